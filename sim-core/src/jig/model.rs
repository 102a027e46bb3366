//! The jig's model: the one typed description of the rig that every consumer takes (the app
//! and its worker, share links, model files, the CLI). It says where the plant comes from
//! (the printed or identified second-order channels, eqs 5.5–5.8, or the physical string of
//! appendix B.2.2), the coils, the force law, the bias, the driver and the sensor, and carries
//! its [`Provenance`]: which preset, which fields were edited, or which experiments it was
//! identified from with each parameter's interval.
//!
//! Every number has a [`Field`] with its unit and range; the same table drives the model
//! panel's inputs, the checks on a share link or a model file, and the CLI's validation.
//!
//! The functions are `#[inline]` for the browser's size budget, not for speed: none is hot, and
//! inlined they are generated in the calling crate (the app, optimised for size) rather than in
//! sim-core (optimised for speed). Without it the app's wasm grew by ~40 KB gzipped.

use crate::control::closed_loop::{Controller, LoopReading, ThesisLoop};
use crate::control::decouple::{static_decoupler, StaticForm};
use crate::error::{Result, SimError};
use crate::identify::data::InputKind;
use crate::identify::fit::FitReport;
use crate::identify::models::ModelKind;
use crate::jig::plant::{pendulum_channel, second_order_channel};
use crate::jig::presets::{FIRST_PRINCIPLES_DAMPING_RATIO, PRINTED_CHANNELS, PRINTED_DECOUPLER};
use crate::lti::tf::TransferFunction;
use crate::lti::Lti;
use crate::numerics::optimise::ParamEstimate;
use crate::physics::beam::BeamProperties;
use crate::physics::electromagnet::{Coil, Driver};
use crate::physics::sensor::PositionSensor;
use serde::{Deserialize, Serialize};

/// One second-order channel `G(s) = gain / (s² + c·s + ωn²)` (the form of eqs 5.5–5.8),
/// from control current (A) to tip displacement in mm (the documented loop reading).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// Numerator gain, mm·s⁻²·A⁻¹.
    pub gain: f64,
    /// Damping coefficient c, s⁻¹.
    pub damping_per_s: f64,
    /// Stiffness term ωn², s⁻².
    pub stiffness_per_s2: f64,
}

/// Where the plant comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// Four second-order channels (eqs 5.5–5.8), output in mm.
    Printed,
    /// The string from its properties (3-link pendulum), output in m.
    Physical,
}

impl PlantKind {
    /// Every plant kind, in the picker's order.
    pub const ALL: [PlantKind; 2] = [PlantKind::Printed, PlantKind::Physical];

    /// The id the picker and model files use ("printed", "physical").
    #[inline]
    pub fn id(self) -> &'static str {
        match self {
            PlantKind::Printed => "printed",
            PlantKind::Physical => "physical",
        }
    }

    /// The picker's label.
    #[inline]
    pub fn label(self) -> &'static str {
        match self {
            PlantKind::Printed => "printed channels (eqs 5.5–5.8)",
            PlantKind::Physical => "the string from its properties",
        }
    }

    /// The plant kind of `id` ([`PlantKind::id`]), with a message naming the known ones
    /// otherwise.
    #[inline]
    pub fn parse(id: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.id() == id.trim())
            .ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "unknown plant “{}” (known: printed, physical)",
                    id.trim()
                ))
            })
    }
}

/// The jig: everything the loop, the virtual jig and the instrument need to know about it.
///
/// Serialised with the field names the app's share links have used since they carried a model
/// (`loop_model`), so older links and saved work still open; fields added since
/// ([`JigModel::sensor`], [`JigModel::provenance`]) have defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JigModel {
    /// Which plant the loop uses.
    pub plant: PlantKind,
    /// G_XX, G_YX, G_XY, G_YY (the order of [`crate::jig::presets::printed_plants`]): G_YX drives
    /// output Y from input X, G_XY output X from input Y.
    pub channels: [Channel; 4],
    /// The string (Table 5.1), for the physical plant.
    pub beam: BeamProperties,
    /// Damping ratio of the string's first mode (physical plant; beam theory gives none).
    pub damping_ratio: f64,
    /// Coils +X, −X, +Y, −Y (Table 3.1).
    pub coils: [Coil; 4],
    /// Force per unit control current of a push-pull pair, N/A (2 × 0.023, eq 5.12).
    pub force_per_control_current_n_per_a: f64,
    /// Bias current of every coil, A (eq 4.13; 0.2 A in section 5.1.6).
    pub bias_current_a: f64,
    /// Largest current a driver gives, A.
    pub driver_max_current_a: f64,
    /// The position sensor (appendix A.5); the default one unless a model file says otherwise.
    #[serde(default)]
    pub sensor: PositionSensor,
    /// Where the numbers come from.
    #[serde(default)]
    pub provenance: Provenance,
}

/// The named starting points of the preset picker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PresetId {
    /// "Thesis, as printed": eqs 5.5–5.8, Table 3.1, eq 5.12, 0.2 A bias (section 5.1.6).
    Thesis,
    /// The printed plant with its cross channels removed.
    Uncoupled,
    /// The Table 5.1 string from its properties (3-link pendulum).
    FirstPrinciples,
}

impl PresetId {
    /// Every preset, in the picker's order.
    pub const ALL: [PresetId; 3] = [
        PresetId::Thesis,
        PresetId::Uncoupled,
        PresetId::FirstPrinciples,
    ];

    /// The id written in links, files and on the command line.
    #[inline]
    pub fn id(self) -> &'static str {
        match self {
            PresetId::Thesis => "thesis",
            PresetId::Uncoupled => "uncoupled",
            PresetId::FirstPrinciples => "first-principles",
        }
    }

    /// The picker's label.
    #[inline]
    pub fn label(self) -> &'static str {
        match self {
            PresetId::Thesis => "Thesis, as printed (eqs 5.5–5.8)",
            PresetId::Uncoupled => "Thesis, cross channels removed",
            PresetId::FirstPrinciples => "First principles (the Table 5.1 string)",
        }
    }

    /// The preset of `id` ([`PresetId::id`]), with a message naming the known ones otherwise.
    #[inline]
    pub fn parse(id: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|p| p.id() == id.trim())
            .ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "unknown preset “{}” (known: thesis, uncoupled, first-principles)",
                    id.trim()
                ))
            })
    }
}

/// Which static decoupler the loop uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DecouplerChoice {
    /// The printed one, eq 5.13.
    #[default]
    Printed,
    /// Eq 2.10 computed from this plant: D₁₂ = −G_XY(0)/G_XX(0), D₂₁ = −G_YX(0)/G_YY(0).
    Simple,
    /// No decoupler (the identity).
    None,
}

impl DecouplerChoice {
    /// Every choice, in the picker's order.
    pub const ALL: [DecouplerChoice; 3] = [
        DecouplerChoice::Printed,
        DecouplerChoice::Simple,
        DecouplerChoice::None,
    ];

    /// The id written in links and on the command line.
    #[inline]
    pub fn id(self) -> &'static str {
        match self {
            DecouplerChoice::Printed => "printed",
            DecouplerChoice::Simple => "simple",
            DecouplerChoice::None => "none",
        }
    }

    /// The choice of `id` ([`DecouplerChoice::id`]).
    #[inline]
    pub fn parse(id: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|d| d.id() == id.trim())
            .ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "unknown decoupler “{}” (known: printed, simple, none)",
                    id.trim()
                ))
            })
    }
}

impl Default for JigModel {
    fn default() -> Self {
        Self::thesis()
    }
}

impl JigModel {
    /// "Thesis, as printed": eqs 5.5–5.8, Table 3.1, eq 5.12, 0.2 A bias (section 5.1.6).
    #[inline]
    pub fn thesis() -> Self {
        let ch = |[gain, damping_per_s, stiffness_per_s2]: [f64; 3]| Channel {
            gain,
            damping_per_s,
            stiffness_per_s2,
        };
        let [a, b, c, d] = PRINTED_CHANNELS;
        Self {
            plant: PlantKind::Printed,
            channels: [ch(a), ch(b), ch(c), ch(d)],
            beam: BeamProperties::thesis_table_5_1(),
            damping_ratio: FIRST_PRINCIPLES_DAMPING_RATIO,
            coils: Coil::thesis_table_3_1(),
            force_per_control_current_n_per_a: LoopReading::documented()
                .force_per_control_current_n_per_a,
            bias_current_a: 0.2,
            driver_max_current_a: Driver::default().max_current_a,
            sensor: PositionSensor::default(),
            provenance: Provenance::preset(PresetId::Thesis),
        }
    }

    /// "First principles": the Table 5.1 string with its 4 g tip mass as a 3-link pendulum,
    /// k_F = 2 × 0.023 N/A (eq 5.12), the coils of Table 3.1.
    #[inline]
    pub fn first_principles() -> Self {
        Self::preset(PresetId::FirstPrinciples).0
    }

    /// The preset `id`, with the decoupler it comes with.
    #[inline]
    pub fn preset(id: PresetId) -> (Self, DecouplerChoice) {
        let mut m = Self::thesis();
        m.provenance = Provenance::preset(id);
        match id {
            PresetId::Thesis => (m, DecouplerChoice::Printed),
            PresetId::Uncoupled => {
                for k in [1, 2] {
                    m.channels[k].gain = 0.0;
                }
                (m, DecouplerChoice::None)
            }
            PresetId::FirstPrinciples => {
                m.plant = PlantKind::Physical;
                (m, DecouplerChoice::None)
            }
        }
    }

    /// The preset whose numbers this model has (whatever its provenance says).
    #[inline]
    pub fn matching_preset(&self) -> Option<PresetId> {
        PresetId::ALL
            .into_iter()
            .find(|&id| Self::preset(id).0.same_numbers(self))
    }

    /// True when every number (not the provenance) is the same as `other`'s.
    #[inline]
    pub fn same_numbers(&self, other: &JigModel) -> bool {
        let strip = |m: &JigModel| JigModel {
            provenance: Provenance::default(),
            ..m.clone()
        };
        strip(self) == strip(other)
    }

    /// The model with a known provenance: one read from a link or file made before models
    /// carried theirs ([`Origin::Unknown`]) is named after the preset it equals, if any.
    #[inline]
    pub fn with_inferred_provenance(mut self) -> Self {
        if self.provenance.origin == Origin::Unknown && self.provenance.edited.is_empty() {
            if let Some(id) = self.matching_preset() {
                self.provenance = Provenance::preset(id);
            }
        }
        self
    }

    /// Output units of the loop's plant per metre of tip displacement: the printed and
    /// identified channels read in mm (the documented loop reading), the physical string in m.
    #[inline]
    pub fn plant_output_per_m(&self) -> f64 {
        match self.plant {
            PlantKind::Printed => LoopReading::documented().plant_output_per_m,
            PlantKind::Physical => 1.0,
        }
    }

    /// The four channels [G_XX, G_YX, G_XY, G_YY] of the loop's plant, in the loop's units
    /// ([`JigModel::plant_output_per_m`] per metre).
    #[inline]
    pub fn plant_channels(&self) -> Result<[TransferFunction; 4]> {
        self.validate()?;
        match self.plant {
            PlantKind::Printed => {
                let tf =
                    |c: &Channel| second_order_channel(c.gain, c.damping_per_s, c.stiffness_per_s2);
                let [a, b, c, d] = &self.channels;
                Ok([tf(a)?, tf(b)?, tf(c)?, tf(d)?])
            }
            PlantKind::Physical => {
                let tf = pendulum_channel(
                    &self.beam,
                    self.damping_ratio,
                    self.force_per_control_current_n_per_a,
                )?;
                let zero = TransferFunction::from_coeffs(&[0.0], &[1.0])?;
                Ok([tf.clone(), zero.clone(), zero, tf])
            }
        }
    }

    /// The two-axis loop of figure 5.7 on this jig: its plant, coils and force constant, the
    /// decoupler `decoupler` (eq 5.13 as printed, eq 2.10 computed from this plant, or none)
    /// and `controller` on both axes. The one constructor of the loop from a model.
    #[inline]
    pub fn thesis_loop(
        &self,
        decoupler: DecouplerChoice,
        controller: impl Into<Controller>,
    ) -> Result<ThesisLoop> {
        let controller = controller.into();
        let mut lp = ThesisLoop {
            plant: self.plant_channels()?,
            decoupler: [[1.0, 0.0], [0.0, 1.0]],
            controllers: [controller, controller],
            coils: self.coils,
            reading: LoopReading {
                plant_output_per_m: self.plant_output_per_m(),
                force_per_control_current_n_per_a: self.force_per_control_current_n_per_a,
                ..LoopReading::documented()
            },
        };
        lp.decoupler = match decoupler {
            DecouplerChoice::None => [[1.0, 0.0], [0.0, 1.0]],
            DecouplerChoice::Simple => static_decoupler(StaticForm::Simple, &lp.plant_ss()?)?,
            DecouplerChoice::Printed => PRINTED_DECOUPLER,
        };
        Ok(lp)
    }

    /// [`JigModel::thesis_loop`] with Table 5.6's first controller on both axes (callers put
    /// in their own).
    #[inline]
    pub fn loop_template(&self, decoupler: DecouplerChoice) -> Result<ThesisLoop> {
        self.thesis_loop(decoupler, crate::control::thesis_table_5_6()[0].controller)
    }

    /// The jig's model with a second-order fit put in as the plant's channel(s): `channels` lists
    /// which of G_XX, G_YX, G_XY, G_YY take the fitted k, c and ωn² (the fit's gain is m·s⁻² per
    /// ampere; the channels are in mm, eqs 5.5–5.8). The other channels, the coils and the rest
    /// are kept; a physical plant becomes the printed-channel form. Refused (with the reason) for
    /// a model other than second order, a fit that did not converge, a step input without a unit
    /// (the gain would not be per ampere) or a channel the model's limits do not allow
    /// (ωn² ≤ 0 is not a string).
    ///
    /// The result's provenance says it was identified: from this fit for the channels set, and,
    /// when the model was already identified with the same kind and estimator, from the earlier
    /// fits for the channels kept (so an X experiment then a Y experiment make one 2×2 record).
    pub fn with_fitted_channels(
        &self,
        fit: &FitReport,
        input: InputKind,
        estimator: Estimator,
        channels: &[ChannelId],
    ) -> Result<JigModel> {
        let model = self;
        let bad = |m: String| SimError::InvalidArgument(m);
        let kind = fit.model;
        if kind != ModelKind::SecondOrder {
            return Err(bad(format!(
                "only a second-order fit can be a channel of the plant (this is “{}”)",
                fit.model
            )));
        }
        if !fit.converged {
            return Err(bad(
                "the fit did not converge; fit again before using it as the plant".into(),
            ));
        }
        if input != InputKind::CurrentA {
            return Err(bad("the experiment's input is a dimensionless step, not a current (i_x_a / i_y_a): the gain would not be per ampere".into()));
        }
        let (Some(k), Some(c), Some(w2)) = (
            fit.param("gain_m_s2_per_unit"),
            fit.param("damping_coeff_per_s"),
            fit.param("omega_sq_rad2_s2"),
        ) else {
            return Err(bad("the fit has no k, c and ωn²".into()));
        };
        if w2.is_nan() || w2 <= 0.0 {
            return Err(bad(format!(
                "the fitted ωn² = {w2} s⁻² is not a stiffness (it must be positive)"
            )));
        }
        if c < 0.0 {
            return Err(bad(format!("the fitted damping c = {c} s⁻¹ is negative")));
        }
        let mut next = model.clone();
        next.plant = PlantKind::Printed;
        for &ch in channels {
            next.channels[ch.index()] = Channel {
                gain: k * 1e3,
                damping_per_s: c,
                stiffness_per_s2: w2,
            };
        }
        let mut id = match &model.provenance.origin {
            Origin::Identified(old) if old.model == kind && old.estimator == estimator => {
                let mut old = old.clone();
                old.channels.retain(|c| !channels.contains(&c.channel));
                old
            }
            _ => Identification {
                model: kind,
                estimator,
                experiments: Vec::new(),
                channels: Vec::new(),
            },
        };
        let name = fit.experiment.trim_end_matches(" (synthetic)").to_string();
        for &ch in channels {
            // Kept in the order G_XX, G_YX, G_XY, G_YY.
            let at = id
                .channels
                .iter()
                .position(|c| c.channel.index() > ch.index())
                .unwrap_or(id.channels.len());
            id.channels.insert(
                at,
                ChannelFit {
                    channel: ch,
                    experiment: name.clone(),
                    fit_percent: fit.fit_percent,
                    params: fit.params.clone(),
                    covariance: fit.covariance.clone(),
                },
            );
        }
        id.experiments = Vec::new();
        for c in &id.channels {
            if !id.experiments.contains(&c.experiment) {
                id.experiments.push(c.experiment.clone());
            }
        }
        next.provenance = Provenance::identified(id);
        next.validate()?;
        Ok(next)
    }

    /// The jig's model with the four fits of a 2×2 identification (section 4.2,
    /// [`crate::identify::fit::identify_cross_coupling`] order: G_XX, G_XY, G_YX, G_YY) as its
    /// plant's channels, each by [`JigModel::with_fitted_channels`]; `inputs` are the input
    /// kinds of the X and the Y experiment. The provenance records one identification with
    /// all four channels.
    pub fn with_cross_fit(
        &self,
        fits: &[FitReport; 4],
        inputs: (InputKind, InputKind),
        estimator: Estimator,
    ) -> Result<JigModel> {
        let [gxx, gxy, gyx, gyy] = fits;
        let (kx, ky) = inputs;
        self.with_fitted_channels(gxx, kx, estimator, &[ChannelId::Gxx])
            .and_then(|m| m.with_fitted_channels(gyx, kx, estimator, &[ChannelId::Gyx]))
            .and_then(|m| m.with_fitted_channels(gxy, ky, estimator, &[ChannelId::Gxy]))
            .and_then(|m| m.with_fitted_channels(gyy, ky, estimator, &[ChannelId::Gyy]))
    }

    /// The value of field `key` in SI units.
    #[inline]
    pub fn get(&self, key: FieldKey) -> f64 {
        match key {
            FieldKey::Gain(k) => self.channels[k].gain,
            FieldKey::Damping(k) => self.channels[k].damping_per_s,
            FieldKey::Stiffness(k) => self.channels[k].stiffness_per_s2,
            FieldKey::Length => self.beam.length_m,
            FieldKey::Diameter => self.beam.diameter_m,
            FieldKey::Youngs => self.beam.youngs_modulus_pa,
            FieldKey::Density => self.beam.density_kg_m3,
            FieldKey::TipMass => self.beam.tip_mass_kg,
            FieldKey::TipInertia => self.beam.tip_inertia_kg_m2,
            FieldKey::DampingRatio => self.damping_ratio,
            FieldKey::Resistance(k) => self.coils[k].resistance_ohm,
            FieldKey::Inductance(k) => self.coils[k].inductance_h,
            FieldKey::ForceConstant => self.force_per_control_current_n_per_a,
            FieldKey::Bias => self.bias_current_a,
            FieldKey::DriverMax => self.driver_max_current_a,
        }
    }

    /// Sets field `key` to `v_si` (SI units), unchecked: see [`Field::parse`].
    #[inline]
    pub fn set(&mut self, key: FieldKey, v_si: f64) {
        let slot = match key {
            FieldKey::Gain(k) => &mut self.channels[k].gain,
            FieldKey::Damping(k) => &mut self.channels[k].damping_per_s,
            FieldKey::Stiffness(k) => &mut self.channels[k].stiffness_per_s2,
            FieldKey::Length => &mut self.beam.length_m,
            FieldKey::Diameter => &mut self.beam.diameter_m,
            FieldKey::Youngs => &mut self.beam.youngs_modulus_pa,
            FieldKey::Density => &mut self.beam.density_kg_m3,
            FieldKey::TipMass => &mut self.beam.tip_mass_kg,
            FieldKey::TipInertia => &mut self.beam.tip_inertia_kg_m2,
            FieldKey::DampingRatio => &mut self.damping_ratio,
            FieldKey::Resistance(k) => &mut self.coils[k].resistance_ohm,
            FieldKey::Inductance(k) => &mut self.coils[k].inductance_h,
            FieldKey::ForceConstant => &mut self.force_per_control_current_n_per_a,
            FieldKey::Bias => &mut self.bias_current_a,
            FieldKey::DriverMax => &mut self.driver_max_current_a,
        };
        *slot = v_si;
    }

    /// Checks every field against its range (a share link is hostile input); the message names
    /// the first bad one.
    #[inline]
    pub fn validate(&self) -> Result<()> {
        for f in fields() {
            let v = self.get(f.key);
            if !(v.is_finite() && (f.min_si()..=f.max_si()).contains(&v)) {
                return Err(SimError::InvalidArgument(format!(
                    "{} = {} {} is outside {}…{} {}",
                    f.label,
                    v / f.scale,
                    f.unit,
                    f.min,
                    f.max,
                    f.unit
                )));
            }
        }
        if self.bias_current_a >= self.driver_max_current_a {
            return Err(SimError::InvalidArgument(
                "the bias current must be below the driver's largest current".into(),
            ));
        }
        self.sensor.validate()?;
        self.provenance.validate()?;
        Ok(())
    }
}

/// What the model implies, next to what beam theory says of the string: where the printed
/// plant and the physics agree and where they do not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelSummary {
    /// Lowest oscillatory mode of the X axis's plant (G_XX), Hz.
    pub first_mode_hz: Option<f64>,
    /// Its damping ratio.
    pub first_mode_damping_ratio: Option<f64>,
    /// DC gain of G_XX, m of tip displacement per A of control current.
    pub dc_gain_m_per_a: f64,
    /// The tip stiffness the plant implies, k = k_F / G_XX(0), N/m (Hooke's law at DC with
    /// the push-pull force F = k_F·i_c).
    pub implied_stiffness_n_per_m: f64,
    /// The string's static tip stiffness from beam theory, k = 3EI/L³ (eq 3.31), N/m.
    pub string_stiffness_n_per_m: f64,
    /// The string's first cantilever mode with its tip body (Euler–Bernoulli, eq 2.4 with
    /// the tip-mass frequency equation), Hz.
    pub string_first_mode_hz: Option<f64>,
}

impl JigModel {
    /// The summary of the model's X axis (the loop's plant) beside the string's beam theory.
    #[inline]
    pub fn summary(&self) -> Result<ModelSummary> {
        let lp = self.loop_template(DecouplerChoice::None)?;
        let g = &lp.plant[0];
        let mode = g
            .poles()?
            .into_iter()
            .filter(|p| p.im > 0.0)
            .min_by(|a, b| a.norm().total_cmp(&b.norm()));
        let dc_gain_m_per_a = g.dc_gain()?[(0, 0)] / lp.reading.plant_output_per_m;
        Ok(ModelSummary {
            first_mode_hz: mode.map(|p| p.norm() / std::f64::consts::TAU),
            first_mode_damping_ratio: mode.map(|p| -p.re / p.norm()),
            dc_gain_m_per_a,
            implied_stiffness_n_per_m: self.force_per_control_current_n_per_a / dc_gain_m_per_a,
            string_stiffness_n_per_m: self.beam.static_tip_stiffness_n_m(),
            string_first_mode_hz: crate::physics::beam::cantilever_modes(&self.beam, 1)
                .ok()
                .and_then(|m| m.first().map(|m| m.freq_hz)),
        })
    }
}

/// Names of the model's numbers. Written in files and links as the field's id in [`FIELDS`]
/// ("gxx-gain", "kf"), so a name that is not a field cannot be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldKey {
    /// Gain of channel k (0 G_XX, 1 G_YX, 2 G_XY, 3 G_YY).
    Gain(usize),
    /// Damping coefficient of channel k.
    Damping(usize),
    /// ωn² of channel k.
    Stiffness(usize),
    /// String length.
    Length,
    /// String diameter.
    Diameter,
    /// Young's modulus.
    Youngs,
    /// Density.
    Density,
    /// Tip mass.
    TipMass,
    /// Tip body's rotary inertia.
    TipInertia,
    /// First-mode damping ratio.
    DampingRatio,
    /// Resistance of coil k.
    Resistance(usize),
    /// Inductance of coil k.
    Inductance(usize),
    /// Push-pull force constant.
    ForceConstant,
    /// Bias current.
    Bias,
    /// Driver limit.
    DriverMax,
}

/// Which part of the model a field belongs to (the panel's groups).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// The printed plant's channels.
    Channels,
    /// The string.
    String,
    /// Coils, drivers and force law.
    Actuators,
}

/// One editable number: what it is, its unit as shown, and its range.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Which number.
    pub key: FieldKey,
    /// Its part of the model.
    pub group: Group,
    /// DOM id and test id suffix.
    pub id: &'static str,
    /// Label.
    pub label: &'static str,
    /// Unit shown (the display unit).
    pub unit: &'static str,
    /// SI value per display unit (1e-3 for mm).
    pub scale: f64,
    /// Smallest value, display units.
    pub min: f64,
    /// Largest value, display units.
    pub max: f64,
}

impl Field {
    /// Smallest value, SI.
    #[inline]
    pub fn min_si(&self) -> f64 {
        self.min * self.scale
    }

    /// Largest value, SI.
    #[inline]
    pub fn max_si(&self) -> f64 {
        self.max * self.scale
    }

    /// A value typed in display units, checked, as SI.
    #[inline]
    pub fn parse(&self, text: &str) -> Result<f64> {
        let t = text.trim();
        let v: f64 = t.parse().map_err(|_| {
            SimError::InvalidArgument(format!("{}: “{t}” is not a number", self.label))
        })?;
        if !(v.is_finite() && (self.min..=self.max).contains(&v)) {
            return Err(SimError::InvalidArgument(format!(
                "{} must lie between {} and {} {}",
                self.label, self.min, self.max, self.unit
            )));
        }
        Ok(v * self.scale)
    }
}

/// Every editable number of the model, in the panel's order (one table: the panel's inputs,
/// the checks on links and files, and the names of edited fields all come from it).
pub const FIELDS: [Field; 30] = [
    field(
        FieldKey::Gain(0),
        Group::Channels,
        "gxx-gain",
        "G_XX gain",
        "mm·s⁻²/A",
        1.0,
        -100000.0,
        100000.0,
    ),
    field(
        FieldKey::Damping(0),
        Group::Channels,
        "gxx-c",
        "G_XX damping c",
        "s⁻¹",
        1.0,
        0.0,
        100.0,
    ),
    field(
        FieldKey::Stiffness(0),
        Group::Channels,
        "gxx-w2",
        "G_XX ωn²",
        "s⁻²",
        1.0,
        0.0,
        100000.0,
    ),
    field(
        FieldKey::Gain(1),
        Group::Channels,
        "gyx-gain",
        "G_YX gain",
        "mm·s⁻²/A",
        1.0,
        -100000.0,
        100000.0,
    ),
    field(
        FieldKey::Damping(1),
        Group::Channels,
        "gyx-c",
        "G_YX damping c",
        "s⁻¹",
        1.0,
        0.0,
        100.0,
    ),
    field(
        FieldKey::Stiffness(1),
        Group::Channels,
        "gyx-w2",
        "G_YX ωn²",
        "s⁻²",
        1.0,
        0.0,
        100000.0,
    ),
    field(
        FieldKey::Gain(2),
        Group::Channels,
        "gxy-gain",
        "G_XY gain",
        "mm·s⁻²/A",
        1.0,
        -100000.0,
        100000.0,
    ),
    field(
        FieldKey::Damping(2),
        Group::Channels,
        "gxy-c",
        "G_XY damping c",
        "s⁻¹",
        1.0,
        0.0,
        100.0,
    ),
    field(
        FieldKey::Stiffness(2),
        Group::Channels,
        "gxy-w2",
        "G_XY ωn²",
        "s⁻²",
        1.0,
        0.0,
        100000.0,
    ),
    field(
        FieldKey::Gain(3),
        Group::Channels,
        "gyy-gain",
        "G_YY gain",
        "mm·s⁻²/A",
        1.0,
        -100000.0,
        100000.0,
    ),
    field(
        FieldKey::Damping(3),
        Group::Channels,
        "gyy-c",
        "G_YY damping c",
        "s⁻¹",
        1.0,
        0.0,
        100.0,
    ),
    field(
        FieldKey::Stiffness(3),
        Group::Channels,
        "gyy-w2",
        "G_YY ωn²",
        "s⁻²",
        1.0,
        0.0,
        100000.0,
    ),
    field(
        FieldKey::Length,
        Group::String,
        "length",
        "Length L",
        "mm",
        0.001,
        20.0,
        400.0,
    ),
    field(
        FieldKey::Diameter,
        Group::String,
        "diameter",
        "Diameter d",
        "mm",
        0.001,
        0.1,
        3.0,
    ),
    field(
        FieldKey::Youngs,
        Group::String,
        "youngs",
        "Young's modulus E",
        "GPa",
        1000000000.0,
        1.0,
        400.0,
    ),
    field(
        FieldKey::Density,
        Group::String,
        "density",
        "Density ρ",
        "kg/m³",
        1.0,
        500.0,
        25000.0,
    ),
    field(
        FieldKey::TipMass,
        Group::String,
        "tip-mass",
        "Tip mass M",
        "g",
        0.001,
        0.1,
        100.0,
    ),
    field(
        FieldKey::TipInertia,
        Group::String,
        "tip-inertia",
        "Tip rotary inertia J",
        "g·mm²",
        1e-9,
        0.0,
        100000.0,
    ),
    field(
        FieldKey::DampingRatio,
        Group::String,
        "zeta",
        "First-mode damping ratio ζ",
        "–",
        1.0,
        0.001,
        0.9,
    ),
    field(
        FieldKey::Resistance(0),
        Group::Actuators,
        "coil1-r",
        "E₁ (+X) resistance R",
        "Ω",
        1.0,
        0.1,
        100.0,
    ),
    field(
        FieldKey::Inductance(0),
        Group::Actuators,
        "coil1-l",
        "E₁ (+X) inductance L",
        "mH",
        0.001,
        0.1,
        1000.0,
    ),
    field(
        FieldKey::Resistance(1),
        Group::Actuators,
        "coil2-r",
        "E₂ (−X) resistance R",
        "Ω",
        1.0,
        0.1,
        100.0,
    ),
    field(
        FieldKey::Inductance(1),
        Group::Actuators,
        "coil2-l",
        "E₂ (−X) inductance L",
        "mH",
        0.001,
        0.1,
        1000.0,
    ),
    field(
        FieldKey::Resistance(2),
        Group::Actuators,
        "coil3-r",
        "E₃ (+Y) resistance R",
        "Ω",
        1.0,
        0.1,
        100.0,
    ),
    field(
        FieldKey::Inductance(2),
        Group::Actuators,
        "coil3-l",
        "E₃ (+Y) inductance L",
        "mH",
        0.001,
        0.1,
        1000.0,
    ),
    field(
        FieldKey::Resistance(3),
        Group::Actuators,
        "coil4-r",
        "E₄ (−Y) resistance R",
        "Ω",
        1.0,
        0.1,
        100.0,
    ),
    field(
        FieldKey::Inductance(3),
        Group::Actuators,
        "coil4-l",
        "E₄ (−Y) inductance L",
        "mH",
        0.001,
        0.1,
        1000.0,
    ),
    field(
        FieldKey::ForceConstant,
        Group::Actuators,
        "kf",
        "Pair force constant k_F",
        "N/A",
        1.0,
        0.001,
        1.0,
    ),
    field(
        FieldKey::Bias,
        Group::Actuators,
        "bias",
        "Bias current i_b",
        "A",
        1.0,
        0.0,
        0.9,
    ),
    field(
        FieldKey::DriverMax,
        Group::Actuators,
        "driver-max",
        "Driver limit",
        "A",
        1.0,
        0.1,
        5.0,
    ),
];

#[allow(clippy::too_many_arguments)]
const fn field(
    key: FieldKey,
    group: Group,
    id: &'static str,
    label: &'static str,
    unit: &'static str,
    scale: f64,
    min: f64,
    max: f64,
) -> Field {
    Field {
        key,
        group,
        id,
        label,
        unit,
        scale,
        min,
        max,
    }
}

/// Every editable number of the model, in the panel's order ([`FIELDS`]).
#[inline]
pub fn fields() -> &'static [Field] {
    &FIELDS
}

/// The field of `key`.
#[inline]
pub fn field_of(key: FieldKey) -> Option<&'static Field> {
    FIELDS.iter().find(|f| f.key == key)
}

impl Serialize for FieldKey {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match field_of(*self) {
            Some(f) => s.serialize_str(f.id),
            None => Err(serde::ser::Error::custom("not a field of the model")),
        }
    }
}

impl<'de> Deserialize<'de> for FieldKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let id = String::deserialize(d)?;
        FIELDS
            .iter()
            .find(|f| f.id == id)
            .map(|f| f.key)
            .ok_or_else(|| {
                serde::de::Error::custom(format!(
                    "“{}” is not a field of the model",
                    id.chars().take(40).collect::<String>()
                ))
            })
    }
}

/// Where a model's numbers come from: its origin, and the fields edited by hand since.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// A preset, an identification, or unknown (links and files made before models carried
    /// their provenance).
    pub origin: Origin,
    /// Fields changed by hand since, in the order first changed. (Always written: the worker's
    /// messages use bincode, which cannot skip a field.)
    #[serde(default)]
    pub edited: Vec<FieldKey>,
}

/// The origin of a model.
///
/// Externally tagged (`"unknown"`, `{"preset": {"preset": "thesis"}}`,
/// `{"identified": {…}}`): serde's internally tagged form buffers every value through its
/// generic `Content` type, which costs the browser's wasm tens of kilobytes.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// Not recorded.
    #[default]
    Unknown,
    /// A named preset.
    Preset {
        /// Which.
        preset: PresetId,
    },
    /// Identified from experiments.
    Identified(Identification),
}

/// How the plant was identified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identification {
    /// The model kind fitted to each channel.
    pub model: ModelKind,
    /// The estimator.
    pub estimator: Estimator,
    /// The experiments' names (file names as loaded), X experiment first.
    pub experiments: Vec<String>,
    /// One entry per identified channel.
    pub channels: Vec<ChannelFit>,
}

/// The estimator an identification used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    /// Least squares on step responses (eq 4.3), Nelder–Mead then Levenberg–Marquardt.
    StepLeastSquares,
    /// Weighted least squares on the estimated frequency response of a sine sweep.
    FrequencyDomain,
}

/// A channel of the 2×2 plant: which output from which input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChannelId {
    /// G_XX: output X from input X.
    Gxx,
    /// G_YX: output Y from input X.
    Gyx,
    /// G_XY: output X from input Y.
    Gxy,
    /// G_YY: output Y from input Y.
    Gyy,
}

impl ChannelId {
    /// All four, in the order of [`JigModel::channels`].
    pub const ALL: [ChannelId; 4] = [
        ChannelId::Gxx,
        ChannelId::Gyx,
        ChannelId::Gxy,
        ChannelId::Gyy,
    ];

    /// The channel an experiment identifies when `output_x` (or Y) is fitted to the input on
    /// `input_x` (or Y).
    pub fn of(input_x: bool, output_x: bool) -> Self {
        match (input_x, output_x) {
            (true, true) => ChannelId::Gxx,
            (true, false) => ChannelId::Gyx,
            (false, true) => ChannelId::Gxy,
            (false, false) => ChannelId::Gyy,
        }
    }

    /// Index into [`JigModel::channels`].
    #[inline]
    pub fn index(self) -> usize {
        match self {
            ChannelId::Gxx => 0,
            ChannelId::Gyx => 1,
            ChannelId::Gxy => 2,
            ChannelId::Gyy => 3,
        }
    }

    /// "G_XX" etc.
    #[inline]
    pub fn name(self) -> &'static str {
        match self {
            ChannelId::Gxx => "G_XX",
            ChannelId::Gyx => "G_YX",
            ChannelId::Gxy => "G_XY",
            ChannelId::Gyy => "G_YY",
        }
    }
}

/// One identified channel: how well it fitted and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelFit {
    /// Which channel.
    pub channel: ChannelId,
    /// The experiment it was fitted to.
    pub experiment: String,
    /// Fit, % (NRMSE).
    pub fit_percent: f64,
    /// Each parameter with its standard error and 95% interval.
    pub params: Vec<ParamEstimate>,
    /// The parameters' covariance, row-major in the order and units of `params` (the fit's
    /// `FitReport::covariance`; absent in files written before it, and then the standard
    /// errors alone describe the uncertainty). Always written (null without one): the worker's
    /// binary messages cannot skip a field.
    #[serde(default)]
    pub covariance: Option<Vec<f64>>,
}

/// Longest text a provenance may carry in one name (a hostile link cannot bloat the page).
pub const MAX_PROVENANCE_NAME: usize = 200;

impl Provenance {
    /// A preset, unedited.
    #[inline]
    pub fn preset(id: PresetId) -> Self {
        Self {
            origin: Origin::Preset { preset: id },
            edited: Vec::new(),
        }
    }

    /// An identification, unedited.
    #[inline]
    pub fn identified(id: Identification) -> Self {
        Self {
            origin: Origin::Identified(id),
            edited: Vec::new(),
        }
    }

    /// Records that `key` was edited by hand.
    #[inline]
    pub fn mark_edited(&mut self, key: FieldKey) {
        if !self.edited.contains(&key) {
            self.edited.push(key);
        }
    }

    /// Checks sizes and numbers (a link is hostile input).
    #[inline]
    pub fn validate(&self) -> Result<()> {
        if self.edited.len() > 64 {
            return Err(SimError::InvalidArgument("too many edited fields".into()));
        }
        for k in &self.edited {
            let ok = match *k {
                FieldKey::Gain(i) | FieldKey::Damping(i) | FieldKey::Stiffness(i) => i < 4,
                FieldKey::Resistance(i) | FieldKey::Inductance(i) => i < 4,
                _ => true,
            };
            if !ok {
                return Err(SimError::InvalidArgument(
                    "an edited field names a channel or coil that does not exist".into(),
                ));
            }
        }
        if let Origin::Identified(id) = &self.origin {
            let long = |s: &String| s.chars().count() > MAX_PROVENANCE_NAME;
            if id.experiments.len() > 32 || id.channels.len() > 4 {
                return Err(SimError::InvalidArgument(
                    "an identification names too many experiments or channels".into(),
                ));
            }
            if id.experiments.iter().any(long) {
                return Err(SimError::InvalidArgument(
                    "an experiment name is too long".into(),
                ));
            }
            for c in &id.channels {
                if long(&c.experiment) || c.params.len() > 32 {
                    return Err(SimError::InvalidArgument(
                        "a channel's fit record is too large".into(),
                    ));
                }
                let finite = c.fit_percent.is_finite()
                    && c.params.iter().all(|p| {
                        p.value.is_finite()
                            && p.std_err.is_none_or(|s| s.is_finite())
                            && p.ci95.is_none_or(|(a, b)| a.is_finite() && b.is_finite())
                            && p.name.chars().count() <= MAX_PROVENANCE_NAME
                    });
                if !finite {
                    return Err(SimError::InvalidArgument(format!(
                        "the fit record of {} has a number that is not finite",
                        c.channel.name()
                    )));
                }
                if let Some(cov) = &c.covariance {
                    let n = c.params.len();
                    if cov.len() != n * n || cov.iter().any(|v| !v.is_finite()) {
                        return Err(SimError::InvalidArgument(format!(
                            "the covariance of {}'s fit is not {n}×{n} finite numbers",
                            c.channel.name()
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// One line for the model panel, e.g. "Identified from x-step.csv + y-step.csv, second
    /// order, fit 97.6 % / 96.9 %" or "Preset: Thesis, as printed (eqs 5.5–5.8); edited: k_F".
    #[inline]
    pub fn describe(&self) -> String {
        let mut out = match &self.origin {
            Origin::Unknown => "Source not recorded".to_string(),
            Origin::Preset { preset } => format!("Preset: {}", preset.label()),
            Origin::Identified(id) => {
                let fits: Vec<String> = id
                    .channels
                    .iter()
                    .map(|c| format!("{} {:.1} %", c.channel.name(), c.fit_percent))
                    .collect();
                let how = match id.estimator {
                    Estimator::StepLeastSquares => "",
                    Estimator::FrequencyDomain => " (frequency domain)",
                };
                format!(
                    "Identified from {}, {}{how}, fit {}",
                    if id.experiments.is_empty() {
                        "unnamed experiments".to_string()
                    } else {
                        id.experiments.join(" + ")
                    },
                    id.model.label(),
                    fits.join(" / ")
                )
            }
        };
        if !self.edited.is_empty() {
            let names: Vec<&str> = self
                .edited
                .iter()
                .map(|k| field_of(*k).map_or("?", |f| f.label))
                .collect();
            out.push_str(&format!("; edited: {}", names.join(", ")));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_the_thesis_one_is_the_printed_loop() {
        for id in PresetId::ALL {
            let (m, dec) = JigModel::preset(id);
            m.validate().unwrap();
            assert_eq!(m.matching_preset(), Some(id));
            assert_eq!(PresetId::parse(id.id()).unwrap(), id);
            m.loop_template(dec).unwrap();
        }
        assert!(PresetId::parse("nope").is_err());
        // The plant kinds' ids are their names in model files.
        for k in PlantKind::ALL {
            assert_eq!(PlantKind::parse(k.id()).unwrap(), k);
            assert_eq!(serde_json::to_value(k).unwrap(), k.id());
        }
        assert!(PlantKind::parse("nope").is_err());
        // The printed loop is the printed numbers, under the documented reading.
        let (m, dec) = JigModel::preset(PresetId::Thesis);
        let lp = m.loop_template(dec).unwrap();
        assert_eq!(lp.plant, crate::jig::presets::printed_plants().unwrap());
        assert_eq!(lp.decoupler, PRINTED_DECOUPLER);
        assert_eq!(lp.coils, Coil::thesis_table_3_1());
        assert_eq!(lp.reading, LoopReading::documented());
        // The virtual jig of the first-principles model is the pendulum of its string, in m.
        let fp = JigModel::first_principles();
        let jig = crate::jig::virtual_jig::Jig::from_model(&fp, 0.0, 1).unwrap();
        let direct = crate::jig::plant::pendulum_plant(
            &fp.beam,
            fp.damping_ratio,
            fp.force_per_control_current_n_per_a,
        )
        .unwrap();
        assert_eq!(jig.plant, direct);
    }

    #[test]
    fn every_field_reads_back_what_was_set_and_checks_its_range() {
        let (mut m, _) = JigModel::preset(PresetId::Thesis);
        let fs = fields();
        // Every key is distinct, so each input edits its own number.
        for (i, a) in fs.iter().enumerate() {
            assert!(fs[i + 1..].iter().all(|b| b.key != a.key && b.id != a.id));
            // The preset's value lies in range.
            let v = m.get(a.key);
            assert!(v >= a.min_si() && v <= a.max_si(), "{} = {v}", a.label);
        }
        for f in fs {
            let mid = 0.5 * (f.min + f.max);
            let si = f.parse(&mid.to_string()).unwrap();
            m.set(f.key, si);
            assert_eq!(m.get(f.key), si);
            assert!(f.parse("abc").is_err());
            assert!(f.parse("NaN").is_err());
            assert!(f.parse(&(f.max * 2.0 + 1.0).to_string()).is_err());
        }
        assert_eq!(m.matching_preset(), None);
        // Out of range in a link: a message naming the field.
        let (mut m, _) = JigModel::preset(PresetId::Thesis);
        m.beam.length_m = 5.0;
        assert!(m.validate().unwrap_err().to_string().contains("Length"));
        m.beam.length_m = f64::NAN;
        assert!(m.validate().is_err());
        let (mut m, _) = JigModel::preset(PresetId::Thesis);
        m.bias_current_a = 0.8;
        m.driver_max_current_a = 0.5;
        assert!(m.validate().is_err());
    }

    #[test]
    fn the_summary_compares_the_plant_with_beam_theory() {
        let s = JigModel::thesis().summary().unwrap();
        // Eq 5.5: ωn² = 171.2 s⁻², c = 0.4902 s⁻¹, DC gain 3197/171.2 mm/A.
        let wn = 171.2f64.sqrt();
        let damped = (171.2 - 0.25 * 0.4902f64.powi(2)).sqrt();
        let f = s.first_mode_hz.unwrap();
        assert!((f - wn / std::f64::consts::TAU).abs() < 1e-9 * f, "{f}");
        assert!(damped < wn);
        let z = s.first_mode_damping_ratio.unwrap();
        assert!((z - 0.4902 / (2.0 * wn)).abs() < 1e-12);
        assert!((s.dc_gain_m_per_a - 3197.0 / 171.2e3).abs() < 1e-15);
        assert!((s.implied_stiffness_n_per_m - 0.046 / (3197.0 / 171.2e3)).abs() < 1e-12);
        // The Table 5.1 string: 3EI/L³ with I = πd⁴/64.
        let i = std::f64::consts::PI * 0.8e-3f64.powi(4) / 64.0;
        let k = 3.0 * 200e9 * i / 0.12f64.powi(3);
        assert!((s.string_stiffness_n_per_m - k).abs() < 1e-9 * k);
        assert!(s.string_first_mode_hz.unwrap() > 0.0);
        // The physical plant's DC compliance is the string's (stiffened by gravity on the
        // hanging string, so a little stiffer than 3EI/L³).
        let (fp, _) = JigModel::preset(PresetId::FirstPrinciples);
        let p = fp.summary().unwrap();
        assert!(
            p.implied_stiffness_n_per_m > k && p.implied_stiffness_n_per_m < 2.0 * k,
            "{} vs {k}",
            p.implied_stiffness_n_per_m
        );
    }

    #[test]
    fn edits_reach_the_loop() {
        let (mut m, dec) = JigModel::preset(PresetId::Thesis);
        m.channels[0].stiffness_per_s2 = 300.0;
        m.coils[1].inductance_h = 0.1;
        m.force_per_control_current_n_per_a = 0.05;
        let lp = m.loop_template(dec).unwrap();
        assert_eq!(lp.plant[0].den().to_descending(), vec![1.0, 0.4902, 300.0]);
        assert_eq!(lp.coils[1].inductance_h, 0.1);
        assert_eq!(lp.reading.force_per_control_current_n_per_a, 0.05);
        m.plant = PlantKind::Physical;
        m.beam.length_m = 0.1;
        let a = m.loop_template(DecouplerChoice::None).unwrap();
        m.beam.length_m = 0.2;
        let b = m.loop_template(DecouplerChoice::None).unwrap();
        assert_ne!(a.plant[0], b.plant[0]);
        // "simple" decouples the plant it is given: an uncoupled plant gets the identity.
        let (u, _) = JigModel::preset(PresetId::Uncoupled);
        let d = u.loop_template(DecouplerChoice::Simple).unwrap().decoupler;
        assert_eq!(d, [[1.0, 0.0], [0.0, 1.0]]);
    }
}

#[cfg(test)]
mod provenance_tests {
    use super::*;

    #[test]
    fn a_fit_record_keeps_its_covariance_and_a_bad_one_is_refused() {
        let fit = |covariance: Option<Vec<f64>>| {
            Provenance::identified(Identification {
                model: ModelKind::SecondOrder,
                estimator: Estimator::StepLeastSquares,
                experiments: vec!["x.csv".into()],
                channels: vec![ChannelFit {
                    channel: ChannelId::Gxx,
                    experiment: "x.csv".into(),
                    fit_percent: 97.0,
                    params: vec![
                        ParamEstimate {
                            name: "k".into(),
                            value: 3.2,
                            std_err: Some(0.01),
                            ci95: Some((3.18, 3.22)),
                        },
                        ParamEstimate {
                            name: "c".into(),
                            value: 0.49,
                            std_err: Some(0.001),
                            ci95: Some((0.488, 0.492)),
                        },
                    ],
                    covariance,
                }],
            })
        };
        let good = fit(Some(vec![1e-4, 2e-6, 2e-6, 1e-6]));
        good.validate().unwrap();
        let back: Provenance =
            serde_json::from_str(&serde_json::to_string(&good).unwrap()).unwrap();
        assert_eq!(back, good);
        // A hostile link: the wrong size, or a number that is not finite.
        for bad in [vec![1e-4, 2e-6, 2e-6], vec![1e-4, f64::NAN, 2e-6, 1e-6]] {
            let e = fit(Some(bad)).validate().unwrap_err();
            assert!(e.to_string().contains("covariance of G_XX"), "{e}");
        }
        // A record written before covariances were kept reads, with none.
        let old = serde_json::to_string(&fit(None))
            .unwrap()
            .replace(",\"covariance\":null", "");
        assert!(!old.contains("covariance"), "{old}");
        let read: Provenance = serde_json::from_str(&old).unwrap();
        assert_eq!(read, fit(None));
    }

    #[test]
    fn provenance_reads_as_one_line_and_survives_json() {
        let (m, _) = JigModel::preset(PresetId::Uncoupled);
        assert_eq!(
            m.provenance.describe(),
            "Preset: Thesis, cross channels removed"
        );
        let mut p = Provenance::identified(Identification {
            model: ModelKind::SecondOrder,
            estimator: Estimator::StepLeastSquares,
            experiments: vec!["x-step.csv".into(), "y-step.csv".into()],
            channels: vec![
                ChannelFit {
                    channel: ChannelId::Gxx,
                    experiment: "x-step.csv".into(),
                    fit_percent: 97.64,
                    params: vec![ParamEstimate {
                        name: "k".into(),
                        value: 3.2,
                        std_err: Some(0.01),
                        ci95: Some((3.18, 3.22)),
                    }],
                    covariance: None,
                },
                ChannelFit {
                    channel: ChannelId::Gyy,
                    experiment: "y-step.csv".into(),
                    fit_percent: 96.91,
                    params: vec![],
                    covariance: None,
                },
            ],
        });
        assert_eq!(
            p.describe(),
            "Identified from x-step.csv + y-step.csv, second-order, fit G_XX 97.6 % / G_YY 96.9 %"
        );
        p.mark_edited(FieldKey::ForceConstant);
        p.mark_edited(FieldKey::ForceConstant);
        assert_eq!(p.edited, vec![FieldKey::ForceConstant]);
        assert!(p.describe().ends_with("; edited: Pair force constant k_F"));
        let m = JigModel {
            provenance: p.clone(),
            ..JigModel::thesis()
        };
        let back: JigModel = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        assert_eq!(back, m);
        assert!(m.same_numbers(&JigModel::thesis()));
        assert_eq!(m.matching_preset(), Some(PresetId::Thesis));
        // Hostile provenance: non-finite numbers and bloated names are refused.
        let mut bad = p.clone();
        if let Origin::Identified(id) = &mut bad.origin {
            id.channels[0].fit_percent = f64::NAN;
        }
        assert!(bad.validate().is_err());
        let mut bad = p;
        if let Origin::Identified(id) = &mut bad.origin {
            id.experiments[0] = "x".repeat(MAX_PROVENANCE_NAME + 1);
        }
        assert!(bad.validate().is_err());
        let mut bad = Provenance::default();
        bad.edited.push(FieldKey::Gain(7));
        assert!(bad.validate().is_err());
    }

    #[test]
    fn a_model_serialised_as_links_wrote_it_before_provenance_still_reads() {
        // The app's share links carried this object as `loop_model` before it moved here.
        let old = serde_json::to_value(JigModel::thesis()).unwrap();
        let mut obj = old.as_object().unwrap().clone();
        obj.remove("provenance");
        obj.remove("sensor");
        let back: JigModel = serde_json::from_value(serde_json::Value::Object(obj)).unwrap();
        assert_eq!(back.provenance.origin, Origin::Unknown);
        assert!(back.same_numbers(&JigModel::thesis()));
        assert_eq!(
            back.with_inferred_provenance().provenance,
            Provenance::preset(PresetId::Thesis)
        );
    }
}
