//! The merit function's penalty: the cost's scale `sigma` and the violation's weight `rho` of
//! `phi = sigma J + rho max_violation`, raised while a QP is elastic and lowered to what its
//! multipliers need.

use super::RHO_MAX;

/// The penalty is kept above the multipliers' l1 norm by this factor when it is lowered.
const PENALTY_MARGIN: f64 = 2.0;
/// The factor the penalty is raised by when a QP cannot meet its linearised rows.
const RAISE: f64 = 10.0;
/// A raise is repeated only while it cuts the QP's elastic variable below this share of the
/// last one.
const ELASTIC_PROGRESS: f64 = 0.9;
/// The cost is rescaled to O(1) when `sigma J` falls below this.
const RESCALE_BELOW: f64 = 0.5;

/// The merit function's weights.
pub(super) struct Penalty {
    /// The cost's scale: `1 / J` at the last rescaling.
    pub(super) sigma: f64,
    /// The violation's weight.
    pub(super) rho: f64,
    /// Not lowered below this (the options' initial penalty).
    floor: f64,
    /// The elastic variable of the last QP at this same point, while the penalty is raised.
    elastic_before: Option<f64>,
}

impl Penalty {
    /// The penalty at a start of cost `cost`: the cost scaled to O(1), so that the penalty and
    /// the QP tolerances are relative; `initial` clamped to `[1e-3, RHO_MAX]`.
    pub(super) fn new(cost: f64, initial: f64) -> Penalty {
        Penalty {
            sigma: 1.0 / cost.max(1e-12),
            rho: initial.clamp(1e-3, RHO_MAX),
            floor: initial,
            elastic_before: None,
        }
    }

    /// `sigma J + rho violation`.
    pub(super) fn merit(&self, cost: f64, violation: f64) -> f64 {
        self.sigma * cost + self.rho * violation
    }

    /// After a QP with elastic variable `t` (`met`: zero, the linearised rows met): whether to
    /// raise the penalty and re-solve. Raised while that still reduces the violation; when it no
    /// longer does, the trust region (not the penalty) limits the step, which is taken.
    pub(super) fn raise_for(&mut self, t: f64, met: bool) -> bool {
        let progress = self
            .elastic_before
            .is_none_or(|prev| t < ELASTIC_PROGRESS * prev);
        if !met && self.rho < RHO_MAX && progress {
            self.elastic_before = Some(t);
            self.rho *= RAISE;
            return true;
        }
        self.elastic_before = None;
        false
    }

    /// Forgets the last elastic QP (the next QP is at another point, or failed).
    pub(super) fn forget(&mut self) {
        self.elastic_before = None;
    }

    /// After a QP that met its linearised rows with multipliers of l1 norm `l1` (of the scaled
    /// cost): the l-infinity merit is exact above `sigma l1`. A penalty raised far above that by
    /// the start's infeasibility makes every later violation of round-off size outweigh the
    /// cost, and the steps shrink to nothing: lower it.
    pub(super) fn lower_to_multipliers(&mut self, l1: f64) {
        let need = self.sigma * l1;
        self.rho = self.rho.min((PENALTY_MARGIN * need).max(self.floor));
    }

    /// At a taken point of cost `cost`: rescale the cost to O(1) when it has fallen, and the
    /// penalty with it, keeping the merit function's balance between cost and violation
    /// (`rho / sigma`, in the cost's own units), which the multipliers were measured against.
    pub(super) fn rescale(&mut self, cost: f64) {
        if self.sigma * cost < RESCALE_BELOW {
            let rescaled = 1.0 / cost.max(1e-12);
            self.rho = (self.rho * rescaled / self.sigma).min(RHO_MAX);
            self.sigma = rescaled;
        }
    }
}
