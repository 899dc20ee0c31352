//! The trust region: a ball `|p|_2 <= radius` around the point, one second-order cone of each QP.

/// After a QP the solver could not solve, the radius is cut to this share.
const SHRINK_FAILED: f64 = 0.25;
/// After a step the model does not favour, the radius is cut to this share of the step.
const SHRINK_UNJUDGED: f64 = 0.5;
/// After a rejected step, the radius is cut to this share of the step.
const SHRINK_REJECTED: f64 = 0.25;
/// A step at least this share of the radius fills the region.
const FILLS: f64 = 0.99;
/// A step that fills the region with a ratio of actual to predicted reduction of at least this
/// doubles it.
const GROW_RATIO: f64 = 0.75;
/// The largest radius.
const MAX_RADIUS: f64 = 10.0;
/// Below this radius the run stops: no step is left to take.
const MIN_RADIUS: f64 = 1e-12;

/// The trust region's radius and its rules.
pub(super) struct TrustRegion {
    /// The radius (in the reduced variables).
    pub(super) radius: f64,
}

impl TrustRegion {
    /// After a QP that failed.
    pub(super) fn after_failed_qp(&mut self) {
        self.radius *= SHRINK_FAILED;
    }

    /// After a step of `length` the model does not favour; `false` when the region is gone.
    pub(super) fn after_unjudged(&mut self, length: f64) -> bool {
        self.radius = SHRINK_UNJUDGED * length.min(self.radius);
        self.radius >= MIN_RADIUS
    }

    /// After a rejected step of `length`; `false` when the region is gone.
    pub(super) fn after_rejected(&mut self, length: f64) -> bool {
        self.radius = SHRINK_REJECTED * length.min(self.radius);
        self.radius >= MIN_RADIUS
    }

    /// Whether a step of `length` fills the region (it was limited by it).
    pub(super) fn filled_by(&self, length: f64) -> bool {
        length >= FILLS * self.radius
    }

    /// After a taken step of `length` with reduction ratio `ratio`: doubled when the step was
    /// good and the region limited it.
    pub(super) fn after_taken(&mut self, ratio: f64, length: f64) {
        if ratio >= GROW_RATIO && self.filled_by(length) {
            self.radius = (2.0 * self.radius).min(MAX_RADIUS);
        }
    }
}
