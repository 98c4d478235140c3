//! Seeded mutations of input files for the property tests of the loaders (issue 16): shared by
//! crates/cli/tests/it/hostile_input.rs and the scenario loader's unit test (included by path there).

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
    /// The value of the k-th `name="…"` attribute replaced by the m-th's (mod their count):
    /// two links or two joints that share a name, in a URDF.
    Rename(usize, usize),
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

/// [`edits`] plus repeated names (for XML files whose elements are named, URDF's links and
/// joints).
pub fn named_edits() -> impl Strategy<Value = Vec<Edit>> {
    let e = prop_oneof![
        3 => edits().prop_map(|v| v[0].clone()),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::Rename(a, b)),
    ];
    proptest::collection::vec(e, 1..4)
}

/// The spans of the values of `name="…"` attributes.
pub fn name_values(text: &str) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut from = 0;
    while let Some(k) = text[from..].find("name=\"") {
        let s = from + k + "name=\"".len();
        let Some(len) = text[s..].find('"') else {
            break;
        };
        v.push((s, s + len));
        from = s + len;
    }
    v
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
            Edit::Rename(k, m) => {
                let spans = name_values(&t);
                if !spans.is_empty() {
                    let (s, e) = spans[k % spans.len()];
                    let (a, b) = spans[m % spans.len()];
                    let name = t[a..b].to_string();
                    t.replace_range(s..e, &name);
                }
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
