//! Presets: complete, serialisable descriptions of the jig, versioned so that saved files and
//! share links stay readable. Two are built in:
//! - "Thesis, as printed": eqs 5.5–5.8, the decoupler of eq 5.13, Table 5.6, Tables 3.1, 5.1
//!   and 5.5, eq 5.12. Numbers as printed, whether or not they agree with each other (the
//!   reproduction report says where they do not).
//! - "First principles": the Table 5.1 string with its 4 g tip mass, to be modelled by the
//!   beam models rather than by the identified transfer functions.

use crate::control::{thesis_table_5_6, PrintedController};
use crate::error::{Result, SimError};
use crate::physics::beam::BeamProperties;
use crate::physics::electromagnet::{Coil, Driver, EmpiricalForceLaw, MagneticCircuit};
use crate::physics::sensor::PositionSensor;
use crate::tf::TransferFunction;
use serde::{Deserialize, Serialize};

/// The thesis's identified plants as printed, eqs 5.5–5.8, in the order
/// (G_XX, G_YX, G_XY, G_YY), i.e. (eq 5.5, eq 5.7, eq 5.6, eq 5.8). The thesis's decoupler
/// (eq 2.10, D₁₂ = −G_XY(0)/G_XX(0), placed before the plant) only decouples G·D when G_XY is
/// the entry from input Y to output X, so the physical loop ([`crate::closed_loop`]) uses
/// G = [[G_XX, G_XY], [G_YX, G_YY]] (rows outputs). (G_YX is printed identical to G_YY.)
/// The one source of these numbers in sim-core.
pub fn printed_plants() -> Result<[TransferFunction; 4]> {
    let tf = |[k, c, w2]: [f64; 3]| TransferFunction::second_order(k, c, w2);
    let [a, b, c, d] = PRINTED_CHANNELS;
    Ok([tf(a)?, tf(b)?, tf(c)?, tf(d)?])
}

/// The printed channels of eqs 5.5–5.8 as (gain, c, ωn²) of `gain / (s² + c s + ωn²)`, in the
/// order of [`printed_plants`] (G_XX, G_YX, G_XY, G_YY); the numbers [`printed_plants`] is
/// built from.
pub const PRINTED_CHANNELS: [[f64; 3]; 4] = [
    [3197.0, 0.4902, 171.2],
    [3197.0, 0.4552, 382.4],
    [3197.0, 0.327, 236.8],
    [3197.0, 0.4552, 382.4],
];

/// The static decoupler of eq 5.13, rows [[D₁₁, D₁₂], [D₂₁, D₂₂]].
pub const PRINTED_DECOUPLER: [[f64; 2]; 2] = [[1.0, -0.7002], [-1.005, 1.0]];

/// The format version written by this code.
pub const PRESET_VERSION: u32 = 1;

/// How the plant is described.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PlantSpec {
    /// Four identified transfer functions (eqs 5.5–5.8): output X from input X and from
    /// input Y, output Y from input X and from input Y.
    Identified {
        /// G_XX (eq 5.5).
        gxx: TransferFunction,
        /// G_YX (eq 5.7): input Y to output X.
        gyx: TransferFunction,
        /// G_XY (eq 5.6): input X to output Y.
        gxy: TransferFunction,
        /// G_YY (eq 5.8).
        gyy: TransferFunction,
    },
    /// The physical string, to be modelled by a beam model.
    Physical,
}

/// A complete preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Preset {
    /// Format version ([`PRESET_VERSION`]).
    pub version: u32,
    /// Human-readable name.
    pub name: String,
    /// Where the numbers come from.
    pub description: String,
    /// The plant.
    pub plant: PlantSpec,
    /// Static decoupler rows [[D₁₁, D₁₂], [D₂₁, D₂₂]] (eq 5.13).
    pub decoupler: [[f64; 2]; 2],
    /// Printed controllers (Table 5.6); empty for presets without printed ones.
    pub controllers: Vec<PrintedController>,
    /// The string (Table 5.1).
    pub beam: BeamProperties,
    /// Coils E₁…E₄ (Table 3.1).
    pub coils: [Coil; 4],
    /// Drivers.
    pub driver: Driver,
    /// Empirical force law (eq 5.12).
    pub force_law: EmpiricalForceLaw,
    /// Magnetic circuit (Table 5.5).
    pub magnetic_circuit: MagneticCircuit,
    /// Position sensor.
    pub sensor: PositionSensor,
    /// Bias current per coil, A (eq 4.13). Not printed in the thesis: 0 unless set.
    pub bias_current_a: f64,
}

impl Preset {
    /// "Thesis, as printed".
    pub fn thesis_as_printed() -> Result<Self> {
        let [gxx, gyx, gxy, gyy] = printed_plants()?;
        Ok(Self {
            version: PRESET_VERSION,
            name: "Thesis, as printed".into(),
            description: "Eqs 5.5–5.8, eq 5.13, Table 5.6, Tables 3.1, 5.1 and 5.5, eq 5.12, exactly as printed".into(),
            plant: PlantSpec::Identified { gxx, gyx, gxy, gyy },
            decoupler: PRINTED_DECOUPLER,
            controllers: thesis_table_5_6().to_vec(),
            beam: BeamProperties::thesis_table_5_1(),
            coils: Coil::thesis_table_3_1(),
            driver: Driver::default(),
            force_law: EmpiricalForceLaw::thesis_eq_5_12(),
            magnetic_circuit: MagneticCircuit::thesis_table_5_5(),
            sensor: PositionSensor::default(),
            bias_current_a: 0.0,
        })
    }

    /// "First principles": the Table 5.1 string modelled from its properties.
    pub fn first_principles() -> Result<Self> {
        let mut p = Self::thesis_as_printed()?;
        p.name = "First principles".into();
        p.description = "The Table 5.1 string with its 4 g tip mass, modelled by the beam models; coils, force law and sensor as printed".into();
        p.plant = PlantSpec::Physical;
        p.controllers.clear();
        Ok(p)
    }

    /// Checks every number (finite, physically possible).
    pub fn validate(&self) -> Result<()> {
        if self.version != PRESET_VERSION {
            return Err(SimError::InvalidArgument(format!(
                "preset format version {} is not supported (this build reads version {PRESET_VERSION})",
                self.version
            )));
        }
        self.beam.validate()?;
        for c in &self.coils {
            c.validate()?;
        }
        self.sensor.validate()?;
        let finite = self.decoupler.iter().flatten().all(|v| v.is_finite())
            && self.bias_current_a.is_finite()
            && self.driver.max_current_a.is_finite()
            && self.driver.max_current_a > 0.0
            && self.driver.max_command_v.is_finite()
            && self.driver.max_command_v > 0.0;
        if !finite {
            return Err(SimError::InvalidArgument(
                "decoupler, bias or driver limits are not valid".into(),
            ));
        }
        for pc in &self.controllers {
            pc.controller.transfer_function()?;
        }
        Ok(())
    }

    /// JSON text of the preset.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| SimError::InvalidArgument(format!("cannot write the preset: {e}")))
    }

    /// Reads and validates a preset from JSON, with a message that names what is wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        if text.len() > 1 << 20 {
            return Err(SimError::InvalidArgument(
                "preset text is larger than 1 MiB".into(),
            ));
        }
        let p: Preset = serde_json::from_str(text)
            .map_err(|e| SimError::InvalidArgument(format!("not a valid preset: {e}")))?;
        p.validate()?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_through_json() {
        for p in [
            Preset::thesis_as_printed().unwrap(),
            Preset::first_principles().unwrap(),
        ] {
            p.validate().unwrap();
            let back = Preset::from_json(&p.to_json().unwrap()).unwrap();
            assert_eq!(back, p);
        }
    }

    #[test]
    fn hostile_presets_give_messages() {
        let good = Preset::thesis_as_printed().unwrap().to_json().unwrap();
        assert!(Preset::from_json("").is_err());
        assert!(Preset::from_json("{\"version\": 1}").is_err());
        let future = good.replacen("\"version\": 1", "\"version\": 99", 1);
        let e = Preset::from_json(&future).unwrap_err().to_string();
        assert!(e.contains("version 99"), "{e}");
        let negative = good.replacen("\"length_m\": 0.12", "\"length_m\": -0.12", 1);
        assert!(Preset::from_json(&negative).is_err());
        let ok = r#"{"num": [1.0], "den": [1.0, 1.0]}"#;
        let bad = r#"{"num": [1.0], "den": [0.0]}"#;
        let plant = |g: &str| {
            format!(
                r#"{{"kind": "identified", "gxx": {g}, "gyx": {ok}, "gxy": {ok}, "gyy": {ok}}}"#
            )
        };
        assert!(serde_json::from_str::<PlantSpec>(&plant(ok)).is_ok());
        assert!(serde_json::from_str::<PlantSpec>(&plant(bad)).is_err());
        assert!(Preset::from_json(&"x".repeat(2 << 20)).is_err());
    }
}
