//! Stance and single support from the ground reactions: a foot is in stance while the vertical
//! force of the plate under it exceeds a threshold (20 N by default, a gait lab's usual one);
//! single support is a run of frames with exactly one foot in stance.

use super::dynamics::{AppliedForce, Multibody};
use super::motion::Trial;

/// The vertical force (N) above which a foot is in stance.
pub const DEFAULT_THRESHOLD: f64 = 20.0;

/// A run of frames `start..end` in single support on load `load` (an index into the trial's
/// loads).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// The first frame.
    pub start: usize,
    /// One past the last frame.
    pub end: usize,
    /// The load (the plate under the stance foot).
    pub load: usize,
}

/// Per load, per frame: the force along the upward vertical (`-g / |g|`), root frame, of the
/// trial's wrenches ([`Trial::wrenches`]; 0 where a load has none).
pub fn vertical_forces<M: Multibody + ?Sized>(
    model: &M,
    trial: &Trial,
    wrenches: &[Vec<Option<AppliedForce>>],
) -> Vec<Vec<f64>> {
    let g = model.gravity();
    let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let up = g.map(|x| -x / n);
    (0..trial.loads.len())
        .map(|load| {
            wrenches
                .iter()
                .map(|frame| match frame[load] {
                    Some(w) => (0..3).map(|i| w.force[i] * up[i]).sum(),
                    None => 0.0,
                })
                .collect()
        })
        .collect()
}

/// Per load, per frame: whether its vertical force exceeds `threshold`.
pub fn stance(vertical: &[Vec<f64>], threshold: f64) -> Vec<Vec<bool>> {
    vertical
        .iter()
        .map(|f| f.iter().map(|&v| v > threshold).collect())
        .collect()
}

/// The single-support windows: maximal runs of frames in which exactly one load is in stance
/// (always the same one), in time order.
pub fn single_support(stance: &[Vec<bool>]) -> Vec<Window> {
    let frames = stance.first().map_or(0, Vec::len);
    let alone = |k: usize| {
        let mut on = (0..stance.len()).filter(|&l| stance[l][k]);
        match (on.next(), on.next()) {
            (Some(l), None) => Some(l),
            _ => None,
        }
    };
    let mut windows: Vec<Window> = Vec::new();
    for k in 0..frames {
        let Some(load) = alone(k) else { continue };
        match windows.last_mut() {
            Some(w) if w.end == k && w.load == load => w.end = k + 1,
            _ => windows.push(Window {
                start: k,
                end: k + 1,
                load,
            }),
        }
    }
    windows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_support_is_a_run_with_one_foot_down() {
        // Right down 0-5, left down 4-9, right again 8-11: double support at 4-5 and 8.
        let right = [
            700.0, 650.0, 600.0, 400.0, 100.0, 30.0, 0.0, 0.0, 50.0, 400.0, 700.0,
        ];
        let left = [
            0.0, 0.0, 0.0, 0.0, 300.0, 500.0, 700.0, 650.0, 200.0, 10.0, 0.0,
        ];
        let s = stance(&[right.to_vec(), left.to_vec()], DEFAULT_THRESHOLD);
        assert!(!s[1][9], "10 N is below the threshold");
        let w = single_support(&s);
        assert_eq!(
            w,
            [
                Window {
                    start: 0,
                    end: 4,
                    load: 0
                },
                Window {
                    start: 6,
                    end: 8,
                    load: 1
                },
                Window {
                    start: 9,
                    end: 11,
                    load: 0
                },
            ]
        );
        // No foot down, or both: no window.
        assert!(single_support(&stance(&[vec![0.0; 3], vec![0.0; 3]], 20.0)).is_empty());
        assert!(single_support(&[]).is_empty());
    }
}
