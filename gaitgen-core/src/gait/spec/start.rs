//! The default start of a specified gait: inverse kinematics at `-T`, `0` and `T`, joined by
//! quadratics in time.
//!
//! A damped Gauss-Newton (Levenberg-Marquardt) iteration, marched in small steps from `-T` to `T`
//! from the specification's standing posture (each step from the last), places the swing foot on
//! its path (`x = sl t / T`; the height through `initial_height`, `step_height`, 0;
//! `step_width` if given; level if `flat`), keeps the upright frame vertical and the joint
//! equalities exact, and carries the centre of mass over the stance foot at the walking speed
//! (`com_x = v t`, `com_y = 0`), as the paper's start carries the hip; a weak pull towards the
//! posture picks one pose among the many a redundant model has. Joints stay inside the model's
//! position limits and the specification's joint bounds at each instant. The start needs to be
//! good, not feasible: the SQP's elastic QPs take it from there.

use super::GaitSpec;
use crate::error::GaitError;
use crate::model::{rotation_entry_gradient, GaitModel};
use crate::problem::{Bound, GaitProblem, Quantity, When};
use nalgebra::{DMatrix, DVector};

/// One least-squares target: a residual and its gradient in `q`.
type Residual<const N: usize> = (f64, [f64; N]);

/// Steps of the march from `-T` to `T` (even: `t = 0` is one of them).
const MARCH: usize = 16;

/// Weight of the pull towards the posture, against residuals in metres and radians.
const POSTURE_WEIGHT: f64 = 1e-2;

/// The inverse kinematics marched over the step, interpolated: `initial[i][k]` multiplies `t^k`.
pub fn initial_guess<M: GaitModel<N>, const N: usize>(
    model: &M,
    spec: &GaitSpec,
    problem: &GaitProblem<N>,
) -> Result<[Vec<f64>; N], GaitError> {
    let half = problem.half_period;
    let swing = M::frame_index(&spec.swing_foot.frame).expect("resolved by the problem");
    let upright = spec.upright.as_ref().and_then(|u| M::frame_index(&u.frame));
    let (fwd, lat, up) = GaitSpec::axes::<M, N>();
    let posture = spec.posture::<M, N>()?;
    // Swing-foot height: the quadratic through the three heights the constraints fix.
    let (ha, hb, hc) = (spec.initial_height, spec.step_height, 0.0);
    let height = |t: f64| {
        hb + (hc - ha) / (2.0 * half) * t + (ha + hc - 2.0 * hb) / (2.0 * half * half) * t * t
    };
    let mut q = posture;
    let mut samples = [[0.0; 3]; N];
    for step in 0..=MARCH {
        let t = -half + 2.0 * half * step as f64 / MARCH as f64;
        let instant = match step {
            0 => Some(When::Start),
            s if s == MARCH / 2 => Some(When::Mid),
            s if s == MARCH => Some(When::End),
            _ => None,
        };
        let bounds = joint_box::<M, N>(problem, instant);
        let residuals = |q: &[f64; N]| -> Vec<Residual<N>> {
            let mut r = Vec::new();
            let p = model.frame_position(swing, q);
            let jp = model.frame_jacobian(swing, q);
            r.push((p[fwd] - spec.step_length * t / half, jp[fwd]));
            r.push((p[up] - height(t), jp[up]));
            if let Some(w) = spec.step_width {
                r.push((p[lat] - w, jp[lat]));
            }
            if spec.swing_foot.flat {
                for (row, col) in [(fwd, 2), (lat, 2), (lat, 0)] {
                    r.push(rotation_entry(model, swing, q, row, col));
                }
            }
            if let Some(f) = upright {
                for row in [fwd, lat] {
                    r.push(rotation_entry(model, f, q, row, 2));
                }
            }
            for c in &problem.constraints {
                if let (Quantity::JointCombination(terms), Bound::Eq(v)) = (&c.quantity, c.bound) {
                    let mut g = [0.0; N];
                    let mut s = -v;
                    for &(j, w) in terms {
                        g[j] += w;
                        s += w * q[j];
                    }
                    r.push((s, g));
                }
            }
            let (c, jc) = com_with_jacobian(model, q);
            r.push((c[fwd] - spec.speed * t, jc[fwd]));
            r.push((c[lat], jc[lat]));
            for j in 0..N {
                let mut g = [0.0; N];
                g[j] = POSTURE_WEIGHT;
                r.push((POSTURE_WEIGHT * (q[j] - posture[j]), g));
            }
            r
        };
        q = levenberg_marquardt(q, &bounds, residuals);
        let k = match instant {
            Some(When::Start) => 0,
            Some(When::Mid) => 1,
            Some(When::End) => 2,
            _ => continue,
        };
        for i in 0..N {
            samples[i][k] = q[i];
        }
    }
    // The quadratic through (-T, a), (0, b), (T, c).
    Ok(samples.map(|[a, b, c]| {
        vec![
            b,
            (c - a) / (2.0 * half),
            (a + c - 2.0 * b) / (2.0 * half * half),
        ]
    }))
}

/// Entry `[row][col]` of a frame's rotation and its gradient.
fn rotation_entry<M: GaitModel<N>, const N: usize>(
    model: &M,
    frame: usize,
    q: &[f64; N],
    row: usize,
    col: usize,
) -> Residual<N> {
    let r = model.frame_rotation(frame, q);
    let w = model.frame_angular_jacobian(frame, q);
    (r[row][col], rotation_entry_gradient(&r, &w, row, col))
}

/// The centre of mass and its Jacobian by central differences (a start needs no more).
fn com_with_jacobian<M: GaitModel<N>, const N: usize>(
    model: &M,
    q: &[f64; N],
) -> ([f64; 3], [[f64; N]; 3]) {
    let h = 1e-6;
    let mut jac = [[0.0; N]; 3];
    for j in 0..N {
        let (mut a, mut b) = (*q, *q);
        a[j] += h;
        b[j] -= h;
        let (ca, cb) = (model.com(&a), model.com(&b));
        for k in 0..3 {
            jac[k][j] = (ca[k] - cb[k]) / (2.0 * h);
        }
    }
    (model.com(q), jac)
}

/// The box each joint must stay in at a grid instant (`Start`, `Mid`, `End`, or `None` between):
/// the model's limits and the problem's single-joint bounds that apply then.
fn joint_box<M: GaitModel<N>, const N: usize>(
    problem: &GaitProblem<N>,
    instant: Option<When>,
) -> [[f64; 2]; N] {
    let mut bounds = M::POSITION_LIMITS;
    for c in &problem.constraints {
        let Quantity::Joint(j) = c.quantity else {
            continue;
        };
        let applies = match c.when {
            When::Grid => true,
            When::Interior => !matches!(instant, Some(When::Start | When::End)),
            When::At(_) => false,
            w => Some(w) == instant,
        };
        if !applies {
            continue;
        }
        let (lo, hi) = c.bound.interval();
        bounds[j] = [bounds[j][0].max(lo), bounds[j][1].min(hi)];
        if bounds[j][0] > bounds[j][1] {
            // Contradictory bounds: the SQP names the constraint; the start stays inside the
            // model's own limits.
            bounds[j] = M::POSITION_LIMITS[j];
        }
    }
    bounds
}

/// Minimises the sum of squared residuals inside `bounds`, from `q`: damped Gauss-Newton
/// steps in the joints that are free (a joint at a bound whose step would leave the box is held
/// there), the damping raised on a failed step and lowered on a good one.
fn levenberg_marquardt<const N: usize>(
    q: [f64; N],
    bounds: &[[f64; 2]; N],
    residuals: impl Fn(&[f64; N]) -> Vec<Residual<N>>,
) -> [f64; N] {
    let clamp = |q: [f64; N]| -> [f64; N] {
        std::array::from_fn(|j| q[j].clamp(bounds[j][0], bounds[j][1]))
    };
    let cost = |r: &[Residual<N>]| r.iter().map(|(v, _)| v * v).sum::<f64>();
    let mut q = clamp(q);
    let mut r = residuals(&q);
    let mut mu = 1e-3;
    for _ in 0..200 {
        let m = r.len();
        let jac = DMatrix::from_fn(m, N, |i, j| r[i].1[j]);
        let res = DVector::from_fn(m, |i, _| r[i].0);
        let mut held = [false; N];
        let mut step = DVector::zeros(N);
        for _ in 0..=N {
            let free = |j: usize| !held[j];
            let jf = DMatrix::from_fn(m, N, |i, j| if free(j) { jac[(i, j)] } else { 0.0 });
            let lhs = jf.transpose() * &jf + DMatrix::identity(N, N) * mu;
            let Some(s) = lhs.cholesky().map(|c| c.solve(&(-(jf.transpose() * &res)))) else {
                break;
            };
            step = s;
            let leaving = (0..N).filter(|&j| {
                free(j)
                    && ((q[j] <= bounds[j][0] && step[j] < 0.0)
                        || (q[j] >= bounds[j][1] && step[j] > 0.0))
            });
            let mut any = false;
            for j in leaving.collect::<Vec<_>>() {
                held[j] = true;
                any = true;
            }
            if !any {
                break;
            }
        }
        let trial = clamp(std::array::from_fn(|j| q[j] + step[j]));
        let rt = residuals(&trial);
        let (c0, c1) = (cost(&r), cost(&rt));
        if c1.is_finite() && c1 < c0 {
            let done = c0 - c1 < 1e-16 * (1.0 + c0);
            q = trial;
            r = rt;
            mu = (mu * 0.3).max(1e-9);
            if done {
                break;
            }
        } else {
            mu *= 10.0;
            if mu > 1e8 {
                break;
            }
        }
    }
    q
}
