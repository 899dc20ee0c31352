//! Which products are written fused into the sum that uses them (multiply-adds).

use crate::sym::{Graph, Id, LId, LNode, LaneGraph, Node};
use proc_macro2::TokenStream;
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

/// What every function of one model shares: the facade's path, and the products that are
/// written fused into the sum that uses them.
pub struct Context {
    /// The path of the facade crate (`::gaitgen`).
    pub krate: TokenStream,
    /// Products with a single use (over all the model's functions), by a sum. Deciding this
    /// once for the whole graph gives a node the same rounding in every function, so that
    /// `mass_matrix` stays bit-identical to `rnea_derivatives`' d tau / d qdd.
    pub fused: HashSet<Id>,
    /// The same for lane products (`a * s` with a single use, by a lane sum).
    pub lane_fused: HashSet<LId>,
}

impl Context {
    /// The fusion decisions over every output of the model, scalar and lane.
    pub fn new(
        g: &Graph,
        lg: &LaneGraph,
        outputs: &[Id],
        lane_outputs: &[LId],
        krate: &TokenStream,
    ) -> Context {
        let (lane_order, outputs, order) = super::lower::reach(g, lg, outputs, lane_outputs);
        let outputs = &outputs;
        let mut uses: HashMap<Id, u32> = HashMap::default();
        let mut count = |id: Id| *uses.entry(id).or_default() += 1;
        for &n in &order {
            g.operands(n).ids().for_each(&mut count);
        }
        for &o in outputs {
            count(o);
        }
        let single_product = |id: Id| matches!(g.node(id), Node::Mul(..)) && uses[&id] == 1;
        let mut fused = HashSet::default();
        for &n in &order {
            if let Node::Add(a, b) | Node::Sub(a, b) = g.node(n) {
                if single_product(a) {
                    fused.insert(a);
                } else if single_product(b) {
                    fused.insert(b);
                }
            }
        }
        let mut lane_uses: HashMap<LId, u32> = HashMap::default();
        for &n in &lane_order {
            for a in lg.operands(n).0.ids() {
                *lane_uses.entry(a).or_default() += 1;
            }
        }
        for &o in lane_outputs {
            *lane_uses.entry(o).or_default() += 1;
        }
        let single_scale = |id: LId| matches!(lg.node(id), LNode::Scale(..)) && lane_uses[&id] == 1;
        let mut lane_fused = HashSet::default();
        for &n in &lane_order {
            if let LNode::Add(a, b) | LNode::Sub(a, b) = lg.node(n) {
                if single_scale(a) {
                    lane_fused.insert(a);
                } else if single_scale(b) {
                    lane_fused.insert(b);
                }
            }
        }
        Context {
            krate: krate.clone(),
            fused,
            lane_fused,
        }
    }
}
