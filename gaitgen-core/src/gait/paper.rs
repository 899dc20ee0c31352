//! The paper's model and gaits as ready presets: Table I, the passivity weights (eqs 21-23), the
//! two gaits of Tables II and III, and the constraint set of eqs 24-28 for a biped4 model.

use crate::measures::{extended_com_reach, Foot};
use crate::model::GaitModel;
use crate::problem::{Bound, Constraint, GaitProblem, Quantity, When};
use crate::quadrature::Quadrature;
use crate::sqp::GaitError;

/// Table I: link lengths (m); link 2 is the hip, whose torso mass sits 0.4 m above it.
pub const TABLE_I_LENGTHS: [f64; 4] = [0.90, 0.01, 0.43, 0.47];
/// Table I: masses (kg).
pub const TABLE_I_MASSES: [f64; 4] = [13.9, 47.2, 10.6, 3.3];
/// Table I: centre-of-mass ratios `c_i`.
pub const TABLE_I_RATIOS: [f64; 4] = [0.674, 0.5, 0.445, 0.405];

/// The reach of eq 17 for Table I (0.905 m).
pub fn table_i_reach() -> f64 {
    extended_com_reach(&TABLE_I_LENGTHS, &TABLE_I_MASSES, &TABLE_I_RATIOS)
}

/// Passivity weights (eq 21): `w_i` proportional to `1 / tau_max,i^2`, normalised to sum 1.
pub fn passivity_weights<const N: usize>(tau_max: [f64; N]) -> [f64; N] {
    let inv = tau_max.map(|t| 1.0 / (t * t));
    let s: f64 = inv.iter().sum();
    inv.map(|w| w / s)
}

/// The weights of eq 23 from eq 22 (`tau_max,2..4 = 2 tau_max,1`): `[4/7, 1/7, 1/7, 1/7]`,
/// printed as `[0.571, 0.143, 0.143, 0.143]`.
pub fn paper_weights() -> [f64; 4] {
    passivity_weights([1.0, 2.0, 2.0, 2.0])
}

/// Gait parameters (Tables II and III).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitParams {
    /// Walking speed `v` (m/s).
    pub speed: f64,
    /// Step length `sl` (m).
    pub step_length: f64,
    /// Malleolus height of the rear foot at `-T`, `mhi` (m).
    pub malleolus_height: f64,
    /// Step height at mid-stance `sh` (m).
    pub step_height: f64,
    /// Tolerance `eps` of the step height (m); the paper does not give it.
    pub step_height_tol: f64,
}

/// The default `eps`: 1 cm. The paper leaves it unstated; see the README for its effect.
pub const DEFAULT_STEP_HEIGHT_TOL: f64 = 0.01;

/// Table II: human-like walking.
pub const HUMAN_LIKE: GaitParams = GaitParams {
    speed: 1.53,
    step_length: 0.5,
    malleolus_height: 0.07,
    step_height: 0.1,
    step_height_tol: DEFAULT_STEP_HEIGHT_TOL,
};

/// Table III: robotic walking.
pub const ROBOTIC: GaitParams = GaitParams {
    speed: 0.3,
    step_length: 0.35,
    malleolus_height: 0.07,
    step_height: 0.1,
    step_height_tol: DEFAULT_STEP_HEIGHT_TOL,
};

impl GaitParams {
    /// `T = sl / (2 v)` (eq 8).
    pub fn half_period(&self) -> f64 {
        self.step_length / (2.0 * self.speed)
    }

    /// Checks signs and finiteness.
    pub fn validate(&self) -> Result<(), GaitError> {
        let checks = [
            ("speed", self.speed, true),
            ("step length", self.step_length, true),
            ("malleolus height", self.malleolus_height, false),
            ("step height", self.step_height, false),
            ("step height tolerance", self.step_height_tol, false),
        ];
        super::check_amounts(&checks)?;
        Ok(())
    }
}

/// Options of the paper's problem beyond Tables II-III.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperOptions {
    /// Polynomial degree (eq 19: 3).
    pub degree: usize,
    /// Points of the constraint grid `t_i` (11).
    pub grid: usize,
    /// Cost quadrature.
    pub quadrature: Quadrature,
    /// Constrain the ZMP to this foot's support region on the grid (section 6.3.2).
    pub zmp_foot: Option<Foot>,
}

impl Default for PaperOptions {
    fn default() -> Self {
        PaperOptions {
            degree: 3,
            grid: 11,
            quadrature: Quadrature::default(),
            zmp_foot: None,
        }
    }
}

fn index(names: &[&str], name: &str, kind: &str) -> Result<usize, GaitError> {
    names.iter().position(|n| *n == name).ok_or_else(|| {
        GaitError::InvalidProblem(format!("the model has no {kind} `{name}` (biped4 preset)"))
    })
}

/// The vertical axis of the root frame: the coordinate gravity is along.
pub fn vertical_axis(gravity: [f64; 3]) -> usize {
    (0..3)
        .max_by(|&a, &b| gravity[a].abs().total_cmp(&gravity[b].abs()))
        .unwrap_or(2)
}

/// The paper's single-support problem (eqs 20, 24-28) for a biped4 model with joints
/// `stance_ankle, stance_hip, swing_hip, swing_knee` and a frame `swing_ankle`, with an initial
/// guess from inverse kinematics at `-T`, `0`, `T` (hip at `x = v t`, pelvis level).
pub fn biped4_problem<M: GaitModel<4>>(
    params: &GaitParams,
    options: &PaperOptions,
) -> Result<GaitProblem<4>, GaitError> {
    params.validate()?;
    let joints = M::JOINT_NAMES;
    let j: [usize; 4] = [
        index(&joints, "stance_ankle", "joint")?,
        index(&joints, "stance_hip", "joint")?,
        index(&joints, "swing_hip", "joint")?,
        index(&joints, "swing_knee", "joint")?,
    ];
    let ankle = index(M::FRAME_NAMES, "swing_ankle", "frame")?;
    let up = vertical_axis(M::GRAVITY);
    let (sl, mhi, sh, eps) = (
        params.step_length,
        params.malleolus_height,
        params.step_height,
        params.step_height_tol,
    );
    let x4 = Quantity::Frame {
        frame: ankle,
        axis: 0,
    };
    let y4 = Quantity::Frame {
        frame: ankle,
        axis: up,
    };
    let c = |name: &str, quantity: &Quantity, when: When, bound: Bound| Constraint {
        name: name.to_string(),
        quantity: quantity.clone(),
        when,
        bound,
    };
    let mut constraints = vec![
        c("x4(-T) = -sl", &x4, When::Start, Bound::Eq(-sl)),
        c("x4(T) = sl", &x4, When::End, Bound::Eq(sl)),
        c("y4(-T) = mhi", &y4, When::Start, Bound::Eq(mhi)),
        c("y4(T) = 0", &y4, When::End, Bound::Eq(0.0)),
        c("y4(t_i) >= 0", &y4, When::Grid, Bound::Ge(0.0)),
        c(
            "y4(0) = sh +- eps",
            &y4,
            When::Mid,
            Bound::Range(sh - eps, sh + eps),
        ),
        c(
            "theta4(t_i) <= 0",
            &Quantity::Joint(j[3]),
            When::Grid,
            Bound::Le(0.0),
        ),
        c(
            "theta4(T) = 0",
            &Quantity::Joint(j[3]),
            When::End,
            Bound::Eq(0.0),
        ),
        c(
            "theta3(t_i) <= 0",
            &Quantity::Joint(j[2]),
            When::Grid,
            Bound::Le(0.0),
        ),
        c(
            "theta3(-T) <= -pi/2",
            &Quantity::Joint(j[2]),
            When::Start,
            Bound::Le(-std::f64::consts::FRAC_PI_2),
        ),
        c(
            "theta1(t_i) = -theta2(t_i)",
            &Quantity::JointCombination(vec![(j[0], 1.0), (j[1], 1.0)]),
            When::Grid,
            Bound::Eq(0.0),
        ),
    ];
    if let Some(foot) = options.zmp_foot {
        constraints.push(c(
            &format!("ZMP_x(t_i) in [-a, b] ({} foot)", foot.name),
            &Quantity::Zmp { axis: 0 },
            When::Grid,
            Bound::Range(-foot.a, foot.b),
        ));
    }
    let half = params.half_period();
    let lengths = link_lengths::<M>(ankle)?;
    let initial = initial_guess(params, &lengths, half, j)?;
    Ok(GaitProblem {
        half_period: half,
        degree: options.degree,
        weights: paper_weights(),
        quadrature: options.quadrature,
        grid: options.grid,
        constraints,
        initial,
    })
}

/// `l_1..l_4` of a biped4 model from its tree: the joint offsets and the swing-ankle frame.
fn link_lengths<M: GaitModel<4>>(ankle: usize) -> Result<[f64; 4], GaitError> {
    let norm = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let tree = &M::TREE;
    let mut l = [0.0; 4];
    for (i, li) in l.iter_mut().enumerate().take(3) {
        let body = tree
            .bodies
            .get(i + 2)
            .and_then(|b| b.joint)
            .ok_or_else(|| {
                GaitError::InvalidProblem("the biped4 preset needs a 4-link chain".into())
            })?;
        *li = norm(body.origin.pos);
    }
    l[3] = norm(tree.frames[ankle].offset.pos);
    Ok(l)
}

/// Inverse kinematics at `-T`, `0`, `T`, interpolated by quadratics.
fn initial_guess(
    p: &GaitParams,
    l: &[f64; 4],
    half: f64,
    j: [usize; 4],
) -> Result<[Vec<f64>; 4], GaitError> {
    let times = [-half, 0.0, half];
    let targets = [
        (
            "x4(-T) = -sl, y4(-T) = mhi",
            -p.step_length,
            p.malleolus_height,
        ),
        ("y4(0) = sh +- eps", 0.0, p.step_height),
        ("x4(T) = sl, y4(T) = 0", p.step_length, 0.0),
    ];
    let mut samples = [[0.0; 3]; 4];
    for (k, (&t, (name, ax, ay))) in times.iter().zip(targets).enumerate() {
        let hip_x = p.speed * t;
        if hip_x.abs() >= l[0] {
            return Err(GaitError::Infeasible {
                constraint: name.to_string(),
                violation: hip_x.abs() - l[0],
            });
        }
        let th1 = (hip_x / l[0]).acos();
        let hip = [hip_x + l[1], l[0] * th1.sin()];
        let d = [ax - hip[0], ay - hip[1]];
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if dist > l[2] + l[3] {
            return Err(GaitError::Infeasible {
                constraint: name.to_string(),
                violation: dist - (l[2] + l[3]),
            });
        }
        let c4 = ((dist * dist - l[2] * l[2] - l[3] * l[3]) / (2.0 * l[2] * l[3])).clamp(-1.0, 1.0);
        let th4 = -c4.acos();
        let th3 = d[1].atan2(d[0]) - (l[3] * th4.sin()).atan2(l[2] + l[3] * th4.cos());
        samples[j[0]][k] = th1;
        samples[j[1]][k] = -th1;
        samples[j[2]][k] = th3;
        samples[j[3]][k] = th4;
    }
    // Quadratic through (-T, a), (0, b), (T, c).
    Ok(samples.map(|[a, b, c]| {
        vec![
            b,
            (c - a) / (2.0 * half),
            (a + c - 2.0 * b) / (2.0 * half * half),
        ]
    }))
}
