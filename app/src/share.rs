//! Share links and saved work: the state a user would want to hand on (plant, identified
//! model, decoupler, controller, view), as a versioned, compressed URL fragment
//! `#v1.<base64url(deflate(json))>`, and the same text kept in localStorage.
//!
//! Decoding treats the text as hostile: a length cap before anything else, a cap on the
//! inflated size (a "zip bomb" stops there), strict JSON into typed fields, and every number
//! checked for finiteness and range. Any failure is a message for the user, never a panic.

use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use base64::Engine;
use serde::{Deserialize, Serialize};

use crate::state::{DAMPING_MAX, DAMPING_MIN};

/// Current link format version.
pub const VERSION: u32 = 1;
/// Longest fragment accepted, characters (links are far shorter; see the tests).
pub const MAX_FRAGMENT_CHARS: usize = 8192;
/// Largest inflated JSON accepted, bytes.
const MAX_JSON_BYTES: usize = 64 * 1024;
/// Largest controller coefficient accepted (as the tuner's bound).
const MAX_COEFF: f64 = 1e6;

/// An identified model as a table of named parameters (what the identification panel shows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SharedModel {
    /// Model name, as sim-core reports it.
    pub model: String,
    /// Experiment it was fitted to.
    pub experiment: String,
    /// (name, value, unit) of each parameter, SI.
    pub params: Vec<(String, f64, String)>,
    /// Fit, %.
    pub fit_percent: f64,
}

/// Everything a link carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SharedState {
    /// Damping coefficient of the plant panel, s⁻¹.
    pub damping_coeff_per_s: f64,
    /// Frequency unit of the plots: "hz" or "rad".
    pub freq_unit: String,
    /// Length unit of the deflection plots: "mm" or "m" (links made before it open in mm).
    #[serde(default = "default_length_unit")]
    pub length_unit: String,
    /// Cost of the control panel: ise, iae, itse, itae or hinf.
    pub cost: String,
    /// Decoupler of the control panel: printed, simple or none.
    pub decoupler: String,
    /// Lead-lag coefficients α₁…α₄ (eq 4.4).
    pub coeffs: [f64; 4],
    /// The identified model, if any.
    pub model: Option<SharedModel>,
    /// The jig's model of the model panel (links made before it existed open the thesis's).
    #[serde(default)]
    pub loop_model: crate::model::ModelParams,
}

impl Default for SharedState {
    fn default() -> Self {
        Self {
            damping_coeff_per_s: crate::state::PlantParams::default().damping_coeff_per_s,
            freq_unit: "hz".into(),
            length_unit: default_length_unit(),
            cost: "iae".into(),
            decoupler: "printed".into(),
            coeffs: crate::panels::control::START,
            model: None,
            loop_model: crate::model::ModelParams::default(),
        }
    }
}

fn default_length_unit() -> String {
    "mm".into()
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope {
    v: u32,
    s: SharedState,
}

impl SharedState {
    /// Checks every field; the message names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        let d = self.damping_coeff_per_s;
        if !(d.is_finite() && (DAMPING_MIN..=DAMPING_MAX).contains(&d)) {
            return Err(format!(
                "damping {d} is outside {DAMPING_MIN}…{DAMPING_MAX} s⁻¹"
            ));
        }
        if !matches!(self.freq_unit.as_str(), "hz" | "rad") {
            return Err("unknown frequency unit".into());
        }
        if !matches!(self.length_unit.as_str(), "mm" | "m") {
            return Err("unknown length unit".into());
        }
        if !matches!(self.cost.as_str(), "ise" | "iae" | "itse" | "itae" | "hinf") {
            return Err("unknown cost function".into());
        }
        if !matches!(self.decoupler.as_str(), "printed" | "simple" | "none") {
            return Err("unknown decoupler".into());
        }
        if let Some(k) = self
            .coeffs
            .iter()
            .position(|c| !(c.is_finite() && c.abs() <= MAX_COEFF))
        {
            return Err(format!(
                "controller coefficient α{} is not a usable number",
                k + 1
            ));
        }
        self.loop_model
            .validate()
            .map_err(|e| format!("the jig's model: {e}"))?;
        if let Some(m) = &self.model {
            if m.model.len() > 64 || m.experiment.len() > 256 || m.params.len() > 32 {
                return Err("the identified model is too large".into());
            }
            if !m.fit_percent.is_finite()
                || m.params
                    .iter()
                    .any(|(n, v, u)| !v.is_finite() || n.len() > 32 || u.len() > 32)
            {
                return Err("the identified model has a bad parameter".into());
            }
        }
        Ok(())
    }
}

/// The fragment (without `#`) for `state`.
pub fn encode(state: &SharedState) -> String {
    let json = serde_json::to_vec(&Envelope {
        v: VERSION,
        s: state.clone(),
    })
    .unwrap_or_default();
    let packed = miniz_oxide::deflate::compress_to_vec(&json, 9);
    format!("v{VERSION}.{}", URL_SAFE_NO_PAD.encode(packed))
}

/// The state in a fragment (with or without the leading `#`), or what is wrong with it.
pub fn decode(fragment: &str) -> Result<SharedState, String> {
    let f = fragment.strip_prefix('#').unwrap_or(fragment);
    if f.len() > MAX_FRAGMENT_CHARS {
        return Err(format!(
            "the link is {} characters long; FOA Lab links are under {MAX_FRAGMENT_CHARS}",
            f.len()
        ));
    }
    let (version, body) = f
        .split_once('.')
        .ok_or("the link has no FOA Lab state in it (expected #v1.…)")?;
    match version
        .strip_prefix('v')
        .and_then(|v| v.parse::<u32>().ok())
    {
        Some(VERSION) => {}
        Some(v) => {
            return Err(format!(
                "the link was made by a newer or unknown version (v{v}); this page reads v{VERSION}"
            ))
        }
        None => return Err("the link's version tag is not readable".into()),
    }
    let packed = URL_SAFE_NO_PAD
        .decode(body.trim_end_matches('='))
        .map_err(|_| "the link is damaged (not base64url)".to_string())?;
    let json = miniz_oxide::inflate::decompress_to_vec_with_limit(&packed, MAX_JSON_BYTES)
        .map_err(|_| "the link is damaged (it does not decompress)".to_string())?;
    let env: Envelope = serde_json::from_slice(&json)
        .map_err(|e| format!("the link's contents are not FOA Lab state ({e})"))?;
    if env.v != VERSION {
        return Err("the link's inner version does not match its tag".into());
    }
    env.s
        .validate()
        .map_err(|e| format!("the link's state is not usable: {e}"))?;
    Ok(env.s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full() -> SharedState {
        SharedState {
            damping_coeff_per_s: 2.4902,
            freq_unit: "rad".into(),
            length_unit: "m".into(),
            cost: "itae".into(),
            decoupler: "simple".into(),
            coeffs: [
                25.940316933977,
                1046.6236225129965,
                48.7035243311736,
                1.0050609316637e-8,
            ],
            model: Some(SharedModel {
                model: "second-order".into(),
                experiment: "x-step-0.2A.csv".into(),
                params: vec![
                    ("k".into(), 3197.123456789, "m/s²/A".into()),
                    ("c".into(), 0.490212345, "1/s".into()),
                    ("w2".into(), 171.2000123, "1/s²".into()),
                ],
                fit_percent: 99.87654,
            }),
            loop_model: {
                // An edited physical model: every number a full-precision double.
                let (mut m, _) = crate::model::ModelParams::preset("first-principles").unwrap();
                m.beam.length_m = 0.1234567891234;
                m.coils[2].inductance_h = 0.031234567891;
                m.channels[1].gain = 1234.567891234;
                m.force_per_control_current_n_per_a = 0.04712345678;
                m
            },
        }
    }

    #[test]
    fn round_trip_is_exact_and_short() {
        for s in [SharedState::default(), full()] {
            let f = encode(&s);
            assert!(f.len() <= 2000, "{} characters", f.len());
            assert!(f
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)));
            assert_eq!(decode(&f).unwrap(), s);
            assert_eq!(decode(&format!("#{f}")).unwrap(), s);
        }
    }

    #[test]
    fn hostile_links_give_messages() {
        let good = encode(&full());
        let mut bad_state = full();
        bad_state.coeffs[2] = f64::MAX;
        let mut bad_damping = full();
        bad_damping.damping_coeff_per_s = -1.0;
        let mut bad_model = full();
        bad_model.loop_model.beam.diameter_m = 1.0;
        let cases: Vec<String> = vec![
            String::new(),
            "#".into(),
            "hello".into(),
            "v2.abc".into(),
            "vX.abc".into(),
            "v1.".into(),
            "v1.!!!!".into(),
            "v1.AAAA".into(),
            good[..good.len() / 2].to_string(),
            format!("v1.{}", "A".repeat(MAX_FRAGMENT_CHARS)),
            format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(
                    b"{\"v\":1,\"s\":{}}",
                    9
                ))
            ),
            format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(b"[1,2,3]", 9))
            ),
            // A bomb: a megabyte of spaces compresses to a few hundred bytes.
            format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(
                    &vec![b' '; 1 << 20],
                    9
                ))
            ),
            encode(&bad_state),
            encode(&bad_damping),
            encode(&bad_model),
        ];
        for c in cases {
            let e = decode(&c).expect_err(&c);
            assert!(!e.is_empty());
        }
    }

    #[test]
    fn random_bytes_never_panic() {
        // A cheap deterministic fuzz over mutated good links.
        let good = encode(&full()).into_bytes();
        let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_.=#%";
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..3000 {
            let mut s = good.clone();
            for _ in 0..(x % 4 + 1) {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let i = (x as usize) % s.len();
                s[i] = alphabet[(x >> 32) as usize % alphabet.len()];
            }
            let _ = decode(&String::from_utf8_lossy(&s));
        }
    }
}
