//! The thesis's two-axis closed loop (figure 5.7) under a documented loop reading: per-axis
//! lead-lag controllers (eq 4.4) → static decoupler (eq 5.13) → push-pull coil pairs (eqs
//! 3.28, 4.13) → the 2×2 plant (eqs 5.5–5.8), disturbance forces at the plant input, the
//! position sensor in the feedback path.
//!
//! # The loop reading
//! The thesis never states the units of G's input and output or what the controller's output
//! is physically. Read literally (y = G·(D·C·e + d) with SI everywhere), every Table 5.6
//! controller gives an unstable loop. The reading used here, [`LoopReading::documented`]:
//! - G (eqs 5.5–5.8) maps the control current i_c (A) to the tip displacement in **mm**: it
//!   was identified from current steps (section 5.1.1), and its DC gain of 18.7 mm/A puts a
//!   1 A step well inside the 40 mm aperture (18.7 m/A or m/N would not be physical);
//! - the controller acts on the error in metres (SI) and its output is the driver's current
//!   demand in A; each coil's current follows its demand through the coil's own RL lag,
//!   i = R/(Ls + R)·i_demand (eq 3.28, Table 3.1), and the driver saturates at ±1 A per coil;
//! - with eq 4.13 a pair carries i_b ± i_c, so the axis's control current is (i₁ − i₂)/2;
//! - the actuator's sign is inside G (it was identified from current to displacement), so a
//!   positive control current moves the tip in +x;
//! - a disturbance force d enters at G's input as the equivalent current d/k_F, with
//!   k_F = 2 × 0.023 N/A from the push-pull pair of eq 5.12.
//!
//! The reading is a choice among unit conventions, not a fitted number: `examples/loop_readings`
//! prints how many Table 5.6 controllers each alternative stabilises.

use crate::analysis::discrete::{margins_discrete, step_info_discrete};
use crate::analysis::margins::{margins_ss, Margins};
use crate::analysis::{step_info, StepInfoOptions};
use crate::control::digital::{sample_time_s, DiscreteController, Discretisation};
use crate::control::{LeadLag, Pid};
use crate::error::{ensure_finite, Result, SimError};
use crate::lti::interconnect::Interconnect;
use crate::lti::ss::StateSpace;
use crate::lti::tf::TransferFunction;
use crate::lti::{Continuous, Discrete, Lti, TimeDomain};
use crate::physics::electromagnet::{Coil, Driver};
use crate::physics::sensor::{NoiseSource, PositionSensor};
use crate::sim::SimWorkspace;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// What the loop's signals mean physically (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoopReading {
    /// Units of G's output per metre of tip displacement (1000: G gives mm).
    pub plant_output_per_m: f64,
    /// Whether each coil's current follows its demand through the RL lag (eq 3.28).
    pub coil_lag: bool,
    /// Force per unit control current of a push-pull pair, N/A (2 × 0.023 from eq 5.12).
    pub force_per_control_current_n_per_a: f64,
}

impl LoopReading {
    /// The reading this project documents for the printed preset.
    pub fn documented() -> Self {
        Self {
            plant_output_per_m: 1000.0,
            coil_lag: true,
            force_per_control_current_n_per_a: 0.046,
        }
    }

    /// Checks that the reading's numbers are usable.
    pub fn validate(&self) -> Result<()> {
        ensure_finite(
            "loop reading",
            [
                self.plant_output_per_m,
                self.force_per_control_current_n_per_a,
            ]
            .iter(),
        )?;
        if self.plant_output_per_m <= 0.0 || self.force_per_control_current_n_per_a == 0.0 {
            return Err(SimError::InvalidArgument(
                "the plant's output scale must be positive and the force constant non-zero".into(),
            ));
        }
        Ok(())
    }
}

/// The disturbance force on the tip when the frame accelerates by `accel_m_s2`: in the
/// frame's coordinates the tip body feels the inertial force F = −M·a (Newton's second law,
/// the relation eq 1.2 inverts to read the acceleration from the control force).
pub fn frame_acceleration_force_n(tip_mass_kg: f64, accel_m_s2: f64) -> Result<f64> {
    ensure_finite("frame acceleration", [tip_mass_kg, accel_m_s2].iter())?;
    if tip_mass_kg <= 0.0 {
        return Err(SimError::InvalidArgument(
            "the tip mass must be positive".into(),
        ));
    }
    Ok(-tip_mass_kg * accel_m_s2)
}

/// The frame acceleration read from the steady control current of an axis that holds the
/// tip still: the actuator force k_F·i_c balances the inertial force, so a = k_F·i_c/M (the
/// linear counterpart of eq 1.2, a = K_p i_c²/M).
pub fn acceleration_from_control_current_m_s2(
    reading: &LoopReading,
    tip_mass_kg: f64,
    control_current_a: f64,
) -> Result<f64> {
    reading.validate()?;
    ensure_finite("control current", [tip_mass_kg, control_current_a].iter())?;
    if tip_mass_kg <= 0.0 {
        return Err(SimError::InvalidArgument(
            "the tip mass must be positive".into(),
        ));
    }
    Ok(reading.force_per_control_current_n_per_a * control_current_a / tip_mass_kg)
}

/// A controller on one axis: the lead-lag of eq 4.4 or a PID.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Controller {
    /// Eq 4.4.
    LeadLag(LeadLag),
    /// PID with a filtered derivative.
    Pid(Pid),
}

impl Controller {
    /// Its transfer function (error in m → current demand in A).
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        match self {
            Controller::LeadLag(c) => c.transfer_function(),
            Controller::Pid(c) => c.transfer_function(),
        }
    }
}

impl From<LeadLag> for Controller {
    fn from(c: LeadLag) -> Self {
        Controller::LeadLag(c)
    }
}

impl From<Pid> for Controller {
    fn from(c: Pid) -> Self {
        Controller::Pid(c)
    }
}

/// The two-axis loop of figure 5.7.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThesisLoop {
    /// The plant channels in the order of [`crate::jig::presets::printed_plants`] (built from a
    /// model by [`crate::jig::JigModel::thesis_loop`]):
    /// [G_XX, G_YX, G_XY, G_YY]; G = [[G_XX, G_XY], [G_YX, G_YY]] (rows outputs, columns
    /// inputs), the convention eq 2.10 needs.
    pub plant: [TransferFunction; 4],
    /// Static decoupler D (eq 2.10), demands w = D·v.
    pub decoupler: [[f64; 2]; 2],
    /// Controllers of the X and Y axes.
    pub controllers: [Controller; 2],
    /// Coils +X, −X, +Y, −Y (Table 3.1).
    pub coils: [Coil; 4],
    /// The reading.
    pub reading: LoopReading,
}

/// Settings of a sampled-data run of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunOptions {
    /// Length of the run, s.
    pub duration_s: f64,
    /// Disturbance force steps (X, Y) applied at t = 0, N.
    pub disturbance_n: (f64, f64),
    /// Bias current of every coil, A (eq 4.13; 0.2 A in section 5.1.6).
    pub bias_a: f64,
    /// The drivers.
    pub driver: Driver,
    /// The sensor; its sample rate is the controller's.
    pub sensor: PositionSensor,
    /// Seed of the sensor noise.
    pub noise_seed: u64,
    /// Plant samples per controller sample (the output's resolution).
    pub substeps: usize,
    /// How the controllers are discretised at the sensor's rate (ZOH unless chosen).
    #[serde(default)]
    pub controller_discretisation: Discretisation,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            duration_s: 10.0,
            disturbance_n: (0.03, 0.0),
            bias_a: 0.2,
            driver: Driver::default(),
            sensor: PositionSensor::default(),
            noise_seed: 1,
            substeps: 10,
            controller_discretisation: Discretisation::Zoh,
        }
    }
}

/// The record of a sampled-data run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopRun {
    /// Time, s (plant resolution).
    pub t_s: Vec<f64>,
    /// True tip X, m.
    pub x_m: Vec<f64>,
    /// True tip Y, m.
    pub y_m: Vec<f64>,
    /// Control currents (i₁ − i₂)/2 of the X and Y pairs, A.
    pub control_current_a: Vec<(f64, f64)>,
    /// Samples at which at least one coil's demand was clipped by its driver.
    pub saturated_samples: usize,
    /// Samples at which the LED was outside the aperture (the last reading was held).
    pub lost_samples: usize,
    /// First time the LED left the aperture, s.
    pub first_lost_s: Option<f64>,
    /// Controller samples taken.
    pub samples: usize,
}

impl ThesisLoop {
    /// The same loop with the axes uncoupled: the cross plants removed and no decoupler, so
    /// each axis is its own SISO loop C·lag·G_XX (or G_YY).
    pub fn without_coupling(&self) -> Result<Self> {
        let zero = TransferFunction::from_coeffs(&[0.0], &[1.0])?;
        let mut out = self.clone();
        out.plant[1] = zero.clone();
        out.plant[2] = zero;
        out.decoupler = [[1.0, 0.0], [0.0, 1.0]];
        Ok(out)
    }

    fn validate(&self) -> Result<()> {
        self.reading.validate()?;
        ensure_finite("decoupler", self.decoupler.iter().flatten())?;
        for c in &self.coils {
            c.validate()?;
        }
        Ok(())
    }

    /// The plant as one 2×2 state space, inputs (i_cx, i_cy) A, outputs in G's units.
    pub fn plant_ss(&self) -> Result<StateSpace<Continuous>> {
        let [gxx, gyx, gxy, gyy] = &self.plant;
        let mut ic = Interconnect::new(Continuous);
        ic.input("u_x")?.input("u_y")?;
        // Eq 2.10's D₁₂ = −G_XY(0)/G_XX(0) decouples G·D only if G_XY is row X, column Y:
        // G_XY (eq 5.6) drives output X from input Y, G_YX (eq 5.7) output Y from input X.
        ic.block("Gxx", gxx.to_ss()?, &["u_x"], &["xx"])?;
        ic.block("Gxy", gxy.to_ss()?, &["u_y"], &["xy"])?;
        ic.block("Gyx", gyx.to_ss()?, &["u_x"], &["yx"])?;
        ic.block("Gyy", gyy.to_ss()?, &["u_y"], &["yy"])?;
        ic.sum("y_x", &[("xx", 1.0), ("xy", 1.0)])?;
        ic.sum("y_y", &[("yx", 1.0), ("yy", 1.0)])?;
        ic.build(&["y_x", "y_y"])
    }

    /// The coil lag R/(Ls + R) of coil k (or 1 without the lag).
    fn coil_lag(&self, k: usize) -> Result<StateSpace<Continuous>> {
        let c = &self.coils[k];
        if self.reading.coil_lag {
            TransferFunction::from_coeffs(&[c.resistance_ohm], &[c.inductance_h, c.resistance_ohm])?
                .to_ss()
        } else {
            TransferFunction::from_coeffs(&[1.0], &[1.0])?.to_ss()
        }
    }

    /// The linear closed loop (bias currents cancel in eq 4.13 and the drivers never
    /// saturate). Inputs (d_x, d_y) in N; outputs (x, y) in m and the control currents
    /// (i_cx, i_cy) in A.
    pub fn linear(&self) -> Result<StateSpace<Continuous>> {
        self.validate()?;
        let r = self.reading;
        let mut ic = Interconnect::new(Continuous);
        ic.input("d_x")?.input("d_y")?;
        ic.sum("x_m", &[("g_x", 1.0 / r.plant_output_per_m)])?;
        ic.sum("y_m", &[("g_y", 1.0 / r.plant_output_per_m)])?;
        ic.sum("e_x", &[("x_m", -1.0)])?;
        ic.sum("e_y", &[("y_m", -1.0)])?;
        ic.block(
            "C_x",
            self.controllers[0].transfer_function()?.to_ss()?,
            &["e_x"],
            &["v_x"],
        )?;
        ic.block(
            "C_y",
            self.controllers[1].transfer_function()?.to_ss()?,
            &["e_y"],
            &["v_y"],
        )?;
        let dec = DMatrix::from_fn(2, 2, |i, j| self.decoupler[i][j]);
        ic.gain("D", dec, &["v_x", "v_y"], &["w_x", "w_y"])?;
        // Eq 4.13: the pair carries i_b ± w; the control current is (i₁ − i₂)/2.
        ic.block("L1", self.coil_lag(0)?, &["w_x"], &["a1"])?;
        ic.block("L2", self.coil_lag(1)?, &["w_x"], &["a2"])?;
        ic.block("L3", self.coil_lag(2)?, &["w_y"], &["a3"])?;
        ic.block("L4", self.coil_lag(3)?, &["w_y"], &["a4"])?;
        ic.sum("i_cx", &[("a1", 0.5), ("a2", 0.5)])?;
        ic.sum("i_cy", &[("a3", 0.5), ("a4", 0.5)])?;
        let kf = r.force_per_control_current_n_per_a;
        ic.sum("p_x", &[("i_cx", 1.0), ("d_x", 1.0 / kf)])?;
        ic.sum("p_y", &[("i_cy", 1.0), ("d_y", 1.0 / kf)])?;
        ic.block("G", self.plant_ss()?, &["p_x", "p_y"], &["g_x", "g_y"])?;
        ic.build(&["x_m", "y_m", "i_cx", "i_cy"])
    }

    /// The loop gain of one axis (0: X, 1: Y) broken at that axis's controller output, with
    /// the other axis's loop closed: L(s) = C(s)·P_eff(s), P_eff = P_ii − P_ij C P_ji/(1 + C P_jj),
    /// where P is the open loop from the controllers' outputs to (x, y) (decoupler, coils and
    /// plant included). In the negative-feedback convention of `margin`: the axis's closed loop
    /// is L/(1 + L), and its margins are this loop's gain, phase and delay margins.
    pub fn axis_loop_gain(&self, axis: usize) -> Result<StateSpace<Continuous>> {
        let ctrls = [
            self.controllers[0].transfer_function()?.to_ss()?,
            self.controllers[1].transfer_function()?.to_ss()?,
        ];
        axis_loop_gain_of(Continuous, self.open_loop()?, ctrls, axis)
    }

    /// The plant one axis's controller sees (0: X, 1: Y), from its output to the axis's
    /// deflection with the other axis's loop closed: P_eff = P_ii − P_ij C_j P_ji/(1 + C_j P_jj)
    /// ([`ThesisLoop::axis_loop_gain`] is C_i·P_eff). The Gang of Four of the axis is that of
    /// P_eff and C_i (`analysis::loop_shape`).
    pub fn axis_plant(&self, axis: usize) -> Result<StateSpace<Continuous>> {
        let other = self.controllers[(1 + axis) % 2]
            .transfer_function()?
            .to_ss()?;
        axis_plant_of(Continuous, self.open_loop()?, other, axis)
    }

    /// The discrete controllers of both axes at sample time `dt_s`.
    pub fn discrete_controllers(
        &self,
        dt_s: f64,
        method: Discretisation,
    ) -> Result<[DiscreteController; 2]> {
        Ok([
            DiscreteController::new(&self.controllers[0].transfer_function()?, dt_s, method)?,
            DiscreteController::new(&self.controllers[1].transfer_function()?, dt_s, method)?,
        ])
    }

    /// The sampled-data loop at sample time `dt_s`: the open loop of [`ThesisLoop::open_loop`]
    /// discretised exactly by ZOH (the controllers' outputs and the disturbance steps are held
    /// between samples, so at the sample instants this is exact), closed through the discrete
    /// controllers. Inputs (d_x, d_y) in N; outputs (x, y) in m and (i_cx, i_cy) in A at the
    /// sample instants. The sensor reading at sample k sets the demand held over [kT, (k+1)T),
    /// as in [`ThesisLoop::run`] (no extra computation delay).
    pub fn sampled_linear(
        &self,
        dt_s: f64,
        method: Discretisation,
    ) -> Result<StateSpace<Discrete>> {
        let domain = Discrete { dt_s };
        let open = self.open_loop()?.c2d_zoh(dt_s)?;
        let ctrls = self.discrete_controllers(dt_s, method)?;
        let mut ic = Interconnect::new(domain);
        ic.input("d_x")?.input("d_y")?;
        ic.block(
            "P",
            open,
            &["v_x", "v_y", "d_x", "d_y"],
            &["x_m", "y_m", "i_cx", "i_cy"],
        )?;
        ic.sum("e_x", &[("x_m", -1.0)])?;
        ic.sum("e_y", &[("y_m", -1.0)])?;
        ic.block("C_x", ctrls[0].to_ss()?, &["e_x"], &["v_x"])?;
        ic.block("C_y", ctrls[1].to_ss()?, &["e_y"], &["v_y"])?;
        ic.build(&["x_m", "y_m", "i_cx", "i_cy"])
    }

    /// The sampled-data loop gain of one axis, as [`ThesisLoop::axis_loop_gain`] in z.
    pub fn sampled_axis_loop_gain(
        &self,
        axis: usize,
        dt_s: f64,
        method: Discretisation,
    ) -> Result<StateSpace<Discrete>> {
        let open = self.open_loop()?.c2d_zoh(dt_s)?;
        let [cx, cy] = self.discrete_controllers(dt_s, method)?;
        axis_loop_gain_of(Discrete { dt_s }, open, [cx.to_ss()?, cy.to_ss()?], axis)
    }

    /// The loop re-evaluated in sampled-data form at `opts.rate_hz` beside the continuous loop:
    /// per-axis margins, the X settling time after a d_x step, and the warnings of
    /// [`RateWarning`].
    pub fn sampled_data(&self, opts: &SampledDataOptions) -> Result<SampledDataReport> {
        let dt = sample_time_s(opts.rate_hz)?;
        if !(opts.horizon_s.is_finite() && opts.horizon_s > 0.0 && opts.horizon_s / dt <= 1e6) {
            return Err(SimError::InvalidArgument(
                "the horizon must be positive and at most 10⁶ samples".into(),
            ));
        }
        let controllers = self.discrete_controllers(dt, opts.method)?;
        let cl = self.linear()?;
        let stable_c = cl.is_stable()?;
        let margins_c = [
            margins_ss(&self.axis_loop_gain(0)?)?,
            margins_ss(&self.axis_loop_gain(1)?)?,
        ];
        let settling_c = if stable_c {
            // The grid only brackets the crossings; step_info refines them on the exact
            // response.
            let samples = ((opts.horizon_s / dt).round() as usize).clamp(1000, 100_000);
            step_info(
                &cl,
                0,
                0,
                opts.horizon_s,
                samples,
                StepInfoOptions::default(),
            )?
            .settling_time_s
        } else {
            None
        };
        let cld = self.sampled_linear(dt, opts.method)?;
        let stable_d = cld.is_stable()?;
        let margins_d = [
            margins_discrete(&self.sampled_axis_loop_gain(0, dt, opts.method)?)?,
            margins_discrete(&self.sampled_axis_loop_gain(1, dt, opts.method)?)?,
        ];
        let settling_d = if stable_d {
            let samples = ((opts.horizon_s / dt).round() as usize + 1).max(2);
            step_info_discrete(&cld, 0, 0, samples, StepInfoOptions::default())?.settling_time_s
        } else {
            None
        };
        let crossover_hz = margins_c
            .iter()
            .flat_map(|m| m.gain_crossings.iter())
            .map(|g| g.omega_rad_s / (2.0 * std::f64::consts::PI))
            .filter(|f| f.is_finite())
            .fold(None, |acc: Option<f64>, f| {
                Some(acc.map_or(f, |a| a.max(f)))
            });
        let continuous = LoopFigures {
            stable: stable_c,
            margins: margins_c,
            settling_time_s: settling_c,
        };
        let sampled = LoopFigures {
            stable: stable_d,
            margins: margins_d,
            settling_time_s: settling_d,
        };
        let warnings = RateWarning::judge(opts.rate_hz, crossover_hz, &continuous, &sampled);
        Ok(SampledDataReport {
            rate_hz: opts.rate_hz,
            method: opts.method,
            controllers,
            crossover_hz,
            continuous,
            sampled,
            warnings,
        })
    }

    /// The loop opened at the controllers: inputs (v_x, v_y) — the controllers' outputs, A —
    /// and (d_x, d_y) in N; outputs (x, y) in m and (i_cx, i_cy) in A. Closing it with
    /// v = C(s)·(−x, −y) gives [`ThesisLoop::linear`].
    pub fn open_loop(&self) -> Result<StateSpace<Continuous>> {
        self.validate()?;
        let r = self.reading;
        let mut ic = Interconnect::new(Continuous);
        ic.input("v_x")?.input("v_y")?.input("d_x")?.input("d_y")?;
        ic.sum("x_m", &[("g_x", 1.0 / r.plant_output_per_m)])?;
        ic.sum("y_m", &[("g_y", 1.0 / r.plant_output_per_m)])?;
        let dec = DMatrix::from_fn(2, 2, |i, j| self.decoupler[i][j]);
        ic.gain("D", dec, &["v_x", "v_y"], &["w_x", "w_y"])?;
        ic.block("L1", self.coil_lag(0)?, &["w_x"], &["a1"])?;
        ic.block("L2", self.coil_lag(1)?, &["w_x"], &["a2"])?;
        ic.block("L3", self.coil_lag(2)?, &["w_y"], &["a3"])?;
        ic.block("L4", self.coil_lag(3)?, &["w_y"], &["a4"])?;
        ic.sum("i_cx", &[("a1", 0.5), ("a2", 0.5)])?;
        ic.sum("i_cy", &[("a3", 0.5), ("a4", 0.5)])?;
        let kf = r.force_per_control_current_n_per_a;
        ic.sum("p_x", &[("i_cx", 1.0), ("d_x", 1.0 / kf)])?;
        ic.sum("p_y", &[("i_cy", 1.0), ("d_y", 1.0 / kf)])?;
        ic.block("G", self.plant_ss()?, &["p_x", "p_y"], &["g_x", "g_y"])?;
        ic.build(&["x_m", "y_m", "i_cx", "i_cy"])
    }

    /// Plant and coils in continuous time: inputs (coil demands 1–4 in A, d_x, d_y in N),
    /// outputs (x, y in m, coil currents 1–4 in A). Without the coil lag a coil's current is
    /// its demand.
    fn plant_with_coils(&self) -> Result<StateSpace<Continuous>> {
        let r = self.reading;
        let mut ic = Interconnect::new(Continuous);
        for name in ["c1", "c2", "c3", "c4", "d_x", "d_y"] {
            ic.input(name)?;
        }
        for (k, (dem, out)) in [("c1", "i1"), ("c2", "i2"), ("c3", "i3"), ("c4", "i4")]
            .into_iter()
            .enumerate()
        {
            ic.block(&format!("L{k}"), self.coil_lag(k)?, &[dem], &[out])?;
        }
        let kf = r.force_per_control_current_n_per_a;
        ic.sum("p_x", &[("i1", 0.5), ("i2", -0.5), ("d_x", 1.0 / kf)])?;
        ic.sum("p_y", &[("i3", 0.5), ("i4", -0.5), ("d_y", 1.0 / kf)])?;
        ic.block("G", self.plant_ss()?, &["p_x", "p_y"], &["g_x", "g_y"])?;
        ic.sum("x_m", &[("g_x", 1.0 / r.plant_output_per_m)])?;
        ic.sum("y_m", &[("g_y", 1.0 / r.plant_output_per_m)])?;
        ic.build(&["x_m", "y_m", "i1", "i2", "i3", "i4"])
    }

    /// A sampled-data run with the loop's nonlinearities: the sensor samples, quantises and
    /// loses the LED outside its aperture (the last reading is then held, and counted), the
    /// controllers run in discrete time (their difference equations at the sensor's rate, by
    /// `opts.controller_discretisation`), each coil's
    /// demand i_b ± w is clipped by its driver, and the plant and coils are integrated
    /// exactly (ZOH) between samples. Coils start carrying the bias current, the plant at rest.
    pub fn run(&self, opts: &RunOptions) -> Result<LoopRun> {
        self.validate()?;
        opts.sensor.validate()?;
        ensure_finite(
            "run options",
            [
                opts.duration_s,
                opts.disturbance_n.0,
                opts.disturbance_n.1,
                opts.bias_a,
            ]
            .iter(),
        )?;
        let dt = opts.sensor.dt_s();
        let steps = (opts.duration_s / dt).round();
        if !(opts.duration_s > 0.0 && steps <= 1e6) || opts.substeps == 0 || opts.substeps > 1000 {
            return Err(SimError::InvalidArgument(
                "a run needs a positive duration of at most 10⁶ samples and 1–1000 substeps".into(),
            ));
        }
        let steps = steps as usize;
        let h = dt / opts.substeps as f64;
        let plant = self.plant_with_coils()?.c2d_zoh(h)?;
        let ctrl = self.discrete_controllers(dt, opts.controller_discretisation)?;
        let mut pws = SimWorkspace::new(&plant);
        // The coils start at the bias: set their states through the steady state of the
        // discrete lag (x = i for the first-order realisation R/(Ls+R) → state gain 1/C).
        let x0 = self.initial_state(&plant, opts.bias_a)?;
        pws.set_state(&x0)?;
        let mut cws = [ctrl[0].state(), ctrl[1].state()];
        let mut noise = NoiseSource::new(opts.noise_seed);
        let n_out = steps * opts.substeps + 1;
        let mut run = LoopRun {
            t_s: Vec::with_capacity(n_out),
            x_m: Vec::with_capacity(n_out),
            y_m: Vec::with_capacity(n_out),
            control_current_a: Vec::with_capacity(n_out),
            saturated_samples: 0,
            lost_samples: 0,
            first_lost_s: None,
            samples: steps,
        };
        let u0 = [
            opts.bias_a,
            opts.bias_a,
            opts.bias_a,
            opts.bias_a,
            opts.disturbance_n.0,
            opts.disturbance_n.1,
        ];
        let mut y = pws.output(&plant, &u0).to_vec();
        let mut held = (0.0, 0.0);
        let record = |run: &mut LoopRun, t: f64, y: &[f64]| {
            run.t_s.push(t);
            run.x_m.push(y[0]);
            run.y_m.push(y[1]);
            run.control_current_a
                .push((0.5 * (y[2] - y[3]), 0.5 * (y[4] - y[5])));
        };
        record(&mut run, 0.0, &y);
        for k in 0..steps {
            let t = k as f64 * dt;
            let reading = opts.sensor.read((y[0], y[1]), (0.0, 0.0), &mut noise);
            match (reading.x_m, reading.y_m) {
                (Some(mx), Some(my)) => held = (mx, my),
                _ => {
                    run.lost_samples += 1;
                    run.first_lost_s.get_or_insert(t);
                }
            }
            let vx = ctrl[0].step(&mut cws[0], -held.0);
            let vy = ctrl[1].step(&mut cws[1], -held.1);
            let d = &self.decoupler;
            let (wx, wy) = (d[0][0] * vx + d[0][1] * vy, d[1][0] * vx + d[1][1] * vy);
            let demands = [
                opts.bias_a + wx,
                opts.bias_a - wx,
                opts.bias_a + wy,
                opts.bias_a - wy,
            ];
            let mut u = [0.0; 6];
            let mut clipped = false;
            for (slot, dem) in u.iter_mut().zip(demands) {
                let (c, sat) = opts.driver.saturate(dem);
                *slot = c;
                clipped |= sat;
            }
            if clipped {
                run.saturated_samples += 1;
            }
            u[4] = opts.disturbance_n.0;
            u[5] = opts.disturbance_n.1;
            for j in 0..opts.substeps {
                pws.step(&plant, &u);
                let out = pws.output(&plant, &u);
                y.copy_from_slice(out);
                if !y.iter().all(|v| v.is_finite()) {
                    return Err(SimError::Numerical("the loop's response overflowed".into()));
                }
                record(&mut run, t + (j + 1) as f64 * h, &y);
            }
        }
        Ok(run)
    }

    /// The plant state with every coil carrying `bias_a` in steady state and the tip at rest.
    fn initial_state(&self, plant: &StateSpace<Discrete>, bias_a: f64) -> Result<Vec<f64>> {
        // Steady state of x = A x + B u for u = (bias × 4, 0, 0): (I − A) x = B u. The plant
        // part sees (i₁ − i₂)/2 = 0, so only the coil states are non-zero.
        let n = plant.nstates();
        let mut u = DMatrix::zeros(6, 1);
        for k in 0..4 {
            u[(k, 0)] = bias_a;
        }
        let rhs = plant.b() * u;
        let m = DMatrix::identity(n, n) - plant.a();
        let x = m.lu().solve(&rhs).ok_or_else(|| {
            SimError::Numerical("the plant has a pole at z = 1 (no steady state)".into())
        })?;
        Ok(x.iter().copied().collect())
    }
}

/// The loop gain of one axis from the open loop `open` (inputs v_x, v_y, …; outputs x, y, …)
/// and the two controllers, in either time domain (see [`ThesisLoop::axis_loop_gain`]).
fn axis_loop_gain_of<T: TimeDomain>(
    domain: T,
    open: StateSpace<T>,
    ctrls: [StateSpace<T>; 2],
    axis: usize,
) -> Result<StateSpace<T>> {
    let [c0, c1] = ctrls;
    let (c_axis, c_other) = if axis == 0 { (c0, c1) } else { (c1, c0) };
    axis_interconnect(domain, open, c_other, axis, Some(c_axis))
}

/// P_eff of [`ThesisLoop::axis_plant`]: the open loop's axis `axis` with the other axis
/// closed through `c_other`.
fn axis_plant_of<T: TimeDomain>(
    domain: T,
    open: StateSpace<T>,
    c_other: StateSpace<T>,
    axis: usize,
) -> Result<StateSpace<T>> {
    axis_interconnect(domain, open, c_other, axis, None)
}

/// The open loop's axis `axis` from its controller's output, the other axis closed through
/// `c_other`, ending at the axis's deflection, or, with `c_axis`, at that controller's output
/// (the loop gain).
fn axis_interconnect<T: TimeDomain>(
    domain: T,
    open: StateSpace<T>,
    c_other: StateSpace<T>,
    axis: usize,
    c_axis: Option<StateSpace<T>>,
) -> Result<StateSpace<T>> {
    if axis > 1 {
        return Err(SimError::InvalidArgument(format!(
            "axis {axis}: 0 (X) or 1 (Y)"
        )));
    }
    let p = StateSpace::with_domain(
        open.a().clone(),
        open.b().columns(0, 2).into_owned(),
        open.c().rows(0, 2).into_owned(),
        open.d().view((0, 0), (2, 2)).into_owned(),
        domain,
    )?;
    let other = 1 - axis;
    let v = ["v_0", "v_1"];
    let y = ["y_0", "y_1"];
    let mut ic = Interconnect::new(domain);
    ic.input(v[axis])?;
    ic.block("P", p, &[v[0], v[1]], &[y[0], y[1]])?;
    ic.sum("e_o", &[(y[other], -1.0)])?;
    ic.block("C_o", c_other, &["e_o"], &[v[other]])?;
    match c_axis {
        Some(c) => {
            ic.block("C", c, &[y[axis]], &["l"])?;
            ic.build(&["l"])
        }
        None => ic.build(&[y[axis]]),
    }
}

/// What [`ThesisLoop::sampled_data`] evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampledDataOptions {
    /// The controller's sample rate, Hz (the thesis: the sensor's 100 Hz).
    pub rate_hz: f64,
    /// How the controllers are discretised.
    pub method: Discretisation,
    /// Horizon of the settling-time simulation, s.
    pub horizon_s: f64,
}

impl Default for SampledDataOptions {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            method: Discretisation::Tustin { prewarp_hz: None },
            horizon_s: 60.0,
        }
    }
}

/// Margins and settling of one form of the loop (continuous or sampled).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopFigures {
    /// Every closed-loop pole in the stability region (the whole two-axis loop).
    pub stable: bool,
    /// Margins of the X and Y loop gains, each with the other axis closed (frequencies in
    /// rad/s, delay margins in s).
    pub margins: [Margins; 2],
    /// 2% settling time of X after a d_x step (stepinfo's definition), s; `None` when
    /// unstable or not settled within the horizon.
    pub settling_time_s: Option<f64>,
}

/// Why a sample rate may be too slow for the loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RateWarning {
    /// The rate is below 10× the highest gain-crossover frequency of the continuous loop
    /// (the usual rule of thumb asks for 10–30×).
    BelowTenTimesCrossover {
        /// The sample rate, Hz.
        rate_hz: f64,
        /// The highest gain crossover of the two axes, Hz.
        crossover_hz: f64,
    },
    /// The continuous loop is stable, the sampled one is not.
    SampledLoopUnstable,
    /// The continuous loop is itself unstable: the rate cannot be judged.
    ContinuousLoopUnstable,
    /// Sampling cost an axis more than 10° of phase margin.
    PhaseMarginDrop {
        /// 0: X, 1: Y.
        axis: usize,
        /// Continuous phase margin, degrees.
        continuous_deg: f64,
        /// Sampled-data phase margin, degrees.
        sampled_deg: f64,
    },
    /// Sampling brought an axis's gain margin more than 3 dB closer to 0 dB.
    GainMarginDrop {
        /// 0: X, 1: Y.
        axis: usize,
        /// Continuous gain margin, dB.
        continuous_db: f64,
        /// Sampled-data gain margin, dB.
        sampled_db: f64,
    },
}

/// A phase-margin loss that triggers [`RateWarning::PhaseMarginDrop`], degrees.
pub const PHASE_MARGIN_DROP_DEG: f64 = 10.0;
/// A gain-margin loss that triggers [`RateWarning::GainMarginDrop`], dB.
pub const GAIN_MARGIN_DROP_DB: f64 = 3.0;
/// The ratio of sample rate to crossover below which [`RateWarning::BelowTenTimesCrossover`].
pub const MIN_RATE_PER_CROSSOVER: f64 = 10.0;

impl RateWarning {
    /// The rule: warn when the rate is below [`MIN_RATE_PER_CROSSOVER`] × the continuous
    /// loop's highest gain crossover, when sampling destabilises a stable loop, and when it
    /// costs an axis more than [`PHASE_MARGIN_DROP_DEG`] of phase margin or brings its gain
    /// margin more than [`GAIN_MARGIN_DROP_DB`] closer to 0 dB. An unstable continuous loop
    /// gets only [`RateWarning::ContinuousLoopUnstable`].
    pub fn judge(
        rate_hz: f64,
        crossover_hz: Option<f64>,
        continuous: &LoopFigures,
        sampled: &LoopFigures,
    ) -> Vec<RateWarning> {
        let mut out = Vec::new();
        if !continuous.stable {
            out.push(RateWarning::ContinuousLoopUnstable);
            return out;
        }
        if let Some(fc) = crossover_hz {
            if rate_hz < MIN_RATE_PER_CROSSOVER * fc {
                out.push(RateWarning::BelowTenTimesCrossover {
                    rate_hz,
                    crossover_hz: fc,
                });
            }
        }
        if !sampled.stable {
            out.push(RateWarning::SampledLoopUnstable);
        }
        let db = |g: f64| 20.0 * g.log10();
        for axis in 0..2 {
            let (c, s) = (&continuous.margins[axis], &sampled.margins[axis]);
            let (pc, ps) = (c.phase_margin_deg, s.phase_margin_deg);
            if pc.is_finite() && (!ps.is_finite() || pc - ps > PHASE_MARGIN_DROP_DEG) {
                out.push(RateWarning::PhaseMarginDrop {
                    axis,
                    continuous_deg: pc,
                    sampled_deg: ps,
                });
            }
            let (gc, gs) = (db(c.gain_margin), db(s.gain_margin));
            if gs.is_finite() && gc.abs() - gs.abs() > GAIN_MARGIN_DROP_DB {
                out.push(RateWarning::GainMarginDrop {
                    axis,
                    continuous_db: gc,
                    sampled_db: gs,
                });
            }
        }
        out
    }

    /// The warning in words.
    pub fn message(&self) -> String {
        let name = |a: &usize| if *a == 0 { "X" } else { "Y" };
        match self {
            RateWarning::BelowTenTimesCrossover {
                rate_hz,
                crossover_hz,
            } => format!(
                "{rate_hz} Hz is only {:.1}× the loop's crossover at {crossover_hz:.3} Hz (ask for at least {MIN_RATE_PER_CROSSOVER}×)",
                rate_hz / crossover_hz
            ),
            RateWarning::SampledLoopUnstable => {
                "the loop is stable in continuous time but unstable at this rate".into()
            }
            RateWarning::ContinuousLoopUnstable => {
                "the continuous loop is already unstable; the rate cannot help".into()
            }
            RateWarning::PhaseMarginDrop {
                axis,
                continuous_deg,
                sampled_deg,
            } => format!(
                "sampling costs the {} axis {:.1}° of phase margin ({continuous_deg:.1}° → {sampled_deg:.1}°)",
                name(axis),
                continuous_deg - sampled_deg
            ),
            RateWarning::GainMarginDrop {
                axis,
                continuous_db,
                sampled_db,
            } => format!(
                "sampling brings the {} axis's gain margin from {continuous_db:.1} dB to {sampled_db:.1} dB",
                name(axis)
            ),
        }
    }
}

/// The loop at a sample rate beside the continuous loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampledDataReport {
    /// The sample rate, Hz.
    pub rate_hz: f64,
    /// The discretisation.
    pub method: Discretisation,
    /// The X and Y controllers' difference equations.
    pub controllers: [DiscreteController; 2],
    /// The highest gain crossover of the continuous axis loops, Hz.
    pub crossover_hz: Option<f64>,
    /// The continuous loop.
    pub continuous: LoopFigures,
    /// The sampled-data loop.
    pub sampled: LoopFigures,
    /// What makes the rate questionable (empty: none).
    pub warnings: Vec<RateWarning>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{step_info, StepInfoOptions};
    use crate::control::thesis_table_5_6;
    use crate::lti::Lti;

    fn iae() -> LeadLag {
        thesis_table_5_6()[1].controller
    }

    fn plain_iae() -> ThesisLoop {
        let mut lp = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, iae())
            .unwrap();
        lp.decoupler = [[1.0, 0.0], [0.0, 1.0]];
        lp
    }

    #[test]
    fn the_sampled_linear_loop_is_the_ideal_run_at_the_samples() {
        // Ideal sensor and drivers: run() at the sample instants is the sampled-data linear
        // loop's step response, for both discretisations.
        let lp = plain_iae();
        for method in [
            Discretisation::Zoh,
            Discretisation::Tustin {
                prewarp_hz: Some(5.0),
            },
        ] {
            let opts = RunOptions {
                duration_s: 3.0,
                disturbance_n: (0.003, -0.002),
                driver: Driver {
                    max_current_a: 1e6,
                    max_command_v: 1e6,
                },
                sensor: PositionSensor {
                    bits: 24,
                    aperture_diameter_m: 0.05,
                    noise_std_m: 0.0,
                    ..PositionSensor::default()
                },
                substeps: 1,
                controller_discretisation: method,
                ..RunOptions::default()
            };
            let run = lp.run(&opts).unwrap();
            let cld = lp.sampled_linear(0.01, method).unwrap();
            let mut ws = SimWorkspace::new(&cld);
            let peak = run.x_m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (k, x) in run.x_m.iter().enumerate().take(300) {
                let y = ws.step(&cld, &[0.003, -0.002]);
                assert!(
                    (y[0] - x).abs() < 1e-3 * peak,
                    "{method:?} {k}: {} vs {x}",
                    y[0]
                );
            }
        }
    }

    #[test]
    fn a_fast_rate_keeps_the_continuous_figures_and_a_slow_one_warns() {
        let lp = plain_iae();
        let fast = lp
            .sampled_data(&SampledDataOptions {
                rate_hz: 5000.0,
                ..SampledDataOptions::default()
            })
            .unwrap();
        assert!(fast.continuous.stable && fast.sampled.stable);
        assert!(fast.warnings.is_empty(), "{:?}", fast.warnings);
        for axis in 0..2 {
            let (c, s) = (&fast.continuous.margins[axis], &fast.sampled.margins[axis]);
            assert!((c.phase_margin_deg - s.phase_margin_deg).abs() < 1.0);
        }
        let (tc, ts) = (
            fast.continuous.settling_time_s.unwrap(),
            fast.sampled.settling_time_s.unwrap(),
        );
        assert!((tc - ts).abs() < 0.02 * tc, "{tc} vs {ts}");
        let at_100 = lp.sampled_data(&SampledDataOptions::default()).unwrap();
        assert!(!at_100
            .warnings
            .iter()
            .any(|w| matches!(w, RateWarning::BelowTenTimesCrossover { .. })));
        let slow = lp
            .sampled_data(&SampledDataOptions {
                rate_hz: 4.0,
                ..SampledDataOptions::default()
            })
            .unwrap();
        assert!(
            slow.warnings
                .iter()
                .any(|w| matches!(w, RateWarning::BelowTenTimesCrossover { .. })),
            "{:?}",
            slow.warnings
        );
        for w in &slow.warnings {
            assert!(!w.message().is_empty());
        }
        let printed = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, iae())
            .unwrap();
        let r = printed
            .sampled_data(&SampledDataOptions::default())
            .unwrap();
        assert_eq!(r.warnings, vec![RateWarning::ContinuousLoopUnstable]);
        assert!(lp
            .sampled_data(&SampledDataOptions {
                rate_hz: f64::NAN,
                ..SampledDataOptions::default()
            })
            .is_err());
    }

    #[test]
    fn axis_loop_gain_closes_to_the_interconnected_loop() {
        // L/(1 + L) of the X axis (Y closed) must have the poles of the full closed loop that
        // the X loop can see, and the full loop is stable exactly when 1 + L has no RHP zeros.
        let c = LeadLag {
            a1: 20.0,
            a2: 100.0,
            a3: 40.0,
            a4: 400.0,
        };
        let mut lp = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, c)
            .unwrap();
        lp.decoupler = [[1.0, 0.0], [0.0, 1.0]];
        let l = lp.axis_loop_gain(0).unwrap();
        assert_eq!((l.inputs(), l.outputs()), (1, 1));
        let closed = l
            .feedback(
                &StateSpace::gain(DMatrix::identity(1, 1), Continuous).unwrap(),
                -1.0,
            )
            .unwrap();
        let full = lp.linear().unwrap();
        let want = full.poles().unwrap();
        let got = closed.poles().unwrap();
        // Every pole of L/(1+L) is a pole of the full loop (within rounding).
        for z in &got {
            assert!(
                want.iter()
                    .any(|w| (w - z).norm() < 1e-6 * z.norm().max(1.0)),
                "{z}"
            );
        }
        // The margins' stability verdict (closed-loop RHP poles by the Nyquist count) agrees
        // with the full loop's poles, for a stable loop and for the printed, unstable one.
        for lp in [
            lp.clone(),
            crate::jig::JigModel::thesis()
                .thesis_loop(
                    crate::jig::DecouplerChoice::Printed,
                    crate::control::thesis_table_5_6()[0].controller,
                )
                .unwrap(),
        ] {
            let m = crate::analysis::margins::margins_ss(&lp.axis_loop_gain(0).unwrap()).unwrap();
            let rhp = lp
                .linear()
                .unwrap()
                .poles()
                .unwrap()
                .iter()
                .filter(|p| p.re > 0.0)
                .count();
            assert_eq!(m.closed_loop_rhp_poles, rhp);
        }
        assert!(lp.axis_loop_gain(2).is_err());
    }

    #[test]
    fn linear_loop_has_the_expected_shape_and_dc_gain() {
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, iae())
            .unwrap();
        let cl = lp.linear().unwrap();
        assert_eq!((cl.outputs(), cl.inputs()), (4, 2));
        // At DC with C(0) = α₂/α₄ and unit coil gains, x = G(0)(D C(0)(−x) + d/k_F)/1000 per
        // axis — checked here on the full 2×2 by solving the static loop by hand.
        let g0 = lp.plant_ss().unwrap().dc_gain().unwrap() / 1000.0;
        let c0 = iae().a2 / iae().a4;
        let dm = DMatrix::from_fn(2, 2, |i, j| lp.decoupler[i][j]);
        let loop0 = &g0 * &dm * c0;
        let m = DMatrix::identity(2, 2) + loop0;
        let want = m.lu().solve(&(g0 / 0.046)).unwrap();
        let got = cl.dc_gain().unwrap();
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (got[(i, j)] - want[(i, j)]).abs() <= 1e-9 * want.amax(),
                    "({i},{j}) {} vs {}",
                    got[(i, j)],
                    want[(i, j)]
                );
            }
        }
    }

    #[test]
    fn fast_ideal_sampling_approaches_the_linear_loop() {
        // A 5 kHz sensor with 24 bits, a huge aperture and drivers that never saturate: the
        // sampled-data loop must follow the continuous one (the sample-and-hold delay of
        // 0.2 ms is the only difference). Coupled plant, no decoupler (a stable case).
        let mut lp = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, iae())
            .unwrap();
        lp.decoupler = [[1.0, 0.0], [0.0, 1.0]];
        assert!(lp.linear().unwrap().is_stable().unwrap());
        let opts = RunOptions {
            duration_s: 6.0,
            disturbance_n: (0.003, -0.002),
            driver: Driver {
                max_current_a: 1e6,
                max_command_v: 1e6,
            },
            sensor: PositionSensor {
                sample_rate_hz: 5000.0,
                bits: 24,
                aperture_diameter_m: 10.0,
                ..PositionSensor::default()
            },
            substeps: 1,
            ..RunOptions::default()
        };
        let run = lp.run(&opts).unwrap();
        assert_eq!(run.lost_samples, 0);
        assert_eq!(run.saturated_samples, 0);
        let cl = lp.linear().unwrap();
        let u: Vec<Vec<f64>> = run.t_s.iter().map(|_| vec![0.003, -0.002]).collect();
        let lin = crate::sim::lsim(&cl, &run.t_s, &u, None).unwrap();
        let peak = lin
            .output(0)
            .unwrap()
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        for (k, (a, b)) in run.x_m.iter().zip(lin.output(0).unwrap()).enumerate() {
            assert!(
                (a - b).abs() <= 0.02 * peak,
                "t = {}: {a} vs {b}",
                run.t_s[k]
            );
        }
    }

    #[test]
    fn large_disturbances_saturate_the_drivers_and_lose_the_led_without_nan() {
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, iae())
            .unwrap()
            .without_coupling()
            .unwrap();
        // 0.04 N needs about 0.87 A of control current: i_b + i_c passes the 1 A limit.
        let run = lp
            .run(&RunOptions {
                duration_s: 8.0,
                disturbance_n: (0.04, 0.0),
                ..RunOptions::default()
            })
            .unwrap();
        assert!(run.saturated_samples > 0);
        for (cx, cy) in &run.control_current_a {
            // Each coil within ±1 A: |i_c| = |i₁ − i₂|/2 ≤ 1 A.
            assert!(cx.abs() <= 1.0 + 1e-9 && cy.abs() <= 1.0 + 1e-9);
        }
        // 0.2 N throws the tip out of the aperture before the loop can hold it.
        let run = lp
            .run(&RunOptions {
                duration_s: 3.0,
                disturbance_n: (0.2, 0.1),
                ..RunOptions::default()
            })
            .unwrap();
        assert!(run.lost_samples > 0 && run.first_lost_s.is_some());
        assert!(run.x_m.iter().chain(&run.y_m).all(|v| v.is_finite()));
    }

    #[test]
    fn the_printed_decoupler_destabilises_the_printed_controllers() {
        // A finding of the reproduction report, pinned: under the documented reading the
        // ISE, IAE, ITSE and ITAE controllers hold the coupled plant without a decoupler, and
        // the eq 5.13 decoupler makes every one of them unstable.
        for row in &thesis_table_5_6()[..4] {
            let lp = crate::jig::JigModel::thesis()
                .thesis_loop(crate::jig::DecouplerChoice::Printed, row.controller)
                .unwrap();
            assert!(!lp.linear().unwrap().is_stable().unwrap(), "{:?}", row.cost);
            let mut plain = lp.clone();
            plain.decoupler = [[1.0, 0.0], [0.0, 1.0]];
            assert!(
                plain.linear().unwrap().is_stable().unwrap(),
                "{:?}",
                row.cost
            );
        }
    }

    #[test]
    fn the_control_current_reads_the_frame_acceleration() {
        // A 0.5 m/s² frame acceleration on the 4 g tip is a −2 mN disturbance; the loop's
        // steady control current balances part of it (the lead-lag has no integrator, so the
        // string's spring takes the rest) and reads back an acceleration of the right sign
        // and, through the force balance at the final deflection, the right size.
        let m = 0.004;
        let d = frame_acceleration_force_n(m, 0.5).unwrap();
        assert!((d + 0.002).abs() < 1e-15);
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, iae())
            .unwrap()
            .without_coupling()
            .unwrap();
        let cl = lp.linear().unwrap();
        let g = cl.dc_gain().unwrap();
        let (x_ss, ic_ss) = (g[(0, 0)] * d, g[(2, 0)] * d);
        // Force balance at DC: G(0)·(i_c + d/k_F) = 1000·x.
        let g0 = lp.plant[0].dc_gain().unwrap()[(0, 0)];
        assert!((g0 * (ic_ss + d / 0.046) - 1000.0 * x_ss).abs() < 1e-12);
        let a = acceleration_from_control_current_m_s2(&lp.reading, m, ic_ss).unwrap();
        assert!(a > 0.0 && a < 0.5, "{a}");
        assert!(frame_acceleration_force_n(0.0, 1.0).is_err());
        assert!(acceleration_from_control_current_m_s2(&lp.reading, m, f64::NAN).is_err());
    }

    #[test]
    fn the_first_principles_loop_is_stable_and_uncoupled() {
        let lp = crate::jig::JigModel::first_principles()
            .thesis_loop(
                crate::jig::DecouplerChoice::None,
                LeadLag {
                    a1: 20.0,
                    a2: 100.0,
                    a3: 40.0,
                    a4: 400.0,
                },
            )
            .unwrap();
        let cl = lp.linear().unwrap();
        assert!(cl.is_stable().unwrap());
        let g = cl.dc_gain().unwrap();
        assert!(
            g[(1, 0)].abs() < 1e-12 * g[(0, 0)].abs(),
            "X does not move Y"
        );
        // The static deflection per newton is close to the string's compliance (the weak
        // controller barely resists it).
        let k = crate::physics::beam::BeamProperties::thesis_table_5_1().static_tip_stiffness_n_m();
        assert!(
            g[(0, 0)] > 0.5 / k && g[(0, 0)] < 1.0 / k,
            "{} vs {}",
            g[(0, 0)],
            1.0 / k
        );
    }

    #[test]
    fn a_physical_loop_follows_its_string() {
        use crate::jig::{DecouplerChoice, JigModel};
        use crate::physics::beam::BeamProperties;
        let zeta = crate::jig::presets::FIRST_PRINCIPLES_DAMPING_RATIO;
        assert!((zeta - 0.4902 / (2.0 * 171.2f64.sqrt())).abs() < 1e-15);
        let physical = |props: &BeamProperties, zeta: f64| {
            let mut m = JigModel::first_principles();
            m.beam = *props;
            m.damping_ratio = zeta;
            m.thesis_loop(DecouplerChoice::None, iae())
        };
        let first_mode = |props: &BeamProperties, zeta: f64| {
            let lp = physical(props, zeta).unwrap();
            let p = lp.plant[0].poles().unwrap();
            let m = p
                .iter()
                .filter(|p| p.im > 0.0)
                .min_by(|a, b| a.norm().total_cmp(&b.norm()))
                .copied()
                .unwrap();
            (m.norm(), -m.re / m.norm())
        };
        let base = BeamProperties::thesis_table_5_1();
        let (w0, z0) = first_mode(&base, zeta);
        assert!((z0 - zeta).abs() < 1e-3 * zeta, "{z0} vs {zeta}");
        // A shorter string is stiffer; a heavier tip is slower; the damping ratio is as asked.
        let short = BeamProperties {
            length_m: 0.08,
            ..base
        };
        let heavy = BeamProperties {
            tip_mass_kg: 0.008,
            ..base
        };
        assert!(first_mode(&short, zeta).0 > w0);
        assert!(first_mode(&heavy, zeta).0 < w0);
        let (_, z) = first_mode(&base, 0.1);
        assert!((z - 0.1).abs() < 2e-2, "{z}");
        let first = JigModel::first_principles()
            .thesis_loop(DecouplerChoice::None, iae())
            .unwrap();
        assert_eq!(first, physical(&base, zeta).unwrap());
        assert_eq!(first.reading.plant_output_per_m, 1.0);
        assert_eq!(first.decoupler, [[1.0, 0.0], [0.0, 1.0]]);
        for bad in [0.0, 1.0, f64::NAN] {
            assert!(physical(&base, bad).is_err());
        }
        let negative = BeamProperties {
            length_m: -0.1,
            ..base
        };
        assert!(physical(&negative, zeta).is_err());
    }

    #[test]
    fn hostile_settings_are_errors() {
        let mut lp = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, iae())
            .unwrap();
        let bad = RunOptions {
            duration_s: f64::NAN,
            ..RunOptions::default()
        };
        assert!(lp.run(&bad).is_err());
        let bad = RunOptions {
            duration_s: 1e9,
            ..RunOptions::default()
        };
        assert!(lp.run(&bad).is_err());
        lp.reading.plant_output_per_m = 0.0;
        assert!(lp.linear().is_err());
    }

    #[test]
    fn ise_controller_settles_like_the_printed_value_under_the_reading() {
        // Not a tuned number: the reading is fixed by units. Checked so that a change to the
        // loop that moves it is noticed; the reproduction report shows all five rows.
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(
                crate::jig::DecouplerChoice::Printed,
                thesis_table_5_6()[0].controller,
            )
            .unwrap()
            .without_coupling()
            .unwrap();
        let cl = lp.linear().unwrap();
        let si = step_info(&cl, 0, 0, 60.0, 6001, StepInfoOptions::default()).unwrap();
        let ts = si.settling_time_s.unwrap();
        assert!(ts > 1.0 && ts < 20.0, "{ts}");
    }
}
