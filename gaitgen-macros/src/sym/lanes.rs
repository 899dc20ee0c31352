//! Four-lane expressions: derivatives along four inputs at once.
//!
//! A forward-mode sweep with respect to four joint coordinates carries, for every scalar node,
//! its four partial derivatives together as one lane node (one AVX2 register in the generated
//! code). The derivative rules only ever multiply a lane node by a scalar of the primal graph
//! (`d(a b) = da b + a db`), so a lane node is a sum, difference or negation of lane nodes, a
//! lane node scaled by a scalar node, or a constant seed. Like [`Graph`], the lane graph is
//! hash-consed and its constructors drop zeros, so a lane node's cost is paid once however many
//! outputs share it, and lanes that are structurally zero cost nothing extra.

use super::graph::{Dag, Graph, Id, Node, Operands, ONE, ZERO};

/// Index of a node in a [`LaneGraph`].
pub type LId = u32;

/// The zero lanes, always node 0.
pub const LZERO: LId = 0;

/// One four-lane operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LNode {
    /// Constant lanes, by bit pattern (`-0.0` normalised to `0.0`).
    Const([u64; 4]),
    /// `a + b`, operands ordered.
    Add(LId, LId),
    /// `a - b`.
    Sub(LId, LId),
    /// `-a`.
    Neg(LId),
    /// `a * s`, every lane times the scalar node `s`.
    Scale(LId, Id),
}

/// The interned four-lane DAG, over the scalars of a [`Graph`].
#[derive(Debug)]
pub struct LaneGraph {
    dag: Dag<LNode>,
}

impl Default for LaneGraph {
    fn default() -> Self {
        Self::new()
    }
}

impl LaneGraph {
    /// A lane graph holding only the zero lanes.
    pub fn new() -> Self {
        let mut lg = LaneGraph { dag: Dag::new() };
        let z = lg.constant([0.0; 4]);
        debug_assert_eq!(z, LZERO);
        lg
    }

    /// The node behind an id.
    pub fn node(&self, id: LId) -> LNode {
        self.dag.node(id)
    }

    fn intern(&mut self, node: LNode) -> LId {
        self.dag.intern(node)
    }

    /// The constant lanes of a node, if it is one.
    pub fn as_const(&self, id: LId) -> Option<[f64; 4]> {
        match self.node(id) {
            LNode::Const(bits) => Some(bits.map(f64::from_bits)),
            _ => None,
        }
    }

    /// Constant lanes (finite, as model data is validated before use).
    pub fn constant(&mut self, x: [f64; 4]) -> LId {
        let bits = x.map(|v| if v == 0.0 { 0f64 } else { v }.to_bits());
        self.intern(LNode::Const(bits))
    }

    /// The seed `e_lane`: one in `lane`, zero elsewhere.
    pub fn unit(&mut self, lane: usize) -> LId {
        let mut x = [0.0; 4];
        x[lane] = 1.0;
        self.constant(x)
    }

    /// `-a`.
    pub fn neg(&mut self, a: LId) -> LId {
        match self.node(a) {
            LNode::Const(_) => {
                let c = self.as_const(a).expect("constant");
                self.constant(c.map(|v| -v))
            }
            LNode::Neg(x) => x,
            LNode::Sub(x, y) => self.sub(y, x),
            _ => self.intern(LNode::Neg(a)),
        }
    }

    /// `a + b`.
    pub fn add(&mut self, g: &mut Graph, a: LId, b: LId) -> LId {
        if a == LZERO {
            return b;
        }
        if b == LZERO {
            return a;
        }
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant([x[0] + y[0], x[1] + y[1], x[2] + y[2], x[3] + y[3]]);
        }
        match (self.node(a), self.node(b)) {
            (_, LNode::Neg(nb)) => return self.sub(a, nb),
            (LNode::Neg(na), _) => return self.sub(b, na),
            // Two scalars in the same constant lanes: one scalar sum, one product.
            (LNode::Scale(ca, s), LNode::Scale(cb, t))
                if ca == cb && self.as_const(ca).is_some() =>
            {
                let st = g.add(s, t);
                return self.scale(g, ca, st);
            }
            _ => {}
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(LNode::Add(a, b))
    }

    /// `a - b`.
    pub fn sub(&mut self, a: LId, b: LId) -> LId {
        if a == b {
            return LZERO;
        }
        if b == LZERO {
            return a;
        }
        if a == LZERO {
            return self.neg(b);
        }
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant([x[0] - y[0], x[1] - y[1], x[2] - y[2], x[3] - y[3]]);
        }
        if let LNode::Neg(nb) = self.node(b) {
            return self.add_plain(a, nb);
        }
        if let LNode::Neg(na) = self.node(a) {
            // -x - b = -(x + b): one negation instead of two.
            let s = self.add_plain(na, b);
            return self.neg(s);
        }
        self.intern(LNode::Sub(a, b))
    }

    /// `a + b` of two non-negated, non-zero operands (no scalar folding needed).
    fn add_plain(&mut self, a: LId, b: LId) -> LId {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(LNode::Add(a, b))
    }

    /// `a * s`: every lane of `a` times the scalar node `s`.
    pub fn scale(&mut self, g: &mut Graph, a: LId, s: Id) -> LId {
        if a == LZERO || s == ZERO {
            return LZERO;
        }
        if s == ONE {
            return a;
        }
        if let Some(k) = g.as_const(s) {
            if let Some(c) = self.as_const(a) {
                return self.constant(c.map(|v| v * k));
            }
            if k < 0.0 {
                let pos = g.constant(-k);
                let p = self.scale(g, a, pos);
                return self.neg(p);
            }
        }
        if let Node::Neg(t) = g.node(s) {
            let p = self.scale(g, a, t);
            return self.neg(p);
        }
        match self.node(a) {
            LNode::Neg(x) => {
                let p = self.scale(g, x, s);
                self.neg(p)
            }
            // A scalar in constant lanes stays one: the product of the scalars may already
            // exist in the primal graph.
            LNode::Scale(c, t) if self.as_const(c).is_some() => {
                let ts = g.mul(t, s);
                self.scale(g, c, ts)
            }
            _ => self.intern(LNode::Scale(a, s)),
        }
    }

    /// The lane operands (lane ids, by arity) and the scalar operand of a node.
    pub fn operands(&self, id: LId) -> (Operands, Option<Id>) {
        match self.node(id) {
            LNode::Const(_) => (Operands::None, None),
            LNode::Add(a, b) | LNode::Sub(a, b) => (Operands::Two(a, b), None),
            LNode::Neg(a) => (Operands::One(a), None),
            LNode::Scale(a, s) => (Operands::One(a), Some(s)),
        }
    }

    /// Every lane node reachable from `roots`, in increasing id (topological) order.
    pub fn reachable(&self, roots: &[LId]) -> Vec<LId> {
        self.dag.reachable(roots, |id| self.operands(id).0)
    }

    /// Evaluates a lane node numerically (used by the compiler's own unit tests).
    #[cfg(test)]
    pub fn eval(&self, g: &Graph, id: LId, value_of: &dyn Fn(super::Var) -> f64) -> [f64; 4] {
        let mut val = std::collections::HashMap::<LId, [f64; 4]>::new();
        for n in self.reachable(&[id]) {
            let get = |x: LId| val[&x];
            let scalar = |s: Id| g.eval(s, value_of);
            let zip = |a: [f64; 4], b: [f64; 4], f: fn(f64, f64) -> f64| {
                std::array::from_fn(|k| f(a[k], b[k]))
            };
            let v = match self.node(n) {
                LNode::Const(bits) => bits.map(f64::from_bits),
                LNode::Add(a, b) => zip(get(a), get(b), |x, y| x + y),
                LNode::Sub(a, b) => zip(get(a), get(b), |x, y| x - y),
                LNode::Neg(a) => get(a).map(|x| -x),
                LNode::Scale(a, s) => get(a).map(|x| x * scalar(s)),
            };
            val.insert(n, v);
        }
        val[&id]
    }

    /// The scalar nodes that the lane nodes `order` read.
    pub fn scalars(&self, order: &[LId]) -> Vec<Id> {
        order.iter().filter_map(|&n| self.operands(n).1).collect()
    }
}
