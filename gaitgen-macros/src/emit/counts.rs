//! Operation counts, written into every generated function's doc comment.

/// Operation counts of one generated function.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Divisions.
    pub divs: usize,
    /// Negations.
    pub negs: usize,
    /// `sin_cos` calls (a lone `sin` or `cos` counts as one).
    pub trig: usize,
    /// Spline evaluations (a value or a derivative of a coupling spline: a search among its
    /// knots and a cubic).
    pub splines: usize,
    /// Multiplications whose product feeds a single sum, emitted as one multiply-add
    /// (fused where the CPU has FMA; counted in `muls` and `adds` too).
    pub fmas: usize,
    /// Four-lane additions and subtractions (one AVX2 instruction each).
    pub lane_adds: usize,
    /// Four-lane multiplications by a scalar (and divisions by one).
    pub lane_muls: usize,
    /// Four-lane negations.
    pub lane_negs: usize,
    /// Four-lane multiplications emitted as multiply-adds (counted in `lane_muls` and
    /// `lane_adds` too).
    pub lane_fmas: usize,
}

impl Counts {
    /// The doc-comment line of a function's counts.
    pub fn doc(&self) -> String {
        let fused = if self.fmas > 0 {
            format!(
                " ({} of them multiply-adds, fused on CPUs with FMA)",
                self.fmas
            )
        } else {
            String::new()
        };
        let splines = if self.splines > 0 {
            format!(", {} spline evaluations", self.splines)
        } else {
            String::new()
        };
        format!(
            "Operation count: {} add/sub, {} mul{fused}, {} div, {} neg, {} sin/cos \
             evaluations{splines}.",
            self.adds, self.muls, self.divs, self.negs, self.trig
        )
    }

    /// The counts of a lane body, whose code runs fused.
    pub fn lanes_doc(&self) -> String {
        format!(
            "On CPUs with AVX2 and FMA the derivatives run four inputs at a time, in four-lane \
             vectors: {} add/sub, {} mul ({} of them multiply-adds) and {} neg on lanes, with \
             {} add/sub, {} mul ({} multiply-adds), {} div, {} neg and {} sin/cos evaluations \
             on scalars.",
            self.lane_adds,
            self.lane_muls,
            self.lane_fmas,
            self.lane_negs,
            self.adds,
            self.muls,
            self.fmas,
            self.divs,
            self.negs,
            self.trig
        )
    }

    /// Scalar operations, for choosing the largest of several bodies.
    fn scalar_ops(&self) -> usize {
        self.adds + self.muls + self.divs + self.trig + self.splines
    }

    /// The larger of two counts (by scalar operations).
    pub fn max(self, other: Counts) -> Counts {
        if other.scalar_ops() > self.scalar_ops() {
            other
        } else {
            self
        }
    }
}
