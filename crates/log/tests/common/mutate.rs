// A copy of xtask/tests/common/mutate.rs (the house style of seeded loader mutations), kept here
// so that this crate's tests stand on their own while the xtask is reorganised.
//! Seeded mutations of input files for the property tests of the loaders (issue 16).
//! Used by this crate's tests/it/mutated.rs.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Numbers that break naive code: overflow to ±∞ on any product, denormals, zero, signs,
/// integers past u64 and i64.
const HOSTILE: &[&str] = &[
    "1e308",
    "-1e308",
    "5e-324",
    "0",
    "-0",
    "-1",
    "1e400",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "1e-300",
    "3.5",
    "\"x\"",
    "null",
    "[]",
    "{}",
];

/// One edit of `text`: a number replaced by a hostile one, a byte range deleted, a segment
/// duplicated, or the text cut.
#[derive(Debug, Clone)]
pub enum Edit {
    Number(usize, usize),
    Delete(usize, usize),
    Duplicate(usize, usize),
    Truncate(usize),
}

pub fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let e = prop_oneof![
        4 => (any::<usize>(), 0..HOSTILE.len()).prop_map(|(a, b)| Edit::Number(a, b)),
        1 => (any::<usize>(), 1usize..40).prop_map(|(a, b)| Edit::Delete(a, b)),
        1 => (any::<usize>(), 1usize..200).prop_map(|(a, b)| Edit::Duplicate(a, b)),
        1 => any::<usize>().prop_map(Edit::Truncate),
    ];
    proptest::collection::vec(e, 1..4)
}

/// Char-boundary-safe position `k mod len`.
fn at(text: &str, k: usize) -> usize {
    if text.is_empty() {
        return 0;
    }
    let mut i = k % text.len();
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The char boundary at or before `e`, at most the end of `text`.
fn end(text: &str, e: usize) -> usize {
    let mut e = e.min(text.len());
    while !text.is_char_boundary(e) {
        e -= 1;
    }
    e
}

/// `text` with `edits` applied in turn.
pub fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut t = text.to_string();
    for e in edits {
        match *e {
            Edit::Number(k, h) => {
                // The k-th numeric token (mod their count).
                let spans: Vec<(usize, usize)> = {
                    let b = t.as_bytes();
                    let mut v = Vec::new();
                    let mut i = 0;
                    while i < b.len() {
                        if b[i].is_ascii_digit()
                            || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
                        {
                            let s = i;
                            i += 1;
                            while i < b.len() && (b[i].is_ascii_digit() || b"+-.eE".contains(&b[i]))
                            {
                                i += 1;
                            }
                            v.push((s, i));
                        } else {
                            i += 1;
                        }
                    }
                    v
                };
                if let Some(&(s, e)) = spans.get(k % spans.len().max(1)) {
                    t.replace_range(s..e, HOSTILE[h]);
                }
            }
            Edit::Delete(k, n) => {
                let s = at(&t, k);
                let e = end(&t, s + n);
                t.replace_range(s..e, "");
            }
            Edit::Duplicate(k, n) => {
                let s = at(&t, k);
                let seg = t[s..end(&t, s + n)].to_string();
                t.insert_str(s, &seg);
            }
            Edit::Truncate(k) => {
                let s = at(&t, k);
                t.truncate(s);
            }
        }
    }
    t
}

/// Seeded: the same cases on every run and machine.
pub fn config() -> Config {
    Config {
        cases: 256,
        rng_seed: RngSeed::Fixed(16),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Bytes that break naive binary readers when written over a length, a count or a value: all
/// ones (a huge length), zero, a NaN, 1e308, the sign bit.
const HOSTILE_BYTES: &[[u8; 8]] = &[
    [0xff; 8],
    [0; 8],
    [0, 0, 0, 0, 0, 0, 0xf8, 0x7f],
    [0xb0, 0x6d, 0x9e, 0x4d, 0x1d, 0x91, 0xe1, 0x7f],
    [0, 0, 0, 0x80, 0, 0, 0, 0x80],
    [0xff, 0xff, 0xff, 0x7f, 0, 0, 0, 0],
];

/// `bytes` with `edits` applied in turn, the binary twin of [`mutate`]: `Number(k, h)` writes
/// 1 to 8 bytes of a hostile pattern at `k mod len`; the others as for text.
pub fn mutate_bytes(bytes: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for e in edits {
        if b.is_empty() {
            break;
        }
        let len = b.len();
        match *e {
            Edit::Number(k, h) => {
                let s = k % len;
                let p = &HOSTILE_BYTES[h % HOSTILE_BYTES.len()];
                let w = 1 + (k / len) % 8;
                for (i, v) in p.iter().take(w).enumerate() {
                    if let Some(x) = b.get_mut(s + i) {
                        *x = *v;
                    }
                }
            }
            Edit::Delete(k, n) => {
                let s = k % len;
                b.drain(s..(s + n).min(len));
            }
            Edit::Duplicate(k, n) => {
                let s = k % len;
                let seg = b[s..(s + n).min(len)].to_vec();
                b.splice(s..s, seg);
            }
            Edit::Truncate(k) => b.truncate(k % len),
        }
    }
    b
}
