//! Decimal numbers of a text log, parsed from bytes: a fast path for the plain decimals that
//! loggers write (`-1.2345678`), and the standard library's parser for everything else.
//!
//! Why by hand: replaying a 1-hour 1 kHz log parses 68 M numbers. Under callgrind (the
//! program and command in docs/fdi.md, "Replay speed") `str::parse::<f64>` costs about 240
//! instructions per field of 8–10 characters, and the `fast-float2` crate about 180; the
//! path below costs about 60. It takes only `[+-]digits[.digits]` with at most 15 digits in
//! all and no exponent: the digits then form an integer m < 10¹⁵ < 2⁵³ and the divisor 10^f
//! (f ≤ 15) is exact in binary64, so the one IEEE division m / 10^f is correctly rounded:
//! bit for bit the value `str::parse` gives (Clinger's fast path, W. D. Clinger, "How to read
//! floating point numbers accurately", PLDI 1990). Anything else (an exponent, more digits,
//! `NaN`, `inf`, spaces) goes to `str::parse` unchanged.

/// 10^k for k = 0…15, each exact in binary64.
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// Most digits of the fast path: 10¹⁵ − 1 < 2⁵³, so every such integer is exact.
const MAX_DIGITS: usize = 15;

/// `text` as a number, as `str::parse::<f64>` of its trimmed UTF-8 would give it; `None` where
/// that fails (not UTF-8, not a number).
#[inline]
pub(crate) fn parse(text: &[u8]) -> Option<f64> {
    match plain(text) {
        Some(v) => Some(v),
        None => std::str::from_utf8(text).ok()?.trim().parse().ok(),
    }
}

/// The fast path (module docs): `None` for anything but a plain decimal of ≤ 15 digits.
#[inline]
fn plain(text: &[u8]) -> Option<f64> {
    let (neg, body) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, text),
    };
    if body.len() > MAX_DIGITS + 1 {
        return None;
    }
    let (m, int_digits, rest) = digits(0, body);
    let (m, frac_digits) = match rest.split_first() {
        Some((b'.', frac)) => {
            let (m, k, rest) = digits(m, frac);
            if !rest.is_empty() {
                return None;
            }
            (m, k)
        }
        None => (m, 0),
        Some(_) => return None,
    };
    let all = int_digits + frac_digits;
    if all == 0 || all > MAX_DIGITS {
        return None;
    }
    let v = m as f64 / POW10[frac_digits];
    Some(if neg { -v } else { v })
}

/// Accumulates the leading ASCII digits of `s` onto `m`: the value, how many, and the rest.
/// At most 16 digits reach here (the caller's length check), so `m` cannot overflow.
#[inline]
fn digits(mut m: u64, s: &[u8]) -> (u64, usize, &[u8]) {
    let mut k = 0;
    for &c in s {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        m = m * 10 + u64::from(d);
        k += 1;
    }
    (m, k, &s[k..])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn std_parse(s: &str) -> Option<f64> {
        s.trim().parse().ok()
    }

    fn same(s: &str) {
        let a = parse(s.as_bytes());
        let b = std_parse(s);
        match (a, b) {
            (Some(a), Some(b)) if a.is_nan() && b.is_nan() => {}
            (Some(a), Some(b)) => assert_eq!(a.to_bits(), b.to_bits(), "{s:?}"),
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "{s:?}: {a:?} against {b:?}"),
        }
    }

    #[test]
    fn agrees_with_std_bit_for_bit() {
        for s in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.0000",
            "1",
            "-1.1158529",
            "12.9441",
            ".5",
            "5.",
            "-.5",
            "+",
            "-",
            ".",
            "",
            " 1.5",
            "1.5 ",
            "1e3",
            "1.5E-3",
            "nan",
            "NaN",
            "inf",
            "-inf",
            "infinity",
            "1.2.3",
            "1,5",
            "0x10",
            "999999999999999",
            "9999999999999999",
            "0.000000000000001",
            "123456789012345.0",
            "1234567890123456",
            "00000000000000001",
            "-41.0677",
            "1_0",
            "١",
            "1.5\u{a0}",
            "\u{a0}2",
        ] {
            same(s);
        }
    }

    #[test]
    fn agrees_with_std_on_many_decimals() {
        // A fixed pseudo-random sequence (xorshift), every digit count and point position.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = (x % 17) as usize + 1;
            let m = (x >> 8) % 10u64.pow(digits.min(19) as u32);
            let mut s = format!("{m:0digits$}");
            let point = ((x >> 40) as usize) % (digits + 1);
            if point < digits {
                s.insert(point, '.');
            }
            if x & (1 << 63) != 0 {
                s.insert(0, '-');
            }
            same(&s);
        }
    }

    #[test]
    fn non_utf8_is_not_a_number() {
        assert_eq!(parse(b"1.\xff"), None);
        assert_eq!(parse(b"\xff"), None);
    }
}
