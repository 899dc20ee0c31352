//! The curvature the QP's Hessian adds to Gauss-Newton `2 Jr' Jr`: the Lagrangian's Hessian
//! differenced close to a solution ([`Nlp::curvature`](super::nlp::Nlp)), and until then, or
//! whenever that is dropped, the quasi-Newton [`Secant`] estimate of the same.

use super::secant::Secant;
use nalgebra::{DMatrix, DVector};

/// A differenced curvature is kept for at least this many taken steps; after them, a step that
/// neither fills the trust region nor contracts drops it.
const KEEP_STEPS: usize = 2;

/// The QP's curvature beyond Gauss-Newton.
///
/// The differenced Hessian is computed at a point and with multipliers that the run leaves
/// behind: Newton steps on it contract, and a short step inside the trust region that does not
/// (no shorter than half the last) is being taken on a stale one, whose wrong curvature keeps
/// the steps short while the run crawls (seen: 130 steps of 1e-4, none contracting). Such a
/// step drops it; a rejected step drops both estimates, as the model failed there.
#[derive(Clone, Debug)]
pub(super) struct Curvature {
    /// The differenced Hessian beyond Gauss-Newton, with the steps taken on it.
    differenced: Option<(DMatrix<f64>, usize)>,
    secant: Secant,
}

impl Curvature {
    /// No curvature, on `ny` variables.
    pub(super) fn new(ny: usize) -> Curvature {
        Curvature {
            differenced: None,
            secant: Secant::new(ny),
        }
    }

    /// The curvature the next QP uses: the differenced one if there is one, else the secant's,
    /// or `None` (Gauss-Newton alone).
    pub(super) fn matrix(&self) -> Option<&DMatrix<f64>> {
        match &self.differenced {
            Some((c, _)) => Some(c),
            None => self.secant.matrix(),
        }
    }

    /// Whether a differenced curvature is in use.
    pub(super) fn is_differenced(&self) -> bool {
        self.differenced.is_some()
    }

    /// Uses `c`, just differenced (`None`: it was not positive definite where it must be).
    pub(super) fn differenced(&mut self, c: Option<DMatrix<f64>>) {
        self.differenced = c.map(|c| (c, 0));
    }

    /// The secant update with the pair `(step, y_sharp)` of a taken step.
    pub(super) fn secant_update(&mut self, step: &DVector<f64>, y_sharp: &DVector<f64>) {
        self.secant.update(step, y_sharp);
    }

    /// After a taken step that `fills` the trust region or not and `contracted` (was at most
    /// half the last) or not: counts it against the differenced curvature, and drops that when
    /// it has gone stale. Returns whether it was dropped.
    pub(super) fn after_taken(&mut self, fills: bool, contracted: bool) -> bool {
        let Some((_, steps)) = &mut self.differenced else {
            return false;
        };
        *steps += 1;
        let stale = *steps >= KEEP_STEPS && !fills && !contracted;
        if stale {
            self.differenced = None;
        }
        stale
    }

    /// After a rejected step: both estimates are dropped.
    pub(super) fn after_rejected(&mut self) {
        self.differenced = None;
        self.secant.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::Curvature;
    use nalgebra::{dvector, DMatrix};

    #[test]
    fn the_differenced_curvature_goes_stale_after_two_steps_that_neither_fill_nor_contract() {
        let mut c = Curvature::new(2);
        assert!(c.matrix().is_none());
        c.secant_update(&dvector![1.0, 0.0], &dvector![2.0, 0.0]);
        let secant = c.matrix().expect("a pair of positive curvature").clone();
        c.differenced(Some(DMatrix::identity(2, 2)));
        assert_eq!(c.matrix(), Some(&DMatrix::identity(2, 2)));
        // The first step on it is kept whatever it does; then filling or contracting keeps it.
        assert!(!c.after_taken(false, false));
        assert!(!c.after_taken(true, false));
        assert!(!c.after_taken(false, true));
        assert!(c.after_taken(false, false));
        assert!(!c.is_differenced());
        // The secant estimate is back.
        assert_eq!(c.matrix(), Some(&secant));
        c.after_rejected();
        assert!(c.matrix().is_none());
        assert!(!c.after_taken(false, false));
    }
}
