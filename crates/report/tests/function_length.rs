//! The house rule, checked: no function in the library sources of the workspace (every
//! `crates/*/src` and `xtask/src`) is longer than 80 lines (issue 24 for the runner crates; the
//! review for the rest). A function is measured from its `fn` line to the closing brace at the
//! same indentation, as rustfmt lays it out (`cargo fmt` runs in CI before the tests).
//!
//! Functions not yet split would be listed by name in [`NOT_YET_SPLIT`] (empty now): the list
//! may only shrink. A listed function that is now short, or gone, fails the test until it is struck off,
//! and a long function that is not listed fails it too.

use std::path::{Path, PathBuf};

/// Longest function allowed [lines, signature and closing brace included].
const MAX_LINES: usize = 80;

/// The long functions still to split, as (path under the repository, function name): known
/// debt, stated here rather than hidden. Empty since every one was split; nothing may be added.
const NOT_YET_SPLIT: &[(&str, &str)] = &[];

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The name of the function a line declares, if it does (`pub(crate) fn name(`, `fn name<`).
fn declared(line: &str) -> Option<&str> {
    let mut rest = line.trim_start();
    for prefix in [
        "pub(crate) ",
        "pub(super) ",
        "pub ",
        "const ",
        "async ",
        "unsafe ",
    ] {
        rest = rest.strip_prefix(prefix).unwrap_or(rest);
    }
    let rest = rest.strip_prefix("fn ")?;
    let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
    Some(&rest[..end])
}

/// (lines, name, first line) of every function with a body in `text`.
fn functions(text: &str) -> Vec<(usize, String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = declared(line) else { continue };
        let indent = &line[..line.len() - line.trim_start().len()];
        // The signature ends at the first line ending in `{` (a body) or `;` (none).
        let Some(open) = (i..lines.len()).find(|&j| {
            let l = lines[j].trim_end();
            l.ends_with('{') || l.ends_with(';')
        }) else {
            continue;
        };
        if lines[open].trim_end().ends_with(';') {
            continue;
        }
        let close = format!("{indent}}}");
        if let Some(end) = (open + 1..lines.len()).find(|&j| lines[j].trim_end() == close) {
            found.push((end - i + 1, name.to_string(), i + 1));
        }
    }
    found
}

/// Every library source file of the workspace: `crates/*/src` and `xtask/src`.
fn library_sources(root: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    dirs.push(root.join("xtask").join("src"));
    dirs.sort();
    let mut files = Vec::new();
    for d in &dirs {
        rust_files(d, &mut files);
    }
    files
}

#[test]
fn no_library_function_is_longer_than_80_lines_but_the_listed_ones() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let files = library_sources(&root);
    assert!(files.len() > 150, "the sources were not found: {files:?}");
    let mut long = Vec::new();
    let mut still_long = Vec::new();
    let mut measured = 0;
    for f in &files {
        let rel = f
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(f).unwrap();
        for (n, name, line) in functions(&text) {
            measured += 1;
            if n <= MAX_LINES {
                continue;
            }
            if NOT_YET_SPLIT.contains(&(rel.as_str(), name.as_str())) {
                still_long.push((rel.clone(), name));
            } else {
                long.push(format!("{rel}:{line} {name}: {n} lines"));
            }
        }
    }
    assert!(measured > 1500, "only {measured} functions measured");
    assert!(
        long.is_empty(),
        "over {MAX_LINES} lines:\n{}",
        long.join("\n")
    );
    let split: Vec<_> = NOT_YET_SPLIT
        .iter()
        .filter(|(f, n)| !still_long.iter().any(|(g, m)| g == f && m == n))
        .collect();
    assert!(
        split.is_empty(),
        "now {MAX_LINES} lines or fewer (or gone): strike them off NOT_YET_SPLIT: {split:?}"
    );
}

#[test]
fn the_measure_counts_a_function_from_its_signature_to_its_brace() {
    let text = "/// doc\npub fn a(\n    x: u8,\n) -> u8 {\n    x\n}\n\nfn decl();\n    fn b() {\n        1;\n    }\n";
    assert_eq!(
        functions(text),
        vec![(5, "a".to_string(), 2), (3, "b".to_string(), 9)]
    );
}
