//! Errors raised while building a [`Spline`](super::Spline).

use std::fmt;

/// Why a spline could not be built from the given via-points and interval lengths.
///
/// Indices are 0-based array positions (`h[2]`, `via[1][0]`); joints in messages are numbered
/// from 1 as in the paper (`joint 1` is column 0 of the via-point matrix).
#[derive(Debug, Clone, PartialEq)]
pub enum SplineError {
    /// Fewer than two real via-points (rows of the via matrix).
    TooFewPoints {
        /// Number of rows given.
        got: usize,
    },
    /// The via matrix has no columns.
    NoJoints,
    /// `h` must have one entry per interval: (real points) + 1.
    WrongIntervalCount {
        /// Required length of `h`, `m + 2` for `m + 1` real points.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// An interval length is not finite or not > 0 s.
    BadInterval {
        /// Position in `h` (0-based).
        index: usize,
        /// Offending value, s.
        value: f64,
    },
    /// A via-point coordinate is not finite.
    NonFiniteVia {
        /// Row of the via matrix (0-based point index).
        point: usize,
        /// Joint number, 1-based.
        joint: usize,
        /// Offending value, rad.
        value: f64,
    },
    /// A knot layout puts too few knots into a segment (the first and last segments hold the
    /// virtual knots), or has no segment.
    BadLayout {
        /// Segment index (0-based).
        segment: usize,
        /// Knots inserted there.
        inserted: usize,
        /// The least it needs.
        min: usize,
    },
    /// A knot layout inserts more than [`crate::spline::MAX_INSERTED`] knots into a segment.
    TooManyKnots {
        /// Segment index (0-based).
        segment: usize,
        /// Knots inserted there.
        inserted: usize,
    },
    /// The layout's segment count does not match the via-points.
    LayoutSegments {
        /// Segments of the via-points (points - 1).
        expected: usize,
        /// Segments of the layout.
        got: usize,
    },
    /// Wrong number of free knot positions (`joints * free knots`).
    WrongFreeCount {
        /// Required length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A free knot position is not finite.
    NonFiniteFree {
        /// Position in the free-position vector (joint-major, 0-based).
        index: usize,
        /// Offending value, rad.
        value: f64,
    },
    /// The spline system became numerically singular (a zero pivot); cannot happen for finite
    /// positive `h`, reported instead of dividing by zero after overflow.
    Singular,
}

impl fmt::Display for SplineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoints { got } => {
                write!(f, "via: need at least 2 via-points (rows), got {got}")
            }
            Self::NoJoints => write!(f, "via: need at least 1 joint (column), got 0"),
            Self::WrongIntervalCount { expected, got } => write!(
                f,
                "h: need {expected} interval lengths (one per gap between knots: via-points + 1 in the paper's class), got {got}"
            ),
            Self::BadInterval { index, value } => {
                write!(f, "h[{index}]: interval length must be finite and > 0 s, got {value}")
            }
            Self::NonFiniteVia {
                point,
                joint,
                value,
            } => write!(
                f,
                "via[{point}] joint {joint}: position must be finite, got {value}"
            ),
            Self::BadLayout {
                segment,
                inserted,
                min,
            } => write!(
                f,
                "knot layout: segment {segment} needs at least {min} inserted knots, got {inserted}"
            ),
            Self::TooManyKnots { segment, inserted } => write!(
                f,
                "knot layout: segment {segment} may hold at most {} inserted knots, got {inserted}",
                crate::spline::MAX_INSERTED
            ),
            Self::LayoutSegments { expected, got } => write!(
                f,
                "knot layout: {got} segments for {expected} gaps between the via-points"
            ),
            Self::WrongFreeCount { expected, got } => write!(
                f,
                "free knot positions: need {expected} (joints x free knots), got {got}"
            ),
            Self::NonFiniteFree { index, value } => write!(
                f,
                "free knot position [{index}] must be finite, got {value}"
            ),
            Self::Singular => write!(f, "h: spline system is numerically singular"),
        }
    }
}

impl std::error::Error for SplineError {}
