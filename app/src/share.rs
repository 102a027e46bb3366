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
use serde_json::Value;

use crate::plots::{FreqUnit, LengthUnit};
use crate::state::{DAMPING_MAX, DAMPING_MIN};
use sim_core::control::CostKind;
use sim_core::identify::models::ModelKind;
use sim_core::jig::DecouplerChoice;

/// Current link format version.
pub const VERSION: u32 = 1;
/// Longest fragment accepted, characters (links are far shorter; see the tests).
pub const MAX_FRAGMENT_CHARS: usize = 8192;
/// Largest inflated JSON accepted, bytes.
const MAX_JSON_BYTES: usize = 64 * 1024;
/// Largest controller coefficient accepted (as the tuner's bound).
pub const MAX_COEFF: f64 = 1e6;

/// An identified model as a table of named parameters (what the identification panel shows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SharedModel {
    /// The model kind, written as its label ("second-order", as links always have).
    pub model: ModelKind,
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
    /// Frequency unit of the plots, written "hz" or "rad".
    #[serde(with = "freq_unit_name")]
    pub freq_unit: FreqUnit,
    /// Length unit of the deflection plots, written "mm" or "m" (links made before it open
    /// in mm).
    #[serde(default = "default_length_unit", with = "length_unit_name")]
    pub length_unit: LengthUnit,
    /// Cost of the control panel (written ise, iae, itse, itae, hinf or bandwidth).
    pub cost: CostKind,
    /// Decoupler of the control panel (written printed, simple or none).
    pub decoupler: DecouplerChoice,
    /// Lead-lag coefficients α₁…α₄ (eq 4.4).
    pub coeffs: [f64; 4],
    /// The identified model, if any.
    pub model: Option<SharedModel>,
    /// The jig's model of the model panel (links made before it existed open the thesis's).
    #[serde(default)]
    pub loop_model: sim_core::jig::JigModel,
}

impl Default for SharedState {
    fn default() -> Self {
        Self {
            damping_coeff_per_s: crate::state::PlantParams::default().damping_coeff_per_s,
            freq_unit: FreqUnit::Hz,
            length_unit: default_length_unit(),
            cost: CostKind::Iae,
            decoupler: DecouplerChoice::Printed,
            coeffs: crate::lab::START,
            model: None,
            loop_model: sim_core::jig::JigModel::default(),
        }
    }
}

fn default_length_unit() -> LengthUnit {
    LengthUnit::Mm
}

/// `FreqUnit` as links write it.
mod freq_unit_name {
    use crate::plots::FreqUnit;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(u: &FreqUnit, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(match u {
            FreqUnit::Hz => "hz",
            FreqUnit::RadPerS => "rad",
        })
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<FreqUnit, D::Error> {
        match String::deserialize(d)?.as_str() {
            "hz" => Ok(FreqUnit::Hz),
            "rad" => Ok(FreqUnit::RadPerS),
            other => Err(serde::de::Error::custom(format!(
                "unknown frequency unit “{}” (hz or rad)",
                other.chars().take(20).collect::<String>()
            ))),
        }
    }
}

/// `LengthUnit` as links write it.
mod length_unit_name {
    use crate::plots::LengthUnit;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(u: &LengthUnit, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(u.symbol())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<LengthUnit, D::Error> {
        match String::deserialize(d)?.as_str() {
            "mm" => Ok(LengthUnit::Mm),
            "m" => Ok(LengthUnit::M),
            other => Err(serde::de::Error::custom(format!(
                "unknown length unit “{}” (mm or m)",
                other.chars().take(20).collect::<String>()
            ))),
        }
    }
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
        if let Some(k) = self
            .coeffs
            .iter()
            .position(|c| !(c.is_finite() && c.abs() <= MAX_COEFF))
        {
            return Err(format!(
                "controller coefficient α{} = {} is outside −{MAX_COEFF:e}…{MAX_COEFF:e}",
                k + 1,
                self.coeffs[k]
            ));
        }
        self.loop_model
            .validate()
            .map_err(|e| format!("the jig's model: {e}"))?;
        if let Some(m) = &self.model {
            if m.experiment.len() > 256 || m.params.len() > 32 {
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

/// What an address's fragment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fragment<'a> {
    /// No fragment (or a bare `#`).
    Empty,
    /// A place on the page (`#ctl-title`, a step): not FOA Lab state, never an error.
    Anchor(&'a str),
    /// FOA Lab state: `v<digits>.…` (it may still be damaged).
    State(&'a str),
}

/// Tells a state link (`#v1.…`) from an anchor (`#section`) or nothing.
pub fn classify(hash: &str) -> Fragment<'_> {
    let f = hash.strip_prefix('#').unwrap_or(hash);
    if f.is_empty() {
        return Fragment::Empty;
    }
    let tagged = f
        .strip_prefix('v')
        .and_then(|rest| rest.split_once('.'))
        .is_some_and(|(digits, _)| {
            !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
        });
    if tagged {
        Fragment::State(f)
    } else {
        Fragment::Anchor(f)
    }
}

/// A decoded state, with a sentence for every field that had to be dropped or ignored (the
/// rest of the state is kept).
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// The state, every field valid.
    pub state: SharedState,
    /// One note per field that was dropped (kept at its default) or not known.
    pub dropped: Vec<String>,
}

/// The state in a fragment (with or without the leading `#`), or what is wrong with it.
///
/// A fragment that cannot be read at all (too long, not base64url, not deflate, not a JSON
/// object of the right version) is an error. One whose envelope is readable is decoded field
/// by field: a bad or unknown field is dropped with a note and everything else is kept.
pub fn decode(fragment: &str) -> Result<Decoded, String> {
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
    let version = version
        .strip_prefix('v')
        .and_then(|v| v.parse::<u32>().ok())
        .ok_or("the link's version tag is not readable")?;
    // One decoder per format version; a new version adds an arm and keeps the old ones.
    let decode_body: fn(&serde_json::Map<String, Value>) -> Decoded = match version {
        1 => decode_v1,
        v => {
            return Err(format!(
            "the link was made by a newer or unknown version (v{v}); this page reads v1…v{VERSION}"
        ))
        }
    };
    let packed = URL_SAFE_NO_PAD
        .decode(body.trim_end_matches('='))
        .map_err(|_| "the link is damaged (not base64url)".to_string())?;
    let json = miniz_oxide::inflate::decompress_to_vec_with_limit(&packed, MAX_JSON_BYTES)
        .map_err(|_| "the link is damaged (it does not decompress)".to_string())?;
    let env: Value = serde_json::from_slice(&json)
        .map_err(|e| format!("the link's contents are not FOA Lab state ({e})"))?;
    let Value::Object(env) = env else {
        return Err("the link's contents are not FOA Lab state (not an object)".into());
    };
    if env.get("v").and_then(Value::as_u64) != Some(u64::from(version)) {
        return Err("the link's inner version does not match its tag".into());
    }
    let Some(Value::Object(s)) = env.get("s") else {
        return Err("the link's contents are not FOA Lab state (no state object)".into());
    };
    let mut d = decode_body(s);
    // Links made before models carried their provenance: name the preset a model equals.
    d.state.loop_model = d.state.loop_model.with_inferred_provenance();
    Ok(d)
}

/// Format 1 (every build so far: fields added later have defaults, so links and saved work from
/// before `loop_model` or `length_unit` existed read as the thesis's model and mm).
fn decode_v1(s: &serde_json::Map<String, Value>) -> Decoded {
    let mut dropped = Vec::new();
    let mut fields = s.clone();
    // The jig's model is decoded field by field too, so one bad number keeps the others.
    if let Some(m @ Value::Object(_)) = fields.get("loop_model") {
        let model = merge_fields(
            m,
            sim_core::jig::JigModel::default(),
            &|m: &sim_core::jig::JigModel| m.validate().map_err(|e| e.to_string()),
            "loop_model.",
            &mut dropped,
        );
        match serde_json::to_value(model) {
            Ok(v) => {
                fields.insert("loop_model".into(), v);
            }
            Err(_) => {
                fields.remove("loop_model");
            }
        }
    }
    let state = merge_fields(
        &Value::Object(fields),
        SharedState::default(),
        &SharedState::validate,
        "",
        &mut dropped,
    );
    Decoded { state, dropped }
}

/// `base` with every field of `input` that reads and validates laid over it. The whole object
/// is tried first (the common case: nothing to drop); otherwise one field at a time, in two
/// passes so a field that only fits beside a later one (a bias below a raised driver limit)
/// is not dropped for the order.
fn merge_fields<T>(
    input: &Value,
    base: T,
    check: &dyn Fn(&T) -> Result<(), String>,
    path: &str,
    notes: &mut Vec<String>,
) -> T
where
    T: Serialize + serde::de::DeserializeOwned + Clone,
{
    if let Ok(whole) = serde_json::from_value::<T>(input.clone()) {
        if check(&whole).is_ok() {
            return whole;
        }
    }
    let Value::Object(input) = input else {
        notes.push(format!("{path}: not an object; kept the defaults"));
        return base;
    };
    let Ok(Value::Object(mut merged)) = serde_json::to_value(&base) else {
        return base;
    };
    let mut current = base;
    let mut failed: Vec<(String, String)> = Vec::new();
    let mut try_field = |key: &str, value: &Value, merged: &mut serde_json::Map<String, Value>| {
        let old = merged.insert(key.to_string(), value.clone());
        let next = serde_json::from_value::<T>(Value::Object(merged.clone()))
            .map_err(|e| e.to_string())
            .and_then(|t| check(&t).map(|()| t));
        match next {
            Ok(t) => {
                current = t;
                Ok(())
            }
            Err(e) => {
                match old {
                    Some(o) => merged.insert(key.to_string(), o),
                    None => merged.remove(key),
                };
                Err(e)
            }
        }
    };
    for (key, value) in input {
        if !merged.contains_key(key) {
            notes.push(format!(
                "{path}{}: not a field this version knows; ignored",
                short(key)
            ));
            continue;
        }
        if let Err(e) = try_field(key, value, &mut merged) {
            failed.push((key.clone(), e));
        }
    }
    for (key, first_error) in failed {
        if let Some(value) = input.get(&key) {
            if try_field(&key, value, &mut merged).is_ok() {
                continue;
            }
        }
        notes.push(format!(
            "{path}{}: {}; dropped, kept the default",
            short(&key),
            short(&first_error)
        ));
    }
    current
}

/// At most 80 characters of a hostile text, for a message.
fn short(s: &str) -> String {
    if s.chars().count() <= 80 {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(80).collect::<String>())
    }
}

/// One change a user can make, through any control of the page. Every change goes through
/// [`SharedState::apply`], which checks it against the same limits the link decoder applies,
/// so nothing the decoder would refuse can enter the state (or be saved).
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// The plant panel's damping coefficient, s⁻¹.
    Damping(f64),
    /// The frequency unit.
    FreqUnit(FreqUnit),
    /// The length unit.
    LengthUnit(LengthUnit),
    /// The control panel's cost.
    Cost(CostKind),
    /// The control panel's decoupler.
    Decoupler(DecouplerChoice),
    /// One lead-lag coefficient (index 0…3) typed or slid.
    Coeff(usize, f64),
    /// All four coefficients (an optimiser's result).
    Coeffs([f64; 4]),
    /// The identified model (a fit), or none.
    IdentifiedModel(Option<SharedModel>),
    /// The jig's model (a field edit, a loaded model file).
    LoopModel(Box<sim_core::jig::JigModel>),
    /// A preset: the jig's model and the decoupler that goes with it.
    Preset(Box<sim_core::jig::JigModel>, DecouplerChoice),
    /// A model file: its model, and the decoupler, controller and cost it carries.
    ModelFile(Box<sim_core::jig::ModelFile>),
    /// A whole state (restoring earlier work, taking another tab's).
    Whole(Box<SharedState>),
}

impl SharedState {
    /// Applies one edit if the resulting state is valid; otherwise leaves `self` as it was
    /// and says why.
    pub fn apply(&mut self, edit: Edit) -> Result<(), String> {
        let mut next = self.clone();
        match edit {
            Edit::Damping(v) => next.damping_coeff_per_s = v,
            Edit::FreqUnit(u) => next.freq_unit = u,
            Edit::LengthUnit(u) => next.length_unit = u,
            Edit::Cost(c) => next.cost = c,
            Edit::Decoupler(d) => next.decoupler = d,
            Edit::Coeff(k, v) => match next.coeffs.get_mut(k) {
                Some(slot) => *slot = v,
                None => return Err(format!("there is no coefficient α{}", k + 1)),
            },
            Edit::Coeffs(c) => next.coeffs = c,
            Edit::IdentifiedModel(m) => next.model = m,
            Edit::LoopModel(m) => next.loop_model = *m,
            Edit::Preset(m, d) => {
                next.loop_model = *m;
                next.decoupler = d;
            }
            Edit::ModelFile(f) => {
                next.loop_model = f.model;
                if let Some(d) = f.decoupler {
                    next.decoupler = d;
                }
                if let Some(c) = f.controller {
                    next.coeffs = c;
                }
                if let Some(c) = f.cost {
                    next.cost = c;
                }
            }
            Edit::Whole(s) => next = *s,
        }
        next.validate()?;
        *self = next;
        Ok(())
    }
}

/// Share links and saved texts as earlier builds wrote them (the build's commit, then the
/// text; the two oldest made from those builds' struct definitions, which serde writes in
/// declaration order, with the same envelope and packing), committed once and never
/// regenerated: every later build must open each to the same
/// state (`tests::golden_texts_of_every_build_open`, and the browser test `safety_flow`).
/// `tests::print_golden_texts` shows how they were made.
pub const GOLDEN_TEXTS: &[(&str, &str)] = &[
    (
        "b5ec70c (before the model panel and the m/mm toggle)",
        "v1.LZBLjoMwEETv0uvGaf8xu5wDIYTAjNCEz2CSiRRxqRwhJ5sGza67yq569gseUEiEBMULumZchumrbufY9_US15plJUwghdCv8ae-T8MGBaxNBwjtnI5l2JrIWxfb-b7c4spSGkaeziOcxCGlsiIY0tIFrYP3KMk44ZR2SlmpQnAWTS48aauM1lJ67VAKIkuOAl9z2scsrxDGuYu3A_Z_gMS9U5fNa8fVCPHJ3MMYpwPtmaUtLhkJdRVterC9NGszHkAlfANqGbyQShvrfB44_JI-78sVKiyhBaTz6aePIC_p1H8VoPRSKCJi6zQ-b6iYrR-249faszwEkXtnzb7vfw",
    ),
    (
        "cec6eef (the model panel, before the m/mm toggle)",
        "v1.lVNbctsgFN0L31jhIQnwX9aRyWiohGwmEqiAUns83lSWkJX1gh27M3U7rb7QfZx7OOdyQu9oSzGKaHtCg54X63Zd7804dosJHYRZVSvCMBqD-d6tzia0RUEPCKPex_xjkzbwN5jer8tkAoSineFUSgAJQF5YU6macNoqzpUQmJK6rVrGW8YaypRqG1zLShDesJpzSgVvMa0IaUhLFLS1XJiNfMVo9oOZMtnrAUWY64aNDwOMxsgcgLedjcvUDpuYzLIhFXuu-vgO6UUHPWdCL-gNYU6VqCjjddMKqQD8KX5-PD2jV_yCeoRJuXrJY0SfYon_YAhTQStGCIFUSXx-oFfgNtqUVevLcKUqKdqmPmM0eb90N-LLpAu5ZX-MttdTlmmvnTNT5nVCO20d2hZqBN88ubpBrm7EZMfRmRgvCQYmZk5n_NWfWVflWvn0CKdpHuJwCY7fcf7IgzPxqB0sreQ_tP99PIj5zeg5y3X0q9vFLN86rVCnYQa5fwXc6tkkAJgzMgQlaG7cLu0vkZvDVymMizYdu7ddN3O0FaIpKMmCSRqovO0uMPUlZp0JyepSzkrmfL9P0Mn6EqRScMZpTaSUhGYKvbdXS4OJNibtetP5PVBSedNhdawb1v4S3xcQplrJmizf7y0tax-2SCL_r4Pf9Xjc19RcPJxEuWiyN6OHJS-WwdtLwU9dv4YAa9-5EtWlvhZfg8BNq-OtqKTB_SHY9-yaPvyagmd_Pp9_Ag",
    ),
    (
        "f08bb4d (before this change: every field)",
        "v1.lVNbktsgELwL31jLQxLgvz3H1paKSMimVgIF0GZdLl9qj7Any4BfqYqTSvyFe5iepnt0RO9oSzGKaHtEg54X63Zd7804dosJHcCsqhVhGI3BfO9WZxPaoqAHhNFk3C7tr9gMSO9jPtqkDfwbTO_XZTIBoGhnOJUrwA20L6ypVE04bRXnSghMSd1WLeMtYw1lSrUNrmUlCG9YzTmlgreYVoQ0pCUK2louzEa-YjT7wUxZ_uWAIsx1w8aHAUZjZD7gJXY2Lkv72MRklg2p2HPVx3coLzroOQt6QW8Ic6pERRmvm1ZIBeRP8evz6Rm94hfUI0yKGaWOEX2KBf_BEKaCVowQAqVS-PpEr6BttCn72JfhSlVStE19Auu8X7qb8GXSRdyyP0Tb6ynbtNfOmSnrOqKdtg5tizSCbyld8iGXfGKy4-hMjOcCg1izphO-9mfVVXlWPj3iaZqHPFzCDtx5_qiDM_GoHSKt5D-0_308mPnN6DnbdfCr28Vs3zqtcE_DDHL_FXKrZ5OAYM7MAMrbuhbklvDFCuOiTYfubdfNHG2FaApLshCSBilvuzNNfcasMyFZXa6zUjnd3xN0sr6AVArOOK2JlJLQLKH39hJpMNHGpF1vOr8HSSpvOqyOdcPan_F9IWGqlazJ9v3e0rL2YYsk8v86-N2Px31NzcXDSZSLJmczeljyEhl8eyn4qevXEGDtO1dQXe7X4joI0rQ63i6VMqQ_BPueU9Mfv5bgsz-dTj8B",
    ),
    (
        "f08bb4d (the defaults)",
        "v1.rVFbjpwwELyLvxHyg4eHq0SR5YABa02b2GaVzWjunrbZzOYxUiLt8tGC6q5quupKnsnAKhLJcCWT3nYLixq9mWe1m6AQpnVzobwiczBf1QE2kYGs30lFnIElrT-hbUNo9DG_W23wYzKjP3ZnAiJ7sJDMVEZQG2U_cVrTitFcm7Ng_VyRzU_GkQEO53CH97t6Ra5kdxrS72qrBjAu613Joi2QQbBLj3L3Y_44IyY7z2BiPBscr-9ZzW_Vv_lt-5AvJK-b_-AL3j-ic9HV8t3r0bgvRm_ZpRd_wBKza4c7cE7jDvr2FHGrN5NQYMvKCMp7nAVhPMcH0aYX9bSoTZCh79tCTRYD0bj_aTm5zYlZMCFZXcZ56dzejgg6WV9AJnvBBWuolJKyvHf09jW_YKKNScNolF_xPy51T4WoiIXpGE98LSL80kneZs_-pnS8e0iRVH4Yo21E_5DBRN_mKGYfEM0JjR5S8E6NRwgGkoKC6jLfdBia1fHeLHC2PtjnHI7-9muLoaW32w8",
    ),
    (
        "the typed model (models carry their sensor and provenance; edited fields named)",
        "v1.lVRtctsgEL0Lv7HChyQk_8s5Mh4NkZDMWAIVkGs340vlCDlZF6zYmdbttPoFb9m3j32L3tARbSlGHm3fUCenWZuhaa3q-2ZWrgGYZXlNGEa9U9-axeiAtsjJDmE0KjOE_Sc2AdJaH5c6SAW7TrV2mUflAPJ6glU6AtxA-8KKrM4Jp2XNeS0EpiQvs5LxkrGCsrouC5xXmSC8YDnnlApeYpoRUpCS1JBWcqE21Q6jyXZqjPLXBfJQ13Qb6zoojZE6wU30pEyUdtr4oOYNydhz1vojhGfp5BQFvaADwpzWIqOM50UpqhrIn_zH-9Mz2uEX1CJMUjNSHCP65BP-nSFMBc0YIQRCKfDxjnagrdch9rFNxes6q0RZ5BdonbVzcxM-jzKJm_dnr1s5xjbtpTFqjLre0CC1QdskjeCbS6s_ZPXHB933Rnl_DTCwNWq64M_8qDpL14qrRzxF8ZCHVzADd54_6uBMPEoHS7PqH9L_Xh6a-arkFNt1tosZfGzfMi5wTkINcv8SuZaTCkAwRWYAq9u4JuTm8NoKZbwO5-YwNBNHWyGKxBI0mCRBymG40uRXTBvlgpbpOEuRy_0-TgZtE0grwRmnOamqitAoobV6tdQpr32QplWN3YOkOk46jI423dJe8X0iYXVZsSK27_eUkpUPUypS_V8Gv_fjcV6Rc_GwEuWiiN70FoY8WQZvLzg7Nu3iHIx9YxIq0_lcfBYCN7X0t0MpDO53Th-ja_L0NUSjGR48si7672X8l8RGg44fEL56_qqDjxuMJFQMi1PNL2MA9hmrvWp86FYojkXXBNtc6VcU7JydPSoT7xpLWqeHOLzwVqE5KnxdwSN3Pmxmp02rQZhHF8hXnQ6qA6_XuUNX9_kmvu7hfNqk14DRoUe7C3w_AQ",
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    fn full() -> SharedState {
        SharedState {
            damping_coeff_per_s: 2.4902,
            freq_unit: FreqUnit::RadPerS,
            length_unit: LengthUnit::M,
            cost: CostKind::Itae,
            decoupler: DecouplerChoice::Simple,
            coeffs: [
                25.940316933977,
                1046.6236225129965,
                48.7035243311736,
                1.0050609316637e-8,
            ],
            model: Some(SharedModel {
                model: ModelKind::SecondOrder,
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
                let (mut m, _) =
                    sim_core::jig::JigModel::preset(sim_core::jig::PresetId::FirstPrinciples);
                m.beam.length_m = 0.1234567891234;
                m.coils[2].inductance_h = 0.031234567891;
                m.channels[1].gain = 1234.567891234;
                m.force_per_control_current_n_per_a = 0.04712345678;
                use sim_core::jig::model::FieldKey;
                for k in [
                    FieldKey::Length,
                    FieldKey::Inductance(2),
                    FieldKey::Gain(1),
                    FieldKey::ForceConstant,
                ] {
                    m.provenance.mark_edited(k);
                }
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
            let d = decode(&f).unwrap();
            assert_eq!((d.state, d.dropped), (s.clone(), vec![]));
            assert_eq!(decode(&format!("#{f}")).unwrap().state, s);
        }
    }

    #[test]
    fn unreadable_links_give_messages() {
        let good = encode(&full());
        let cases: Vec<String> = vec![
            String::new(),
            "#".into(),
            "hello".into(),
            "v2.abc".into(),
            "vX.abc".into(),
            "v1.".into(),
            "v1.!!!!".into(),
            "v1.AAAA".into(),
            "v1.garbage".into(),
            good[..good.len() / 2].to_string(),
            format!("v1.{}", "A".repeat(MAX_FRAGMENT_CHARS)),
            format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(b"[1,2,3]", 9))
            ),
            format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(
                    b"{\"v\":2,\"s\":{}}",
                    9
                ))
            ),
            // A bomb: a megabyte of spaces compresses to a few hundred bytes.
            format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(
                    &vec![b' '; 1 << 20],
                    9
                ))
            ),
        ];
        for c in cases {
            let e = decode(&c).expect_err(&c);
            assert!(!e.is_empty());
        }
    }

    #[test]
    fn one_bad_field_is_dropped_and_the_rest_kept() {
        let mut bad_coeff = full();
        bad_coeff.coeffs[2] = f64::MAX;
        let mut bad_damping = full();
        bad_damping.damping_coeff_per_s = -1.0;
        let mut bad_model = full();
        bad_model.loop_model.beam.diameter_m = 1.0;
        for (bad, field) in [
            (bad_coeff, "coeffs"),
            (bad_damping, "damping_coeff_per_s"),
            (bad_model, "loop_model.beam"),
        ] {
            let d = decode(&encode(&bad)).unwrap();
            assert_eq!(d.dropped.len(), 1, "{:?}", d.dropped);
            assert!(d.dropped[0].starts_with(field), "{:?}", d.dropped);
            // Everything else is the link's.
            let mut expect = bad.clone();
            let def = SharedState::default();
            match field {
                "coeffs" => expect.coeffs = def.coeffs,
                "damping_coeff_per_s" => expect.damping_coeff_per_s = def.damping_coeff_per_s,
                _ => expect.loop_model.beam = def.loop_model.beam,
            }
            assert_eq!(d.state, expect);
        }
        // An unknown field (a newer build's) is ignored with a note.
        let json = serde_json::json!({"v": 1, "s": {"cost": "ise", "tuner_seed": 7}});
        let f = format!(
            "v1.{}",
            URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(
                json.to_string().as_bytes(),
                9
            ))
        );
        let d = decode(&f).unwrap();
        assert_eq!(d.state.cost, CostKind::Ise);
        assert_eq!(d.dropped.len(), 1);
        assert!(d.dropped[0].contains("tuner_seed"), "{:?}", d.dropped);
        // One bad number inside the jig's model: that number is dropped, its neighbours
        // (a bias that only fits beside the raised driver limit) are kept.
        let mut m = sim_core::jig::JigModel::thesis();
        m.driver_max_current_a = 0.5;
        m.bias_current_a = 0.45;
        let s = SharedState {
            loop_model: m.clone(),
            ..SharedState::default()
        };
        let mut v = serde_json::to_value(&s).unwrap();
        v["coeffs"] = serde_json::json!([1, 2, "x", 4]);
        v["loop_model"]["force_per_control_current_n_per_a"] = serde_json::json!(-3.0);
        let f = format!(
            "v1.{}",
            URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(
                serde_json::json!({"v": 1, "s": v}).to_string().as_bytes(),
                9
            ))
        );
        let d = decode(&f).unwrap();
        assert_eq!(d.state.loop_model, m);
        assert_eq!(d.dropped.len(), 2, "{:?}", d.dropped);
        assert!(
            d.dropped[0].starts_with("loop_model.force_per_control_current_n_per_a"),
            "{:?}",
            d.dropped
        );
        assert!(d.dropped[1].starts_with("coeffs"), "{:?}", d.dropped);
    }

    #[test]
    fn anchors_are_not_links() {
        assert_eq!(classify(""), Fragment::Empty);
        assert_eq!(classify("#"), Fragment::Empty);
        assert_eq!(classify("#ctl-title"), Fragment::Anchor("ctl-title"));
        assert_eq!(classify("#v1"), Fragment::Anchor("v1"));
        assert_eq!(classify("#version.2"), Fragment::Anchor("version.2"));
        assert_eq!(classify("#v1.garbage"), Fragment::State("v1.garbage"));
        assert_eq!(classify("v12.x"), Fragment::State("v12.x"));
    }

    #[test]
    fn edits_outside_the_limits_are_refused_and_change_nothing() {
        let mut s = full();
        let before = s.clone();
        for e in [
            Edit::Coeff(0, 2e6),
            Edit::Coeff(1, f64::NAN),
            Edit::Coeff(4, 1.0),
            Edit::Damping(0.0),
            Edit::Coeffs([1.0, 2.0, f64::INFINITY, 3.0]),
        ] {
            let err = s.apply(e.clone()).expect_err(&format!("{e:?}"));
            assert!(!err.is_empty());
            assert_eq!(s, before);
        }
        let err = s.apply(Edit::Coeff(0, 2e6)).unwrap_err();
        assert!(err.contains("α1") && err.contains("1e6"), "{err}");
        s.apply(Edit::Coeff(0, 99.5)).unwrap();
        assert_eq!(s.coeffs[0], 99.5);
    }

    /// The state the golden texts of every build carry (what each build could express).
    fn golden_state(build: &str) -> SharedState {
        let mut s = full();
        if build != "typed-model" {
            // Before models carried their provenance.
            s.loop_model.provenance = Default::default();
        }
        match build {
            // Before the m/mm toggle: length in mm.
            "cec6eef" => s.length_unit = LengthUnit::Mm,
            // Before the model panel too: the thesis's model.
            "b5ec70c" => {
                s.length_unit = LengthUnit::Mm;
                s.loop_model = sim_core::jig::JigModel::default();
            }
            _ => {}
        }
        s
    }

    #[test]
    fn golden_texts_of_every_build_open() {
        let builds = [
            "b5ec70c",
            "cec6eef",
            "f08bb4d",
            "f08bb4d-default",
            "typed-model",
        ];
        assert_eq!(GOLDEN_TEXTS.len(), builds.len());
        for ((label, text), build) in GOLDEN_TEXTS.iter().zip(builds) {
            let d = decode(text).unwrap_or_else(|e| panic!("{label}: {e}"));
            assert!(d.dropped.is_empty(), "{label}: {:?}", d.dropped);
            let want = if build == "f08bb4d-default" {
                SharedState::default()
            } else {
                golden_state(build)
            };
            assert_eq!(d.state, want, "{label}");
        }
        // Today's encoder still writes today's text.
        assert_eq!(encode(&full()), GOLDEN_TEXTS[4].1);
    }

    /// How the golden texts were made: each build's `SharedState` had the fields below (in
    /// this order; serde writes them in declaration order) and the same envelope, deflate
    /// level and base64url as today. Run with `--ignored --nocapture` to print them; the
    /// committed texts must never change.
    #[test]
    #[ignore]
    fn print_golden_texts() {
        #[derive(Serialize)]
        struct V0 {
            damping_coeff_per_s: f64,
            freq_unit: Value,
            cost: Value,
            decoupler: Value,
            coeffs: [f64; 4],
            model: Option<SharedModel>,
        }
        #[derive(Serialize)]
        struct V1 {
            damping_coeff_per_s: f64,
            freq_unit: Value,
            cost: Value,
            decoupler: Value,
            coeffs: [f64; 4],
            model: Option<SharedModel>,
            loop_model: Value,
        }
        #[derive(Serialize)]
        struct Env<T> {
            v: u32,
            s: T,
        }
        fn text<T: Serialize>(s: T) -> String {
            let json = serde_json::to_vec(&Env { v: 1, s }).unwrap();
            format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(&json, 9))
            )
        }
        let f = full();
        // Today's spelling of each field, and the model as those builds wrote it (before it
        // carried its sensor and provenance).
        let now = serde_json::to_value(&f).unwrap();
        let mut old_model = now["loop_model"].clone();
        if let Some(m) = old_model.as_object_mut() {
            m.remove("sensor");
            m.remove("provenance");
        }
        println!(
            "b5ec70c {}",
            text(V0 {
                damping_coeff_per_s: f.damping_coeff_per_s,
                freq_unit: now["freq_unit"].clone(),
                cost: now["cost"].clone(),
                decoupler: now["decoupler"].clone(),
                coeffs: f.coeffs,
                model: f.model.clone(),
            })
        );
        println!(
            "cec6eef {}",
            text(V1 {
                damping_coeff_per_s: f.damping_coeff_per_s,
                freq_unit: now["freq_unit"].clone(),
                cost: now["cost"].clone(),
                decoupler: now["decoupler"].clone(),
                coeffs: f.coeffs,
                model: f.model.clone(),
                loop_model: old_model.clone(),
            })
        );
        println!("typed-model {}", encode(&f));
        println!("f08bb4d-default {}", encode(&SharedState::default()));
    }

    #[test]
    fn random_bytes_never_panic() {
        // A deterministic fuzz of links and saved texts: good links with damaged characters
        // (mostly unreadable), and good JSON with damaged bytes, packed as a link (what the
        // per-field decoder sees). Every result is an error or a valid state; as saved work,
        // it is never written over. Cases: FOA_LINK_CASES (default 3000 of each).
        let cases: usize = std::env::var("FOA_LINK_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(3000);
        let good = encode(&full()).into_bytes();
        let json = serde_json::to_vec(&Envelope {
            v: VERSION,
            s: full(),
        })
        .unwrap();
        let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_.=#%";
        let json_bytes = b"0123456789.-+eE,:{}[]\"ntrufalsx ";
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let (mut opened, mut partly) = (0usize, 0usize);
        for _ in 0..cases {
            let mut s = good.clone();
            for _ in 0..(next() % 4 + 1) {
                let r = next();
                let i = (r as usize) % s.len();
                s[i] = alphabet[(r >> 32) as usize % alphabet.len()];
            }
            if let Ok(d) = decode(&String::from_utf8_lossy(&s)) {
                assert!(d.state.validate().is_ok());
            }
            let mut j = json.clone();
            for _ in 0..(next() % 3 + 1) {
                let r = next();
                let i = (r as usize) % j.len();
                j[i] = json_bytes[(r >> 32) as usize % json_bytes.len()];
            }
            let text = format!(
                "v1.{}",
                URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(&j, 6))
            );
            if let Ok(d) = decode(&text) {
                assert!(d.state.validate().is_ok());
                opened += 1;
                partly += usize::from(!d.dropped.is_empty());
            }
            let store = crate::storage::MemoryStore::default();
            crate::storage::Store::set(&store, crate::storage::STORAGE_KEY, &text).unwrap();
            let start = crate::storage::start("", &store);
            assert!(start.state.validate().is_ok());
            assert_eq!(
                crate::storage::Store::get(&store, crate::storage::STORAGE_KEY).unwrap(),
                Some(text)
            );
        }
        println!("{cases} damaged JSON texts: {opened} opened ({partly} with a field dropped)");
    }
}

/// Every state a person can reach through the page's controls (each one an [`Edit`]) survives
/// encode → decode unchanged, with nothing dropped.
#[cfg(all(test, not(target_arch = "wasm32")))]
mod edit_properties {
    use super::*;
    use proptest::prelude::*;
    use sim_core::jig::model::{fields, JigModel, PresetId};

    /// A number as a person might type it: often inside a field's range, sometimes anywhere.
    fn number(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => (0.0..=1.0f64).prop_map(move |u| lo + u * (hi - lo)),
            1 => any::<f64>(),
            1 => prop::sample::select(vec![0.0, -0.0, 1e-300, -1e6, 1e6, 2e6, f64::MIN_POSITIVE]),
        ]
    }

    /// What the page's controls can do, as data; the model edits are resolved against the
    /// state they apply to.
    #[derive(Debug, Clone)]
    enum Action {
        Plain(Edit),
        ModelField(usize, f64),
        Preset(usize),
    }

    fn action() -> impl Strategy<Value = Action> {
        let n_fields = fields().len();
        let model = (
            ".{0,20}",
            ".{0,40}",
            prop::collection::vec((".{0,8}", number(-1e4, 1e4), ".{0,6}"), 0..6),
            number(0.0, 100.0),
        )
            .prop_map(|(model, experiment, params, fit_percent)| SharedModel {
                model: ModelKind::parse(&model).unwrap_or(ModelKind::SecondOrder),
                experiment,
                params,
                fit_percent,
            });
        prop_oneof![
            number(0.0, 31.0).prop_map(|v| Action::Plain(Edit::Damping(v))),
            prop::sample::select(vec![FreqUnit::Hz, FreqUnit::RadPerS])
                .prop_map(|u| Action::Plain(Edit::FreqUnit(u))),
            prop::sample::select(vec![LengthUnit::Mm, LengthUnit::M])
                .prop_map(|u| Action::Plain(Edit::LengthUnit(u))),
            prop::sample::select(CostKind::CHOICES.to_vec())
                .prop_map(|c| Action::Plain(Edit::Cost(c))),
            prop::sample::select(DecouplerChoice::ALL.to_vec())
                .prop_map(|d| Action::Plain(Edit::Decoupler(d))),
            (0usize..5, number(-1e5, 1e5)).prop_map(|(k, v)| Action::Plain(Edit::Coeff(k, v))),
            prop::array::uniform4(number(1e-2, 1e5)).prop_map(|c| Action::Plain(Edit::Coeffs(c))),
            prop::option::of(model).prop_map(|m| Action::Plain(Edit::IdentifiedModel(m))),
            (0..n_fields, any::<u64>())
                .prop_map(|(k, bits)| Action::ModelField(k, f64::from_bits(bits))),
            (0..n_fields, 0.0..=1.0f64).prop_map(|(k, u)| Action::ModelField(k, -u)),
            (0..PresetId::ALL.len()).prop_map(Action::Preset),
        ]
    }

    fn resolve(state: &SharedState, a: Action) -> Edit {
        match a {
            Action::Plain(e) => e,
            Action::ModelField(k, v) => {
                let f = &fields()[k];
                // Negative "values" stand for a point inside the field's range.
                let v_si = if (-1.0..=0.0).contains(&v) {
                    f.min_si() + (-v) * (f.max_si() - f.min_si())
                } else {
                    v
                };
                let mut m = state.loop_model.clone();
                m.set(f.key, v_si);
                m.provenance.mark_edited(f.key);
                Edit::LoopModel(Box::new(m))
            }
            Action::Preset(k) => {
                let (m, d) = JigModel::preset(PresetId::ALL[k]);
                Edit::Preset(Box::new(m), d)
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: std::env::var("FOA_EDIT_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256),
            ..ProptestConfig::default()
        })]
        #[test]
        fn every_reachable_state_round_trips(actions in prop::collection::vec(action(), 1..24)) {
            let mut s = SharedState::default();
            for a in actions {
                let edit = resolve(&s, a);
                let before = s.clone();
                if s.apply(edit).is_err() {
                    prop_assert_eq!(&s, &before);
                }
                prop_assert!(s.validate().is_ok());
                let d = decode(&encode(&s)).map_err(TestCaseError::fail)?;
                prop_assert_eq!(&d.dropped, &Vec::<String>::new());
                prop_assert_eq!(&d.state, &s);
            }
        }
    }
}
