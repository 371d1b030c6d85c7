//! Fixed-precision decimal text of an `f64`, byte for byte what `format!("{v:.N}")`
//! writes, without the formatting machinery: the logs write about twenty such numbers per
//! localizer and frame (`frames.csv`, `gt.tum`, `est.tum`, `detections.csv`), and
//! `core::fmt`'s exact mode took about a thousand instructions for each.
//!
//! The value `m · 2^e` is scaled by `10^N` exactly in 128-bit integers and rounded to
//! nearest with ties to even, as the standard library's exact mode rounds the exact
//! binary value; the sign is written for every value with the sign bit set (`-0.000000`
//! as well). Values whose scaled magnitude does not fit the integers (|v| ≥ 2^63, about
//! 9.2 · 10^18), NaN and the infinities go through `format!`'s own code.

use std::fmt::Write as _;

/// The most digits after the point [`push_fixed`] takes (10^9 < 2^30 keeps the scaled
/// mantissa below 2^83).
pub const MAX_DIGITS: usize = 9;

const POW10: [u64; MAX_DIGITS + 1] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
];

/// Appends `v` with `digits` digits after the point (`digits` ≤ 9; more are
/// left to `format!`), exactly as `write!(out, "{v:.digits$}")` does.
#[inline]
pub fn push_fixed(out: &mut String, v: f64, digits: usize) {
    if digits > MAX_DIGITS {
        let _ = write!(out, "{v:.digits$}");
        return;
    }
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    if biased == 0x7ff {
        // NaN, infinities
        let _ = write!(out, "{v:.digits$}");
        return;
    }
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1u64 << 52, biased - 1075)
    };
    let scale = POW10[digits] as u128;
    // v = m · 2^e; q = round_half_even(|v| · 10^digits)
    let q: u128 = if e >= 0 {
        if e > 10 {
            // m · 2^e ≥ 2^63 possible: the standard code
            let _ = write!(out, "{v:.digits$}");
            return;
        }
        ((m as u128) << e) * scale
    } else {
        let k = (-e) as u32;
        let x = m as u128 * scale; // < 2^83
        if k >= 100 {
            // x < 2^83 < 2^(k-1): below half a unit, rounds to 0
            0
        } else {
            let q = x >> k;
            let r = x & ((1u128 << k) - 1);
            let half = 1u128 << (k - 1);
            if r > half || (r == half && q & 1 == 1) {
                q + 1
            } else {
                q
            }
        }
    };
    if bits >> 63 == 1 {
        out.push('-');
    }
    // q < 2^93; its integer part q / 10^digits < 2^64 (|v| < 2^63 + rounding)
    let (int, frac) = if q < u64::MAX as u128 {
        let q = q as u64;
        (q / POW10[digits], q % POW10[digits])
    } else {
        ((q / scale) as u64, (q % scale) as u64)
    };
    let mut buf = [0u8; 20 + 1 + MAX_DIGITS];
    let mut at = buf.len();
    if digits > 0 {
        let mut f = frac;
        for _ in 0..digits {
            at -= 1;
            buf[at] = b'0' + (f % 10) as u8;
            f /= 10;
        }
        at -= 1;
        buf[at] = b'.';
    }
    let mut i = int;
    loop {
        at -= 1;
        buf[at] = b'0' + (i % 10) as u8;
        i /= 10;
        if i == 0 {
            break;
        }
    }
    // only ASCII digits, '.' were written
    out.push_str(std::str::from_utf8(&buf[at..]).expect("ASCII digits"));
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn check(v: f64) {
        for d in 0..=MAX_DIGITS + 1 {
            let mut got = String::new();
            push_fixed(&mut got, v, d);
            assert_eq!(
                got,
                format!("{v:.d$}"),
                "{v:e} ({:#x}) with {d} digits",
                v.to_bits()
            );
        }
    }

    #[test]
    fn special_and_boundary_values_match_the_standard_formatting() {
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::from_bits(1),
            -f64::from_bits(1),
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::EPSILON,
            0.5,
            1.5,
            2.5,
            -2.5,
            0.0078125,  // 7812.5e-6: a tie, to even (down)
            0.0234375,  // 23437.5e-6: a tie, to even (up)
            -0.0078125, // the tie with a sign
            0.05,
            0.15,
            0.25,
            1e-7,
            5e-7,
            4.9999999e-7,
            -5e-7,
            -1e-9,
            1e-300,
            0.1 + 0.2,
            999_999.999_999_5,
            9.999_999_5,
            123_456_789.123_456_79,
            2f64.powi(53),
            2f64.powi(62),
            2f64.powi(63) - 1024.0,
            2f64.powi(63),
            2f64.powi(64),
            1e19,
            -1e19,
            1e22,
            179.999_999_5,
            -179.999_999_5,
            360.0,
        ];
        for v in specials {
            check(v);
        }
    }

    #[test]
    fn every_binade_and_every_tie_matches_the_standard_formatting() {
        // exact ties of every digit count: k / 2^j for small j
        for j in 0..=40 {
            for k in 0..200u64 {
                let v = k as f64 / 2f64.powi(j);
                check(v);
                check(-v);
            }
        }
        // the logs' ranges and far beyond, every binade, random mantissas
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for e in -1074..=1023 {
            for _ in 0..8 {
                let bits = (((e + 1075).clamp(0, 2046) as u64) << 52)
                    | (rng.random::<u64>() & ((1 << 52) - 1));
                let v = f64::from_bits(bits);
                check(v);
                check(-v);
            }
        }
        // typical log values: poses in metres, angles in degrees, times
        for _ in 0..20_000 {
            let v: f64 = rng.random_range(-400.0..400.0);
            check(v);
            let t: f64 = rng.random_range(0.0..4000.0);
            check((t * 30.0).round() / 30.0);
        }
    }
}
