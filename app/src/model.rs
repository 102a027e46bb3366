//! The jig's model as the model panel edits it: a plain struct (no signals), serialised into
//! share links and sent to the worker, from which every loop panel (decouple, control,
//! analysis, jig, accelerometer) builds its [`ThesisLoop`].
//!
//! Two kinds of plant: the printed one (four second-order channels, eqs 5.5–5.8) or the
//! physical string (the 3-link pendulum of appendix B.2.2 from the string's properties).
//! Every number has a [`Field`] with its unit and range; the same table drives the panel's
//! inputs and the checks on a share link.

use serde::{Deserialize, Serialize};
use sim_core::closed_loop::{LoopReading, ThesisLoop};
use sim_core::control::thesis_table_5_6;
use sim_core::identify::jig::FIRST_PRINCIPLES_DAMPING_RATIO;
use sim_core::physics::beam::BeamProperties;
use sim_core::physics::electromagnet::{Coil, Driver};
use sim_core::presets::{PRINTED_CHANNELS, PRINTED_DECOUPLER};
use sim_core::{Lti, TransferFunction};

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

/// Everything the loop panels need to know about the jig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelParams {
    /// Which plant the loop uses.
    pub plant: PlantKind,
    /// G_XX, G_YX, G_XY, G_YY (the order of `sim_core::presets::printed_plants`): G_YX drives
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
}

/// The named starting points of the preset picker: (id, label).
pub const PRESETS: [(&str, &str); 3] = [
    ("thesis", "Thesis, as printed (eqs 5.5–5.8)"),
    ("uncoupled", "Thesis, cross channels removed"),
    (
        "first-principles",
        "First principles (the Table 5.1 string)",
    ),
];

impl Default for ModelParams {
    fn default() -> Self {
        Self::thesis()
    }
}

impl ModelParams {
    /// "Thesis, as printed": eqs 5.5–5.8, Table 3.1, eq 5.12, 0.2 A bias (section 5.1.6).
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
        }
    }

    /// The preset `id` of [`PRESETS`], with the decoupler it comes with.
    pub fn preset(id: &str) -> Result<(Self, &'static str), String> {
        let mut m = Self::thesis();
        match id {
            "thesis" => Ok((m, "printed")),
            "uncoupled" => {
                for k in [1, 2] {
                    m.channels[k].gain = 0.0;
                }
                Ok((m, "none"))
            }
            "first-principles" => {
                m.plant = PlantKind::Physical;
                Ok((m, "none"))
            }
            other => Err(format!("unknown preset “{other}”")),
        }
    }

    /// The preset this model is, if it is one unchanged.
    pub fn matching_preset(&self) -> Option<&'static str> {
        PRESETS
            .iter()
            .map(|(id, _)| *id)
            .find(|id| Self::preset(id).is_ok_and(|(m, _)| &m == self))
    }

    /// The loop of this model with the decoupler named `decoupler` ("printed": eq 5.13;
    /// "simple": eq 2.10 from this plant; "none") and Table 5.6's first controller on both
    /// axes (callers put in their own).
    pub fn loop_template(&self, decoupler: &str) -> Result<ThesisLoop, String> {
        self.validate()?;
        let e = |e: sim_core::SimError| e.to_string();
        let controller = thesis_table_5_6()[0].controller;
        let mut lp = match self.plant {
            PlantKind::Printed => {
                let tf = |c: &Channel| {
                    TransferFunction::second_order(c.gain, c.damping_per_s, c.stiffness_per_s2)
                };
                let [a, b, c, d] = &self.channels;
                let mut lp = ThesisLoop::thesis(controller).map_err(e)?;
                lp.plant = [
                    tf(a).map_err(e)?,
                    tf(b).map_err(e)?,
                    tf(c).map_err(e)?,
                    tf(d).map_err(e)?,
                ];
                lp.coils = self.coils;
                lp.reading.force_per_control_current_n_per_a =
                    self.force_per_control_current_n_per_a;
                lp
            }
            PlantKind::Physical => ThesisLoop::physical(
                &self.beam,
                self.damping_ratio,
                self.force_per_control_current_n_per_a,
                self.coils,
                controller,
            )
            .map_err(e)?,
        };
        lp.decoupler = match decoupler {
            "none" => [[1.0, 0.0], [0.0, 1.0]],
            "simple" => {
                let g = lp.plant_ss().map_err(e)?;
                sim_core::decouple::static_decoupler(sim_core::decouple::StaticForm::Simple, &g)
                    .map_err(e)?
            }
            _ => PRINTED_DECOUPLER,
        };
        Ok(lp)
    }

    /// The value of field `key` in SI units.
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
    pub fn validate(&self) -> Result<(), String> {
        for f in fields() {
            let v = self.get(f.key);
            if !(v.is_finite() && (f.min_si()..=f.max_si()).contains(&v)) {
                return Err(format!(
                    "{} = {} {} is outside {}…{} {}",
                    f.label,
                    v / f.scale,
                    f.unit,
                    f.min,
                    f.max,
                    f.unit
                ));
            }
        }
        if self.bias_current_a >= self.driver_max_current_a {
            return Err("the bias current must be below the driver's largest current".into());
        }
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

impl ModelParams {
    /// The summary of the model's X axis (the loop's plant) beside the string's beam theory.
    pub fn summary(&self) -> Result<ModelSummary, String> {
        let e = |e: sim_core::SimError| e.to_string();
        let lp = self.loop_template("none")?;
        let g = &lp.plant[0];
        let mode = g
            .poles()
            .map_err(e)?
            .into_iter()
            .filter(|p| p.im > 0.0)
            .min_by(|a, b| a.norm().total_cmp(&b.norm()));
        let dc_gain_m_per_a = g.dc_gain().map_err(e)?[(0, 0)] / lp.reading.plant_output_per_m;
        Ok(ModelSummary {
            first_mode_hz: mode.map(|p| p.norm() / std::f64::consts::TAU),
            first_mode_damping_ratio: mode.map(|p| -p.re / p.norm()),
            dc_gain_m_per_a,
            implied_stiffness_n_per_m: self.force_per_control_current_n_per_a / dc_gain_m_per_a,
            string_stiffness_n_per_m: self.beam.static_tip_stiffness_n_m(),
            string_first_mode_hz: sim_core::physics::beam::cantilever_modes(&self.beam, 1)
                .ok()
                .and_then(|m| m.first().map(|m| m.freq_hz)),
        })
    }
}

/// Names of the model's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
    pub id: String,
    /// Label.
    pub label: String,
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
    pub fn min_si(&self) -> f64 {
        self.min * self.scale
    }

    /// Largest value, SI.
    pub fn max_si(&self) -> f64 {
        self.max * self.scale
    }

    /// A value typed in display units, checked, as SI.
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let t = text.trim();
        let v: f64 = t
            .parse()
            .map_err(|_| format!("{}: “{t}” is not a number", self.label))?;
        if !(v.is_finite() && (self.min..=self.max).contains(&v)) {
            return Err(format!(
                "{} must lie between {} and {} {}",
                self.label, self.min, self.max, self.unit
            ));
        }
        Ok(v * self.scale)
    }
}

/// Every editable number of the model, in the panel's order.
pub fn fields() -> Vec<Field> {
    let f = |key, group, id: String, label: String, unit, scale, min, max| Field {
        key,
        group,
        id,
        label,
        unit,
        scale,
        min,
        max,
    };
    let mut out = Vec::new();
    for (k, name) in ["G_XX", "G_YX", "G_XY", "G_YY"].iter().enumerate() {
        let id = name.to_lowercase().replace('_', "");
        out.push(f(
            FieldKey::Gain(k),
            Group::Channels,
            format!("{id}-gain"),
            format!("{name} gain"),
            "mm·s⁻²/A",
            1.0,
            -1e5,
            1e5,
        ));
        out.push(f(
            FieldKey::Damping(k),
            Group::Channels,
            format!("{id}-c"),
            format!("{name} damping c"),
            "s⁻¹",
            1.0,
            0.0,
            100.0,
        ));
        out.push(f(
            FieldKey::Stiffness(k),
            Group::Channels,
            format!("{id}-w2"),
            format!("{name} ωn²"),
            "s⁻²",
            1.0,
            0.0,
            1e5,
        ));
    }
    let s = Group::String;
    out.push(f(
        FieldKey::Length,
        s,
        "length".into(),
        "Length L".into(),
        "mm",
        1e-3,
        20.0,
        400.0,
    ));
    out.push(f(
        FieldKey::Diameter,
        s,
        "diameter".into(),
        "Diameter d".into(),
        "mm",
        1e-3,
        0.1,
        3.0,
    ));
    out.push(f(
        FieldKey::Youngs,
        s,
        "youngs".into(),
        "Young's modulus E".into(),
        "GPa",
        1e9,
        1.0,
        400.0,
    ));
    out.push(f(
        FieldKey::Density,
        s,
        "density".into(),
        "Density ρ".into(),
        "kg/m³",
        1.0,
        500.0,
        25000.0,
    ));
    out.push(f(
        FieldKey::TipMass,
        s,
        "tip-mass".into(),
        "Tip mass M".into(),
        "g",
        1e-3,
        0.1,
        100.0,
    ));
    out.push(f(
        FieldKey::TipInertia,
        s,
        "tip-inertia".into(),
        "Tip rotary inertia J".into(),
        "g·mm²",
        1e-9,
        0.0,
        1e5,
    ));
    out.push(f(
        FieldKey::DampingRatio,
        s,
        "zeta".into(),
        "First-mode damping ratio ζ".into(),
        "–",
        1.0,
        0.001,
        0.9,
    ));
    let a = Group::Actuators;
    for (k, name) in ["E₁ (+X)", "E₂ (−X)", "E₃ (+Y)", "E₄ (−Y)"]
        .iter()
        .enumerate()
    {
        out.push(f(
            FieldKey::Resistance(k),
            a,
            format!("coil{}-r", k + 1),
            format!("{name} resistance R"),
            "Ω",
            1.0,
            0.1,
            100.0,
        ));
        out.push(f(
            FieldKey::Inductance(k),
            a,
            format!("coil{}-l", k + 1),
            format!("{name} inductance L"),
            "mH",
            1e-3,
            0.1,
            1000.0,
        ));
    }
    out.push(f(
        FieldKey::ForceConstant,
        a,
        "kf".into(),
        "Pair force constant k_F".into(),
        "N/A",
        1.0,
        0.001,
        1.0,
    ));
    out.push(f(
        FieldKey::Bias,
        a,
        "bias".into(),
        "Bias current i_b".into(),
        "A",
        1.0,
        0.0,
        0.9,
    ));
    out.push(f(
        FieldKey::DriverMax,
        a,
        "driver-max".into(),
        "Driver limit".into(),
        "A",
        1.0,
        0.1,
        5.0,
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_the_thesis_one_is_the_printed_loop() {
        for (id, _) in PRESETS {
            let (m, dec) = ModelParams::preset(id).unwrap();
            m.validate().unwrap();
            assert_eq!(m.matching_preset(), Some(id));
            m.loop_template(dec).unwrap();
        }
        let (m, dec) = ModelParams::preset("thesis").unwrap();
        let lp = m.loop_template(dec).unwrap();
        let printed = ThesisLoop::thesis(thesis_table_5_6()[0].controller).unwrap();
        assert_eq!(lp, printed);
        let (m, dec) = ModelParams::preset("first-principles").unwrap();
        let fp = ThesisLoop::first_principles(thesis_table_5_6()[0].controller).unwrap();
        assert_eq!(m.loop_template(dec).unwrap(), fp);
        assert!(ModelParams::preset("nope").is_err());
    }

    #[test]
    fn every_field_reads_back_what_was_set_and_checks_its_range() {
        let (mut m, _) = ModelParams::preset("thesis").unwrap();
        let fs = fields();
        // Every key is distinct, so each input edits its own number.
        for (i, a) in fs.iter().enumerate() {
            assert!(fs[i + 1..].iter().all(|b| b.key != a.key && b.id != a.id));
            // The preset's value lies in range.
            let v = m.get(a.key);
            assert!(v >= a.min_si() && v <= a.max_si(), "{} = {v}", a.label);
        }
        for f in &fs {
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
        let (mut m, _) = ModelParams::preset("thesis").unwrap();
        m.beam.length_m = 5.0;
        assert!(m.validate().unwrap_err().contains("Length"));
        m.beam.length_m = f64::NAN;
        assert!(m.validate().is_err());
        let (mut m, _) = ModelParams::preset("thesis").unwrap();
        m.bias_current_a = 0.8;
        m.driver_max_current_a = 0.5;
        assert!(m.validate().is_err());
    }

    #[test]
    fn the_summary_compares_the_plant_with_beam_theory() {
        let s = ModelParams::thesis().summary().unwrap();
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
        let (fp, _) = ModelParams::preset("first-principles").unwrap();
        let p = fp.summary().unwrap();
        assert!(
            p.implied_stiffness_n_per_m > k && p.implied_stiffness_n_per_m < 2.0 * k,
            "{} vs {k}",
            p.implied_stiffness_n_per_m
        );
    }

    #[test]
    fn every_field_at_either_end_of_its_range_gives_numbers_or_messages() {
        // A user may push any number to its limit: the summary, the loop, its evaluation and
        // the instrument either work or say why, and nothing they return is NaN.
        for plant in [PlantKind::Printed, PlantKind::Physical] {
            for f in fields() {
                for end in [f.min_si(), f.max_si()] {
                    let mut m = ModelParams::thesis();
                    m.plant = plant;
                    m.set(f.key, end);
                    if m.validate().is_err() {
                        continue; // e.g. a bias above the driver's limit: refused as typed
                    }
                    if let Ok(s) = m.summary() {
                        assert!(!s.implied_stiffness_n_per_m.is_nan(), "{}", f.label);
                    }
                    let key = crate::LoopKey {
                        model: m.clone(),
                        ..crate::LoopKey::thesis("iae", "none", &crate::lab::START)
                    };
                    if let Ok(l) = crate::LoopEval::compute(&key) {
                        assert!(!l.evaluation.cost.is_nan(), "{} = {end}", f.label);
                    }
                }
            }
        }
    }

    #[test]
    fn edits_reach_the_loop() {
        let (mut m, dec) = ModelParams::preset("thesis").unwrap();
        m.channels[0].stiffness_per_s2 = 300.0;
        m.coils[1].inductance_h = 0.1;
        m.force_per_control_current_n_per_a = 0.05;
        let lp = m.loop_template(dec).unwrap();
        assert_eq!(lp.plant[0].den().to_descending(), vec![1.0, 0.4902, 300.0]);
        assert_eq!(lp.coils[1].inductance_h, 0.1);
        assert_eq!(lp.reading.force_per_control_current_n_per_a, 0.05);
        m.plant = PlantKind::Physical;
        m.beam.length_m = 0.1;
        let a = m.loop_template("none").unwrap();
        m.beam.length_m = 0.2;
        let b = m.loop_template("none").unwrap();
        assert_ne!(a.plant[0], b.plant[0]);
        // "simple" decouples the plant it is given: an uncoupled plant gets the identity.
        let (u, _) = ModelParams::preset("uncoupled").unwrap();
        let d = u.loop_template("simple").unwrap().decoupler;
        assert_eq!(d, [[1.0, 0.0], [0.0, 1.0]]);
    }
}
