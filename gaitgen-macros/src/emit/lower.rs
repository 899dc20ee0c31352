//! Lowering: the nodes a function's outputs reach, in topological order, into a linear list of
//! `let` statements (one per operation), each with the values it defines and reads.
//!
//! The sines and cosines of all joint angles come first, from one vectorised `A::sin_cos`
//! call. Inputs (`q[i]`, ...) and constants are written in place and bind nothing. The list is
//! the input of [`super::parts`], which emits it as one body or cuts it into functions.
//!
//! Statements are written as text, parsed into tokens once per body or part: inside a proc
//! macro every token built one at a time is a call into the compiler, and the large models
//! emit hundreds of thousands of statements.

use super::counts::Counts;
use super::fusion::Context;
use super::names::literal_text as literal;
use crate::sym::{Graph, Id, LId, LNode, LaneGraph, Node, Var};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

/// A value a statement binds: a scalar node or a lane node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Val {
    /// A scalar (`f64`).
    S(Id),
    /// Four lanes (`A::Lanes`).
    L(LId),
}

/// One statement of a lowered body.
pub struct Instr {
    /// The values it binds.
    pub defs: Vec<Val>,
    /// The bound values it reads.
    pub uses: Vec<Val>,
    /// The statement's text (`let x3 = x1 * x2;`).
    pub code: String,
}

/// A function body lowered to statements.
pub struct Lowered {
    /// The statements, in an order where each value is bound before it is read.
    pub instrs: Vec<Instr>,
    /// How each scalar node is written: its binding's name, an input, or a literal.
    pub exprs: HashMap<Id, String>,
    /// The bindings of lane nodes.
    pub lane_exprs: HashMap<LId, String>,
    /// Operation counts.
    pub counts: Counts,
    /// Whether q, qd, qdd are read.
    pub uses: [bool; 3],
    /// The scalars bound by a statement.
    bound: HashSet<Id>,
}

impl Lowered {
    /// Whether the body computes lane values (it then needs `let simd = A::simd();`).
    pub fn has_lanes(&self) -> bool {
        !self.lane_exprs.is_empty()
    }

    /// Whether a scalar is bound by a statement (not an input or a literal).
    pub fn is_bound(&self, id: Id) -> bool {
        self.bound.contains(&id)
    }
}

/// An angle written out as an expression of `q` (a joint coordinate, or sums, differences,
/// negations and constant multiples of them, as joint offsets, mimic multipliers and partial
/// angle sums make), for the argument list of the fused `sin_cos` call; `None` otherwise.
fn angle_expr(g: &Graph, a: Id) -> Option<String> {
    angle_prec(g, a).map(|(t, _)| t)
}

/// [`angle_expr`] with its precedence (0 sum, 1 product, 2 negation, 3 atom), to parenthesise
/// exactly where the graph's grouping needs it (no `unused_parens` in the user's crate).
fn angle_prec(g: &Graph, a: Id) -> Option<(String, u8)> {
    let wrap = |(t, p): (String, u8), min: u8| if p >= min { t } else { format!("({t})") };
    Some(match g.node(a) {
        Node::Var(Var::Q(i)) => (format!("q[{i}]"), 3),
        Node::Const(bits) => {
            let x = f64::from_bits(bits);
            (literal(x), if x < 0.0 { 2 } else { 3 })
        }
        Node::Add(x, y) => {
            let (x, y) = (angle_prec(g, x)?, angle_prec(g, y)?);
            let (x, y) = (wrap(x, 0), wrap(y, 1));
            (format!("{x} + {y}"), 0)
        }
        Node::Sub(x, y) => {
            let (x, y) = (angle_prec(g, x)?, angle_prec(g, y)?);
            let (x, y) = (wrap(x, 0), wrap(y, 1));
            (format!("{x} - {y}"), 0)
        }
        Node::Neg(x) => {
            let x = wrap(angle_prec(g, x)?, 2);
            (negated(&x), 2)
        }
        Node::Mul(x, y) if g.as_const(x).is_some() || g.as_const(y).is_some() => {
            let (x, y) = (angle_prec(g, x)?, angle_prec(g, y)?);
            let (x, y) = (wrap(x, 1), wrap(y, 2));
            (format!("{x} * {y}"), 1)
        }
        _ => return None,
    })
}

/// The `Arith` operation of a product fused into a sum or difference (`prefix` `l_` for lanes):
/// `p + c` is `mul_add`, `p - c` is `mul_sub`, `c - p` is `neg_mul_add`.
fn multiply_add(prefix: &str, sub: bool, product_first: bool) -> String {
    let name = match (sub, product_first) {
        (false, _) => "mul_add",
        (true, true) => "mul_sub",
        (true, false) => "neg_mul_add",
    };
    format!("{prefix}{name}")
}

/// `-x`, spaced when `x` is itself negative (`- -0.5`: the same tokens as `-` before a
/// negative literal, never the joint `--`).
fn negated(x: &str) -> String {
    if x.starts_with('-') {
        format!("- {x}")
    } else {
        format!("-{x}")
    }
}

/// The nodes a body of `outputs` and `lane_outputs` reaches: the lane nodes, the outputs
/// together with the scalars the lane nodes read, and the scalar nodes, each in topological
/// order.
pub fn reach(
    g: &Graph,
    lg: &LaneGraph,
    outputs: &[Id],
    lane_outputs: &[LId],
) -> (Vec<LId>, Vec<Id>, Vec<Id>) {
    let lane_order = lg.reachable(lane_outputs);
    let outputs = [outputs.to_vec(), lg.scalars(&lane_order)].concat();
    let order = g.reachable(&outputs);
    (lane_order, outputs, order)
}

/// The statements being built, and the names handed out so far.
struct Builder<'a> {
    l: Lowered,
    g: &'a Graph,
}

impl Builder<'_> {
    fn expr(&self, id: Id) -> &str {
        &self.l.exprs[&id]
    }

    /// The value a scalar operand reads, if it is bound.
    fn val(&self, id: Id) -> Option<Val> {
        self.l.bound.contains(&id).then_some(Val::S(id))
    }

    fn push(&mut self, defs: Vec<Val>, reads: &[Id], lane_reads: &[LId], code: String) {
        let mut uses: Vec<Val> = reads.iter().filter_map(|&r| self.val(r)).collect();
        uses.extend(lane_reads.iter().map(|&r| Val::L(r)));
        for d in &defs {
            if let Val::S(id) = d {
                self.l.bound.insert(*id);
            }
        }
        self.l.instrs.push(Instr { defs, uses, code });
    }
}

/// Lowers the body computing `outputs` (scalars) and `lane_outputs`, in the generic
/// arithmetic `A`: products fused into their sum are written `A::mul_add` and friends.
pub fn lower(
    g: &Graph,
    lg: &LaneGraph,
    outputs: &[Id],
    lane_outputs: &[LId],
    ctx: &Context,
) -> Lowered {
    let (lane_order, outputs, order) = reach(g, lg, outputs, lane_outputs);
    let reached: HashSet<Id> = order.iter().copied().collect();
    let mut b = Builder {
        l: Lowered {
            instrs: Vec::new(),
            exprs: HashMap::default(),
            lane_exprs: HashMap::default(),
            counts: Counts::default(),
            uses: [false; 3],
            bound: HashSet::default(),
        },
        g,
    };
    lower_angles(&mut b, &order, &reached);
    let needed = needed(&b, &outputs);
    let mut next = 0usize;
    for &n in order.iter().filter(|&&n| needed[n as usize]) {
        let expr = match g.node(n) {
            Node::Const(bits) => literal(f64::from_bits(bits)),
            Node::Var(v) => input(&mut b, v),
            Node::Spline { spline, order, a } => {
                b.l.counts.splines += 1;
                let name = format!("x{next}");
                next += 1;
                let code = format!(
                    "let {name} = Self::{}.derivative({}, {order});",
                    spline_name(spline),
                    b.expr(a)
                );
                b.push(vec![Val::S(n)], &[a], &[], code);
                name
            }
            Node::Sin(a) | Node::Cos(a) => {
                // Unless bound together with its twin by `sin_cos`.
                if !b.l.exprs.contains_key(&n) {
                    lower_lone_trig(&mut b, n, a, &reached);
                }
                continue;
            }
            _ => {
                // A product fused into the multiply-add that uses it is emitted there.
                let Some((value, reads)) = operation(&mut b, n, ctx) else {
                    continue;
                };
                let name = format!("x{next}");
                next += 1;
                b.push(
                    vec![Val::S(n)],
                    &reads,
                    &[],
                    format!("let {name} = {value};"),
                );
                name
            }
        };
        b.l.exprs.insert(n, expr);
    }
    lower_lanes(&mut b, lg, &lane_order, ctx);
    b.l
}

/// The sines and cosines of all the angles come from one vectorised call (they can cost more
/// than the rest of a small model's arithmetic). Angles are joint coordinates (named after
/// them: `s0`, `c0`) or sums of them and offsets (numbered: `s_0`, `c_0`), written out in the
/// call's argument list.
fn lower_angles(b: &mut Builder, order: &[Id], reached: &HashSet<Id>) {
    let g = b.g;
    let mut angles: Vec<(String, String, Option<Id>, Option<Id>)> = Vec::new();
    let mut seen_angles = HashSet::default();
    for &n in order {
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
    if angles.is_empty() {
        return;
    }
    let (mut pats, mut args, mut defs) = (Vec::new(), Vec::new(), Vec::new());
    b.l.counts.trig += angles.len();
    for (i, arg, sin, cos) in angles {
        let mut pat = |id: Option<Id>, name: String| match id {
            Some(id) => {
                b.l.exprs.insert(id, name.clone());
                defs.push(Val::S(id));
                name
            }
            None => "_".to_string(),
        };
        let ps = pat(sin, format!("s{i}"));
        let pc = pat(cos, format!("c{i}"));
        pats.push(format!("({ps}, {pc})"));
        args.push(arg);
    }
    b.l.uses[0] = true;
    let code = format!(
        "let [{}] = A::sin_cos([{}]);",
        pats.join(", "),
        args.join(", ")
    );
    b.push(defs, &[], &[], code);
}

/// The nodes the body still computes, by index: the angles of the `sin_cos` call are written
/// in its arguments, so nothing below a bound sine or cosine is needed for them.
fn needed(b: &Builder, outputs: &[Id]) -> Vec<bool> {
    let mut needed = vec![false; b.g.len()];
    let mut stack: Vec<Id> = outputs.to_vec();
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut needed[id as usize], true) || b.l.exprs.contains_key(&id) {
            continue;
        }
        stack.extend(b.g.operands(id).ids());
    }
    needed
}

/// The inherent constant holding the graph's spline `index` (`SPLINE_3`).
pub fn spline_name(index: u32) -> String {
    format!("SPLINE_{index}")
}

/// An input, `q[i]`, `qd[i]` or `qdd[i]`, marked read.
fn input(b: &mut Builder, v: Var) -> String {
    let (k, name, i) = match v {
        Var::Q(i) => (0, "q", i),
        Var::Qd(i) => (1, "qd", i),
        Var::Qdd(i) => (2, "qdd", i),
    };
    b.l.uses[k] = true;
    format!("{name}[{i}]")
}

/// An arithmetic node's value expression and the nodes it reads, counted; `None` for a product
/// fused into the sum that uses it (counted here, written there).
fn operation(b: &mut Builder, n: Id, ctx: &Context) -> Option<(String, Vec<Id>)> {
    let fused = |id: Id| ctx.fused.contains(&id);
    let node = b.g.node(n);
    let c = &mut b.l.counts;
    match node {
        Node::Neg(_) => c.negs += 1,
        Node::Add(..) | Node::Sub(..) => c.adds += 1,
        Node::Mul(..) => c.muls += 1,
        Node::Div(..) => c.divs += 1,
        _ => unreachable!("leaves are lowered apart"),
    }
    let binary = |b: &Builder, a: Id, op: &str, c: Id| format!("{} {op} {}", b.expr(a), b.expr(c));
    Some(match node {
        Node::Neg(a) => (negated(b.expr(a)), vec![a]),
        Node::Add(a, c) | Node::Sub(a, c) if fused(a) || fused(c) => {
            b.l.counts.fmas += 1;
            let sub = matches!(node, Node::Sub(..));
            let (product, other) = if fused(a) { (a, c) } else { (c, a) };
            let Node::Mul(m1, m2) = b.g.node(product) else {
                unreachable!("only products are fused")
            };
            let (x1, x2, y) = (b.expr(m1), b.expr(m2), b.expr(other));
            let f = multiply_add("", sub, product == a);
            (format!("A::{f}({x1}, {x2}, {y})"), vec![m1, m2, other])
        }
        Node::Mul(..) if fused(n) => return None,
        Node::Add(a, c) => (binary(b, a, "+", c), vec![a, c]),
        Node::Sub(a, c) => (binary(b, a, "-", c), vec![a, c]),
        Node::Mul(a, c) => (binary(b, a, "*", c), vec![a, c]),
        Node::Div(a, c) => (binary(b, a, "/", c), vec![a, c]),
        _ => unreachable!("leaves are lowered apart"),
    })
}

/// A sine or cosine whose argument is not an angle expression: its own call, both of the pair
/// from one `sin_cos` when both are read.
fn lower_lone_trig(b: &mut Builder, n: Id, a: Id, reached: &HashSet<Id>) {
    let g = b.g;
    let k = b.l.counts.trig;
    let (s_name, c_name) = match g.node(a) {
        Node::Var(Var::Q(i)) => (format!("s{i}"), format!("c{i}")),
        _ => (format!("s_{k}"), format!("c_{k}")),
    };
    let arg = b.expr(a).to_string();
    let sin_id = g.lookup(Node::Sin(a)).filter(|s| reached.contains(s));
    let cos_id = g.lookup(Node::Cos(a)).filter(|c| reached.contains(c));
    b.l.counts.trig += 1;
    match (sin_id, cos_id) {
        (Some(s), Some(c)) => {
            let code = format!("let ({s_name}, {c_name}) = {arg}.sin_cos();");
            b.l.exprs.insert(s, s_name);
            b.l.exprs.insert(c, c_name);
            b.push(vec![Val::S(s), Val::S(c)], &[a], &[], code);
        }
        _ if matches!(g.node(n), Node::Sin(_)) => {
            let code = format!("let {s_name} = {arg}.sin();");
            b.l.exprs.insert(n, s_name);
            b.push(vec![Val::S(n)], &[a], &[], code);
        }
        _ => {
            let code = format!("let {c_name} = {arg}.cos();");
            b.l.exprs.insert(n, c_name);
            b.push(vec![Val::S(n)], &[a], &[], code);
        }
    }
}

/// The lane statements (`let v3 = A::l_mul_add(v1, x7, v2);`), after the scalars they read.
fn lower_lanes(b: &mut Builder, lg: &LaneGraph, lane_order: &[LId], ctx: &Context) {
    let fused = |id: LId| ctx.lane_fused.contains(&id);
    let mut next_lane = 0usize;
    for &n in lane_order {
        let e = |b: &Builder, id: LId| b.l.lane_exprs[&id].clone();
        let node = lg.node(n);
        let (value, reads, lane_reads) = match node {
            LNode::Const(bits) => {
                let x = bits.map(|b| literal(f64::from_bits(b)));
                (
                    format!("A::lanes(simd, [{}])", x.join(", ")),
                    vec![],
                    vec![],
                )
            }
            LNode::Add(a, c) | LNode::Sub(a, c) if fused(a) || fused(c) => {
                b.l.counts.lane_adds += 1;
                b.l.counts.lane_fmas += 1;
                let sub = matches!(node, LNode::Sub(..));
                let (product, other) = if fused(a) { (a, c) } else { (c, a) };
                let LNode::Scale(v, f) = lg.node(product) else {
                    unreachable!("only lane products are fused")
                };
                let (x, s, y) = (e(b, v), b.expr(f), e(b, other));
                let op = multiply_add("l_", sub, product == a);
                (format!("A::{op}({x}, {s}, {y})"), vec![f], vec![v, other])
            }
            LNode::Add(a, c) => {
                b.l.counts.lane_adds += 1;
                let (x, y) = (e(b, a), e(b, c));
                (format!("A::l_add({x}, {y})"), vec![], vec![a, c])
            }
            LNode::Sub(a, c) => {
                b.l.counts.lane_adds += 1;
                let (x, y) = (e(b, a), e(b, c));
                (format!("A::l_sub({x}, {y})"), vec![], vec![a, c])
            }
            LNode::Neg(a) => {
                b.l.counts.lane_negs += 1;
                let x = e(b, a);
                (format!("A::l_neg({x})"), vec![], vec![a])
            }
            LNode::Scale(..) if fused(n) => {
                b.l.counts.lane_muls += 1;
                continue; // emitted inside the multiply-add that uses it
            }
            LNode::Scale(a, f) => {
                b.l.counts.lane_muls += 1;
                let (x, s) = (e(b, a), b.expr(f));
                (format!("A::l_mul({x}, {s})"), vec![f], vec![a])
            }
        };
        let name = format!("v{next_lane}");
        next_lane += 1;
        let code = format!("let {name} = {value};");
        b.push(vec![Val::L(n)], &reads, &lane_reads, code);
        b.l.lane_exprs.insert(n, name);
    }
}
