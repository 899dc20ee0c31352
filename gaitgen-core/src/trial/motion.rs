//! A recorded trial on a model: the coordinates of every frame from an inverse-kinematics
//! Storage file, smoothed and differentiated ([`super::filter`]), with the measured external
//! loads at the same times, and its joint moments.

use super::dynamics::{applied_at, frames_of, inverse_dynamics, AppliedForce, Multibody};
use super::filter::low_pass;
use super::loads::ForceSamples;
use super::recording::{LoadSamples, Recording};
use super::TrialError;
use gaitgen_ir::ir::Spline;
use std::path::Path;

/// OpenSim's InverseDynamicsTool's cutoff in its published setups (Hz).
pub const DEFAULT_CUTOFF: f64 = 6.0;

/// A trial: per frame, the state and the loads.
#[derive(Clone, Debug)]
pub struct Trial {
    /// Frame times (s).
    pub time: Vec<f64>,
    /// Per frame, the coordinates (model order; rad or m), velocities and accelerations.
    pub q: Vec<Vec<f64>>,
    /// See `q`.
    pub qd: Vec<Vec<f64>>,
    /// See `q`.
    pub qdd: Vec<Vec<f64>>,
    /// The external forces, their samples interpolated to the frame times.
    pub loads: Vec<ForceSamples>,
}

impl Trial {
    /// Reads the motion `motion` (a Storage file with a column per coordinate of `model`, by
    /// name, degrees converted for rotational coordinates when its header says so; or a CSV
    /// joint log, [`super::recording`]) and the external loads of `loads` (an ExternalLoads
    /// file, with its ground reactions from `grf` or from the file it names), then makes the
    /// trial on `model` ([`Trial::on`]).
    pub fn read<M: Multibody + ?Sized>(
        model: &M,
        motion: &Path,
        loads: Option<&Path>,
        grf: Option<&Path>,
        cutoff: Option<f64>,
        span: Option<[f64; 2]>,
    ) -> Result<Trial, TrialError> {
        Trial::on(model, &Recording::read(motion, loads, grf)?, cutoff, span)
    }

    /// The trial of `recording` on `model`, filtered at `cutoff` Hz (`None`: unfiltered). With
    /// `span`, the frames from `span[0]` to `span[1]` s (OpenSim's `time_range`): the whole
    /// motion is filtered and differentiated, then the frames outside are dropped. The loads
    /// are interpolated linearly to the frame times.
    pub fn on<M: Multibody + ?Sized>(
        model: &M,
        recording: &Recording,
        cutoff: Option<f64>,
        span: Option<[f64; 2]>,
    ) -> Result<Trial, TrialError> {
        let storage = &recording.motion;
        let names = model.coordinate_names();
        let rotational = model.rotational();
        if let Some(extra) = storage.labels.iter().find(|l| !names.contains(&l.as_str())) {
            return Err(TrialError {
                path: storage.path.clone(),
                line: None,
                message: format!(
                    "column `{extra}` is not a coordinate of the model (its coordinates: {})",
                    names.join(", ")
                ),
            });
        }
        let time = storage.time.clone();
        let dt = if time.len() > 1 {
            (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64
        } else {
            1.0
        };
        let mut columns = Vec::with_capacity(names.len());
        for (name, rot) in names.iter().zip(&rotational) {
            let raw = storage.required(name)?;
            let unit = if *rot && storage.in_degrees {
                std::f64::consts::PI / 180.0
            } else {
                1.0
            };
            let x: Vec<f64> = raw.iter().map(|v| v * unit).collect();
            let x = match cutoff {
                Some(fc) => low_pass(&x, dt, fc),
                None => x,
            };
            columns.push(derivatives(&time, &x));
        }
        let frame = |k: usize, order: usize| columns.iter().map(|c| c[order][k]).collect();
        let kept: Vec<usize> = (0..time.len())
            .filter(|&k| span.is_none_or(|[a, b]| time[k] >= a - 1e-9 && time[k] <= b + 1e-9))
            .collect();
        if kept.is_empty() {
            return Err(TrialError {
                path: storage.path.clone(),
                line: None,
                message: format!(
                    "no frame in the time range {:?} s (the motion runs {}-{} s)",
                    span.unwrap_or_default(),
                    time[0],
                    time[time.len() - 1]
                ),
            });
        }
        let time: Vec<f64> = kept.iter().map(|&k| time[k]).collect();
        let mut loads = Vec::new();
        for source in &recording.loads {
            known_bodies(model, &source.path, &source.forces)?;
            loads.extend(at_times(source, &time)?);
        }
        Ok(Trial {
            q: kept.iter().map(|&k| frame(k, 0)).collect(),
            qd: kept.iter().map(|&k| frame(k, 1)).collect(),
            qdd: kept.iter().map(|&k| frame(k, 2)).collect(),
            time,
            loads,
        })
    }

    /// Per frame, per load: its wrench in the root frame (`None` for a load on a body the model
    /// lacks, which [`Trial::read`] rejects).
    pub fn wrenches<M: Multibody + ?Sized>(&self, model: &M) -> Vec<Vec<Option<AppliedForce>>> {
        let frames: Vec<_> = self.loads.iter().map(|l| frames_of(model, l)).collect();
        (0..self.time.len())
            .map(|k| {
                let q = &self.q[k];
                let at = |(l, f): (&ForceSamples, &Option<[usize; 3]>)| {
                    f.map(|f| applied_at(model, f, l.rows[k], q))
                };
                self.loads.iter().zip(&frames).map(at).collect()
            })
            .collect()
    }

    /// The generalised forces of every frame with the loads applied (model order).
    pub fn inverse_dynamics<M: Multibody + ?Sized>(&self, model: &M) -> Vec<Vec<f64>> {
        let wrenches = self.wrenches(model);
        (0..self.time.len())
            .map(|k| {
                let applied: Vec<_> = wrenches[k].iter().flatten().copied().collect();
                inverse_dynamics(model, &self.q[k], &self.qd[k], &self.qdd[k], &applied)
            })
            .collect()
    }
}

/// Every body and frame the loads name is one of the model's: else an error naming the load.
fn known_bodies<M: Multibody + ?Sized>(
    model: &M,
    path: &Path,
    loads: &[ForceSamples],
) -> Result<(), TrialError> {
    let frames = model.frame_names();
    for l in loads {
        let f = &l.force;
        for (role, name) in [
            ("applied_to_body", &f.body),
            ("force_expressed_in_body", &f.force_frame),
            ("point_expressed_in_body", &f.point_frame),
        ] {
            if !frames.contains(&name.as_str()) {
                return Err(TrialError {
                    path: path.to_path_buf(),
                    line: None,
                    message: format!(
                        "ExternalForce `{}`: {role} `{name}` is not a body of the model",
                        f.name
                    ),
                });
            }
        }
    }
    Ok(())
}

/// `[x, x', x'']` at the samples, from the cubic spline through them (a line for two samples,
/// constant for one).
fn derivatives(time: &[f64], x: &[f64]) -> [Vec<f64>; 3] {
    if time.len() < 2 {
        return [x.to_vec(), vec![0.0; x.len()], vec![0.0; x.len()]];
    }
    Spline::simm(time.to_vec(), x).at_knots()
}

/// The forces of `source` interpolated linearly to `time`; an error if a time lies outside
/// the samples.
fn at_times(source: &LoadSamples, time: &[f64]) -> Result<Vec<ForceSamples>, TrialError> {
    let at = &source.time;
    let (t0, t1) = (at[0], at[at.len() - 1]);
    if let Some(&t) = time.iter().find(|&&t| t < t0 - 1e-9 || t > t1 + 1e-9) {
        return Err(TrialError {
            path: source.path.clone(),
            line: None,
            message: format!(
                "the motion's time {t} s is outside the ground reactions' {t0}-{t1} s"
            ),
        });
    }
    Ok(source
        .forces
        .iter()
        .map(|f| ForceSamples {
            force: f.force.clone(),
            rows: time.iter().map(|&t| interpolate(at, &f.rows, t)).collect(),
        })
        .collect())
}

/// Rows sampled at `at`, linearly interpolated at `t` (held at the ends).
fn interpolate(at: &[f64], rows: &[[[f64; 3]; 3]], t: f64) -> [[f64; 3]; 3] {
    let k = at.partition_point(|&x| x <= t);
    if k == 0 {
        return rows[0];
    }
    if k == at.len() {
        return rows[at.len() - 1];
    }
    let w = (t - at[k - 1]) / (at[k] - at[k - 1]);
    std::array::from_fn(|i| {
        std::array::from_fn(|j| (1.0 - w) * rows[k - 1][i][j] + w * rows[k][i][j])
    })
}
