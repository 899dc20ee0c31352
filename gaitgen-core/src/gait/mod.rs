//! The gait problem: polynomial joint [`trajectory`]s (eq 19) and the [`quadrature`] rules that
//! integrate over `[-T, T]`; the [`problem`] of eqs 18-28 as constraints on named quantities;
//! its [`spec`]ification from a TOML file for any model, with an inverse-kinematics start; and the
//! paper's [`feet`].

pub mod feet;
pub mod problem;
pub mod quadrature;
pub mod spec;
pub mod trajectory;

/// Checks amounts `(name, value, strictly positive)`: finite and non-negative (positive when
/// strict), else an `InvalidProblem` naming the first that is not.
pub(crate) fn check_amounts(checks: &[(&str, f64, bool)]) -> Result<(), crate::error::GaitError> {
    for &(what, v, strictly) in checks {
        if !v.is_finite() || v < 0.0 || (strictly && v == 0.0) {
            return Err(crate::error::GaitError::InvalidProblem(format!(
                "{what} must be a {} number, got {v}",
                if strictly { "positive" } else { "non-negative" }
            )));
        }
    }
    Ok(())
}
