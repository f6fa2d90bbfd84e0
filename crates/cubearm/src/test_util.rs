//! Helpers shared by the unit tests of the hand-written math routines.

/// Distance between two floats in units in the last place.
pub(crate) fn ulps(a: f64, b: f64) -> u64 {
    let key = |v: f64| {
        let i = v.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}
