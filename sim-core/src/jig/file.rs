//! The model file: one versioned JSON format for a [`JigModel`], written and read alike by the
//! browser (Export / Open model) and the CLI (`foa model`, `foa identify --out`, `--model` on
//! every command that takes a plant). The schema is documented in `docs/model-file.md`.
//!
//! ```json
//! { "format": "foa-lab-model", "version": 1,
//!   "model": { "plant": "printed", "channels": [...], ..., "provenance": {...} },
//!   "decoupler": "simple", "controller": [a1, a2, a3, a4], "cost": "iae" }
//! ```
//!
//! Reading is tolerant of other versions in the way a user needs: a file from a newer version
//! is refused with the version named; a field this build does not know is named in the error;
//! a bad number names its field and range.

use crate::control::CostKind;
use crate::error::{Result, SimError};
use crate::jig::model::{DecouplerChoice, JigModel};
use serde::{Deserialize, Serialize};

/// The `format` tag of every model file.
pub const MODEL_FORMAT: &str = "foa-lab-model";

/// The format version this build writes and reads.
pub const MODEL_FILE_VERSION: u32 = 1;

/// Largest model file read, bytes.
pub const MAX_MODEL_FILE_BYTES: usize = 1 << 20;

/// A model file: the jig, and optionally the loop set-up that goes with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// [`MODEL_FILE_VERSION`].
    pub version: u32,
    /// The jig.
    pub model: JigModel,
    /// The decoupler the loop uses with it, if chosen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decoupler: Option<DecouplerChoice>,
    /// Lead-lag coefficients α₁…α₄ (eq 4.4) of a tuned controller, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<[f64; 4]>,
    /// The cost the controller was tuned for, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<CostKind>,
}

impl ModelFile {
    /// A file holding `model` alone.
    pub fn new(model: JigModel) -> Self {
        Self {
            format: MODEL_FORMAT.into(),
            version: MODEL_FILE_VERSION,
            model,
            decoupler: None,
            controller: None,
            cost: None,
        }
    }

    /// Checks the tag, the version and every number.
    pub fn validate(&self) -> Result<()> {
        if self.format != MODEL_FORMAT {
            return Err(SimError::InvalidArgument(format!(
                "not a model file (format “{}”, expected “{MODEL_FORMAT}”)",
                self.format.chars().take(40).collect::<String>()
            )));
        }
        if self.version != MODEL_FILE_VERSION {
            return Err(SimError::InvalidArgument(format!(
                "model file version {} is not supported (this build reads version \
                 {MODEL_FILE_VERSION})",
                self.version
            )));
        }
        self.model.validate()?;
        if let Some(c) = self.controller {
            if !c.iter().all(|v| v.is_finite()) {
                return Err(SimError::InvalidArgument(
                    "the controller's coefficients must be finite".into(),
                ));
            }
        }
        Ok(())
    }

    /// Pretty JSON text.
    ///
    /// `#[inline]` here and on [`ModelFile::from_json`] is for the browser's size budget: the
    /// JSON code is then generated in the calling crate (the app's, optimised for size)
    /// rather than in sim-core's, which is optimised for speed.
    #[inline]
    pub fn to_json(&self) -> Result<String> {
        // Through `Value`, whose serialiser the page already has for links: the pretty
        // printer then only needs to know `Value`.
        let e = |e: serde_json::Error| {
            SimError::InvalidArgument(format!("cannot write the model: {e}"))
        };
        serde_json::to_string_pretty(&serde_json::to_value(self).map_err(e)?).map_err(e)
    }

    /// Reads and validates a model file, with a message that names what is wrong.
    #[inline]
    pub fn from_json(text: &str) -> Result<Self> {
        if text.len() > MAX_MODEL_FILE_BYTES {
            return Err(SimError::InvalidArgument(
                "a model file is at most 1 MiB".into(),
            ));
        }
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| SimError::InvalidArgument(format!("not a model file: {e}")))?;
        Self::from_value(value)
    }

    /// As [`ModelFile::from_json`], for JSON already parsed (the page reads links and files
    /// through `serde_json::Value`, so one deserialiser serves both).
    #[inline]
    pub fn from_value(value: serde_json::Value) -> Result<Self> {
        // The tag and version first, so a file of another kind or version says so rather
        // than failing on whichever field differs.
        let format = value.get("format").and_then(|v| v.as_str());
        let version = value.get("version").and_then(|v| v.as_u64());
        match (format, version) {
            (Some(MODEL_FORMAT), Some(v)) if v == u64::from(MODEL_FILE_VERSION) => {}
            (Some(MODEL_FORMAT), Some(v)) => {
                return Err(SimError::InvalidArgument(format!(
                    "model file version {v} is not supported (this build reads version \
                     {MODEL_FILE_VERSION})"
                )))
            }
            _ => {
                return Err(SimError::InvalidArgument(format!(
                    "not a model file: it needs \"format\": \"{MODEL_FORMAT}\" and \"version\": \
                     {MODEL_FILE_VERSION}"
                )))
            }
        }
        let file: ModelFile = serde_json::from_value(value)
            .map_err(|e| SimError::InvalidArgument(format!("model file: {e}")))?;
        file.validate()?;
        Ok(Self {
            model: file.model.clone().with_inferred_provenance(),
            ..file
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jig::model::{PlantKind, PresetId};

    #[test]
    fn every_preset_round_trips_through_a_file() {
        for id in PresetId::ALL {
            let (m, d) = JigModel::preset(id);
            let f = ModelFile {
                decoupler: Some(d),
                controller: Some([1.0, 2.0, 3.0, 4.0]),
                cost: Some(CostKind::Iae),
                ..ModelFile::new(m)
            };
            let back = ModelFile::from_json(&f.to_json().unwrap()).unwrap();
            assert_eq!(back, f);
            assert_eq!(back.model.matching_preset(), Some(id));
        }
    }

    #[test]
    fn hostile_files_give_messages_that_name_the_problem() {
        let good = ModelFile::new(JigModel::thesis()).to_json().unwrap();
        let err = |t: &str| ModelFile::from_json(t).unwrap_err().to_string();
        assert!(err("").contains("not a model file"));
        assert!(err("{}").contains("format"));
        assert!(err("[1,2]").contains("not a model file"));
        let future = good.replacen("\"version\": 1", "\"version\": 7", 1);
        assert!(err(&future).contains("version 7"), "{}", err(&future));
        let long = good.replacen("\"length_m\": 0.12", "\"length_m\": 12.0", 1);
        assert!(err(&long).contains("Length"), "{}", err(&long));
        let unknown = good.replacen("\"bias_current_a\"", "\"bias_amps\"", 1);
        assert!(err(&unknown).contains("bias_amps"), "{}", err(&unknown));
        let nan_like = good.replacen("\"bias_current_a\": 0.2", "\"bias_current_a\": 1e999", 1);
        assert!(ModelFile::from_json(&nan_like).is_err());
        assert!(err(&"x".repeat(2 << 20)).contains("1 MiB"));
        let mut bad = ModelFile::new(JigModel::thesis());
        bad.controller = Some([f64::NAN, 0.0, 0.0, 0.0]);
        assert!(bad.validate().is_err());
    }

    #[test]
    fn a_model_without_provenance_is_named_after_its_preset() {
        // Files and links written before models carried their provenance.
        let mut m = JigModel::preset(PresetId::FirstPrinciples).0;
        m.provenance = Default::default();
        let text = ModelFile::new(m).to_json().unwrap();
        let back = ModelFile::from_json(&text).unwrap();
        assert_eq!(back.model.plant, PlantKind::Physical);
        assert_eq!(
            back.model.provenance,
            crate::jig::model::Provenance::preset(PresetId::FirstPrinciples)
        );
    }
}
