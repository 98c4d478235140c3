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
//! `NaN`, `inf`, spaces) goes to `str::parse` unchanged. [`plain_prefix`] is the same path on
//! the start of a longer text, for the CSV reader's whole-row parse (crate::csvio).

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
pub(crate) fn plain(text: &[u8]) -> Option<f64> {
    let (v, len) = plain_prefix(text)?;
    (len == text.len()).then_some(v)
}

/// The plain decimal at the start of `text` (`[+-]digits[.digits]`, 1 to 15 digits in all)
/// and its length in bytes, or `None` if `text` does not start with one. Where the decimal
/// ends is the caller's to check: [`plain`] wants the whole text, a whole-row parse a
/// delimiter (crate::csvio). `plain_prefix(s) == Some((v, s.len()))` exactly when the fast
/// path takes `s`, with the same `v`.
#[inline(always)]
pub(crate) fn plain_prefix(text: &[u8]) -> Option<(f64, usize)> {
    let (neg, sign) = match text.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    // At most 17 bytes after the sign are looked at: a decimal of ≤ 15 digits with its point
    // fits in 16, so a longer run of digits is refused either way, and `m` stays below 10¹⁷
    // (no overflow).
    let body = &text[sign..];
    let body = &body[..body.len().min(MAX_DIGITS + 2)];
    let (m, int_digits, rest) = digits(0, body);
    let (m, frac_digits, point) = match rest.first() {
        Some(b'.') => {
            let (m, k, _) = digits(m, &rest[1..]);
            (m, k, 1)
        }
        _ => (m, 0, 0),
    };
    let all = int_digits + frac_digits;
    if all == 0 || all > MAX_DIGITS {
        return None;
    }
    let v = m as f64 / POW10[frac_digits];
    Some((if neg { -v } else { v }, sign + all + point))
}

/// Accumulates the leading ASCII digits of `s` onto `m`: the value, how many, and the rest.
/// At most 17 digits reach here (the caller's window), so `m` cannot overflow. (Eight digits
/// at a time by SWAR was tried here and cost more: the fields hold 1–2 integer and 4–7
/// fraction digits, too few to pay for the word's mask and conversion.)
#[inline(always)]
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

    /// The whole-row parse's prefix (crate::csvio) takes a field followed by a delimiter, or
    /// ending the line, exactly when the fast path takes the field alone, with the same bits.
    #[test]
    fn prefix_agrees_with_the_fast_path() {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        let alphabet = b"-+.0123456789e,\"";
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let len = (x % 24) as usize;
            let mut y = x;
            let text: Vec<u8> = (0..len)
                .map(|_| {
                    y = y.rotate_left(5) ^ 0x9e37_79b9_7f4a_7c15;
                    alphabet[(y % alphabet.len() as u64) as usize]
                })
                .collect();
            let field = text.split(|&c| c == b',').next().unwrap_or(&[]);
            let whole = plain(field).map(|v| (v.to_bits(), field.len()));
            let prefix = plain_prefix(&text)
                .filter(|&(_, n)| n == text.len() || text[n] == b',')
                .map(|(v, n)| (v.to_bits(), n));
            assert_eq!(prefix, whole, "{:?}", String::from_utf8_lossy(&text));
        }
    }

    #[test]
    fn non_utf8_is_not_a_number() {
        assert_eq!(parse(b"1.\xff"), None);
        assert_eq!(parse(b"\xff"), None);
    }
}
