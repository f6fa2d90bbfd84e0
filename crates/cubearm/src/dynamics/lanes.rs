//! The number types the dynamics recursions are written over: `f64` for one state, [`F64x4`] for
//! four states side by side (one per lane), so that one generic body serves both.
//!
//! `F64x4` is four plain `f64` operations per operator, written out lane by lane; the compiler
//! packs them into one AVX (or two SSE2) instructions. Every lane rounds exactly as the scalar
//! code does (IEEE add, sub, mul in the same order, no fused multiply-add), so a batch gives
//! bit-for-bit the torques of single calls.

use std::ops::{Add, Mul, Neg, Sub};

/// A field of `f64` lanes: what the generic recursions need.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
{
    /// The value `x` in every lane.
    fn splat(x: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
}

/// Four `f64` lanes (32-byte aligned, one AVX register).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct F64x4(pub(crate) [f64; 4]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                let (a, b) = (self.0, o.0);
                F64x4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}

lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

/// Every lane times a robot constant.
impl Mul<f64> for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn mul(self, k: f64) -> F64x4 {
        let a = self.0;
        F64x4([a[0] * k, a[1] * k, a[2] * k, a[3] * k])
    }
}

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        let a = self.0;
        F64x4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl Real for F64x4 {
    #[inline(always)]
    fn splat(x: f64) -> F64x4 {
        F64x4([x; 4])
    }
}

/// A 3-vector of lanes, for the recursions' angular and linear quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct V3<S> {
    pub(crate) x: S,
    pub(crate) y: S,
    pub(crate) z: S,
}

impl<S: Real> V3<S> {
    #[inline(always)]
    pub(crate) fn new(x: S, y: S, z: S) -> Self {
        V3 { x, y, z }
    }

    /// The constant vector `c` in every lane.
    #[inline(always)]
    pub(crate) fn splat(c: [f64; 3]) -> Self {
        V3::new(S::splat(c[0]), S::splat(c[1]), S::splat(c[2]))
    }

    #[inline(always)]
    pub(crate) fn add(self, o: Self) -> Self {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }

    #[inline(always)]
    pub(crate) fn scale(self, k: f64) -> Self {
        V3::new(self.x * k, self.y * k, self.z * k)
    }

    #[inline(always)]
    pub(crate) fn cross(self, o: Self) -> Self {
        V3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    /// `self x c` for a constant vector `c`.
    #[inline(always)]
    pub(crate) fn cross_c(self, c: [f64; 3]) -> Self {
        V3::new(
            self.y * c[2] - self.z * c[1],
            self.z * c[0] - self.x * c[2],
            self.x * c[1] - self.y * c[0],
        )
    }

    /// `c x self` for a constant vector `c`.
    #[inline(always)]
    pub(crate) fn c_cross(self, c: [f64; 3]) -> Self {
        V3::new(
            self.z * c[1] - self.y * c[2],
            self.x * c[2] - self.z * c[0],
            self.y * c[0] - self.x * c[1],
        )
    }

    /// `self x (a, 0, d)`: the cross with an MDH offset, whose y is zero.
    #[inline(always)]
    pub(crate) fn cross_ad(self, a: f64, d: f64) -> Self {
        V3::new(self.y * d, self.z * a - self.x * d, -(self.y * a))
    }

    /// `self x (a, 0, d)` with a lane-varying `d` (a prismatic joint's `d + q`).
    #[inline(always)]
    pub(crate) fn cross_ad_s(self, a: f64, d: S) -> Self {
        V3::new(self.y * d, self.z * a - self.x * d, -(self.y * a))
    }

    /// `(a, 0, d) x self` with a lane-varying `d`.
    #[inline(always)]
    pub(crate) fn ad_cross_s(self, a: f64, d: S) -> Self {
        V3::new(-(self.y * d), self.x * d - self.z * a, self.y * a)
    }

    /// `(a, 0, d) x self`.
    #[inline(always)]
    pub(crate) fn ad_cross(self, a: f64, d: f64) -> Self {
        V3::new(-(self.y * d), self.x * d - self.z * a, self.y * a)
    }

    /// `I self` for a constant symmetric `I` given as `[xx, yy, zz, xy, xz, yz]`.
    #[inline(always)]
    pub(crate) fn sym_mul(self, i: &[f64; 6]) -> Self {
        V3::new(
            self.x * i[0] + self.y * i[3] + self.z * i[4],
            self.x * i[3] + self.y * i[1] + self.z * i[5],
            self.x * i[4] + self.y * i[5] + self.z * i[2],
        )
    }

    /// `RotX(alpha) self`, from `sin(alpha)`, `cos(alpha)`.
    #[inline(always)]
    pub(crate) fn rot_x(self, s: f64, c: f64) -> Self {
        V3::new(self.x, self.y * c - self.z * s, self.y * s + self.z * c)
    }

    /// `RotX(alpha)^T self`.
    #[inline(always)]
    pub(crate) fn rot_x_t(self, s: f64, c: f64) -> Self {
        V3::new(self.x, self.y * c + self.z * s, self.z * c - self.y * s)
    }

    /// `RotZ(theta) self`, from lanes of `sin(theta)`, `cos(theta)`.
    #[inline(always)]
    pub(crate) fn rot_z(self, s: S, c: S) -> Self {
        V3::new(self.x * c - self.y * s, self.x * s + self.y * c, self.z)
    }

    /// `RotZ(theta)^T self`.
    #[inline(always)]
    pub(crate) fn rot_z_t(self, s: S, c: S) -> Self {
        V3::new(self.x * c + self.y * s, self.y * c - self.x * s, self.z)
    }
}
