//! `sim_core::numerics::spectrum::amplitude_spectrum` against scipy.signal.periodogram: reference values
//! computed once by `tests/golden/make_spectrum_golden.py` and committed as
//! `tests/golden/spectrum.json` (no Python in CI).

use serde_json::Value;
use sim_core::numerics::spectrum::{amplitude_spectrum, Window};

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

#[test]
fn amplitude_spectra_match_scipy_periodogram() {
    let doc: Value =
        serde_json::from_str(include_str!("golden/spectrum.json")).expect("spectrum.json parses");
    let cases = doc["cases"].as_array().expect("cases");
    assert_eq!(cases.len(), 3);
    for case in cases {
        let name = case["name"].as_str().expect("name");
        let y = floats(&case["y"]);
        let dt = case["dt_s"].as_f64().expect("dt");
        let nfft = case["nfft"].as_u64().expect("nfft") as usize;
        let window = match case["window"].as_str() {
            Some("hann") => Window::Hann,
            _ => Window::Rectangular,
        };
        let pad = (1..=64)
            .find(|p| (p * y.len()).next_power_of_two() == nfft)
            .expect("a padding factor giving nfft");
        let s = amplitude_spectrum(&y, dt, window, pad).expect("spectrum");
        let (want_f, want_a) = (floats(&case["freq_hz"]), floats(&case["amplitude"]));
        assert!(s.freq_hz.len() >= want_f.len(), "{name}");
        let top = want_a.iter().copied().fold(0.0, f64::max);
        for k in 0..want_f.len() {
            assert!(
                (s.freq_hz[k] - want_f[k]).abs() <= 1e-12 * want_f[k].abs().max(1.0),
                "{name} bin {k}: {} Hz vs {} Hz",
                s.freq_hz[k],
                want_f[k]
            );
            let err = (s.amplitude[k] - want_a[k]).abs();
            assert!(
                err <= 1e-9 * want_a[k] || err <= 1e-12 * top,
                "{name} bin {k}: {} vs scipy {}",
                s.amplitude[k],
                want_a[k]
            );
        }
    }
}
