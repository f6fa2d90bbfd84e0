//! `atan2` for the closed-form IK.
//!
//! The IK takes up to 19 `atan2` a pose, and glibc's (call, wrapper, fenv save and restore, ~140
//! instructions in all) was a quarter to a third of an IK call. This is Cephes' `atan`
//! (S. Moshier) in the `atan2` form of Agner Fog's VCL (`vectormath_trig.h`), which the `wide`
//! crate also ports: t = min(|x|, |y|) / max(|x|, |y|) in [0, 1]; above 0.66 the argument
//! becomes (t - 1) / (t + 1) around pi/4; Cephes' degree-4/5 rational z + z^3 P(z^2) / Q(z^2)
//! (relative error 2.6e-18 on [0, 0.66]); then the octant's multiple of pi/4. Unlike VCL the
//! reduced argument is (n - d) / (n + d) straight from the operands (one division, the numerator
//! exact), the octant's sign goes into that numerator, and k pi/4 is added in two parts. The
//! result is within 2 ulp of libm (1 ulp but for about one input in two million, see the
//! tests). No branch depends on the data but one, which sends both-zero, infinite, NaN and huge
//! inputs (never met by IK from a finite pose) to libm, so their IEEE results stay exact.

// Cephes `atan.c` coefficients (P highest degree first; Q monic, its leading 1 left out).
#[allow(clippy::excessive_precision)]
const P: [f64; 5] = [
    -8.750608600031904122785E-1,
    -1.615753718733365076637E1,
    -7.500855792314704667340E1,
    -1.228866684490136173410E2,
    -6.485021904942025371773E1,
];
#[allow(clippy::excessive_precision)]
const Q: [f64; 5] = [
    2.485846490142306297962E1,
    1.650270098316988542046E2,
    4.328810604912902668951E2,
    4.853903996359136964868E2,
    1.945506571482613964425E2,
];

/// pi/4 - `FRAC_PI_4` (Cephes' `MOREBITS` / 2). `FRAC_PI_4` ends in three zero bits, so
/// `k * FRAC_PI_4` is exact for k <= 4 and `k * PI_4_LO` carries the rest of k pi/4.
#[allow(clippy::excessive_precision)]
const PI_4_LO: f64 = 3.061616997868382943065E-17;

/// Above this |x| + |y| the result comes from libm (n + d could overflow).
const HUGE: f64 = f64::MAX / 2.0;

/// `atan2(y, x)` (rad, in [-pi, pi]), within 2 ulp of libm's.
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::FRAC_PI_4;
    let (ax, ay) = (x.abs(), y.abs());
    // false for NaN too; below it n + d cannot overflow
    let sum = ax + ay;
    if !(sum > 0.0 && sum <= HUGE) {
        return y.atan2(x);
    }
    // |result| = k pi/4 + s atan(num / den), s = +-1: the octant is reflected about pi/4 when
    // |y| > |x| and about pi/2 when x < 0 (-0 included, as libm). Without SSE4.1 blends LLVM
    // makes a branch of most float selects (bool masks and 0/1 factors included), and those
    // mispredict on varied poses: n and d are written as the compares that minsd / maxsd do
    // (no NaN gets here; `f64::min` would add NaN handling), and the middle range
    // (n > 0.66 d) is the sign bit of d - n / 0.66 spread to a mask (not inverted: LLVM turns
    // an inverted one back into a select; and d - n / 0.66 < 0 still holds for subnormal n = d).
    let swap = ay > ax;
    let n = if ay < ax { ay } else { ax };
    let d = if ax > ay { ax } else { ay };
    let m = ((d - n * (1.0 / 0.66)).to_bits() as i64 >> 63) as u64;
    let neg = x.is_sign_negative();
    let k = (m & 1) as i32;
    let k = if swap { 2 - k } else { k };
    let k = if neg { 4 - k } else { k };
    // n - d is exact (d / 2 <= n <= d)
    let num = n - f64::from_bits(d.to_bits() & m);
    let den = d + f64::from_bits(n.to_bits() & m);
    let num = f64::from_bits(num.to_bits() ^ (u64::from(swap != neg) << 63));
    let z = num / den;
    let zz = z * z;
    let p = (((P[0] * zz + P[1]) * zz + P[2]) * zz + P[3]) * zz + P[4];
    let q = ((((zz + Q[0]) * zz + Q[1]) * zz + Q[2]) * zz + Q[3]) * zz + Q[4];
    let r = z + z * (zz * p / q);
    let k = f64::from(k);
    (k * FRAC_PI_4 + (r + k * PI_4_LO)).copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::ulps;

    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            self.0
        }
        /// Uniform in [0, 1).
        fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
        /// Random sign, mantissa and binary exponent in [lo, hi).
        fn wide(&mut self, lo: i32, hi: i32) -> f64 {
            let e = lo + (self.next() >> 33) as i32 % (hi - lo);
            let m = 1.0 + self.unit();
            let s = if self.next() >> 63 == 1 { -1.0 } else { 1.0 };
            // in two factors: 2^e alone would over- or underflow at the ends
            s * m * 2f64.powi(e / 2) * 2f64.powi(e - e / 2)
        }
    }

    #[test]
    fn within_two_ulp_of_libm() {
        let mut g = Lcg(0x5eed_a7a2);
        let (mut worst, mut at, mut hist, mut total) = (0, (0.0, 0.0), [0u32; 3], 0u32);
        for k in 0..2_400_000u32 {
            let (y, x) = match k % 8 {
                // the unit square, all quadrants
                0 => (2.0 * g.unit() - 1.0, 2.0 * g.unit() - 1.0),
                // magnitudes 2^-30 .. 2^30 each, any ratio
                1 | 2 => (g.wide(-30, 30), g.wide(-30, 30)),
                // the whole range, subnormal to near overflow (some go to libm)
                3 => (g.wide(-1074, 1024), g.wide(-1074, 1024)),
                // near the diagonals and the 0.66 split, both orders
                4 => {
                    let x = g.wide(-20, 20);
                    let t = if k % 16 == 4 { 1.0 } else { 0.66 };
                    let y = x * t * (1.0 + 1e-3 * (2.0 * g.unit() - 1.0));
                    if g.next() >> 63 == 1 {
                        (y, -x)
                    } else {
                        (-x, y)
                    }
                }
                // near the axes
                5 => {
                    let (a, b) = (g.wide(-10, 10), g.wide(-10, 10) * 1e-12);
                    if g.next() >> 63 == 1 {
                        (a, b)
                    } else {
                        (b, a)
                    }
                }
                // what IK passes: r (sin, cos) of an angle
                _ => {
                    let (s, c) = (std::f64::consts::TAU * g.unit()).sin_cos();
                    let r = g.wide(-8, 4).abs();
                    (r * s, r * c)
                }
            };
            let e = ulps(atan2(y, x), y.atan2(x));
            if e > worst {
                (worst, at) = (e, (y, x));
            }
            hist[(e as usize).min(2)] += 1;
            total += 1;
        }
        eprintln!(
            "atan2 on {total} inputs: worst {worst} ulp from libm at {at:?}; {} at 1 ulp, {} at 2+",
            hist[1], hist[2]
        );
        // the quotient's rounding alone can be ~0.8 ulp of the result (t just above 0.5, its atan
        // just below), plus the final rounding: about one input in two million is 2 ulp away
        assert!(worst <= 2, "worst {worst} ulp at atan2{at:?}");
    }

    #[test]
    fn special_cases_as_libm() {
        let tiny = f64::from_bits(1);
        let vals = [
            0.0,
            -0.0,
            tiny,
            -tiny,
            f64::MIN_POSITIVE,
            1e-300,
            0.5,
            1.0,
            -1.0,
            0.66,
            1e300,
            HUGE,
            -HUGE,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for y in vals {
            for x in vals {
                let (a, b) = (atan2(y, x), y.atan2(x));
                let exact = |v: f64| v == 0.0 || !v.is_finite();
                if b.is_nan() {
                    assert!(a.is_nan(), "atan2({y}, {x}) = {a}");
                } else if exact(y) || exact(x) {
                    assert_eq!(a.to_bits(), b.to_bits(), "atan2({y}, {x}): {a} vs {b}");
                } else {
                    assert!(ulps(a, b) <= 1, "atan2({y}, {x}): {a} vs {b}");
                }
            }
        }
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        assert_eq!(atan2(0.0, 0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(atan2(-0.0, 2.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(atan2(0.0, -2.0), PI);
        assert_eq!(atan2(-0.0, -2.0), -PI);
        assert_eq!(atan2(-0.0, -0.0), -PI);
        assert_eq!(atan2(3.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(-3.0, -0.0), -FRAC_PI_2);
        assert_eq!(atan2(2.0, -2.0), 3.0 * FRAC_PI_4);
        assert_eq!(atan2(-1.0, f64::NEG_INFINITY), -PI);
    }
}
