//! The cubic's basis functions on one interval and their derivatives w.r.t. its length.
//!
//! On `[t_i, t_i + h]` with local offset `s = t - t_i` and `u = h - s`,
//!
//! ```text
//! Q(s) = a_i (u^3/(6h) - h u/6) + a_{i+1} (s^3/(6h) - h s/6) + q_{i+1} s/h + q_i u/h
//!      = a_i A(s,h) + a_{i+1} B(s,h) + q_{i+1} C(s,h) + q_i D(s,h),
//! ```
//!
//! which is the textbook form `a_i u^3/(6h) + a_{i+1} s^3/(6h) + (q_{i+1}/h - a_{i+1} h/6) s +
//! (q_i/h - a_i h/6) u` regrouped by coefficient. [`basis`] gives `d^o/ds^o` of
//! `[A, B, C, D]`, [`basis_dh`] their partial derivatives w.r.t. `h` at fixed `s`.

/// `d^o/ds^o [A, B, C, D]` at offset `s` (s) of an interval of length `h` (s); `o` in 0..=3.
#[inline]
pub(crate) fn basis(o: usize, s: f64, h: f64) -> [f64; 4] {
    let u = h - s;
    let ih = 1.0 / h;
    match o {
        0 => [
            u * u * u * ih / 6.0 - h * u / 6.0,
            s * s * s * ih / 6.0 - h * s / 6.0,
            s * ih,
            u * ih,
        ],
        1 => [
            -0.5 * u * u * ih + h / 6.0,
            0.5 * s * s * ih - h / 6.0,
            ih,
            -ih,
        ],
        2 => [u * ih, s * ih, 0.0, 0.0],
        3 => [-ih, ih, 0.0, 0.0],
        _ => [0.0; 4],
    }
}

/// `d/dh` (at fixed `s`) of [`basis`]`(o, s, h)`.
#[inline]
pub(crate) fn basis_dh(o: usize, s: f64, h: f64) -> [f64; 4] {
    let u = h - s;
    let ih = 1.0 / h;
    let ih2 = ih * ih;
    match o {
        0 => [
            0.5 * u * u * ih - u * u * u * ih2 / 6.0 - (u + h) / 6.0,
            -s * s * s * ih2 / 6.0 - s / 6.0,
            -s * ih2,
            s * ih2,
        ],
        1 => [
            -u * ih + 0.5 * u * u * ih2 + 1.0 / 6.0,
            -0.5 * s * s * ih2 - 1.0 / 6.0,
            -ih2,
            ih2,
        ],
        2 => [s * ih2, -s * ih2, 0.0, 0.0],
        3 => [ih2, -ih2, 0.0, 0.0],
        _ => [0.0; 4],
    }
}

/// `sum_o c[o] * f(o, s, h)` for `f` = [`basis`] or [`basis_dh`].
#[inline]
pub(crate) fn combine(f: fn(usize, f64, f64) -> [f64; 4], c: [f64; 4], s: f64, h: f64) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (o, &co) in c.iter().enumerate() {
        if co != 0.0 {
            let b = f(o, s, h);
            for k in 0..4 {
                out[k] += co * b[k];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let (s, h) = (0.37, 1.3);
        let e = 1e-6;
        for o in 0..3 {
            let (p, m) = (basis(o, s + e, h), basis(o, s - e, h));
            let next = basis(o + 1, s, h);
            let (ph, mh) = (basis(o, s, h + e), basis(o, s, h - e));
            let dh = basis_dh(o, s, h);
            for k in 0..4 {
                assert!(
                    ((p[k] - m[k]) / (2.0 * e) - next[k]).abs() < 1e-8,
                    "ds o={o} k={k}"
                );
                assert!(
                    ((ph[k] - mh[k]) / (2.0 * e) - dh[k]).abs() < 1e-8,
                    "dh o={o} k={k}"
                );
            }
        }
        let (ph, mh) = (basis(3, s, h + e), basis(3, s, h - e));
        let dh = basis_dh(3, s, h);
        for k in 0..4 {
            assert!(((ph[k] - mh[k]) / (2.0 * e) - dh[k]).abs() < 1e-8);
        }
    }

    #[test]
    fn interpolates_and_has_knot_accelerations() {
        let h = 0.8;
        assert_eq!(basis(0, 0.0, h)[3], 1.0);
        assert_eq!(basis(0, h, h)[2], 1.0);
        assert!(basis(0, 0.0, h)[0].abs() < 1e-16 && basis(0, h, h)[1].abs() < 1e-16);
        assert_eq!(basis(2, 0.0, h), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(basis(2, h, h), [0.0, 1.0, 0.0, 0.0]);
    }
}
