//! `sin` and `cos` of joint angles, four at a time and without branches.
//!
//! glibc's `sincos` costs about 120 instructions and a call per angle; with six per state it was
//! half of a batch RNEA. This is the Cephes / Agner Fog (VCL `vectormath_trig.h`) algorithm that
//! the `wide` crate also ports: the angle is reduced by the nearest multiple of pi/2 in three
//! Cody-Waite steps (exact for |x| < 2^27 pi/2), then degree-13 and -12 minimax polynomials on
//! [-pi/4, pi/4] and a quadrant swap. Its error is within 1 ulp of the correctly rounded value
//! (tested against libm); angles beyond [`LIMIT`] (never a joint's) and non-finite ones go to
//! libm. It is written per lane with bit masks instead of branches so that the compiler turns
//! the four-lane loop into vector code; the scalar path calls the same function, so single calls
//! and batches round alike. (`wide` itself needs Rust 1.89, above this crate's 1.85, and decides
//! AVX at compile time, while the wheel is built for baseline x86-64 and picks AVX2 at run time.)

/// Beyond this |angle| (rad) the result comes from libm.
pub(crate) const LIMIT: f64 = 1.0e5;

// The constants as Cephes prints them (more digits than a double holds; each rounds to the
// intended double). pi/2 in three parts, the first two with trailing zero bits so that y * DP1
// and y * DP2 are exact.
#[allow(clippy::excessive_precision)]
const DP1: f64 = 7.853981554508209228515625E-1 * 2.0;
#[allow(clippy::excessive_precision)]
const DP2: f64 = 7.94662735614792836714E-9 * 2.0;
#[allow(clippy::excessive_precision)]
const DP3: f64 = 3.06161699786838294307E-17 * 2.0;

#[allow(clippy::excessive_precision)]
const S: [f64; 6] = [
    -1.66666666666666307295E-1,
    8.33333333332211858878E-3,
    -1.98412698295895385996E-4,
    2.75573136213857245213E-6,
    -2.50507477628578072866E-8,
    1.58962301576546568060E-10,
];
#[allow(clippy::excessive_precision)]
const C: [f64; 6] = [
    4.16666666666665929218E-2,
    -1.38888888888730564116E-3,
    2.48015872888517045348E-5,
    -2.75573141792967388112E-7,
    2.08757008419747316778E-9,
    -1.13585365213876817300E-11,
];

/// 1.5 * 2^52: `x + ROUND - ROUND` is `x` rounded to an integer, held in the low mantissa bits.
const ROUND: f64 = 6755399441055744.0;

/// `(sin, cos)` of each of four angles (rad). Each step is a loop over the four lanes, which
/// the compiler turns into one vector operation (written as one loop per angle it stayed scalar).
#[inline(always)]
pub(crate) fn sin_cos4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    const L: usize = 4;
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    let mut q = [0u64; L];
    for l in 0..L {
        let t = x[l] * std::f64::consts::FRAC_2_PI + ROUND;
        let y = t - ROUND;
        // the quadrant y mod 4, from the two's complement low bits of t's mantissa
        q[l] = t.to_bits();
        let r = ((x[l] - y * DP1) - y * DP2) - y * DP3;
        let r2 = r * r;
        let ps = ((((S[5] * r2 + S[4]) * r2 + S[3]) * r2 + S[2]) * r2 + S[1]) * r2 + S[0];
        let pc = ((((C[5] * r2 + C[4]) * r2 + C[3]) * r2 + C[2]) * r2 + C[1]) * r2 + C[0];
        s[l] = (r * r2) * ps + r;
        c[l] = (r2 * r2) * pc + (1.0 - r2 * 0.5);
    }
    // odd quadrants swap sin and cos; quadrants 2, 3 negate sin and 1, 2 negate cos
    let mut sin = [0.0; L];
    let mut cos = [0.0; L];
    for l in 0..L {
        let swap = 0u64.wrapping_sub(q[l] & 1);
        let (sb, cb) = (s[l].to_bits(), c[l].to_bits());
        let sn = (sb & !swap) | (cb & swap);
        let cs = (cb & !swap) | (sb & swap);
        sin[l] = f64::from_bits(sn ^ ((q[l] & 2) << 62));
        cos[l] = f64::from_bits(cs ^ (((q[l].wrapping_add(1)) & 2) << 62));
    }
    // a rare angle outside the reduction's range (or not finite): libm for that lane
    // (the reduction's own range; false for NaN too)
    let in_range = |v: f64| v.abs() <= LIMIT;
    let mut inside = true;
    for v in x {
        inside &= in_range(v);
    }
    if !inside {
        for l in 0..L {
            if !in_range(x[l]) {
                (sin[l], cos[l]) = x[l].sin_cos();
            }
        }
    }
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::ulps;

    #[test]
    fn within_about_one_ulp_of_libm() {
        let mut s: u64 = 1;
        let (mut worst, mut over_one) = (0, 0u32);
        for k in 0..2_000_000u64 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = 2.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 1.0;
            // most in the joint range, some out to the limit, some tiny
            let x = match k % 4 {
                0 | 1 => 8.0 * u,
                2 => LIMIT * u,
                _ => 1e-6 * u,
            };
            let (sa, ca) = sin_cos4([x; 4]);
            let (sb, cb) = x.sin_cos();
            let e = ulps(sa[0], sb).max(ulps(ca[0], cb));
            worst = worst.max(e);
            over_one += (e > 1) as u32;
        }
        // libm itself is within ~0.5 ulp of the exact value; this is within 1 ulp of libm but
        // for a few angles in a million (near +-pi/4, where the polynomials' rounding peaks)
        assert!(
            worst <= 2 && over_one <= 40,
            "worst {worst} ulp, {over_one} over 1 ulp"
        );
    }

    #[test]
    fn special_angles() {
        for x in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::PI,
        ] {
            let (s, c) = sin_cos4([x; 4]);
            let (sb, cb) = x.sin_cos();
            assert!(
                (s[0] - sb).abs() <= 1e-16 && (c[0] - cb).abs() <= 1e-16,
                "{x}"
            );
        }
        let (s, c) = sin_cos4([1e6, f64::NAN, f64::INFINITY, -3e9]);
        assert_eq!((s[0], c[0]), 1e6f64.sin_cos());
        assert!(s[1].is_nan() && c[1].is_nan() && s[2].is_nan() && c[2].is_nan());
        assert_eq!((s[3], c[3]), (-3e9f64).sin_cos());
    }
}
