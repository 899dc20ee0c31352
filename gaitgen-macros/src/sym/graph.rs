//! The symbolic expression graph: a hash-consed DAG of scalar operations.
//!
//! Every node is interned, so a subexpression built twice is stored once (common-subexpression
//! elimination by construction). The smart constructors fold constants and apply the identities
//! that remove the zeros and ones of axes, origins and inertias (`x*0 = 0`, `x*1 = x`, `x+0 = x`,
//! `--x = x`, ...). Node ids are handed out in creation order, and a node is only ever created
//! after its operands, so increasing id order is a topological order.

use crate::ir::Spline;
use rustc_hash::FxHashMap as HashMap;

/// Index of a node in a [`Graph`].
pub type Id = u32;

/// An input of the generated functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// Joint position `q[i]`.
    Q(u16),
    /// Joint velocity `qd[i]`.
    Qd(u16),
    /// Joint acceleration `qdd[i]`.
    Qdd(u16),
}

/// One scalar operation. Operands are ids of earlier nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A finite constant, stored by its bit pattern (`-0.0` is normalised to `0.0`).
    Const(u64),
    /// An input variable.
    Var(Var),
    /// `sin(a)`.
    Sin(Id),
    /// `cos(a)`.
    Cos(Id),
    /// `a + b`, operands ordered (`a <= b`).
    Add(Id, Id),
    /// `a - b`.
    Sub(Id, Id),
    /// `a * b`, operands ordered (`a <= b`).
    Mul(Id, Id),
    /// `a / b`.
    Div(Id, Id),
    /// `-a`.
    Neg(Id),
    /// The `order`-th derivative of the graph's spline `spline` at `a` (a joint following its
    /// coordinate along a spline, [`Graph::spline`]).
    Spline {
        /// Index into the graph's splines.
        spline: u32,
        /// 0 for the value.
        order: u8,
        /// The argument.
        a: Id,
    },
}

/// A hash-consed node store: each distinct node once, ids in creation order. A node is only
/// created after its operands, so increasing id order is a topological order. Shared by the
/// scalar [`Graph`] and the lane graph.
#[derive(Debug)]
pub struct Dag<N> {
    nodes: Vec<N>,
    index: HashMap<N, u32>,
}

impl<N: Copy + Eq + std::hash::Hash> Dag<N> {
    /// An empty store.
    pub fn new() -> Self {
        Dag {
            nodes: Vec::new(),
            index: HashMap::default(),
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// The node behind an id.
    pub fn node(&self, id: u32) -> N {
        self.nodes[id as usize]
    }

    /// The id of `node`, created if new.
    pub fn intern(&mut self, node: N) -> u32 {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = u32::try_from(self.nodes.len()).expect("expression graph exceeds u32 nodes");
        self.nodes.push(node);
        self.index.insert(node, id);
        id
    }

    /// The id of `node` if the store already holds it (without creating it).
    pub fn lookup(&self, node: N) -> Option<u32> {
        self.index.get(&node).copied()
    }

    /// Every node reachable from `roots` through `operands`, in increasing id (topological)
    /// order.
    pub fn reachable(&self, roots: &[u32], operands: impl Fn(u32) -> Operands) -> Vec<u32> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<u32> = roots.to_vec();
        let mut found = Vec::new();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id as usize], true) {
                continue;
            }
            found.push(id);
            stack.extend(operands(id).ids());
        }
        // Sorting what was found, not scanning every node: a frame's small body reaches a few
        // hundred of the graph's hundreds of thousands.
        found.sort_unstable();
        found
    }
}

/// The interned expression DAG.
#[derive(Debug)]
pub struct Graph {
    dag: Dag<Node>,
    /// The splines `Node::Spline` evaluates, each once.
    splines: Vec<Spline>,
}

/// The constant `0.0`, always node 0.
pub const ZERO: Id = 0;
/// The constant `1.0`, always node 1.
pub const ONE: Id = 1;

impl Default for Graph {
    fn default() -> Self {
        Self::new()
    }
}

impl Graph {
    /// A graph holding only the constants 0 and 1.
    pub fn new() -> Self {
        let mut g = Graph {
            dag: Dag::new(),
            splines: Vec::new(),
        };
        let zero = g.intern(Node::Const(0f64.to_bits()));
        let one = g.intern(Node::Const(1f64.to_bits()));
        debug_assert_eq!((zero, one), (ZERO, ONE));
        g
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.dag.len()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> Node {
        self.dag.node(id)
    }

    fn intern(&mut self, node: Node) -> Id {
        self.dag.intern(node)
    }

    /// The id of `node` if the graph already holds it (without creating it).
    pub fn lookup(&self, node: Node) -> Option<Id> {
        self.dag.lookup(node)
    }

    /// The constant value of a node, if it is one.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// A constant. The caller guarantees it is finite (model data is validated before use).
    pub fn constant(&mut self, value: f64) -> Id {
        debug_assert!(value.is_finite(), "non-finite constant {value}");
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    /// An input variable.
    pub fn var(&mut self, v: Var) -> Id {
        self.intern(Node::Var(v))
    }

    /// `sin(a)`.
    pub fn sin(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(c) => self.constant(c.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    /// `cos(a)`.
    pub fn cos(&mut self, a: Id) -> Id {
        match self.as_const(a) {
            Some(c) => self.constant(c.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// The `order`-th derivative of `spline` at `a`; beyond its third the derivative is zero
    /// (a cubic's), as is every derivative beyond the first outside the knots (the end lines).
    pub fn spline(&mut self, spline: &Spline, order: u8, a: Id) -> Id {
        if order > 3 {
            return ZERO;
        }
        let index = match self.splines.iter().position(|s| s == spline) {
            Some(i) => i,
            None => {
                self.splines.push(spline.clone());
                self.splines.len() - 1
            }
        };
        self.spline_node(index as u32, order, a)
    }

    /// `Node::Spline` of the graph's spline `index` (see [`Graph::spline`]).
    pub(super) fn spline_node(&mut self, index: u32, order: u8, a: Id) -> Id {
        if order > 3 {
            return ZERO;
        }
        match self.as_const(a) {
            Some(x) => {
                let v = self.splines[index as usize].derivative(x, order);
                self.constant(v)
            }
            None => self.intern(Node::Spline {
                spline: index,
                order,
                a,
            }),
        }
    }

    /// The splines `Node::Spline` refers to, by index.
    pub fn splines(&self) -> &[Spline] {
        &self.splines
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(bits) => self.constant(-f64::from_bits(bits)),
            Node::Neg(inner) => inner,
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a + b`.
    #[allow(clippy::redundant_guards)] // `x == 0.0` reads as the identity it applies
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x + y),
            (Some(x), None) if x == 0.0 => return b,
            (None, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        if let Node::Neg(nb) = self.node(b) {
            return self.sub(a, nb);
        }
        if let Node::Neg(na) = self.node(a) {
            return self.sub(b, na);
        }
        // `x + (-c)` is `x - c`: negative constants never stand as operands of a sum.
        for (c, other) in [(a, b), (b, a)] {
            if let Some(x) = self.as_const(c) {
                if x < 0.0 {
                    let k = self.constant(-x);
                    return self.sub(other, k);
                }
            }
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// `a - b`.
    #[allow(clippy::redundant_guards)]
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if a == b {
            return ZERO;
        }
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x - y),
            (Some(x), None) if x == 0.0 => return self.neg(b),
            (None, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        if let Node::Neg(nb) = self.node(b) {
            return self.add(a, nb);
        }
        if let Some(y) = self.as_const(b) {
            if y < 0.0 {
                let k = self.constant(-y);
                return self.add(a, k);
            }
        }
        if let Node::Neg(na) = self.node(a) {
            // -x - b = -(x + b): one negation instead of two.
            let s = self.add(na, b);
            return self.neg(s);
        }
        if let Some(x) = self.as_const(a) {
            if x < 0.0 {
                // -c - b = -(c + b)
                let k = self.constant(-x);
                let s = self.add(k, b);
                return self.neg(s);
            }
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a * b`.
    #[allow(clippy::redundant_guards)]
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x * y),
            (Some(x), _) | (_, Some(x)) if x == 0.0 => return ZERO,
            (Some(x), None) if x == 1.0 => return b,
            (None, Some(y)) if y == 1.0 => return a,
            (Some(x), None) if x == -1.0 => return self.neg(b),
            (None, Some(y)) if y == -1.0 => return self.neg(a),
            _ => {}
        }
        // Pull negations out so that `(-x) * y` and `x * (-y)` share `x * y`.
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), Node::Neg(y)) => return self.mul(x, y),
            (Node::Neg(x), _) => {
                let p = self.mul(x, b);
                return self.neg(p);
            }
            (_, Node::Neg(y)) => {
                let p = self.mul(a, y);
                return self.neg(p);
            }
            _ => {}
        }
        // A negative constant factor becomes a negation of the positive product.
        for (c, other) in [(a, b), (b, a)] {
            if let Some(x) = self.as_const(c) {
                if x < 0.0 {
                    let k = self.constant(-x);
                    let p = self.mul(k, other);
                    return self.neg(p);
                }
            }
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    /// `a / b`.
    #[allow(clippy::redundant_guards)]
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) if y != 0.0 => return self.constant(x / y),
            (Some(x), _) if x == 0.0 => return ZERO,
            (None, Some(y)) if y == 1.0 => return a,
            _ => {}
        }
        self.intern(Node::Div(a, b))
    }

    /// The operands of a node.
    pub fn operands(&self, id: Id) -> Operands {
        match self.node(id) {
            Node::Const(_) | Node::Var(_) => Operands::None,
            Node::Sin(a) | Node::Cos(a) | Node::Neg(a) | Node::Spline { a, .. } => Operands::One(a),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => {
                Operands::Two(a, b)
            }
        }
    }

    /// Every node reachable from `roots`, in increasing id (topological) order.
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        self.dag.reachable(roots, |id| self.operands(id))
    }

    /// Evaluates a node numerically (used by the compiler's own unit tests).
    #[cfg(test)]
    pub fn eval(&self, id: Id, value_of: &dyn Fn(Var) -> f64) -> f64 {
        self.eval_many(&[id], value_of)[0]
    }

    /// Evaluates nodes numerically, their shared subexpressions once.
    #[cfg(test)]
    pub fn eval_many(&self, ids: &[Id], value_of: &dyn Fn(Var) -> f64) -> Vec<f64> {
        let order = self.reachable(ids);
        let mut val: HashMap<Id, f64> = HashMap::default();
        for &n in &order {
            let get = |x: Id| val[&x];
            let v = match self.node(n) {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Var(v) => value_of(v),
                Node::Sin(a) => get(a).sin(),
                Node::Cos(a) => get(a).cos(),
                Node::Neg(a) => -get(a),
                Node::Add(a, b) => get(a) + get(b),
                Node::Sub(a, b) => get(a) - get(b),
                Node::Mul(a, b) => get(a) * get(b),
                Node::Div(a, b) => get(a) / get(b),
                Node::Spline { spline, order, a } => {
                    self.splines[spline as usize].derivative(get(a), order)
                }
            };
            val.insert(n, v);
        }
        ids.iter().map(|id| val[id]).collect()
    }
}

/// The operands of a node, by arity (scalar ids in a [`Graph`], lane ids in a `LaneGraph`).
#[derive(Clone, Copy, Debug)]
pub enum Operands {
    /// A leaf.
    None,
    /// A unary operation.
    One(Id),
    /// A binary operation.
    Two(Id, Id),
}

impl Operands {
    /// The operand ids, in order.
    pub fn ids(self) -> impl Iterator<Item = Id> {
        let (ids, n) = match self {
            Operands::None => ([0, 0], 0),
            Operands::One(a) => ([a, 0], 1),
            Operands::Two(a, b) => ([a, b], 2),
        };
        ids.into_iter().take(n)
    }
}
