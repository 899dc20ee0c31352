//! The paper's model and gaits as ready presets: Table I, the passivity weights (eqs 21-23), the
//! two gaits of Tables II and III, and their problem (eqs 20, 24-28) as a gait
//! [specification](crate::spec) of a biped4 model: [`biped4_spec`] is `models/biped4.gait.toml`
//! with a gait's parameters, solved by the same path as any specification.

use crate::error::GaitError;
use crate::measures::{extended_com_reach, Foot, MeasureSetup, RmsConvention, Sole, PAPER_FEET};
use crate::model::GaitModel;
use crate::problem::GaitProblem;
use crate::quadrature::Quadrature;
use crate::spec::{GaitSpec, JointBound, JointSum, Support, SwingFoot, Weights, WhenSpec};
use std::collections::BTreeMap;

pub use crate::spec::{passivity_weights, DEFAULT_STEP_HEIGHT_TOL};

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
        crate::gait::check_amounts(&checks)?;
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

/// The paper's problem for a gait (eqs 20, 24-28) as a specification of a biped4 model (joints
/// `stance_ankle, stance_hip, swing_hip, swing_knee`, frame `swing_ankle`): with
/// [`HUMAN_LIKE`] and the default options it equals the bundled `models/biped4.gait.toml`.
///
/// - eq 24: the swing ankle at `x = -sl` and `x = sl` at the ends;
/// - eqs 25-27: its height `mhi` at `-T`, `0` at `T`, `sh +- eps` at mid-stance and `>= 0`
///   between;
/// - the knee bends one way (`theta4 <= 0`) and lands straight (`theta4(T) = 0`), the swing hip
///   `theta3 <= 0` and `theta3(-T) <= -pi/2`;
/// - eq 28: `theta1 = -theta2` on the grid (the torso upright);
/// - eq 20's weights from eq 21 with the model's effort limits (the URDF's 1000, 2000, 2000,
///   2000 N m, eq 22);
/// - with `options.zmp_foot`, the ZMP on that foot (section 6.3.2).
pub fn biped4_spec(params: &GaitParams, options: &PaperOptions) -> GaitSpec {
    let bound = |name: &str, when: &str, max: f64, equal: bool| JointBound {
        name: name.into(),
        when: WhenSpec::Named(when.into()),
        min: None,
        max: (!equal).then_some(max),
        equal: equal.then_some(max),
    };
    let half_pi = std::f64::consts::FRAC_PI_2;
    GaitSpec {
        speed: params.speed,
        step_length: params.step_length,
        step_height: params.step_height,
        step_height_tol: params.step_height_tol,
        initial_height: params.malleolus_height,
        step_width: None,
        degree: options.degree,
        grid: options.grid,
        quadrature: (options.quadrature != Quadrature::default())
            .then(|| options.quadrature.to_string()),
        joint_limits: false,
        torque_limits: false,
        swing_foot: SwingFoot {
            frame: "swing_ankle".into(),
            flat: false,
        },
        support: options.zmp_foot.as_ref().map(Support::paper_foot),
        equal: vec![JointSum {
            joints: BTreeMap::from([("stance_ankle".into(), 1.0), ("stance_hip".into(), 1.0)]),
            value: 0.0,
        }],
        joint: vec![
            bound("swing_knee", "grid", 0.0, false),
            bound("swing_knee", "end", 0.0, true),
            bound("swing_hip", "grid", 0.0, false),
            bound("swing_hip", "start", -half_pi, false),
        ],
        upright: None,
        mirror: None,
        weights: Weights::default(),
        // Table I's angles: the legs at +-pi/2 from the ground, the knee slightly bent.
        posture: BTreeMap::from([
            ("stance_ankle".into(), half_pi),
            ("stance_hip".into(), -half_pi),
            ("swing_hip".into(), -half_pi),
            ("swing_knee".into(), -0.2),
        ]),
    }
}

/// The paper's problem for a gait on a biped4 model `M`: [`biped4_spec`], with the
/// inverse-kinematics start of any specification.
pub fn biped4_problem<M: GaitModel<4> + Default>(
    params: &GaitParams,
    options: &PaperOptions,
) -> Result<GaitProblem<4>, GaitError> {
    params.validate()?;
    biped4_spec(params, options).problem(&M::default())
}

/// Table IV's measures of a gait of a biped4 model `M`: on the paper's three feet (stilt, human,
/// ski), PGM over the stance ankle (eq 30), K with Table I's reach ([`table_i_reach`], where the
/// model's geometry would count the torso mass 0.4 m off the hip: `docs/gait-spec.md`), under
/// `rms`.
pub fn measure_setup<M: GaitModel<4>>(rms: RmsConvention) -> MeasureSetup {
    MeasureSetup {
        rms,
        reach: table_i_reach(),
        ..MeasureSetup::of::<M, 4>(PAPER_FEET.iter().map(Sole::from_foot).collect())
    }
}
