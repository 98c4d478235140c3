//! The Action Priority table printed in docs/fmea.md is the one the code uses.

use ftarm_fmea::action_priority;

#[test]
fn ap_table_in_the_docs_matches_the_code() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/fmea.md");
    let doc = std::fs::read_to_string(path).expect("docs/fmea.md is readable");
    // Bands as the handbook groups them, worst first.
    let s_bands: [(&str, std::ops::RangeInclusive<u8>); 5] = [
        ("9–10", 9..=10),
        ("7–8", 7..=8),
        ("4–6", 4..=6),
        ("2–3", 2..=3),
        ("1", 1..=1),
    ];
    let o_bands = [8..=10u8, 6..=7, 4..=5, 2..=3, 1..=1];
    let d_bands = [7..=10u8, 5..=6, 2..=4, 1..=1];
    for (label, s_band) in s_bands {
        let line = doc
            .lines()
            .find(|l| l.starts_with(&format!("| {label} | ")))
            .unwrap_or_else(|| panic!("no AP table line for S {label}"));
        let cells: Vec<&str> = line
            .trim_matches('|')
            .split('|')
            .map(str::trim)
            .skip(1)
            .collect();
        assert_eq!(cells.len(), 5, "{line}");
        for (cell, o_band) in cells.iter().zip(&o_bands) {
            let letters: Vec<&str> = cell.split_whitespace().collect();
            assert_eq!(letters.len(), 4, "{line}");
            for (letter, d_band) in letters.iter().zip(&d_bands) {
                // Every (S, O, D) of the cell's bands has the printed priority.
                for s in s_band.clone() {
                    for o in o_band.clone() {
                        for d in d_band.clone() {
                            let ap = action_priority(s, o, d).unwrap();
                            assert_eq!(ap.letter(), *letter, "S {s} O {o} D {d}");
                        }
                    }
                }
            }
        }
    }
}
