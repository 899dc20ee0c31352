//! The constraints a specification writes, one function per group of its keys, in the order the
//! problem lists them: the swing foot (eqs 24-27), the support (the normal force, the ZMP),
//! the model's limits, joint sums (eq 28), joint bounds, the upright frame. The mirror's rows
//! are [`super::Mirror::constraints`].

use super::{frame_named, invalid, joint_named, GaitSpec, JointBound, WhenSpec};
use crate::error::GaitError;
use crate::model::GaitModel;
use crate::problem::{Bound, Constraint, Quantity, When};

/// The root frame's axes: forward, lateral, vertical.
pub(super) type Axes = (usize, usize, usize);

/// The constraints, in order.
#[derive(Default)]
pub(super) struct Rows(pub(super) Vec<Constraint>);

impl Rows {
    /// Appends one constraint.
    pub(super) fn push(&mut self, name: String, quantity: Quantity, when: When, bound: Bound) {
        self.0.push(Constraint {
            name,
            quantity,
            when,
            bound,
        });
    }
}

/// The swing foot (frame `swing`): its position at the ends (eq 24), its height at the ends,
/// between them and at mid-stance (eqs 25-27), its lateral position at the ends, and a flat sole
/// there.
pub(super) fn swing_foot(spec: &GaitSpec, swing: usize, (fwd, lat, up): Axes, rows: &mut Rows) {
    let (sl, sh, eps) = (spec.step_length, spec.step_height, spec.step_height_tol);
    let pos = |axis| Quantity::Frame { frame: swing, axis };
    let f = &spec.swing_foot.frame;
    rows.push(
        format!("{f} x(-T) = -sl"),
        pos(fwd),
        When::Start,
        Bound::Eq(-sl),
    );
    rows.push(format!("{f} x(T) = sl"), pos(fwd), When::End, Bound::Eq(sl));
    rows.push(
        format!("{f} height(-T) = {}", spec.initial_height),
        pos(up),
        When::Start,
        Bound::Eq(spec.initial_height),
    );
    rows.push(
        format!("{f} height(T) = 0"),
        pos(up),
        When::End,
        Bound::Eq(0.0),
    );
    // Between the ends, whose heights are set (`initial_height` is not negative).
    rows.push(
        format!("{f} height >= 0"),
        pos(up),
        When::Interior,
        Bound::Ge(0.0),
    );
    rows.push(
        format!("{f} height(0) = sh +- eps"),
        pos(up),
        When::Mid,
        Bound::Range(sh - eps, sh + eps),
    );
    if let Some(w) = spec.step_width {
        rows.push(
            format!("{f} y(-T) = {w}"),
            pos(lat),
            When::Start,
            Bound::Eq(w),
        );
        rows.push(format!("{f} y(T) = {w}"), pos(lat), When::End, Bound::Eq(w));
    }
    if spec.swing_foot.flat {
        // The sole's z axis vertical and its x axis in the forward-vertical plane.
        let entries = [("z_x", fwd, 2), ("z_y", lat, 2), ("x_y", lat, 0)];
        for (when, at) in [(When::Start, "-T"), (When::End, "T")] {
            for (label, row, col) in entries {
                rows.push(
                    format!("{f} flat ({label}({at}) = 0)"),
                    Quantity::FrameRotation {
                        frame: swing,
                        row,
                        col,
                    },
                    when,
                    Bound::Eq(0.0),
                );
            }
        }
    }
}

/// The stance sole's support: the least normal force, then the ZMP on the sole.
pub(super) fn support<M: GaitModel<N>, const N: usize>(
    spec: &GaitSpec,
    (fwd, lat, up): Axes,
    rows: &mut Rows,
) -> Result<(), GaitError> {
    if let Some(fraction) = spec.support.and_then(|s| s.min_normal_force) {
        if !(fraction.is_finite() && fraction >= 0.0) {
            return Err(invalid(format!(
                "support.min_normal_force must be a non-negative fraction of the weight, \
                 got {fraction}"
            )));
        }
        // The normal is against gravity: `up` is its axis, `sign` its direction on it.
        let sign = -M::GRAVITY[up].signum();
        let least = fraction * M::weight();
        rows.push(
            format!("normal force >= {fraction} weight"),
            Quantity::SupportForce { axis: up },
            When::Grid,
            if sign > 0.0 {
                Bound::Ge(least)
            } else {
                Bound::Le(-least)
            },
        );
    }
    if let Some(s) = spec.support.filter(|s| s.zmp) {
        rows.push(
            "ZMP x in [-heel, toe]".into(),
            Quantity::Zmp { axis: fwd },
            When::Grid,
            Bound::Range(-s.heel, s.toe),
        );
        let (r, l) = (
            s.right.unwrap_or(f64::INFINITY),
            s.left.unwrap_or(f64::INFINITY),
        );
        if let Some(bound) = Bound::between(-r, l) {
            rows.push(
                "ZMP y in [-right, left]".into(),
                Quantity::Zmp { axis: lat },
                When::Grid,
                bound,
            );
        }
    }
    Ok(())
}

/// The model's position limits and effort limits on the grid, joint by joint.
pub(super) fn limits<M: GaitModel<N>, const N: usize>(spec: &GaitSpec, rows: &mut Rows) {
    for (j, name) in M::JOINT_NAMES.iter().enumerate() {
        if spec.joint_limits {
            let [lo, hi] = M::POSITION_LIMITS[j];
            if let Some(b) = Bound::between(lo, hi) {
                rows.push(
                    format!("{name} within its limits"),
                    Quantity::Joint(j),
                    When::Grid,
                    b,
                );
            }
        }
        let e = M::EFFORT_LIMITS[j];
        if spec.torque_limits && e.is_finite() {
            rows.push(
                format!("|tau({name})| <= {e}"),
                Quantity::Torque(j),
                When::Grid,
                Bound::Range(-e, e),
            );
        }
    }
}

/// The `[[equal]]` sums `sum_j c_j q_j = value` on the grid (eq 28).
pub(super) fn sums<M: GaitModel<N>, const N: usize>(
    spec: &GaitSpec,
    rows: &mut Rows,
) -> Result<(), GaitError> {
    for (k, sum) in spec.equal.iter().enumerate() {
        let what = format!("equal[{k}]");
        let terms = sum
            .joints
            .iter()
            .map(|(n, &w)| Ok((joint_named::<M, N>(n, &what)?, w)))
            .collect::<Result<Vec<_>, GaitError>>()?;
        let label = sum
            .joints
            .iter()
            .map(|(n, w)| format!("{w} {n}"))
            .collect::<Vec<_>>()
            .join(" + ");
        rows.push(
            format!("{label} = {}", sum.value),
            Quantity::JointCombination(terms),
            When::Grid,
            Bound::Eq(sum.value),
        );
    }
    Ok(())
}

/// The `[[joint]]` bounds, each at its time.
pub(super) fn joint_bounds<M: GaitModel<N>, const N: usize>(
    spec: &GaitSpec,
    rows: &mut Rows,
) -> Result<(), GaitError> {
    for b in &spec.joint {
        let what = format!("joint `{}`", b.name);
        let j = joint_named::<M, N>(&b.name, &what)?;
        let (when, at) = when_of(b, &what)?;
        let bound = bound_of(b, &what)?;
        let label = match bound {
            Bound::Eq(v) => format!("= {v}"),
            Bound::Le(v) => format!("<= {v}"),
            Bound::Ge(v) => format!(">= {v}"),
            Bound::Range(l, h) => format!("in [{l}, {h}]"),
        };
        rows.push(
            format!("{}{at} {label}", b.name),
            Quantity::Joint(j),
            when,
            bound,
        );
    }
    Ok(())
}

/// When a joint bound applies, and how its name says it.
fn when_of(b: &JointBound, what: &str) -> Result<(When, String), GaitError> {
    Ok(match &b.when {
        WhenSpec::Named(w) => match w.as_str() {
            "start" => (When::Start, "(-T)".to_string()),
            "mid" => (When::Mid, "(0)".into()),
            "end" => (When::End, "(T)".into()),
            "grid" => (When::Grid, String::new()),
            other => {
                return Err(invalid(format!(
                    "{what}: when = \"{other}\" (expected start, mid, end, grid or a time in \
                     seconds)"
                )))
            }
        },
        WhenSpec::Time(t) => (When::At(*t), format!("({t} s)")),
    })
}

/// A joint bound's admissible values.
fn bound_of(b: &JointBound, what: &str) -> Result<Bound, GaitError> {
    match (b.min, b.max, b.equal) {
        (None, None, Some(v)) => Ok(Bound::Eq(v)),
        (Some(l), Some(h), None) => Ok(Bound::Range(l, h)),
        (Some(l), None, None) => Ok(Bound::Ge(l)),
        (None, Some(h), None) => Ok(Bound::Le(h)),
        _ => Err(invalid(format!(
            "{what}: give `equal`, or `min` and/or `max`"
        ))),
    }
}

/// The upright frame: its z axis's lean forward and sideways within `max_tilt` on the grid.
pub(super) fn upright<M: GaitModel<N>, const N: usize>(
    spec: &GaitSpec,
    (fwd, lat, _): Axes,
    rows: &mut Rows,
) -> Result<(), GaitError> {
    let Some(u) = &spec.upright else {
        return Ok(());
    };
    let fr = frame_named::<M, N>(&u.frame, "upright.frame")?;
    if !(u.max_tilt.is_finite() && u.max_tilt >= 0.0) {
        return Err(invalid(format!(
            "upright.max_tilt must be a non-negative angle, got {}",
            u.max_tilt
        )));
    }
    // The z axis's forward and lateral components within sin(max_tilt): the lean in each plane
    // bounded. (Bounding its vertical component by cos(max_tilt) instead would be one row, but
    // one whose gradient vanishes upright: its linearisation misleads the SQP.)
    let s = u.max_tilt.min(std::f64::consts::FRAC_PI_2).sin();
    for (axis, row) in [("forward", fwd), ("lateral", lat)] {
        rows.push(
            format!("{} {axis} lean <= {}", u.frame, u.max_tilt),
            Quantity::FrameRotation {
                frame: fr,
                row,
                col: 2,
            },
            When::Grid,
            Bound::Range(-s, s),
        );
    }
    Ok(())
}
