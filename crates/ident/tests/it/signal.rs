//! The zero-phase Butterworth filter and the derivative against scipy's `butter` +
//! `sosfiltfilt` and numpy's `gradient` (fixtures/reference/signal.json, minted by
//! fixtures/reference/mint_signal.py).

use ftarm_ident::signal::{Butterworth, derivative};

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/reference/signal.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn filtfilt_matches_scipy_sosfiltfilt() {
    let r = reference();
    let x = floats(&r["x"]);
    let fs = r["fs_hz"].as_f64().unwrap();
    for case in r["filters"].as_array().unwrap() {
        let order = case["order"].as_u64().unwrap() as usize;
        let fc = case["cutoff_hz"].as_f64().unwrap();
        let f = Butterworth::low_pass(order, fc, fs).unwrap();
        let y = f.filtfilt(&x).unwrap();
        let want = floats(&case["filtered"]);
        let err = y
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-10, "order {order}, {fc} Hz: differs by {err:e}");
    }
}

#[test]
fn the_derivative_matches_numpy_gradient() {
    let r = reference();
    let x = floats(&r["x"]);
    let d = derivative(&x, 1.0 / r["fs_hz"].as_f64().unwrap()).unwrap();
    let want = floats(&r["gradient"]);
    let err = d
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-9, "differs by {err:e}");
}

#[test]
fn bad_filters_and_short_signals_are_errors() {
    assert!(Butterworth::low_pass(4, 600.0, 1000.0).is_err());
    assert!(Butterworth::low_pass(0, 10.0, 1000.0).is_err());
    let f = Butterworth::low_pass(4, 10.0, 1000.0).unwrap();
    assert!(f.filtfilt(&[1.0; 15]).is_err());
    assert!(f.filtfilt(&[1.0; 16]).is_ok());
    assert!(derivative(&[1.0, 2.0], 0.001).is_err());
}
