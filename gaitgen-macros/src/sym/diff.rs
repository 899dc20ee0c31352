//! Symbolic differentiation on the graph (forward mode, one input variable per sweep).
//!
//! A sweep visits the nodes reachable from the requested outputs in topological order and builds
//! the derivative of each as new graph nodes. Derivatives that are structurally zero stay the
//! constant `ZERO` and cost nothing: the smart constructors drop them, so a torque that does not
//! depend on a joint gets no code for that joint.

use super::graph::{Graph, Id, Node, Var, ONE, ZERO};
use super::lanes::{LId, LaneGraph, LZERO};

impl Graph {
    /// The derivatives of `outputs` with respect to `var`, one id per output.
    #[cfg(test)]
    pub fn derivative(&mut self, outputs: &[Id], var: Var) -> Vec<Id> {
        let order = self.reachable(outputs);
        self.derivative_over(&order, outputs, var)
    }

    /// The derivatives of `outputs` with respect to `var`, one id per output, over `order`, the
    /// nodes `outputs` reach ([`Graph::reachable`]): a Jacobian's columns share it
    /// (differentiating adds nodes, but none that `outputs` reach).
    pub fn derivative_over(&mut self, order: &[Id], outputs: &[Id], var: Var) -> Vec<Id> {
        // Dense map from node id to derivative id; ids not visited stay ZERO.
        let mut d = vec![ZERO; self.len()];
        for &n in order {
            let dn = match self.node(n) {
                Node::Const(_) => ZERO,
                Node::Var(v) => {
                    if v == var {
                        ONE
                    } else {
                        ZERO
                    }
                }
                Node::Sin(a) => {
                    let da = d[a as usize];
                    if da == ZERO {
                        ZERO
                    } else {
                        let c = self.cos(a);
                        self.mul(c, da)
                    }
                }
                Node::Cos(a) => {
                    let da = d[a as usize];
                    if da == ZERO {
                        ZERO
                    } else {
                        let s = self.sin(a);
                        let p = self.mul(s, da);
                        self.neg(p)
                    }
                }
                Node::Neg(a) => {
                    let da = d[a as usize];
                    self.neg(da)
                }
                Node::Spline { spline, order, a } => {
                    let da = d[a as usize];
                    if da == ZERO {
                        ZERO
                    } else {
                        let slope = self.spline_node(spline, order + 1, a);
                        self.mul(slope, da)
                    }
                }
                Node::Add(a, b) => {
                    let (da, db) = (d[a as usize], d[b as usize]);
                    self.add(da, db)
                }
                Node::Sub(a, b) => {
                    let (da, db) = (d[a as usize], d[b as usize]);
                    self.sub(da, db)
                }
                Node::Mul(a, b) => {
                    let (da, db) = (d[a as usize], d[b as usize]);
                    let l = self.mul(da, b);
                    let r = self.mul(a, db);
                    self.add(l, r)
                }
                Node::Div(a, b) => {
                    // d(a/b) = (da - (a/b) db) (1/b), reusing the quotient node itself, and one
                    // reciprocal per denominator for every derivative of it (a division costs
                    // several multiplications; the ZMP's derivatives divide by one reaction).
                    let (da, db) = (d[a as usize], d[b as usize]);
                    if da == ZERO && db == ZERO {
                        ZERO
                    } else {
                        let t = self.mul(n, db);
                        let num = self.sub(da, t);
                        let inv = self.div(ONE, b);
                        self.mul(num, inv)
                    }
                }
            };
            if d.len() < self.len() {
                d.resize(self.len(), ZERO);
            }
            d[n as usize] = dn;
        }
        outputs.iter().map(|&o| d[o as usize]).collect()
    }
}

impl Graph {
    /// The derivatives of `outputs` along up to four inputs at once, as lane nodes of `lg`:
    /// `lane_of(v)` is the lane that carries `d / d v` (`None`: `v` is held constant).
    /// Lane `k` of the result equals the derivative with respect to the input of lane `k`.
    #[cfg(test)]
    pub fn tangents(
        &mut self,
        lg: &mut LaneGraph,
        outputs: &[Id],
        lane_of: impl Fn(Var) -> Option<usize>,
    ) -> Vec<LId> {
        let order = self.reachable(outputs);
        self.tangents_over(lg, &order, outputs, lane_of)
    }

    /// The derivatives of `outputs` along up to four inputs at once, as lane nodes of `lg`
    /// (`lane_of(v)`: the lane that carries `d / d v`, `None`: `v` held constant), over `order`,
    /// the nodes `outputs` reach (as for [`Graph::derivative_over`]). Lane `k` of the result
    /// equals the derivative with respect to the input of lane `k`.
    pub fn tangents_over(
        &mut self,
        lg: &mut LaneGraph,
        order: &[Id],
        outputs: &[Id],
        lane_of: impl Fn(Var) -> Option<usize>,
    ) -> Vec<LId> {
        let mut d = vec![LZERO; self.len()];
        for &n in order {
            let dn = match self.node(n) {
                Node::Const(_) => LZERO,
                Node::Var(v) => match lane_of(v) {
                    Some(k) => lg.unit(k),
                    None => LZERO,
                },
                Node::Sin(a) => {
                    let da = d[a as usize];
                    if da == LZERO {
                        LZERO
                    } else {
                        let c = self.cos(a);
                        lg.scale(self, da, c)
                    }
                }
                Node::Cos(a) => {
                    let da = d[a as usize];
                    if da == LZERO {
                        LZERO
                    } else {
                        let s = self.sin(a);
                        let p = lg.scale(self, da, s);
                        lg.neg(p)
                    }
                }
                Node::Neg(a) => lg.neg(d[a as usize]),
                Node::Spline { spline, order, a } => {
                    let da = d[a as usize];
                    if da == LZERO {
                        LZERO
                    } else {
                        let slope = self.spline_node(spline, order + 1, a);
                        lg.scale(self, da, slope)
                    }
                }
                Node::Add(a, b) => lg.add(self, d[a as usize], d[b as usize]),
                Node::Sub(a, b) => lg.sub(d[a as usize], d[b as usize]),
                Node::Mul(a, b) => {
                    let l = lg.scale(self, d[a as usize], b);
                    let r = lg.scale(self, d[b as usize], a);
                    lg.add(self, l, r)
                }
                Node::Div(a, b) => {
                    // d(a/b) = (da - (a/b) db) (1/b), as above: lanes times one scalar
                    // reciprocal instead of a vector division each.
                    let t = lg.scale(self, d[b as usize], n);
                    let num = lg.sub(d[a as usize], t);
                    let inv = self.div(ONE, b);
                    lg.scale(self, num, inv)
                }
            };
            if d.len() < self.len() {
                d.resize(self.len(), LZERO);
            }
            d[n as usize] = dn;
        }
        outputs.iter().map(|&o| d[o as usize]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(v: Var) -> f64 {
        match v {
            Var::Q(i) => 0.3 + i as f64,
            Var::Qd(i) => -0.7 + 0.5 * i as f64,
            Var::Qdd(i) => 1.1 - i as f64,
        }
    }

    #[test]
    fn derivative_matches_central_difference() {
        let mut g = Graph::new();
        let q0 = g.var(Var::Q(0));
        let q1 = g.var(Var::Q(1));
        let s = g.sin(q0);
        let c = g.cos(q1);
        let p = g.mul(s, c);
        let k = g.constant(2.5);
        let num = g.add(p, k);
        let den = g.add(q1, k);
        let f = g.div(num, den);
        for (var, i) in [(Var::Q(0), 0usize), (Var::Q(1), 1)] {
            let df = g.derivative(&[f], var)[0];
            let h = 1e-6;
            let shifted = |delta: f64| {
                move |v: Var| {
                    if v == var {
                        value(v) + delta
                    } else {
                        value(v)
                    }
                }
            };
            let fd = (g.eval(f, &shifted(h)) - g.eval(f, &shifted(-h))) / (2.0 * h);
            let exact = g.eval(df, &value);
            assert!((fd - exact).abs() < 1e-8, "var {i}: {fd} vs {exact}");
        }
    }

    #[test]
    fn tangents_carry_the_four_derivatives() {
        let mut g = Graph::new();
        let q: Vec<Id> = (0..3).map(|i| g.var(Var::Q(i))).collect();
        let qd = g.var(Var::Qd(0));
        let s = g.sin(q[0]);
        let c = g.cos(q[1]);
        let p = g.mul(s, c);
        let k = g.constant(-2.5);
        let r = g.mul(k, q[2]);
        let num = g.add(p, r);
        let num = g.mul(num, qd);
        let three = g.constant(3.0);
        let den = g.add(q[1], three);
        let f = g.div(num, den);
        let mut lg = LaneGraph::new();
        // Lanes 0..2: q0..q2; lane 3: qd0.
        let lane_of = |v: Var| match v {
            Var::Q(i) => Some(i as usize),
            Var::Qd(0) => Some(3),
            _ => None,
        };
        let t = g.tangents(&mut lg, &[f], lane_of)[0];
        let lanes = lg.eval(&g, t, &value);
        for (k, var) in [Var::Q(0), Var::Q(1), Var::Q(2), Var::Qd(0)]
            .into_iter()
            .enumerate()
        {
            let d = g.derivative(&[f], var)[0];
            let exact = g.eval(d, &value);
            assert!(
                (lanes[k] - exact).abs() <= 1e-15 * exact.abs().max(1.0),
                "{var:?}"
            );
        }
        // A variable of no lane leaves the output without derivatives.
        let none = g.tangents(&mut lg, &[f], |_| None)[0];
        assert_eq!(none, LZERO);
    }

    #[test]
    fn structural_zeros_cost_nothing() {
        let mut g = Graph::new();
        let q0 = g.var(Var::Q(0));
        let s = g.sin(q0);
        assert_eq!(g.derivative(&[s], Var::Q(1)), vec![ZERO]);
        let before = g.len();
        assert_eq!(g.derivative(&[s], Var::Qd(0)), vec![ZERO]);
        assert_eq!(g.len(), before);
    }

    #[test]
    fn hash_consing_shares_subexpressions() {
        let mut g = Graph::new();
        let a = g.var(Var::Q(0));
        let b = g.var(Var::Qd(0));
        let x = g.mul(a, b);
        let y = g.mul(b, a);
        assert_eq!(x, y);
        let na = g.neg(a);
        let z = g.mul(na, b);
        assert_eq!(g.node(z), Node::Neg(x));
        let k0 = g.constant(0.0);
        assert_eq!(g.mul(x, k0), ZERO);
        assert_eq!(g.add(x, ZERO), x);
        assert_eq!(g.sub(x, x), ZERO);
    }
}
