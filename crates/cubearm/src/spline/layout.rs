//! Where the knots are: the via-points, the two virtual knots and the free inserted knots.

use super::SplineError;

/// What one knot of a [`Spline`](super::Spline) is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KnotKind {
    /// Real via-point `p` (0-based row of the via matrix): its position is given.
    Via(usize),
    /// One of the two virtual knots (second and second-to-last): its position follows from the
    /// rest conditions at the nearer end, `q_1 = q_0 + h_0^2 a_1 / 6`.
    Virtual,
    /// Inserted knot `index` (0-based among the free knots, in time order): its position per
    /// joint is a free variable of the planner.
    Free(usize),
}

/// How many knots are inserted in each segment (between two consecutive via-points).
///
/// The first inserted knot of the first segment and the last inserted knot of the last segment
/// are the virtual knots (so those segments need at least one each; a single segment at least
/// two); every other inserted knot is free. The paper's class (Gasparetto and Zanotto 2007) is
/// one inserted knot in the first and the last segment and none elsewhere
/// ([`KnotLayout::paper`]).
///
/// ```
/// use cubearm::spline::KnotLayout;
/// let paper = KnotLayout::paper(3);
/// assert_eq!(paper.inserted(), &[1, 0, 1]);
/// assert_eq!((paper.knot_count(), paper.free_count()), (6, 0));
/// let rich = KnotLayout::uniform(3, 2).unwrap(); // 2 inserted knots per segment
/// assert_eq!((rich.knot_count(), rich.free_count()), (10, 4));
/// assert!(KnotLayout::new(vec![0, 1]).is_err()); // the first segment needs its virtual knot
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KnotLayout {
    inserted: Vec<usize>,
}

/// Most knots one segment may hold (far above what the planner uses, 1-3: a bound on the
/// work and memory of one spline).
pub const MAX_INSERTED: usize = 64;

impl KnotLayout {
    /// The layout with `inserted[s]` knots inserted in segment `s`.
    ///
    /// # Errors
    /// [`SplineError::BadLayout`] for no segment, or too few knots in the first or last segment
    /// to hold the virtual knots; [`SplineError::TooManyKnots`] above [`MAX_INSERTED`].
    pub fn new(inserted: Vec<usize>) -> Result<Self, SplineError> {
        let m = inserted.len();
        if m == 0 {
            return Err(SplineError::BadLayout {
                segment: 0,
                inserted: 0,
                min: 1,
            });
        }
        let need = |s: usize| {
            if m == 1 {
                2
            } else if s == 0 || s + 1 == m {
                1
            } else {
                0
            }
        };
        for (s, &k) in inserted.iter().enumerate() {
            if k > MAX_INSERTED {
                return Err(SplineError::TooManyKnots {
                    segment: s,
                    inserted: k,
                });
            }
            if k < need(s) {
                return Err(SplineError::BadLayout {
                    segment: s,
                    inserted: k,
                    min: need(s),
                });
            }
        }
        Ok(Self { inserted })
    }

    /// The paper's class for `segments` (>= 1) segments: the two virtual knots only.
    ///
    /// # Panics
    /// If `segments` is 0.
    pub fn paper(segments: usize) -> Self {
        assert!(segments >= 1, "a spline needs at least one segment");
        let mut inserted = vec![0; segments];
        inserted[0] += 1;
        inserted[segments - 1] += 1;
        Self { inserted }
    }

    /// `per_segment` inserted knots in every one of `segments` segments (at least 2 for a single
    /// segment, which must hold both virtual knots).
    ///
    /// # Errors
    /// As [`KnotLayout::new`].
    pub fn uniform(segments: usize, per_segment: usize) -> Result<Self, SplineError> {
        Self::new(vec![per_segment; segments])
    }

    /// Number of segments `m` (via-points minus one).
    pub fn segments(&self) -> usize {
        self.inserted.len()
    }

    /// Inserted knots per segment.
    pub fn inserted(&self) -> &[usize] {
        &self.inserted
    }

    /// Number of knots: the `m + 1` via-points plus every inserted knot.
    pub fn knot_count(&self) -> usize {
        self.segments() + 1 + self.inserted.iter().sum::<usize>()
    }

    /// Number of free knots (inserted knots other than the two virtual ones).
    pub fn free_count(&self) -> usize {
        self.inserted.iter().sum::<usize>() - 2
    }

    /// Whether this is the paper's layout (two virtual knots, nothing else).
    pub fn is_paper(&self) -> bool {
        self.free_count() == 0
    }

    /// The kind of every knot, in time order.
    pub fn kinds(&self) -> Vec<KnotKind> {
        let n = self.knot_count();
        let mut out = Vec::with_capacity(n);
        let mut free = 0;
        for (s, &k) in self.inserted.iter().enumerate() {
            out.push(KnotKind::Via(s));
            for _ in 0..k {
                let at = out.len();
                if at == 1 || at == n - 2 {
                    out.push(KnotKind::Virtual);
                } else {
                    out.push(KnotKind::Free(free));
                    free += 1;
                }
            }
        }
        out.push(KnotKind::Via(self.segments()));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_of_the_paper_and_a_rich_layout() {
        use KnotKind::*;
        assert_eq!(
            KnotLayout::paper(1).kinds(),
            vec![Via(0), Virtual, Virtual, Via(1)]
        );
        assert_eq!(
            KnotLayout::paper(2).kinds(),
            vec![Via(0), Virtual, Via(1), Virtual, Via(2)]
        );
        assert_eq!(
            KnotLayout::uniform(2, 2).unwrap().kinds(),
            vec![Via(0), Virtual, Free(0), Via(1), Free(1), Virtual, Via(2)]
        );
        assert_eq!(
            KnotLayout::new(vec![1]).unwrap_err(),
            SplineError::BadLayout {
                segment: 0,
                inserted: 1,
                min: 2
            }
        );
        assert_eq!(
            KnotLayout::new(vec![1, 3, 0]).unwrap_err(),
            SplineError::BadLayout {
                segment: 2,
                inserted: 0,
                min: 1
            }
        );
    }
}
