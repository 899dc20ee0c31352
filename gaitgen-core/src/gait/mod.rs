//! The gait problem: polynomial joint [`trajectory`]s (eq 19) and the [`quadrature`] rules that
//! integrate over `[-T, T]`; the [`problem`] of eqs 18-28 as constraints on named quantities;
//! its [`spec`]ification from a TOML file for any model, with an inverse-kinematics start; and the
//! [`paper`]'s model, weights and gaits as presets.

pub mod paper;
pub mod problem;
pub mod quadrature;
pub mod spec;
pub mod trajectory;
