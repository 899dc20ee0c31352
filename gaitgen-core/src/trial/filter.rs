//! The coordinates of a trial smoothed and differentiated as biomechanists expect, comparable
//! with OpenSim's InverseDynamicsTool:
//!
//! 1. each coordinate is padded at both ends by half its length with its odd reflection about
//!    the end sample (`2 x_0 - x_k`), so that the filter starts and ends on a continuation of
//!    the signal rather than a step;
//! 2. low-pass filtered with zero phase: a third-order Butterworth filter (bilinear transform,
//!    the cutoff prewarped) run forward, then backward (the square of its magnitude response:
//!    0.5 at the cutoff, no phase lag);
//! 3. fitted by the cubic spline through the filtered samples (the Forsythe-Malcolm-Moler spline
//!    of the compiler's `SimmSpline`), whose exact first and second derivatives at the sample
//!    times are the velocities and accelerations.
//!
//! OpenSim's tool pads, filters (its `lowpassIIR`) and fits a fifth-order GCV spline; the
//! differences are in the smoothing of the derivatives, of the size tests/opensim.rs measures.

/// A second-order section `y = (b0 x + b1 x' + b2 x'') - a1 y' - a2 y''` (a first-order one has
/// `b2 = a2 = 0`).
#[derive(Clone, Copy, Debug)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
}

impl Section {
    /// The delay (samples) of the section's response to a ramp: `sum k b_k / sum b_k -
    /// sum k a_k / sum a_k` with `a_0 = 1`, its group delay at zero frequency.
    fn delay(&self) -> f64 {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        (b1 + 2.0 * b2) / (b0 + b1 + b2) - (a1 + 2.0 * a2) / (1.0 + a1 + a2)
    }

    /// Runs the section over `x` in place, started in the steady state of the line through the
    /// first two samples (so that a line passes through it delayed, without a start-up
    /// transient).
    fn run(&self, x: &mut [f64]) {
        let slope = if x.len() > 1 { x[1] - x[0] } else { 0.0 };
        let tau = self.delay();
        let (mut x1, mut x2) = (x[0] - slope, x[0] - 2.0 * slope);
        let (mut y1, mut y2) = (x[0] - slope * (1.0 + tau), x[0] - slope * (2.0 + tau));
        for v in x.iter_mut() {
            let xi = *v;
            let yi =
                self.b[0] * xi + self.b[1] * x1 + self.b[2] * x2 - self.a[0] * y1 - self.a[1] * y2;
            (x2, x1, y2, y1) = (x1, xi, y1, yi);
            *v = yi;
        }
    }
}

/// The third-order Butterworth low-pass at `cutoff` Hz for samples `dt` apart, as a first- and
/// a second-order section (poles of the prototype at `-1` and `-1/2 +- i sqrt(3)/2`).
fn butterworth3(dt: f64, cutoff: f64) -> [Section; 2] {
    // Prewarped analog cutoff, in units of 2/dt: w = tan(pi fc dt).
    let w = (std::f64::consts::PI * cutoff * dt).tan();
    // s = (1 - z^-1) / (1 + z^-1) / w on the normalised prototype.
    let first = {
        let k = 1.0 / (1.0 + w);
        Section {
            b: [w * k, w * k, 0.0],
            a: [(w - 1.0) * k, 0.0],
        }
    };
    let second = {
        // 1 / (s^2 + s + 1).
        let w2 = w * w;
        let d = 1.0 + w + w2;
        Section {
            b: [w2 / d, 2.0 * w2 / d, w2 / d],
            a: [2.0 * (w2 - 1.0) / d, (1.0 - w + w2) / d],
        }
    };
    [first, second]
}

/// `x` low-pass filtered at `cutoff` Hz with zero phase (padded, forward and backward), for
/// samples `dt` apart. `x` of fewer than two samples comes back as it is.
pub fn low_pass(x: &[f64], dt: f64, cutoff: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return x.to_vec();
    }
    let pad = (n / 2).max(1).min(n - 1);
    let mut padded = Vec::with_capacity(n + 2 * pad);
    padded.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
    padded.extend_from_slice(x);
    padded.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
    let sections = butterworth3(dt, cutoff);
    let mut y = padded;
    for _pass in ["forward", "backward"] {
        for s in &sections {
            s.run(&mut y);
        }
        y.reverse();
    }
    y.truncate(pad + n);
    y.drain(..pad);
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gain of the forward-backward filter at frequency `f`: a sine through it, away from
    /// the ends.
    fn gain(f: f64) -> f64 {
        let dt = 0.01;
        let x: Vec<f64> = (0..2000)
            .map(|i| (2.0 * std::f64::consts::PI * f * i as f64 * dt).sin())
            .collect();
        let y = low_pass(&x, dt, 6.0);
        let peak = |v: &[f64]| v[500..1500].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        peak(&y) / peak(&x)
    }

    #[test]
    fn the_filter_passes_slow_motion_and_halves_twice_at_the_cutoff() {
        // Butterworth of order 3 forward and backward: |H|^2 = 1 / (1 + (w/wc)^6), 0.5 at the
        // cutoff (the bilinear transform keeps the cutoff where it is prewarped).
        assert!((gain(1.0) - 1.0).abs() < 1e-3, "{}", gain(1.0));
        assert!((gain(6.0) - 0.5).abs() < 5e-3, "{}", gain(6.0));
        assert!(gain(20.0) < 2e-3, "{}", gain(20.0));
    }

    #[test]
    fn a_line_and_a_constant_pass_unchanged_to_the_ends() {
        let x: Vec<f64> = (0..50).map(|i| 0.3 + 0.02 * i as f64).collect();
        let y = low_pass(&x, 0.01, 6.0);
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
    }
}
