//! Alignment of a stream sampled at its own times onto a table's times (a bag's input topic
//! onto its joint-state stamps). Irregular sampling is normal; the rule is stated, and no
//! value is ever taken from a sample later than the row it fills, except the bracketing
//! sample that linear interpolation reads by definition.

/// How a value is found for a time that falls between two samples of a stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Alignment {
    /// The nearest earlier (or equal) sample: zero-order hold, causal, what a real-time loop
    /// sees.
    PreviousSample,
    /// Linear interpolation between the samples at or before and after t (offline replay
    /// only: it reads the next sample). Never extrapolates past the last sample.
    Linear,
}

/// Values of the stream (`src_t` strictly increasing, `src_v` row-major with `width` values
/// per sample) at each time of `at` (non-decreasing). A time before the first sample, or
/// (for [`Alignment::Linear`]) after the last one, has no value: `None`.
pub fn align(
    src_t: &[f64],
    src_v: &[f64],
    width: usize,
    at: &[f64],
    mode: Alignment,
) -> Vec<Option<Vec<f64>>> {
    let mut out = Vec::with_capacity(at.len());
    let mut k = 0; // src_t[k] is the first sample after the current time, once advanced.
    for &t in at {
        while k < src_t.len() && src_t[k] <= t {
            k += 1;
        }
        // Samples 0..k are at or before t.
        let row = |i: usize| &src_v[i * width..(i + 1) * width];
        let value = match (k, mode) {
            (0, _) => None,
            (k, Alignment::PreviousSample) => Some(row(k - 1).to_vec()),
            (k, Alignment::Linear) if src_t[k - 1] == t => Some(row(k - 1).to_vec()),
            (k, Alignment::Linear) if k < src_t.len() => {
                let (t0, t1) = (src_t[k - 1], src_t[k]);
                let s = (t - t0) / (t1 - t0);
                Some(
                    row(k - 1)
                        .iter()
                        .zip(row(k))
                        .map(|(a, b)| a + s * (b - a))
                        .collect(),
                )
            }
            _ => None,
        };
        out.push(value);
    }
    out
}
