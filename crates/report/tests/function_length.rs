//! The runners' house rule, checked: no function of ftarm-report or ftarm-cli is longer than
//! 80 lines (issue 24). A function is measured from its `fn` line to the closing brace at the
//! same indentation, as rustfmt lays it out (`cargo fmt` runs in CI before the tests).

use std::path::{Path, PathBuf};

/// Longest function allowed [lines, signature and closing brace included].
const MAX_LINES: usize = 80;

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

#[test]
fn no_function_of_the_runner_crates_is_longer_than_80_lines() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for krate in ["report", "cli"] {
        rust_files(&crates.join(krate).join("src"), &mut files);
    }
    assert!(files.len() > 20, "the sources were not found: {files:?}");
    let mut long = Vec::new();
    let mut measured = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, name, line) in functions(&text) {
            measured += 1;
            if n > MAX_LINES {
                long.push(format!("{}:{line} {name}: {n} lines", f.display()));
            }
        }
    }
    assert!(measured > 200, "only {measured} functions measured");
    assert!(
        long.is_empty(),
        "over {MAX_LINES} lines:\n{}",
        long.join("\n")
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
