//! The family of gaits an atlas sweeps: a gait specification on any model (the paper's problem
//! is `paper::biped4_spec`), its parameters set by the axes, measured as a
//! [`MeasureSetup`] says.

use super::GaitFamily;
use crate::measures::{self, MeasureSetup};
use crate::model::GaitModel;
use crate::problem::GaitProblem;
use crate::spec::GaitSpec;
use crate::sqp::{GaitError, GaitSolution};

/// The parameters of a gait specification an atlas may sweep, by column name.
pub const SPEC_PARAMETERS: [&str; 8] = [
    "speed",
    "step_length",
    "step_height",
    "step_height_tol",
    "initial_height",
    "step_width",
    "degree",
    "grid",
];

fn count(name: &str, v: f64) -> Result<usize, GaitError> {
    if v >= 0.0 && v.fract() == 0.0 && v <= 1e6 {
        Ok(v as usize)
    } else {
        Err(GaitError::InvalidProblem(format!(
            "{name} = {v} is not a whole number"
        )))
    }
}

fn unknown(name: &str, known: &[&str]) -> GaitError {
    GaitError::InvalidProblem(format!(
        "`{name}` is not a parameter of the gait (sweepable: {})",
        known.join(", ")
    ))
}

/// A gait specification on any model, with its measures: `cost`, `pgm` (over the setup's
/// ankle), `dbar`, `dbar_sagittal`, and per sole `dgm_<sole>` and `dgm_sagittal_<sole>`, then
/// `max_abs_zmp_x`, `max_abs_zmp_y`.
#[derive(Clone, Debug)]
pub struct SpecFamily<M> {
    /// The model.
    pub model: M,
    /// The specification the axes do not set.
    pub spec: GaitSpec,
    /// The swept parameters, in axis order (names of [`SPEC_PARAMETERS`]).
    pub axes: Vec<String>,
    /// How each gait is measured.
    pub setup: MeasureSetup,
}

/// Sets the specification's parameter `name` to `v`.
fn set_spec(s: &mut GaitSpec, name: &str, v: f64) -> Result<(), GaitError> {
    match name {
        "speed" => s.speed = v,
        "step_length" => s.step_length = v,
        "step_height" => s.step_height = v,
        "step_height_tol" => s.step_height_tol = v,
        "initial_height" => s.initial_height = v,
        "step_width" => s.step_width = Some(v),
        "degree" => s.degree = count(name, v)?,
        "grid" => s.grid = count(name, v)?,
        other => return Err(unknown(other, &SPEC_PARAMETERS)),
    }
    Ok(())
}

impl<M> SpecFamily<M> {
    /// The family with the parameters that are not swept set to `fixed` (name, value).
    pub fn fixing(mut self, fixed: &[(&str, f64)]) -> Result<Self, GaitError> {
        for &(name, v) in fixed {
            set_spec(&mut self.spec, name, v)?;
        }
        Ok(self)
    }

    /// The specification of the cell with swept `values` (in axis order).
    pub fn spec_with(&self, values: &[f64]) -> Result<GaitSpec, GaitError> {
        let mut s = self.spec.clone();
        for (name, &v) in self.axes.iter().zip(values) {
            set_spec(&mut s, name, v)?;
        }
        Ok(s)
    }
}

impl<M: GaitModel<N> + Sync, const N: usize> GaitFamily<N> for SpecFamily<M> {
    type Model = M;

    fn model(&self) -> &M {
        &self.model
    }

    fn problem(&self, values: &[f64]) -> Result<GaitProblem<N>, GaitError> {
        self.spec_with(values)?.problem(&self.model)
    }

    fn problem_without_start(&self, values: &[f64]) -> Result<GaitProblem<N>, GaitError> {
        self.spec_with(values)?.problem_without_start(&self.model)
    }

    fn measure_names(&self) -> Vec<String> {
        let mut names = vec![
            "cost".to_string(),
            "pgm".into(),
            "dbar".into(),
            "dbar_sagittal".into(),
        ];
        for s in &self.setup.soles {
            names.push(format!("dgm_{}", s.name));
            names.push(format!("dgm_sagittal_{}", s.name));
        }
        names.extend(["max_abs_zmp_x".into(), "max_abs_zmp_y".into()]);
        names
    }

    fn measure(&self, problem: &GaitProblem<N>, solution: &GaitSolution<N>) -> Vec<f64> {
        let m = measures::evaluate(
            &self.model,
            &solution.trajectory,
            &problem.weights,
            problem.quadrature,
            &self.setup,
        );
        let mut out = vec![m.cost, m.pgm, m.dbar, m.dbar_sagittal];
        for s in &m.soles {
            out.push(s.dgm);
            out.push(s.dgm_sagittal);
        }
        out.extend(m.max_abs_zmp);
        out
    }
}
