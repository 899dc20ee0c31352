//! Stage 5: emission. Lowers the graph to straight-line Rust and wraps it in the model's items.
//!
//! Each generated function walks the nodes its outputs reach, in topological order, into one
//! `let` binding per operation; the sine and cosine of a joint angle come from one `sin_cos` call.
//! Nothing else is emitted: no loops, no branches on model data, no allocation.

use crate::algo::{Jacobians, LaneJacobians, Program};
use crate::ir::{JointKind, Tree};
use crate::sym::{Graph, Id, LId, LNode, LaneGraph, Node, Var};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote, ToTokens};
use std::collections::HashMap;

/// Operation counts of one generated function.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Divisions.
    pub divs: usize,
    /// Negations.
    pub negs: usize,
    /// `sin_cos` calls (a lone `sin` or `cos` counts as one).
    pub trig: usize,
    /// Multiplications whose product feeds a single sum, emitted as one multiply-add
    /// (fused where the CPU has FMA; counted in `muls` and `adds` too).
    pub fmas: usize,
    /// Four-lane additions and subtractions (one AVX2 instruction each).
    pub lane_adds: usize,
    /// Four-lane multiplications by a scalar (and divisions by one).
    pub lane_muls: usize,
    /// Four-lane negations.
    pub lane_negs: usize,
    /// Four-lane multiplications emitted as multiply-adds (counted in `lane_muls` and
    /// `lane_adds` too).
    pub lane_fmas: usize,
}

impl Counts {
    /// The doc-comment line of a function's counts.
    fn doc(&self) -> String {
        let fused = if self.fmas > 0 {
            format!(
                " ({} of them multiply-adds, fused on CPUs with FMA)",
                self.fmas
            )
        } else {
            String::new()
        };
        format!(
            "Operation count: {} add/sub, {} mul{fused}, {} div, {} neg, {} sin/cos evaluations.",
            self.adds, self.muls, self.divs, self.negs, self.trig
        )
    }

    /// The counts of a lane body, whose code runs fused.
    fn lanes_doc(&self) -> String {
        format!(
            "On CPUs with AVX2 and FMA the derivatives run four inputs at a time, in four-lane \
             vectors: {} add/sub, {} mul ({} of them multiply-adds) and {} neg on lanes, with \
             {} add/sub, {} mul ({} multiply-adds), {} div, {} neg and {} sin/cos evaluations \
             on scalars.",
            self.lane_adds,
            self.lane_muls,
            self.lane_fmas,
            self.lane_negs,
            self.adds,
            self.muls,
            self.fmas,
            self.divs,
            self.negs,
            self.trig
        )
    }
}

/// The straight-line body of one function.
struct Lowered {
    stmts: Vec<TokenStream>,
    exprs: HashMap<Id, TokenStream>,
    /// The bindings of lane nodes.
    lane_exprs: HashMap<LId, TokenStream>,
    counts: Counts,
    /// Whether q, qd, qdd are read.
    uses: [bool; 3],
    /// Whether the body is written in a generic arithmetic `A: Arith` (small bodies; the
    /// scratch-array form of large ones is plain).
    generic: bool,
}

fn literal(x: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(x.abs());
    if x < 0.0 {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// Functions with more operations than this keep their intermediates in one scratch array
/// instead of `let` bindings: rustc nests a scope per `let` and overflows its stack on a few
/// thousand of them (seen with 3000 on rustc 1.95), while array stores nest nothing.
const MAX_LETS: usize = 1500;

/// Statements per helper function in scratch mode: LLVM's time grows faster than linearly with
/// the size of one function, so large bodies are cut into non-inlined parts that share the
/// scratch array.
const PART: usize = 1500;

/// What every function of one model shares: the facade's path, and the products that are
/// written fused into the sum that uses them.
struct Context {
    krate: TokenStream,
    /// Products with a single use (over all the model's functions), by a sum. Deciding this
    /// once for the whole graph gives a node the same rounding in every function, so that
    /// `mass_matrix` stays bit-identical to `rnea_derivatives`' d tau / d qdd.
    fused: std::collections::HashSet<Id>,
    /// The same for lane products (`a * s` with a single use, by a lane sum).
    lane_fused: std::collections::HashSet<LId>,
}

impl Context {
    fn new(
        g: &Graph,
        lg: &LaneGraph,
        outputs: &[Id],
        lane_outputs: &[LId],
        krate: &TokenStream,
    ) -> Context {
        let lane_order = lg.reachable(lane_outputs);
        let outputs = &[outputs.to_vec(), lg.scalars(&lane_order)].concat();
        let order = g.reachable(outputs);
        let mut uses: HashMap<Id, u32> = HashMap::new();
        let mut count = |id: Id| *uses.entry(id).or_default() += 1;
        for &n in &order {
            g.operands(n).ids().for_each(&mut count);
        }
        for &o in outputs {
            count(o);
        }
        let single_product = |id: Id| matches!(g.node(id), Node::Mul(..)) && uses[&id] == 1;
        let mut fused = std::collections::HashSet::new();
        for &n in &order {
            if let Node::Add(a, b) | Node::Sub(a, b) = g.node(n) {
                if single_product(a) {
                    fused.insert(a);
                } else if single_product(b) {
                    fused.insert(b);
                }
            }
        }
        let mut lane_uses: HashMap<LId, u32> = HashMap::new();
        for &n in &lane_order {
            for a in lg.operands(n).0.ids() {
                *lane_uses.entry(a).or_default() += 1;
            }
        }
        for &o in lane_outputs {
            *lane_uses.entry(o).or_default() += 1;
        }
        let single_scale = |id: LId| matches!(lg.node(id), LNode::Scale(..)) && lane_uses[&id] == 1;
        let mut lane_fused = std::collections::HashSet::new();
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

/// An angle written out as an expression of `q` (a joint coordinate, or sums, differences,
/// negations and constant multiples of them, as joint offsets, mimic multipliers and partial
/// angle sums make), for the argument list of the fused `sin_cos` call; `None` otherwise.
fn angle_expr(g: &Graph, a: Id) -> Option<TokenStream> {
    angle_prec(g, a).map(|(t, _)| t)
}

/// [`angle_expr`] with its precedence (0 sum, 1 product, 2 negation, 3 atom), to parenthesise
/// exactly where the graph's grouping needs it (no `unused_parens` in the user's crate).
fn angle_prec(g: &Graph, a: Id) -> Option<(TokenStream, u8)> {
    let wrap = |(t, p): (TokenStream, u8), min: u8| if p >= min { t } else { quote!((#t)) };
    Some(match g.node(a) {
        Node::Var(Var::Q(i)) => {
            let i = Literal::usize_unsuffixed(i as usize);
            (quote!(q[#i]), 3)
        }
        Node::Const(bits) => {
            let x = f64::from_bits(bits);
            (literal(x), if x < 0.0 { 2 } else { 3 })
        }
        Node::Add(x, y) => {
            let (x, y) = (angle_prec(g, x)?, angle_prec(g, y)?);
            let (x, y) = (wrap(x, 0), wrap(y, 1));
            (quote!(#x + #y), 0)
        }
        Node::Sub(x, y) => {
            let (x, y) = (angle_prec(g, x)?, angle_prec(g, y)?);
            let (x, y) = (wrap(x, 0), wrap(y, 1));
            (quote!(#x - #y), 0)
        }
        Node::Neg(x) => {
            let x = wrap(angle_prec(g, x)?, 2);
            (quote!(-#x), 2)
        }
        Node::Mul(x, y) if g.as_const(x).is_some() || g.as_const(y).is_some() => {
            let (x, y) = (angle_prec(g, x)?, angle_prec(g, y)?);
            let (x, y) = (wrap(x, 1), wrap(y, 2));
            (quote!(#x * #y), 1)
        }
        _ => return None,
    })
}

/// The number of operations (bindings) among `nodes`.
fn ops_in(g: &Graph, nodes: &[Id]) -> usize {
    nodes
        .iter()
        .filter(|&&n| {
            !matches!(
                g.node(n),
                Node::Const(_) | Node::Var(_) | Node::Sin(_) | Node::Cos(_)
            )
        })
        .count()
}

/// The number of operations a body of `outputs` would bind.
fn op_count(g: &Graph, outputs: &[Id]) -> usize {
    ops_in(g, &g.reachable(outputs))
}

fn lower(
    g: &Graph,
    lg: &LaneGraph,
    outputs: &[Id],
    lane_outputs: &[LId],
    ctx: &Context,
    allow_generic: bool,
) -> Lowered {
    let krate = &ctx.krate;
    let lane_order = lg.reachable(lane_outputs);
    let outputs = &[outputs.to_vec(), lg.scalars(&lane_order)].concat();
    let order = g.reachable(outputs);
    let reached: std::collections::HashSet<Id> = order.iter().copied().collect();
    let ops = ops_in(g, &order);
    // (Lane bodies are chosen only for Jacobians whose scalar form fits in `let`s.)
    let scratch = ops > MAX_LETS && lane_order.is_empty();
    // The generic form (small bodies only) writes products fused into sums as multiply-adds.
    let generic = allow_generic && !scratch;
    let fused = |id: Id| generic && ctx.fused.contains(&id);
    let trig_nodes = order
        .iter()
        .filter(|&&n| matches!(g.node(n), Node::Sin(_) | Node::Cos(_)))
        .count();
    let len = Literal::usize_unsuffixed(ops + trig_nodes);
    let mut l = Lowered {
        stmts: if scratch {
            vec![quote!(let mut t = [0.0f64; #len];)]
        } else {
            Vec::new()
        },
        exprs: HashMap::new(),
        lane_exprs: HashMap::new(),
        counts: Counts::default(),
        uses: [false; 3],
        generic,
    };
    assert!(
        lane_order.is_empty() || generic,
        "lane outputs need the generic form"
    );
    // The sines and cosines of all the angles come from one vectorised call (they can cost
    // more than the rest of a small model's arithmetic). Angles are joint coordinates (named after them: `s0`, `c0`) or sums of them and
    // offsets (numbered: `s_0`, `c_0`), written out in the call's argument list.
    let mut angles: Vec<(String, TokenStream, Option<Id>, Option<Id>)> = Vec::new();
    let mut seen_angles = std::collections::HashSet::new();
    for &n in &order {
        if let Node::Sin(a) | Node::Cos(a) = g.node(n) {
            if let Some(arg) = angle_expr(g, a) {
                if seen_angles.insert(a) {
                    let name = match g.node(a) {
                        Node::Var(Var::Q(i)) => format!("{i}"),
                        _ => format!("_{}", angles.len()),
                    };
                    let sin = g.lookup(Node::Sin(a)).filter(|s| reached.contains(s));
                    let cos = g.lookup(Node::Cos(a)).filter(|c| reached.contains(c));
                    angles.push((name, arg, sin, cos));
                }
            }
        }
    }
    let mut next = 0usize;
    let mut stores = Vec::new();
    let n_angles = angles.len();
    if n_angles >= 1 {
        let mut pats = Vec::new();
        let mut args = Vec::new();
        for (i, arg, sin, cos) in angles {
            let mut pat = |id: Option<Id>, name: String, l: &mut Lowered| match id {
                Some(id) => {
                    let ident = format_ident!("{}", name);
                    if scratch {
                        // Helper parts see the scratch array only.
                        let k = Literal::usize_unsuffixed(next);
                        next += 1;
                        stores.push(quote!(t[#k] = #ident;));
                        l.exprs.insert(id, quote!(t[#k]));
                    } else {
                        l.exprs.insert(id, quote!(#ident));
                    }
                    quote!(#ident)
                }
                None => quote!(_),
            };
            let ps = pat(sin, format!("s{i}"), &mut l);
            let pc = pat(cos, format!("c{i}"), &mut l);
            pats.push(quote!((#ps, #pc)));
            args.push(arg);
        }
        l.uses[0] = true;
        l.counts.trig += n_angles;
        let call = if !generic {
            quote!(#krate::trig::sin_cos)
        } else {
            quote!(A::sin_cos)
        };
        l.stmts
            .push(quote!(let [#(#pats),*] = #call([#(#args),*]);));
        l.stmts.append(&mut stores);
    }
    let prelude = l.stmts.len();
    // The nodes the body still computes: the angles of the `sin_cos` call are written in its
    // arguments, so nothing below a bound sine or cosine is needed for them.
    let mut needed = vec![false; g.len()];
    let mut stack: Vec<Id> = outputs.to_vec();
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut needed[id as usize], true) || l.exprs.contains_key(&id) {
            continue;
        }
        stack.extend(g.operands(id).ids());
    }
    for &n in order.iter().filter(|&&n| needed[n as usize]) {
        let e = |l: &Lowered, id: Id| l.exprs[&id].clone();
        let expr = match g.node(n) {
            Node::Const(bits) => literal(f64::from_bits(bits)),
            Node::Var(v) => {
                let (k, name, i) = match v {
                    Var::Q(i) => (0, "q", i),
                    Var::Qd(i) => (1, "qd", i),
                    Var::Qdd(i) => (2, "qdd", i),
                };
                l.uses[k] = true;
                let name = Ident::new(name, Span::call_site());
                let i = Literal::usize_unsuffixed(i as usize);
                quote!(#name[#i])
            }
            Node::Sin(a) | Node::Cos(a) => {
                if l.exprs.contains_key(&n) {
                    continue; // bound together with its twin by `sin_cos`
                }
                let (s_name, c_name) = match g.node(a) {
                    Node::Var(Var::Q(i)) => (format_ident!("s{}", i), format_ident!("c{}", i)),
                    _ => {
                        let k = l.counts.trig;
                        (format_ident!("s_{}", k), format_ident!("c_{}", k))
                    }
                };
                let arg = e(&l, a);
                let sin_id = g.lookup(Node::Sin(a));
                let cos_id = g.lookup(Node::Cos(a));
                let both = sin_id.is_some_and(|s| reached.contains(&s))
                    && cos_id.is_some_and(|c| reached.contains(&c));
                l.counts.trig += 1;
                if scratch {
                    // Both into the scratch array (a slot each), from one call.
                    let (ks, kc) = (next, next + 1);
                    next += 2;
                    let (ks, kc) = (Literal::usize_unsuffixed(ks), Literal::usize_unsuffixed(kc));
                    l.stmts
                        .push(quote!({ let (s, c) = #arg.sin_cos(); t[#ks] = s; t[#kc] = c; }));
                    if let Some(id) = sin_id {
                        l.exprs.insert(id, quote!(t[#ks]));
                    }
                    if let Some(id) = cos_id {
                        l.exprs.insert(id, quote!(t[#kc]));
                    }
                } else if both {
                    l.stmts
                        .push(quote!(let (#s_name, #c_name) = #arg.sin_cos();));
                    l.exprs.insert(sin_id.unwrap_or(n), quote!(#s_name));
                    l.exprs.insert(cos_id.unwrap_or(n), quote!(#c_name));
                } else if matches!(g.node(n), Node::Sin(_)) {
                    l.stmts.push(quote!(let #s_name = #arg.sin();));
                    l.exprs.insert(n, quote!(#s_name));
                } else {
                    l.stmts.push(quote!(let #c_name = #arg.cos();));
                    l.exprs.insert(n, quote!(#c_name));
                }
                continue;
            }
            node => {
                let value = match node {
                    Node::Neg(a) => {
                        l.counts.negs += 1;
                        let a = e(&l, a);
                        quote!(-#a)
                    }
                    Node::Add(a, b) | Node::Sub(a, b) if fused(a) || fused(b) => {
                        l.counts.adds += 1;
                        l.counts.fmas += 1;
                        let sub = matches!(node, Node::Sub(..));
                        let (product, other) = if fused(a) { (a, b) } else { (b, a) };
                        let Node::Mul(m1, m2) = g.node(product) else {
                            unreachable!("only products are fused")
                        };
                        let (m1, m2, c) = (e(&l, m1), e(&l, m2), e(&l, other));
                        match (sub, product == a) {
                            (false, _) => quote!(A::mul_add(#m1, #m2, #c)),
                            (true, true) => quote!(A::mul_sub(#m1, #m2, #c)),
                            (true, false) => quote!(A::neg_mul_add(#m1, #m2, #c)),
                        }
                    }
                    Node::Add(a, b) => {
                        l.counts.adds += 1;
                        let (a, b) = (e(&l, a), e(&l, b));
                        quote!(#a + #b)
                    }
                    Node::Sub(a, b) => {
                        l.counts.adds += 1;
                        let (a, b) = (e(&l, a), e(&l, b));
                        quote!(#a - #b)
                    }
                    Node::Mul(..) if fused(n) => {
                        l.counts.muls += 1;
                        continue; // emitted inside the multiply-add that uses it
                    }
                    Node::Mul(a, b) => {
                        l.counts.muls += 1;
                        let (a, b) = (e(&l, a), e(&l, b));
                        quote!(#a * #b)
                    }
                    Node::Div(a, b) => {
                        l.counts.divs += 1;
                        let (a, b) = (e(&l, a), e(&l, b));
                        quote!(#a / #b)
                    }
                    _ => unreachable!("leaves are handled above"),
                };
                let k = next;
                next += 1;
                if scratch {
                    let k = Literal::usize_unsuffixed(k);
                    l.stmts.push(quote!(t[#k] = #value;));
                    quote!(t[#k])
                } else {
                    let name = format_ident!("x{}", k);
                    l.stmts.push(quote!(let #name = #value;));
                    quote!(#name)
                }
            }
        };
        l.exprs.insert(n, expr);
    }
    if !lane_order.is_empty() {
        l.stmts.push(quote!(let simd = A::simd();));
    }
    let mut next_lane = 0usize;
    for &n in &lane_order {
        let e = |l: &Lowered, id: LId| l.lane_exprs[&id].clone();
        let s = |l: &Lowered, id: Id| l.exprs[&id].clone();
        let fused = |id: LId| ctx.lane_fused.contains(&id);
        let node = lg.node(n);
        let value = match node {
            LNode::Const(bits) => {
                let x = bits.map(|b| literal(f64::from_bits(b)));
                quote!(A::lanes(simd, [#(#x),*]))
            }
            LNode::Add(a, b) | LNode::Sub(a, b) if fused(a) || fused(b) => {
                l.counts.lane_adds += 1;
                l.counts.lane_fmas += 1;
                let sub = matches!(node, LNode::Sub(..));
                let (product, other) = if fused(a) { (a, b) } else { (b, a) };
                let LNode::Scale(v, f) = lg.node(product) else {
                    unreachable!("only lane products are fused")
                };
                let (v, f, c) = (e(&l, v), s(&l, f), e(&l, other));
                match (sub, product == a) {
                    (false, _) => quote!(A::l_mul_add(#v, #f, #c)),
                    (true, true) => quote!(A::l_mul_sub(#v, #f, #c)),
                    (true, false) => quote!(A::l_neg_mul_add(#v, #f, #c)),
                }
            }
            LNode::Add(a, b) => {
                l.counts.lane_adds += 1;
                let (a, b) = (e(&l, a), e(&l, b));
                quote!(A::l_add(#a, #b))
            }
            LNode::Sub(a, b) => {
                l.counts.lane_adds += 1;
                let (a, b) = (e(&l, a), e(&l, b));
                quote!(A::l_sub(#a, #b))
            }
            LNode::Neg(a) => {
                l.counts.lane_negs += 1;
                let a = e(&l, a);
                quote!(A::l_neg(#a))
            }
            LNode::Scale(..) if fused(n) => {
                l.counts.lane_muls += 1;
                continue; // emitted inside the multiply-add that uses it
            }
            LNode::Scale(a, f) => {
                l.counts.lane_muls += 1;
                let (a, f) = (e(&l, a), s(&l, f));
                quote!(A::l_mul(#a, #f))
            }
            LNode::Quot(a, f) => {
                l.counts.lane_muls += 1;
                let (a, f) = (e(&l, a), s(&l, f));
                quote!(A::l_div(#a, #f))
            }
        };
        let name = format_ident!("v{}", next_lane);
        next_lane += 1;
        l.stmts.push(quote!(let #name = #value;));
        l.lane_exprs.insert(n, quote!(#name));
    }
    if scratch {
        // Cut the body into non-inlined parts over the shared scratch array.
        let body = l.stmts.split_off(prelude);
        // The parts take the inputs the whole function reads (the others may not exist).
        let inputs: Vec<Ident> = ["q", "qd", "qdd"]
            .iter()
            .zip(l.uses)
            .filter(|(_, used)| *used)
            .map(|(name, _)| format_ident!("{}", name))
            .collect();
        for (i, part) in body.chunks(PART).enumerate() {
            let name = format_ident!("part{}", i);
            l.stmts.push(quote! {
                #[inline(never)]
                #[allow(unused_variables)]
                fn #name(t: &mut [f64; #len], #(#inputs: &[f64]),*) {
                    #(#part)*
                }
                #name(&mut t, #(#inputs),*);
            });
        }
    }
    l
}

fn params(uses: [bool; 3], n: &Literal) -> TokenStream {
    let names = ["q", "qd", "qdd"];
    let ps = (0..3).map(|k| {
        let name = if uses[k] {
            format_ident!("{}", names[k])
        } else {
            format_ident!("_{}", names[k])
        };
        quote!(#name: &[f64; #n])
    });
    quote!(#(#ps),*)
}

/// The constant-name form of a model name: `swing-ankle` -> `SWING_ANKLE`.
pub fn const_name(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.starts_with(|c: char| c.is_ascii_digit()) || s.is_empty() {
        s.insert(0, '_');
    }
    s
}

/// The type-name form of a model name: `biped4` -> `Biped4`, `my_robot` -> `MyRobot`.
pub fn type_name(name: &str) -> String {
    let mut s = String::new();
    for part in name.split(|c: char| !c.is_ascii_alphanumeric()) {
        let mut chars = part.chars();
        if let Some(first) = chars.next() {
            s.push(first.to_ascii_uppercase());
            s.extend(chars);
        }
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, 'M');
    }
    s
}

fn array(l: &Lowered, ids: &[Id]) -> TokenStream {
    let items = ids.iter().map(|id| &l.exprs[id]);
    quote!([#(#items),*])
}

fn matrix(l: &Lowered, rows: &[Vec<Id>]) -> TokenStream {
    let rows = rows.iter().map(|r| array(l, r));
    quote!([#(#rows),*])
}

fn flatten(rows: &[Vec<Id>]) -> Vec<Id> {
    rows.iter().flatten().copied().collect()
}

fn jac_ids(j: &Jacobians) -> Vec<Id> {
    [flatten(&j.dq), flatten(&j.dqd), flatten(&j.dqdd)].concat()
}

fn lane_ids(j: &LaneJacobians) -> Vec<LId> {
    let dqdd = j.dqdd.as_deref().map(flatten).unwrap_or_default();
    [flatten(&j.dq), flatten(&j.dqd), dqdd].concat()
}

/// The three Jacobian matrices a body computed: from lanes where it has them (a lane body
/// without `dqdd` lanes computes d / d qdd in scalars), else from the scalar nodes.
fn jacobian_matrices(
    l: &Lowered,
    scalar: &Jacobians,
    lanes: Option<&LaneJacobians>,
    dof: usize,
) -> [TokenStream; 3] {
    match lanes.filter(|_| !l.lane_exprs.is_empty()) {
        None => [
            matrix(l, &scalar.dq),
            matrix(l, &scalar.dqd),
            matrix(l, &scalar.dqdd),
        ],
        Some(j) => [
            lane_matrix(l, &j.dq, dof, "dq"),
            lane_matrix(l, &j.dqd, dof, "dqd"),
            match &j.dqdd {
                Some(dqdd) => lane_matrix(l, dqdd, dof, "dqdd"),
                None => matrix(l, &scalar.dqdd),
            },
        ],
    }
}

/// A Jacobian `[[f64; n]; rows]` from its lane rows (`[row][chunk]`): the rows themselves for
/// four joints, else a block that unpacks the chunks.
fn lane_matrix(l: &Lowered, rows: &[Vec<LId>], n: usize, prefix: &str) -> TokenStream {
    if n == 4 {
        let rows = rows.iter().map(|r| {
            let v = &l.lane_exprs[&r[0]];
            quote!(A::to_array(#v))
        });
        return quote!([#(#rows),*]);
    }
    let name = |i: usize, k: usize| format_ident!("{}{}_{}", prefix, i, k);
    let mut stmts = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        for (k, v) in r.iter().enumerate() {
            let (name, v) = (name(i, k), &l.lane_exprs[v]);
            stmts.push(quote!(let #name = A::to_array(#v);));
        }
    }
    let out = (0..rows.len()).map(|i| {
        let row = (0..n).map(|j| {
            let (name, lane) = (name(i, j / 4), Literal::usize_unsuffixed(j % 4));
            quote!(#name[#lane])
        });
        quote!([#(#row),*])
    });
    quote!({ #(#stmts)* [#(#out),*] })
}

/// What a function body computes: scalar outputs, and lane outputs (Jacobian rows).
struct Body {
    scalars: Vec<Id>,
    lanes: Vec<LId>,
}

impl Body {
    fn scalar(ids: Vec<Id>) -> Body {
        Body {
            scalars: ids,
            lanes: Vec::new(),
        }
    }
}

/// A generated function: doc comment with counts, signature, straight-line body.
struct Function {
    counts: Counts,
    body: TokenStream,
    /// Whether q, qd, qdd are read.
    uses: [bool; 3],
    /// Whether the body is generic over `A: Arith`.
    generic: bool,
}

fn function(
    g: &Graph,
    lg: &LaneGraph,
    ctx: &Context,
    body: &Body,
    allow_generic: bool,
    ret: impl FnOnce(&Lowered) -> TokenStream,
) -> Function {
    let l = lower(g, lg, &body.scalars, &body.lanes, ctx, allow_generic);
    let stmts = &l.stmts;
    let value = ret(&l);
    Function {
        counts: l.counts,
        body: quote!({ #(#stmts)* #value }),
        uses: l.uses,
        generic: l.generic,
    }
}

/// One method of the `GaitModel` impl. A generic body goes into `impl Ty` as `NAME_with<A>`,
/// with `NAME_fused`, its fused instantiation compiled for AVX2 and FMA; the method calls that
/// one when `arith::fused_available()`, else the portable instantiation. A body that is not
/// generic is the method's own. Returns the inherent items and the method.
#[allow(clippy::too_many_arguments)]
fn method(
    krate: &TokenStream,
    name: &str,
    params: TokenStream,
    ret: TokenStream,
    body: TokenStream,
    lanes: Option<TokenStream>,
    generic: bool,
    fused: bool,
) -> (TokenStream, TokenStream) {
    let ident = format_ident!("{}", name);
    if !generic {
        return (quote!(), quote!(fn #ident(&self, #params) -> #ret #body));
    }
    let with = format_ident!("{}_with", name);
    let fused_fn = format_ident!("{}_fused", name);
    // The argument names, from `name: type, ...`.
    let parsed: syn::punctuated::Punctuated<syn::PatType, syn::Token![,]> =
        syn::parse::Parser::parse2(
            syn::punctuated::Punctuated::parse_terminated,
            params.clone(),
        )
        .expect("generated parameter lists parse");
    let args: Vec<TokenStream> = parsed.iter().map(|p| p.pat.to_token_stream()).collect();
    let doc_with = format!("`{name}` in the arithmetic `A` (see `gaitgen::arith`).");
    if !fused {
        // `fused = false`: the portable instantiation only, and no `unsafe`.
        return (
            quote! {
                #[doc = #doc_with]
                #[inline(always)]
                fn #with<A: #krate::arith::Arith>(#params) -> #ret #body
            },
            quote! {
                fn #ident(&self, #params) -> #ret {
                    Self::#with::<#krate::arith::Portable>(#(#args),*)
                }
            },
        );
    }
    let doc_fused = format!(
        "`{name}` in fused arithmetic, compiled for AVX2 and FMA (on x86-64). \
         Safety: the CPU must have them, as `arith::fused_available()` checks."
    );
    // A Jacobian's fused code carries four derivatives to a lane (`NAME_lanes`).
    let (lanes_item, fused_with) = match lanes {
        Some(lanes) => {
            let lanes_fn = format_ident!("{}_lanes", name);
            let doc = format!(
                "`{name}` with the derivatives four inputs at a time, in the lanes of `A`."
            );
            (
                quote! {
                    #[doc = #doc]
                    #[inline(always)]
                    fn #lanes_fn<A: #krate::arith::Arith>(#params) -> #ret #lanes
                },
                lanes_fn,
            )
        }
        None => (quote!(), with.clone()),
    };
    (
        quote! {
            #[doc = #doc_with]
            #[inline(always)]
            fn #with<A: #krate::arith::Arith>(#params) -> #ret #body

            #lanes_item

            #[doc = #doc_fused]
            #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
            unsafe fn #fused_fn(#params) -> #ret {
                Self::#fused_with::<#krate::arith::Fused>(#(#args),*)
            }
        },
        quote! {
            fn #ident(&self, #params) -> #ret {
                if #krate::arith::fused_available() {
                    return unsafe { Self::#fused_fn(#(#args),*) };
                }
                Self::#with::<#krate::arith::Portable>(#(#args),*)
            }
        },
    )
}

/// Emits the model struct, its constants and its `GaitModel` implementation.
pub fn model(
    p: &Program,
    ty: &Ident,
    krate: &TokenStream,
    fused: bool,
) -> syn::Result<TokenStream> {
    let g = &p.graph;
    let tree = &p.tree;
    let n = Literal::usize_unsuffixed(tree.dof());

    let lg = &p.lanes;
    let dof = tree.dof();
    let jac_body =
        |values: &[Id], jac: &Jacobians| Body::scalar([values.to_vec(), jac_ids(jac)].concat());
    let rnea_b = Body::scalar(p.tau.clone());
    let rnea_d_b = jac_body(&p.tau, &p.tau_jac);
    let mass_b = Body::scalar(flatten(&p.tau_jac.dqdd));
    let com_b = Body::scalar(p.com.to_vec());
    let gcom_b = Body::scalar(p.gcom.to_vec());
    let zmp_b = Body::scalar(p.zmp.to_vec());
    let zmp_d_b = jac_body(&p.zmp, &p.zmp_jac);
    // The fused (AVX2) code of a Jacobian along q, qd and qdd carries four derivatives to a
    // register: a quarter of the instructions, in three independent chains (one per input
    // family) that the CPU overlaps. Measured on biped4, `rnea_derivatives` 107 -> 93 ns and
    // `zmp_derivatives` 128 -> 99 ns. A single family (the mass matrix, frame Jacobians) is
    // one chain of dependent vector operations, slower than its scalar columns side by side
    // (`mass_matrix` 26 -> 45 ns), and so is the portable code on arrays of lanes
    // (`rnea_derivatives` 127 -> 151 ns): those stay scalar.
    // d tau / d qdd stays scalar there too, bit-identical to `mass_matrix` (3 ns more than in
    // lanes, measured).
    let lanes_body = |values: &[Id], jac: &Jacobians, lanes: &Option<LaneJacobians>| {
        let small = op_count(g, &[values.to_vec(), jac_ids(jac)].concat()) <= MAX_LETS;
        let lanes = lanes.as_ref().filter(|_| fused && small)?;
        let scalar_dqdd = match lanes.dqdd {
            Some(_) => Vec::new(),
            None => flatten(&jac.dqdd),
        };
        Some(Body {
            scalars: [values.to_vec(), scalar_dqdd].concat(),
            lanes: lane_ids(lanes),
        })
    };
    let rnea_d_lb = lanes_body(&p.tau, &p.tau_jac, &p.tau_lanes);
    let zmp_d_lb = lanes_body(&p.zmp, &p.zmp_jac, &p.zmp_lanes);
    let frame_pos_b: Vec<Body> = p
        .frame_pos
        .iter()
        .map(|f| Body::scalar(f.to_vec()))
        .collect();
    let frame_jac_b: Vec<Body> = p
        .frame_jac
        .iter()
        .map(|j| Body::scalar(flatten(j)))
        .collect();
    let bodies = [
        &rnea_b, &rnea_d_b, &mass_b, &com_b, &gcom_b, &zmp_b, &zmp_d_b,
    ]
    .into_iter()
    .chain(rnea_d_lb.iter().chain(&zmp_d_lb))
    .chain(&frame_pos_b)
    .chain(&frame_jac_b);
    let (mut all_scalars, mut all_lanes) = (Vec::new(), Vec::new());
    for b in bodies {
        all_scalars.extend(&b.scalars);
        all_lanes.extend(&b.lanes);
    }
    let ctx = Context::new(g, lg, &all_scalars, &all_lanes, krate);
    let rnea = function(g, lg, &ctx, &rnea_b, true, |l| array(l, &p.tau));
    let rnea_d_ret = |l: &Lowered| {
        let tau = array(l, &p.tau);
        let [dq, dqd, dqdd] = jacobian_matrices(l, &p.tau_jac, p.tau_lanes.as_ref(), dof);
        quote!(#krate::RneaDerivatives { tau: #tau, dtau_dq: #dq, dtau_dqd: #dqd, dtau_dqdd: #dqdd })
    };
    let rnea_d = function(g, lg, &ctx, &rnea_d_b, true, rnea_d_ret);
    let rnea_d_lanes = rnea_d_lb.map(|b| function(g, lg, &ctx, &b, true, rnea_d_ret));
    let mass_fn = function(g, lg, &ctx, &mass_b, true, |l| matrix(l, &p.tau_jac.dqdd));
    let com = function(g, lg, &ctx, &com_b, true, |l| array(l, &p.com));
    let gcom = function(g, lg, &ctx, &gcom_b, true, |l| array(l, &p.gcom));
    let zmp = function(g, lg, &ctx, &zmp_b, true, |l| array(l, &p.zmp));
    let zmp_d_ret = |l: &Lowered| {
        let z = array(l, &p.zmp);
        let [dq, dqd, dqdd] = jacobian_matrices(l, &p.zmp_jac, p.zmp_lanes.as_ref(), dof);
        quote!(#krate::ZmpDerivatives { zmp: #z, dzmp_dq: #dq, dzmp_dqd: #dqd, dzmp_dqdd: #dqdd })
    };
    let zmp_d = function(g, lg, &ctx, &zmp_d_b, true, zmp_d_ret);
    let zmp_d_lanes = zmp_d_lb.map(|b| function(g, lg, &ctx, &b, true, zmp_d_ret));

    // Frames: one straight-line arm per frame.
    let mut pos_arms = Vec::new();
    let mut jac_arms = Vec::new();
    let mut frame_counts = Counts::default();
    let mut jac_counts = Counts::default();
    let (mut frame_pos_uses, mut frame_jac_uses) = (false, false);
    // The frame methods match on the frame: generic only if every arm can be.
    let frames_generic =
        p.frame_pos.iter().zip(&p.frame_jac).all(|(pos, jac)| {
            op_count(g, pos) <= MAX_LETS && op_count(g, &flatten(jac)) <= MAX_LETS
        });
    let (mut frame_pos_generic, mut frame_jac_generic) = (true, true);
    for (k, ((pos, pos_b), (jac, jac_b))) in p
        .frame_pos
        .iter()
        .zip(&frame_pos_b)
        .zip(p.frame_jac.iter().zip(&frame_jac_b))
        .enumerate()
    {
        let k = Literal::usize_unsuffixed(k);
        let f = function(g, lg, &ctx, pos_b, frames_generic, |l| array(l, pos));
        frame_pos_uses |= f.uses[0];
        frame_pos_generic &= f.generic;
        frame_counts = max_counts(frame_counts, f.counts);
        let body = f.body;
        pos_arms.push(quote!(#k => #body));
        let f = function(g, lg, &ctx, jac_b, frames_generic, |l| matrix(l, jac));
        frame_jac_uses |= f.uses[0];
        frame_jac_generic &= f.generic;
        jac_counts = max_counts(jac_counts, f.counts);
        let body = f.body;
        jac_arms.push(quote!(#k => #body));
    }
    let n_frames = tree.frames.len();
    let q_pos = if frame_pos_uses {
        quote!(q)
    } else {
        quote!(_q)
    };
    let q_jac = if frame_jac_uses {
        quote!(q)
    } else {
        quote!(_q)
    };

    // Names and constants.
    let name = &tree.name;
    let joint_names: Vec<&str> = tree.joints().map(|j| j.name.as_str()).collect();
    let frame_names: Vec<&str> = tree.frames.iter().map(|f| f.name.as_str()).collect();
    let mut seen = HashMap::new();
    let mut consts = Vec::new();
    for (kind, names) in [("JOINT", &joint_names), ("FRAME", &frame_names)] {
        for (i, nm) in names.iter().enumerate() {
            let c = format!("{kind}_{}", const_name(nm));
            if let Some(prev) = seen.insert(c.clone(), *nm) {
                return Err(syn::Error::new(
                    Span::call_site(),
                    format!(
                        "{} names `{prev}` and `{nm}` both map to the constant `{c}`: rename one",
                        kind.to_lowercase()
                    ),
                ));
            }
            let ident = Ident::new(&c, Span::call_site());
            let doc = if kind == "JOINT" {
                format!("Index of joint `{nm}` in `q`, `qd`, `qdd` and `tau`.")
            } else {
                format!("Index of frame `{nm}` for `frame_position` and `frame_jacobian`.")
            };
            let i = Literal::usize_unsuffixed(i);
            consts.push(quote!(#[doc = #doc] pub const #ident: usize = #i;));
        }
    }
    let mass = literal(tree.moving_mass());
    let gravity = tree.gravity.map(literal);
    let tree_tokens = tree_model(tree, krate);

    let doc_struct = format!(
        "The `{name}` model compiled by `gait_model!`: {n} joints ({}), {} bodies, {} frames, \
         moving mass {} kg.\n\nGeneralised coordinates are the movable joints in depth-first \
         order from the root link `{}`, children in file order.",
        joint_names.join(", "),
        tree.bodies.len(),
        n_frames,
        tree.moving_mass(),
        tree.bodies[0].name,
    );
    let doc = |what: &str, c: Counts| format!("{what}\n\n{}", c.doc());
    let d_rnea = doc(
        "Inverse dynamics: the unrolled Newton-Euler recursions (eqs 5-7).",
        rnea.counts,
    );
    // The counts of the fused code, where it has its own body in lanes.
    let lanes_doc = |f: &Option<Function>| match f {
        Some(f) => format!("\n\n{}", f.counts.lanes_doc()),
        None => String::new(),
    };
    let d_rnea_d = doc(
        "Torques and their exact Jacobians w.r.t. q, qd, qdd.",
        rnea_d.counts,
    ) + &lanes_doc(&rnea_d_lanes);
    let d_mass = doc(
        "Joint-space mass matrix M(q) = d tau / d qdd.",
        mass_fn.counts,
    );
    let d_com = doc(
        "Centre of mass of the moving bodies, root frame.",
        com.counts,
    );
    let d_gcom = doc(
        "Ground projection of the centre of mass (eq 11).",
        gcom.counts,
    );
    let d_zmp = doc(
        "Zero-moment point on the ground plane (eq 10 with rotational inertia).",
        zmp.counts,
    );
    let d_zmp_d = doc(
        "ZMP and its exact Jacobians w.r.t. q, qd, qdd.",
        zmp_d.counts,
    ) + &lanes_doc(&zmp_d_lanes);
    let d_fp = doc(
        "World position of a frame (largest arm's count below).",
        frame_counts,
    );
    let d_fj = doc(
        "Jacobian d position / d q of a frame (largest arm's count below).",
        jac_counts,
    );
    let p_rnea = params(rnea.uses, &n);
    let p_rnea_d = params(rnea_d.uses, &n);
    let p_zmp = params(zmp.uses, &n);
    let p_zmp_d = params(zmp_d.uses, &n);
    let q_of = |uses: bool| if uses { quote!(q) } else { quote!(_q) };
    let q_mass = q_of(mass_fn.uses[0]);
    let q_com = q_of(com.uses[0]);
    let q_gcom = q_of(gcom.uses[0]);
    let panic_msg = format!("frame index {{}} out of range: `{name}` has {n_frames} frames");
    let frame_pos_body = quote!({
        match frame {
            #(#pos_arms,)*
            _ => panic!(#panic_msg, frame),
        }
    });
    let frame_jac_body = quote!({
        match frame {
            #(#jac_arms,)*
            _ => panic!(#panic_msg, frame),
        }
    });
    let (inherent, methods): (Vec<TokenStream>, Vec<TokenStream>) = [
        (
            d_rnea,
            "rnea",
            p_rnea,
            quote!([f64; #n]),
            rnea.body,
            rnea.generic,
        ),
        (
            d_rnea_d,
            "rnea_derivatives",
            p_rnea_d,
            quote!(#krate::RneaDerivatives<#n>),
            rnea_d.body,
            rnea_d.generic,
        ),
        (
            d_mass,
            "mass_matrix",
            quote!(#q_mass: &[f64; #n]),
            quote!([[f64; #n]; #n]),
            mass_fn.body,
            mass_fn.generic,
        ),
        (
            d_fp,
            "frame_position",
            quote!(frame: usize, #q_pos: &[f64; #n]),
            quote!([f64; 3]),
            frame_pos_body,
            frame_pos_generic,
        ),
        (
            d_fj,
            "frame_jacobian",
            quote!(frame: usize, #q_jac: &[f64; #n]),
            quote!([[f64; #n]; 3]),
            frame_jac_body,
            frame_jac_generic,
        ),
        (
            d_com,
            "com",
            quote!(#q_com: &[f64; #n]),
            quote!([f64; 3]),
            com.body,
            com.generic,
        ),
        (
            d_gcom,
            "gcom",
            quote!(#q_gcom: &[f64; #n]),
            quote!([f64; 3]),
            gcom.body,
            gcom.generic,
        ),
        (d_zmp, "zmp", p_zmp, quote!([f64; 3]), zmp.body, zmp.generic),
        (
            d_zmp_d,
            "zmp_derivatives",
            p_zmp_d,
            quote!(#krate::ZmpDerivatives<#n>),
            zmp_d.body,
            zmp_d.generic,
        ),
    ]
    .into_iter()
    .map(|(doc, name, params, ret, body, generic)| {
        let lanes = match name {
            "rnea_derivatives" => rnea_d_lanes.as_ref(),
            "zmp_derivatives" => zmp_d_lanes.as_ref(),
            _ => None,
        };
        let lanes = lanes.map(|f| f.body.clone());
        let (item, m) = method(krate, name, params, ret, body, lanes, generic, fused);
        (item, quote!(#[doc = #doc] #[inline] #m))
    })
    .unzip();

    Ok(quote! {
        #[doc = #doc_struct]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
        pub struct #ty;

        #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
        impl #ty {
            #(#consts)*
            #(#inherent)*
        }

        #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
        impl #krate::GaitModel<#n> for #ty {
            const NAME: &'static str = #name;
            const JOINT_NAMES: [&'static str; #n] = [#(#joint_names),*];
            const FRAME_NAMES: &'static [&'static str] = &[#(#frame_names),*];
            const TOTAL_MASS: f64 = #mass;
            const GRAVITY: [f64; 3] = [#(#gravity),*];
            const TREE: #krate::TreeModel = #tree_tokens;

            #(#methods)*
        }
    })
}

fn max_counts(a: Counts, b: Counts) -> Counts {
    if b.adds + b.muls + b.divs + b.trig > a.adds + a.muls + a.divs + a.trig {
        b
    } else {
        a
    }
}

/// The static tree description the interpreted oracle runs on.
fn tree_model(tree: &Tree, krate: &TokenStream) -> TokenStream {
    let m3 = |m: &[[f64; 3]; 3]| {
        let rows = m.iter().map(|r| {
            let r = r.map(literal);
            quote!([#(#r),*])
        });
        quote!([#(#rows),*])
    };
    let v3 = |v: &[f64; 3]| {
        let v = v.map(literal);
        quote!([#(#v),*])
    };
    let pose = |p: &crate::ir::Pose| {
        let (r, t) = (m3(&p.rot), v3(&p.pos));
        quote!(#krate::tree::Pose { rot: #r, pos: #t })
    };
    let bodies = tree.bodies.iter().map(|b| {
        let name = &b.name;
        let parent = match b.parent {
            Some(p) => {
                let p = Literal::usize_unsuffixed(p);
                quote!(Some(#p))
            }
            None => quote!(None),
        };
        let joint = match &b.joint {
            Some(j) => {
                let jname = &j.name;
                let kind = match j.kind {
                    JointKind::Revolute => quote!(#krate::tree::JointKind::Revolute),
                    JointKind::Prismatic => quote!(#krate::tree::JointKind::Prismatic),
                };
                let origin = pose(&j.origin);
                let axis = v3(&j.axis);
                let coordinate = Literal::usize_unsuffixed(j.coordinate);
                let multiplier = literal(j.multiplier);
                let offset = literal(j.offset);
                let mimic = j.mimic;
                quote!(Some(#krate::tree::JointModel {
                    name: #jname, kind: #kind, origin: #origin, axis: #axis,
                    coordinate: #coordinate, multiplier: #multiplier, offset: #offset, mimic: #mimic,
                }))
            }
            None => quote!(None),
        };
        let mass = literal(b.inertia.mass);
        let com = v3(&b.inertia.com);
        let inertia = m3(&b.inertia.inertia);
        quote!(#krate::tree::BodyModel { name: #name, parent: #parent, joint: #joint, mass: #mass, com: #com, inertia: #inertia })
    });
    let frames = tree.frames.iter().map(|f| {
        let name = &f.name;
        let body = Literal::usize_unsuffixed(f.body);
        let offset = pose(&f.offset);
        quote!(#krate::tree::FrameModel { name: #name, body: #body, offset: #offset })
    });
    let name = &tree.name;
    let gravity = v3(&tree.gravity);
    quote!(#krate::TreeModel {
        name: #name,
        bodies: &[#(#bodies),*],
        frames: &[#(#frames),*],
        gravity: #gravity,
    })
}
