//! The gait optimisation problem (eqs 18-28), for any [`GaitModel`].
//!
//! Decision variables are the polynomial coefficients of every joint (eq 19). The cost is the
//! weighted torque integral of eq 20, integrated by a chosen [`Quadrature`]. Constraints name a
//! quantity (a joint, a linear combination of joints, a coordinate of a frame or of the ZMP), the
//! times at which it applies and a bound; joint quantities are linear in the coefficients and are
//! kept exact, frame, ZMP and torque quantities are linearised at every SQP iteration.

use crate::error::GaitError;
use crate::model::GaitModel;
use crate::quadrature::Quadrature;
use crate::trajectory::Trajectory;

/// A scalar function of the motion at one instant.
#[derive(Clone, Debug, PartialEq)]
pub enum Quantity {
    /// Joint position `q_j` (rad or m).
    Joint(usize),
    /// A linear combination `sum c_j q_j` of joint positions.
    JointCombination(Vec<(usize, f64)>),
    /// The mirror defect `q_joint^(d)(t) - sign * q_image^(d)(-t)` of the `derivative` d
    /// (0: positions, 1: velocities). At `t = T` it vanishes when the step ends in the image of
    /// its start under the relabelling that swaps the legs: the symmetry of a periodic walk,
    /// where each step is the last one mirrored. Linear in the coefficients.
    Mirror {
        /// The joint at `t`.
        joint: usize,
        /// The joint it takes its value from at `-t` (its partner on the other leg, or itself).
        image: usize,
        /// `-1` for a joint whose sign the mirror reverses (a trunk's bending or rotation).
        sign: f64,
        /// 0 (positions) or 1 (velocities).
        derivative: usize,
    },
    /// Coordinate `axis` (0 = x, 1 = y, 2 = z) of a frame's position, root frame (m).
    Frame {
        /// Frame index (see `GaitModel::FRAME_NAMES`).
        frame: usize,
        /// Coordinate.
        axis: usize,
    },
    /// Coordinate `axis` of the ZMP on the ground plane (m).
    Zmp {
        /// Coordinate.
        axis: usize,
    },
    /// Coordinate `axis` of the support force (N): what the stance foot transmits to the
    /// moving bodies (`GaitModel::support_force`). Its vertical part is the normal force,
    /// which a foot on the ground keeps positive.
    SupportForce {
        /// Coordinate.
        axis: usize,
    },
    /// Generalised force of joint `j` (N m or N), from the inverse dynamics (eq 5): the
    /// actuation the motion demands.
    Torque(usize),
    /// Entry `[row][col]` of a frame's rotation `root_R_frame`: the `row` coordinate (root axes)
    /// of the frame's axis `col`. A flat sole keeps its z axis vertical (`[x][z] = [y][z] = 0`),
    /// an upright torso keeps `[z][z]` near 1.
    FrameRotation {
        /// Frame index (see `GaitModel::FRAME_NAMES`).
        frame: usize,
        /// Root axis.
        row: usize,
        /// Frame axis.
        col: usize,
    },
}

impl Quantity {
    /// Whether the quantity is linear in the coefficients (joint quantities are).
    pub fn is_linear(&self) -> bool {
        matches!(
            self,
            Quantity::Joint(_) | Quantity::JointCombination(_) | Quantity::Mirror { .. }
        )
    }
}

/// When a constraint applies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum When {
    /// At `t = -T`.
    Start,
    /// At `t = 0` (mid-stance).
    Mid,
    /// At `t = T`.
    End,
    /// At a given time (s).
    At(f64),
    /// At every point of the problem's time grid `t_i`.
    Grid,
    /// At the grid's points between its ends (the ends left to their own constraints).
    Interior,
}

/// The admissible values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// `= value`.
    Eq(f64),
    /// `<= value`.
    Le(f64),
    /// `>= value`.
    Ge(f64),
    /// `lo <= . <= hi`.
    Range(f64, f64),
}

impl Bound {
    /// `lo <= . <= hi` with either side possibly infinite: a range, one side, or `None` when
    /// both are infinite (no bound at all).
    pub fn between(lo: f64, hi: f64) -> Option<Bound> {
        match (lo.is_finite(), hi.is_finite()) {
            (true, true) => Some(Bound::Range(lo, hi)),
            (true, false) => Some(Bound::Ge(lo)),
            (false, true) => Some(Bound::Le(hi)),
            (false, false) => None,
        }
    }

    /// The interval `[lo, hi]` the bound admits, open sides infinite.
    pub fn interval(&self) -> (f64, f64) {
        match *self {
            Bound::Eq(v) => (v, v),
            Bound::Le(h) => (f64::NEG_INFINITY, h),
            Bound::Ge(l) => (l, f64::INFINITY),
            Bound::Range(l, h) => (l, h),
        }
    }

    /// How far `v` lies outside the bound (0 when satisfied).
    pub fn violation(&self, v: f64) -> f64 {
        match *self {
            Bound::Eq(t) => (v - t).abs(),
            Bound::Le(h) => (v - h).max(0.0),
            Bound::Ge(l) => (l - v).max(0.0),
            Bound::Range(l, h) => (l - v).max(v - h).max(0.0),
        }
    }
}

/// The steps of each grid interval at which a solved gait's grid constraints are checked
/// ([`GaitProblem::worst_between_grid`]).
pub const BETWEEN_GRID_STEPS: usize = 10;

/// The worst violation of a constraint found by sampling a gait.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SampledViolation {
    /// The constraint's name.
    pub constraint: String,
    /// When (s).
    pub t: f64,
    /// How far outside its bound (see [`Constraint::scaled_violation`]); 0 when every sample
    /// holds.
    pub violation: f64,
}

/// One instant of a trajectory, with the dynamics evaluated once, on first use.
struct Instant<'a, M, const N: usize> {
    model: &'a M,
    traj: &'a Trajectory<N>,
    t: f64,
    state: ([f64; N], [f64; N], [f64; N]),
    tau: Option<[f64; N]>,
    zmp: Option<[f64; 3]>,
    force: Option<[f64; 3]>,
}

impl<'a, M: GaitModel<N>, const N: usize> Instant<'a, M, N> {
    fn new(model: &'a M, traj: &'a Trajectory<N>, t: f64) -> Self {
        Instant {
            model,
            traj,
            t,
            state: traj.state(t),
            tau: None,
            zmp: None,
            force: None,
        }
    }

    /// The value of `quantity` at this instant.
    fn value(&mut self, quantity: &Quantity) -> f64 {
        let (q, qd, qdd) = &self.state;
        let model = self.model;
        match *quantity {
            Quantity::Joint(j) => q[j],
            Quantity::JointCombination(ref terms) => terms.iter().map(|&(j, c)| c * q[j]).sum(),
            Quantity::Mirror {
                joint,
                image,
                sign,
                derivative,
            } => {
                let mirrored = self.traj.state(-self.t);
                let (now, then) = match derivative {
                    0 => (q[joint], mirrored.0[image]),
                    _ => (qd[joint], mirrored.1[image]),
                };
                now - sign * then
            }
            Quantity::Frame { frame, axis } => model.frame_position(frame, q)[axis],
            Quantity::FrameRotation { frame, row, col } => model.frame_rotation(frame, q)[row][col],
            Quantity::Zmp { axis } => self.zmp.get_or_insert_with(|| model.zmp(q, qd, qdd))[axis],
            Quantity::SupportForce { axis } => self
                .force
                .get_or_insert_with(|| model.support_force(q, qd, qdd))[axis],
            Quantity::Torque(j) => self.tau.get_or_insert_with(|| model.rnea(q, qd, qdd))[j],
        }
    }
}

/// One constraint of the gait.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// A name for error messages and reports, e.g. `x4(-T) = -sl`.
    pub name: String,
    /// What is constrained.
    pub quantity: Quantity,
    /// When.
    pub when: When,
    /// The bound.
    pub bound: Bound,
}

impl Constraint {
    /// How far `v` lies outside the bound, in the units the optimiser's feasibility tolerance
    /// applies to: metres and radians as they are, a torque as a fraction of its bound (of
    /// 1 N m at least), a support force as a fraction of the weight `weight` (N).
    pub fn scaled_violation(&self, v: f64, weight: f64) -> f64 {
        let unit = |target: f64| match self.quantity {
            Quantity::Torque(_) => target.abs().max(1.0),
            Quantity::SupportForce { .. } => weight,
            _ => 1.0,
        };
        match self.bound {
            Bound::Eq(t) => (v - t).abs() / unit(t),
            Bound::Le(h) => (v - h).max(0.0) / unit(h),
            Bound::Ge(l) => (l - v).max(0.0) / unit(l),
            Bound::Range(l, h) => ((l - v).max(0.0) / unit(l)).max((v - h).max(0.0) / unit(h)),
        }
    }
}

/// A gait optimisation problem for an `N`-joint model.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitProblem<const N: usize> {
    /// `T` (s): the single-support phase spans `[-T, T]` (eq 8: `T = sl / (2 v)`).
    pub half_period: f64,
    /// Polynomial degree of every joint trajectory (eq 19 uses 3).
    pub degree: usize,
    /// Torque weights `w_i` of the cost (eq 20).
    pub weights: [f64; N],
    /// Rule for the time integral of the cost.
    pub quadrature: Quadrature,
    /// Number of points of the constraint time grid `t_i` (ends included).
    pub grid: usize,
    /// Constraints.
    pub constraints: Vec<Constraint>,
    /// Initial guess: `initial[i][k]` multiplies `t^k` (t in s); missing powers are zero.
    pub initial: [Vec<f64>; N],
}

impl<const N: usize> GaitProblem<N> {
    /// The times at which `when` applies.
    pub fn times(&self, when: When) -> Vec<f64> {
        match when {
            When::Start => vec![-self.half_period],
            When::Mid => vec![0.0],
            When::End => vec![self.half_period],
            When::At(t) => vec![t],
            When::Grid => crate::trajectory::uniform_grid(self.half_period, self.grid),
            When::Interior => {
                let grid = crate::trajectory::uniform_grid(self.half_period, self.grid);
                let inner = grid.len().saturating_sub(2);
                grid.into_iter().skip(1).take(inner).collect()
            }
        }
    }

    /// The worst violation of the grid constraints (`Grid` and `Interior`) between the grid's
    /// points: each is evaluated at `per_interval` equal steps of every grid interval, where the
    /// optimiser never looked. `None` when the problem has no grid constraint. Violations are in
    /// the units of the feasibility tolerance ([`Constraint::scaled_violation`]).
    pub fn worst_between_grid<M: GaitModel<N>>(
        &self,
        model: &M,
        traj: &Trajectory<N>,
        per_interval: usize,
    ) -> Option<SampledViolation> {
        let on_grid: Vec<&Constraint> = self
            .constraints
            .iter()
            .filter(|c| matches!(c.when, When::Grid | When::Interior))
            .collect();
        if on_grid.is_empty() {
            return None;
        }
        let steps = (self.grid.max(2) - 1) * per_interval.max(1);
        let half = self.half_period;
        let mut worst = SampledViolation {
            constraint: on_grid[0].name.clone(),
            t: -half,
            violation: 0.0,
        };
        for k in 0..=steps {
            let t = -half + 2.0 * half * k as f64 / steps as f64;
            let mut at = Instant::new(model, traj, t);
            for c in &on_grid {
                let interior = k > 0 && k < steps;
                if c.when == When::Interior && !interior {
                    continue;
                }
                let v = c.scaled_violation(at.value(&c.quantity), M::weight());
                if v > worst.violation {
                    worst = SampledViolation {
                        constraint: c.name.clone(),
                        t,
                        violation: v,
                    };
                }
            }
        }
        Some(worst)
    }

    /// Checks the numbers of the problem.
    pub fn validate(&self, frames: usize) -> Result<(), GaitError> {
        finite(self.half_period, "the half period T")?;
        if self.half_period <= 0.0 {
            return Err(invalid(format!(
                "the half period T = {} s must be positive",
                self.half_period
            )));
        }
        if self.degree < 3 {
            return Err(invalid(format!(
                "polynomial degree {} is below 3: continuous velocity and acceleration need a cubic",
                self.degree
            )));
        }
        if self.degree > 12 {
            return Err(invalid(format!(
                "polynomial degree {} is above 12 (monomials ill-conditioned)",
                self.degree
            )));
        }
        if self.grid < 2 {
            return Err(invalid(format!(
                "the time grid needs at least 2 points, got {}",
                self.grid
            )));
        }
        self.quadrature.validate()?;
        for (i, w) in self.weights.iter().enumerate() {
            finite(*w, &format!("weight w_{}", i + 1))?;
            if *w < 0.0 {
                return Err(invalid(format!("weight w_{} = {w} is negative", i + 1)));
            }
        }
        if self.weights.iter().all(|&w| w == 0.0) {
            return Err(invalid("all torque weights are zero".into()));
        }
        for c in &self.constraints {
            check_constraint::<N>(c, frames)?;
        }
        for (i, c) in self.initial.iter().enumerate() {
            if c.iter().any(|x| !x.is_finite()) {
                return Err(invalid(format!("initial guess of joint {i} is not finite")));
            }
        }
        Ok(())
    }
}

/// A constraint's bound finite and not empty, its time finite, its quantity's indices within
/// the model (`N` joints, `frames` frames).
fn check_constraint<const N: usize>(c: &Constraint, frames: usize) -> Result<(), GaitError> {
    let what = format!("constraint `{}`", c.name);
    match c.bound {
        Bound::Eq(v) | Bound::Le(v) | Bound::Ge(v) => finite(v, &what)?,
        Bound::Range(l, h) => {
            finite(l, &what)?;
            finite(h, &what)?;
            if l > h {
                return Err(invalid(format!("{what}: empty range [{l}, {h}]")));
            }
        }
    }
    if let When::At(t) = c.when {
        finite(t, &what)?;
    }
    match &c.quantity {
        Quantity::Joint(j) if *j >= N => return Err(invalid(format!("{what}: no joint {j}"))),
        Quantity::JointCombination(v) if v.iter().any(|(j, c)| *j >= N || !c.is_finite()) => {
            return Err(invalid(format!("{what}: bad joint combination {v:?}")))
        }
        Quantity::Mirror {
            joint,
            image,
            sign,
            derivative,
        } if *joint >= N || *image >= N || !sign.is_finite() || *derivative > 1 => {
            return Err(invalid(format!(
                "{what}: bad mirror (joint {joint}, image {image}, sign {sign}, \
                     derivative {derivative})"
            )))
        }
        Quantity::Frame { frame, axis } if *frame >= frames || *axis > 2 => {
            return Err(invalid(format!("{what}: no frame {frame} / axis {axis}")))
        }
        Quantity::Zmp { axis } | Quantity::SupportForce { axis } if *axis > 2 => {
            return Err(invalid(format!("{what}: no axis {axis}")))
        }
        Quantity::Torque(j) if *j >= N => return Err(invalid(format!("{what}: no joint {j}"))),
        Quantity::FrameRotation { frame, row, col } if *frame >= frames || *row > 2 || *col > 2 => {
            return Err(invalid(format!(
                "{what}: no frame {frame} / rotation entry [{row}][{col}]"
            )))
        }
        _ => {}
    }
    Ok(())
}

/// The problem's error for `message`.
fn invalid(message: String) -> GaitError {
    GaitError::InvalidProblem(message)
}

/// `x` finite, else an error naming `what`.
fn finite(x: f64, what: &str) -> Result<(), GaitError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(invalid(format!("{what} is not a finite number ({x})")))
    }
}
