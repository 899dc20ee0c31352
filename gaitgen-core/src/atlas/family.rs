//! The families of gaits an atlas sweeps: the paper's problem on a biped4 model, and a gait
//! specification on any model.

use super::GaitFamily;
use crate::measures::ground::{self, Sole};
use crate::measures::{self, RmsConvention, PAPER_FEET};
use crate::model::GaitModel;
use crate::paper::{self, GaitParams, PaperOptions};
use crate::problem::GaitProblem;
use crate::spec::GaitSpec;
use crate::sqp::{GaitError, GaitSolution};

/// The parameters of the paper's problem an atlas may sweep, by column name.
pub const PAPER_PARAMETERS: [&str; 7] = [
    "speed",
    "step_length",
    "step_height",
    "malleolus_height",
    "step_height_tol",
    "degree",
    "grid",
];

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

/// The paper's single-support problem (eqs 24-28) on a biped4 model, with Table IV's measures:
/// `cost`, `pgm`, `dbar`, `dgm_stilt`, `dgm_human`, `dgm_ski` (eq 15 on the paper's three feet)
/// and `max_abs_zmp_x`.
#[derive(Clone, Debug)]
pub struct PaperFamily<M> {
    /// The model.
    pub model: M,
    /// The parameters the axes do not set.
    pub params: GaitParams,
    /// The options the axes do not set.
    pub options: PaperOptions,
    /// The swept parameters, in axis order (names of [`PAPER_PARAMETERS`]).
    pub axes: Vec<String>,
    /// The RMS convention of the measures.
    pub rms: RmsConvention,
}

/// Sets the paper's parameter `name` to `v`.
fn set_paper(
    p: &mut GaitParams,
    o: &mut PaperOptions,
    name: &str,
    v: f64,
) -> Result<(), GaitError> {
    match name {
        "speed" => p.speed = v,
        "step_length" => p.step_length = v,
        "step_height" => p.step_height = v,
        "malleolus_height" => p.malleolus_height = v,
        "step_height_tol" => p.step_height_tol = v,
        "degree" => o.degree = count(name, v)?,
        "grid" => o.grid = count(name, v)?,
        other => return Err(unknown(other, &PAPER_PARAMETERS)),
    }
    Ok(())
}

impl<M> PaperFamily<M> {
    /// The family with the parameters that are not swept set to `fixed` (name, value).
    pub fn fixing(mut self, fixed: &[(&str, f64)]) -> Result<Self, GaitError> {
        for &(name, v) in fixed {
            set_paper(&mut self.params, &mut self.options, name, v)?;
        }
        Ok(self)
    }

    /// The parameters and options of the cell with swept `values` (in axis order).
    pub fn parameters(&self, values: &[f64]) -> Result<(GaitParams, PaperOptions), GaitError> {
        let (mut p, mut o) = (self.params, self.options);
        for (name, &v) in self.axes.iter().zip(values) {
            set_paper(&mut p, &mut o, name, v)?;
        }
        Ok((p, o))
    }
}

impl<M: GaitModel<4> + Sync> GaitFamily<4> for PaperFamily<M> {
    type Model = M;

    fn model(&self) -> &M {
        &self.model
    }

    fn problem(&self, values: &[f64]) -> Result<GaitProblem<4>, GaitError> {
        let (p, o) = self.parameters(values)?;
        p.validate()?;
        paper::biped4_spec(&p, &o).problem(&self.model)
    }

    fn measure_names(&self) -> Vec<String> {
        let mut names = vec!["cost".to_string(), "pgm".into(), "dbar".into()];
        names.extend(PAPER_FEET.iter().map(|f| format!("dgm_{}", f.name)));
        names.push("max_abs_zmp_x".into());
        names
    }

    fn measure(&self, problem: &GaitProblem<4>, solution: &GaitSolution<4>) -> Vec<f64> {
        let m = measures::evaluate(
            &self.model,
            &solution.trajectory,
            &problem.weights,
            problem.quadrature,
            self.rms,
            &PAPER_FEET,
            paper::table_i_reach(),
        );
        let mut out = vec![m.cost, m.pgm, m.dbar];
        out.extend(m.feet.iter().map(|f| f.dgm));
        out.push(m.max_abs_zmp_x);
        out
    }
}

/// A gait specification on any model, with the ground-plane measures: `cost`, `pgm` (over
/// `ankle`), `dbar`, `dbar_sagittal`, and per sole `dgm_<sole>` and `dgm_sagittal_<sole>`, then
/// `max_abs_zmp_x`, `max_abs_zmp_y`.
#[derive(Clone, Debug)]
pub struct SpecFamily<M> {
    /// The model.
    pub model: M,
    /// The specification the axes do not set.
    pub spec: GaitSpec,
    /// The swept parameters, in axis order (names of [`SPEC_PARAMETERS`]).
    pub axes: Vec<String>,
    /// The stance-ankle joints of PGM.
    pub ankle: Vec<usize>,
    /// The soles DGM is measured on.
    pub soles: Vec<Sole>,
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

    fn measure_names(&self) -> Vec<String> {
        let mut names = vec![
            "cost".to_string(),
            "pgm".into(),
            "dbar".into(),
            "dbar_sagittal".into(),
        ];
        for s in &self.soles {
            names.push(format!("dgm_{}", s.name));
            names.push(format!("dgm_sagittal_{}", s.name));
        }
        names.extend(["max_abs_zmp_x".into(), "max_abs_zmp_y".into()]);
        names
    }

    fn measure(&self, problem: &GaitProblem<N>, solution: &GaitSolution<N>) -> Vec<f64> {
        let (fwd, lat, _) = GaitSpec::axes::<M, N>();
        let m = ground::evaluate(
            &self.model,
            &solution.trajectory,
            &problem.weights,
            problem.quadrature,
            RmsConvention::default(),
            &self.ankle,
            &self.soles,
            (fwd, lat),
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
