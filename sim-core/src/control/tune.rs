//! Controller tuning on the full two-axis loop (thesis sections 4.3, 5.2–5.4): the lead-lag of
//! eq 4.4 (or a PID with a derivative filter) on both axes, tuned by Nelder–Mead on ISE, IAE,
//! ITSE, ITAE (eqs 4.9–4.12) over a horizon of both axes' errors after a step disturbance, or
//! on the H∞ norm from disturbance to error (eq 4.8), with optional penalties on the peak
//! current and on the tip leaving the aperture; or for the instrument, maximising the band over
//! which the accelerometer's reading is within ±3 dB of the true acceleration under the
//! current limit and the aperture ([`CostKind::Bandwidth`], [`bandwidth_tradeoff`]). Unstable
//! candidates are rejected by their closed-loop poles before anything is simulated.

use crate::analysis::{step_info_sampled, StepInfoOptions};
use crate::control::closed_loop::{acceleration_from_control_current_m_s2, Controller, ThesisLoop};
use crate::control::{CostKind, LeadLag, Pid};
use crate::error::{ensure_finite, Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::Lti;
use crate::numerics::optimise::{Flow, NelderMead, NelderMeadRun, Observer, RunState};
use crate::physics::sensor::NoiseSource;
use crate::sim::modal::Stepper;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// The controller structure being tuned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Structure {
    /// Eq 4.4: (s² + α₁s + α₂)/(s² + α₃s + α₄).
    LeadLag,
    /// k_p + k_i/s + k_d·s/(τ_f s + 1).
    Pid,
}

impl Structure {
    /// The controller of this structure with parameters θ.
    pub fn controller(self, theta: &[f64]) -> Result<Controller> {
        ensure_finite("controller parameters", theta.iter())?;
        match (self, theta) {
            (Structure::LeadLag, [a1, a2, a3, a4]) => Ok(Controller::LeadLag(LeadLag {
                a1: *a1,
                a2: *a2,
                a3: *a3,
                a4: *a4,
            })),
            (Structure::Pid, [kp, ki, kd, tf]) => Ok(Controller::Pid(Pid {
                kp: *kp,
                ki: *ki,
                kd: *kd,
                filter_s: *tf,
            })),
            _ => Err(SimError::Dimension(format!(
                "{self:?} takes 4 parameters, got {}",
                theta.len()
            ))),
        }
    }

    /// Parameter names.
    pub fn names(self) -> [&'static str; 4] {
        match self {
            Structure::LeadLag => ["a1", "a2", "a3", "a4"],
            Structure::Pid => ["kp_a_per_m", "ki_a_per_m_s", "kd_a_s_per_m", "filter_s"],
        }
    }
}

/// What is minimised, and over what experiment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TuneSpec {
    /// The cost.
    pub cost: CostKind,
    /// The structure tuned (the same controller on both axes, as in the thesis).
    pub structure: Structure,
    /// Horizon of the cost integrals, s (10 s: the thesis's design settling time).
    pub horizon_s: f64,
    /// Simulation step, s.
    pub dt_s: f64,
    /// Step disturbance forces (X, Y), N (0.03 N in section 5.4).
    pub disturbance_n: (f64, f64),
    /// Bias current per coil, A (a coil's i_b ± i_c must stay within the driver's limit).
    pub bias_a: f64,
    /// The drivers' largest current, A (1 A on the jig): the current penalty's threshold.
    pub max_current_a: f64,
    /// Weight of the squared excess of a coil's peak current over 1 A (0: no penalty),
    /// relative to the cost at the start point. The bandwidth cost holds the limit as a
    /// constraint instead and ignores this weight.
    pub current_penalty: f64,
    /// Weight of the squared excess of the peak deflection over the aperture radius (20 mm);
    /// ignored by the bandwidth cost, which holds the aperture as a constraint.
    pub aperture_penalty: f64,
    /// Nelder–Mead iteration limit per start (fminsearch's default is 200 per parameter).
    pub max_iterations: usize,
    /// Highest band the bandwidth cost credits, Hz: a tenth of the position sensor's sample
    /// rate (10 Hz for the jig's 100 Hz sensor), the same rule as the bench step's rate
    /// warning. The loop here is continuous; a band past it would be one the sampled sensor
    /// cannot deliver, so wider designs all cost the same.
    #[serde(default = "default_band_limit_hz")]
    pub band_limit_hz: f64,
}

fn default_band_limit_hz() -> f64 {
    10.0
}

impl Default for TuneSpec {
    fn default() -> Self {
        Self {
            cost: CostKind::Iae,
            structure: Structure::LeadLag,
            horizon_s: 10.0,
            dt_s: 1e-3,
            disturbance_n: (0.03, 0.0),
            bias_a: 0.2,
            max_current_a: 1.0,
            current_penalty: 0.0,
            aperture_penalty: 0.0,
            max_iterations: 800,
            band_limit_hz: default_band_limit_hz(),
        }
    }
}

/// Largest controller coefficient magnitude the search may use.
pub const MAX_COEFFICIENT: f64 = 1e6;

/// Aperture radius of the sensor, m.
const APERTURE_RADIUS_M: f64 = 0.020;

/// The loop's response to the step disturbance over the horizon, at the simulation step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Tip deflection X, m.
    pub x_m: Vec<f64>,
    /// Tip deflection Y, m.
    pub y_m: Vec<f64>,
    /// Control currents i_c of the X and Y coil pairs, A (eq 4.13; empty for a loop without
    /// current outputs).
    pub control_current_a: (Vec<f64>, Vec<f64>),
}

/// The loop's response to the disturbance for one controller, with its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The controller's parameters.
    pub theta: Vec<f64>,
    /// The cost (without penalties); ∞ when the loop is unstable.
    pub cost: f64,
    /// The cost with penalties (what the optimiser minimises).
    pub penalised_cost: f64,
    /// Closed-loop poles.
    pub poles: Vec<Complex64>,
    /// True when every pole is in the open left half-plane.
    pub stable: bool,
    /// 2% settling time of X, s: stepinfo's definition on the simulated samples, or, when the
    /// loop rejects the disturbance almost entirely (final value under 10% of the peak), the
    /// last exit from a band of 2% of the peak deflection. `None` if not within the horizon.
    pub settling_time_s: Option<f64>,
    /// Overshoot of X, % (undefined when the final value is near zero).
    pub overshoot_pct: Option<f64>,
    /// Largest |x|, |y| over the horizon, m.
    pub peak_deflection_m: f64,
    /// Steady-state deflection of X (DC gain × disturbance), m.
    pub steady_state_error_m: f64,
    /// Largest coil current i_b + |i_c| over the horizon, A.
    pub peak_current_a: f64,
    /// Largest coil voltage R·i + L·di/dt over the horizon, V.
    pub peak_voltage_v: f64,
    /// True when the tip would leave the 40 mm aperture.
    pub leaves_aperture: bool,
    /// The frame acceleration the steady control current implies (eq 1.2, linear form), m/s².
    pub implied_accel_m_s2: f64,
    /// The accelerometer's band with this controller, for the bandwidth cost: the frequency up
    /// to which the X reading â/a is within ±3 dB of the true acceleration, Hz (0 when even
    /// the DC reading is off by more; `None` for the other costs, when unstable, or when
    /// inside up to 1 kHz).
    #[serde(default)]
    pub instrument_band_hz: Option<f64>,
}

/// The tuning problem: a loop template whose controllers are replaced by each candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuner {
    /// The loop (plant, decoupler, coils, reading) whose controllers are tuned.
    pub template: ThesisLoop,
    /// The specification.
    pub spec: TuneSpec,
    /// Cost at the start point, for normalisation (set by `tune`).
    scale: f64,
    /// The loop opened at the controllers, built once: each candidate only closes it.
    open: StateSpace,
}

impl Tuner {
    /// A tuner for `template` and `spec`.
    pub fn new(template: ThesisLoop, spec: TuneSpec) -> Result<Self> {
        ensure_finite(
            "tuning specification",
            [
                spec.horizon_s,
                spec.dt_s,
                spec.disturbance_n.0,
                spec.disturbance_n.1,
                spec.bias_a,
                spec.max_current_a,
                spec.current_penalty,
                spec.aperture_penalty,
                spec.band_limit_hz,
            ]
            .iter(),
        )?;
        if spec.band_limit_hz <= 0.0 {
            return Err(SimError::InvalidArgument(
                "the band the bandwidth cost credits must be positive".into(),
            ));
        }
        if !(spec.dt_s > 0.0 && spec.horizon_s > spec.dt_s && spec.horizon_s / spec.dt_s <= 1e6) {
            return Err(SimError::InvalidArgument(
                "the horizon must be longer than the step and at most 10⁶ steps".into(),
            ));
        }
        if spec.max_current_a <= 0.0 {
            return Err(SimError::InvalidArgument(
                "the drivers' largest current must be positive".into(),
            ));
        }
        if spec.disturbance_n == (0.0, 0.0) && spec.cost != CostKind::Hinf {
            return Err(SimError::InvalidArgument(
                "a zero disturbance makes every integral cost zero".into(),
            ));
        }
        let open = template.open_loop()?;
        if open.d().rows(0, 2).columns(0, 2).amax() != 0.0 {
            return Err(SimError::InvalidArgument(
                "the plant must be strictly proper from the controllers' outputs".into(),
            ));
        }
        Ok(Self {
            template,
            spec,
            scale: 1.0,
            open,
        })
    }

    /// The closed loop for θ; the controller itself must be stable (a lead-lag's α₃, α₄ > 0,
    /// as the thesis's "two control poles which sit in the negative half of the s-plane"; a
    /// PID's filter τ_f > 0, its integrator being the one pole allowed at the origin).
    fn closed_loop(&self, theta: &[f64]) -> Result<StateSpace> {
        // Eq 4.4 is scale-redundant at large coefficients (C tends to a first-order ratio as
        // all four grow together), so the search is kept to |θ| ≤ 10⁶.
        if theta.iter().any(|v| v.abs() > MAX_COEFFICIENT) {
            return Err(SimError::InvalidArgument(format!(
                "controller coefficients are limited to ±{MAX_COEFFICIENT:e}"
            )));
        }
        let c = self.spec.structure.controller(theta)?;
        match c {
            Controller::LeadLag(l)
                if l.a3.is_nan() || l.a4.is_nan() || l.a3 <= 0.0 || l.a4 <= 0.0 =>
            {
                return Err(SimError::Unstable(
                    "the lead-lag's own poles must be stable (α₃ > 0, α₄ > 0)".into(),
                ))
            }
            Controller::Pid(p) if p.filter_s.is_nan() || p.filter_s <= 0.0 => {
                return Err(SimError::InvalidArgument(
                    "the PID's derivative filter must be positive".into(),
                ))
            }
            _ => {}
        }
        self.close(&c.transfer_function()?.to_ss()?)
    }

    /// Closes the open loop with the controller (Ac, Bc, Cc, Dc) on each axis, e = −(x, y):
    /// with the plant strictly proper from v, v = Cc·xc − Dc·(C_xy·xp + D_xy,d·d), so
    /// ẋp = (A − B_v Dc C_xy) xp + B_v Cc xc + (B_d − B_v Dc D_xy,d) d,
    /// ẋc = −Bc C_xy xp + Ac xc − Bc D_xy,d d, and the outputs likewise.
    fn close(&self, ctl: &StateSpace) -> Result<StateSpace> {
        use nalgebra::DMatrix;
        let p = &self.open;
        let (np, nc) = (p.nstates(), ctl.nstates());
        let n = np + 2 * nc;
        let (a, b, c, d) = (p.a(), p.b(), p.c(), p.d());
        let bv = b.columns(0, 2).into_owned();
        let bd = b.columns(2, 2).into_owned();
        let cxy = c.rows(0, 2).into_owned();
        let dxy_d = d.rows(0, 2).columns(2, 2).into_owned();
        let (ac, cc, dc) = (ctl.a(), ctl.c(), ctl.d()[(0, 0)]);
        // Block-diagonal controller pair.
        let mut ack = DMatrix::zeros(2 * nc, 2 * nc);
        let mut bck = DMatrix::zeros(2 * nc, 2);
        let mut cck = DMatrix::zeros(2, 2 * nc);
        for k in 0..2 {
            ack.view_mut((k * nc, k * nc), (nc, nc)).copy_from(ac);
            for i in 0..nc {
                bck[(k * nc + i, k)] = ctl.b()[(i, 0)];
                cck[(k, k * nc + i)] = cc[(0, i)];
            }
        }
        let mut acl = DMatrix::zeros(n, n);
        acl.view_mut((0, 0), (np, np))
            .copy_from(&(a - (&bv * dc) * &cxy));
        acl.view_mut((0, np), (np, 2 * nc)).copy_from(&(&bv * &cck));
        acl.view_mut((np, 0), (2 * nc, np))
            .copy_from(&(-(&bck * &cxy)));
        acl.view_mut((np, np), (2 * nc, 2 * nc)).copy_from(&ack);
        let mut bcl = DMatrix::zeros(n, 2);
        bcl.view_mut((0, 0), (np, 2))
            .copy_from(&(&bd - (&bv * dc) * &dxy_d));
        bcl.view_mut((np, 0), (2 * nc, 2))
            .copy_from(&(-(&bck * &dxy_d)));
        let dv = d.columns(0, 2).into_owned();
        let dd = d.columns(2, 2).into_owned();
        let mut ccl = DMatrix::zeros(c.nrows(), n);
        ccl.view_mut((0, 0), (c.nrows(), np))
            .copy_from(&(c - (&dv * dc) * &cxy));
        ccl.view_mut((0, np), (c.nrows(), 2 * nc))
            .copy_from(&(&dv * &cck));
        let dcl = &dd - (&dv * dc) * &dxy_d;
        StateSpace::new(acl, bcl, ccl, dcl)
    }

    /// Only the outputs the cost needs: (x, y), plus the currents when they are penalised or
    /// the cost is the instrument's.
    fn needed_outputs(&self, cl: StateSpace) -> Result<StateSpace> {
        if self.spec.current_penalty > 0.0 || self.spec.cost == CostKind::Bandwidth {
            return Ok(cl);
        }
        StateSpace::new(
            cl.a().clone(),
            cl.b().clone(),
            cl.c().rows(0, 2).into_owned(),
            cl.d().rows(0, 2).into_owned(),
        )
    }

    /// The full evaluation of one candidate.
    pub fn evaluate(&self, theta: &[f64]) -> Result<Evaluation> {
        self.evaluate_with_trajectory(theta).map(|(ev, _)| ev)
    }

    /// [`Self::evaluate`] and the response of [`Self::trajectory`] with the control currents,
    /// from one simulation (`None` for an unstable loop), for a display that shows both.
    pub fn evaluate_with_trajectory(
        &self,
        theta: &[f64],
    ) -> Result<(Evaluation, Option<Trajectory>)> {
        let cl = self.closed_loop(theta)?;
        let poles = cl.poles()?;
        let stable = poles.iter().all(|p| p.re < 0.0);
        let mut ev = Evaluation {
            theta: theta.to_vec(),
            cost: f64::INFINITY,
            penalised_cost: f64::INFINITY,
            poles,
            stable,
            settling_time_s: None,
            overshoot_pct: None,
            peak_deflection_m: f64::INFINITY,
            steady_state_error_m: f64::INFINITY,
            peak_current_a: f64::INFINITY,
            peak_voltage_v: f64::INFINITY,
            leaves_aperture: true,
            implied_accel_m_s2: f64::NAN,
            instrument_band_hz: None,
        };
        if !stable {
            return Ok((ev, None));
        }
        let run = self.simulate(&cl, true)?;
        ev.cost = run.cost;
        ev.penalised_cost = run.penalised;
        ev.peak_deflection_m = run.peak_deflection;
        ev.peak_current_a = run.peak_current;
        ev.peak_voltage_v = run.peak_voltage;
        ev.leaves_aperture = run.peak_deflection > APERTURE_RADIUS_M;
        let (dx, dy) = self.spec.disturbance_n;
        let g0 = cl.dc_gain()?;
        ev.steady_state_error_m = g0[(0, 0)] * dx + g0[(0, 1)] * dy;
        let ic = g0[(2, 0)] * dx + g0[(2, 1)] * dy;
        // Only where it is the cost: the page evaluates the loop on every slider move, and the
        // band search costs as much as a quarter of that evaluation.
        if cl.outputs() >= 3 && self.spec.cost == CostKind::Bandwidth {
            ev.instrument_band_hz = crate::analysis::band::true_band_hz(&self.instrument_of(&cl)?)?;
        }
        ev.implied_accel_m_s2 = acceleration_from_control_current_m_s2(
            &self.template.reading,
            crate::physics::beam::BeamProperties::thesis_table_5_1().tip_mass_kg,
            ic,
        )?;
        let mut trajectory = None;
        if let Some([x, y, icx, icy]) = run.xy {
            let peak = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let x_ss = ev.steady_state_error_m;
            if x_ss.abs() >= 0.1 * peak {
                let t: Vec<f64> = (0..x.len()).map(|k| k as f64 * self.spec.dt_s).collect();
                if let Ok(si) = step_info_sampled(&t, &x, x_ss, StepInfoOptions::default()) {
                    ev.settling_time_s = si.settling_time_s;
                    ev.overshoot_pct = Some(si.overshoot_pct);
                }
            } else {
                // The loop rejects (nearly) all of the disturbance, so stepinfo's band (2% of
                // the final value) would be ~0 and the overshoot undefined: settling is then
                // the last exit from a band of 2% of the peak deflection.
                let band = 0.02 * peak;
                ev.settling_time_s = x
                    .iter()
                    .rposition(|v| (v - x_ss).abs() > band)
                    .filter(|&k| k + 1 < x.len())
                    .map(|k| (k + 1) as f64 * self.spec.dt_s);
            }
            let t: Vec<f64> = (0..x.len()).map(|k| k as f64 * self.spec.dt_s).collect();
            trajectory = Some(Trajectory {
                t_s: t,
                x_m: x,
                y_m: y,
                control_current_a: (icx, icy),
            });
        }
        Ok((ev, trajectory))
    }

    /// The closed loop's X and Y deflections (m) over the horizon for θ, at the simulation
    /// step, for plotting; an error for an unstable loop.
    pub fn trajectory(&self, theta: &[f64]) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let cl = self.closed_loop(theta)?;
        if !cl.is_stable()? {
            return Err(SimError::Unstable("the closed loop is unstable".into()));
        }
        let dt = self.spec.dt_s;
        let steps = (self.spec.horizon_s / dt).round() as usize;
        let mut stepper = Stepper::new(&cl, dt)?;
        let u = [self.spec.disturbance_n.0, self.spec.disturbance_n.1];
        let (mut t, mut x, mut y) = (
            Vec::with_capacity(steps + 1),
            Vec::with_capacity(steps + 1),
            Vec::with_capacity(steps + 1),
        );
        for k in 0..=steps {
            let out = stepper.step(&u);
            t.push(k as f64 * dt);
            x.push(out[0]);
            y.push(out[1]);
        }
        Ok((t, x, y))
    }

    /// The (normalised, penalised) cost the optimiser sees: ∞ for an invalid or unstable
    /// candidate, found from the poles before any simulation.
    pub fn cost(&self, theta: &[f64]) -> f64 {
        let Ok(cl) = self.closed_loop(theta) else {
            return f64::INFINITY;
        };
        let Ok(cl) = self.needed_outputs(cl) else {
            return f64::INFINITY;
        };
        // One modal decomposition gives both the poles and the fast stepper.
        let stepper = match crate::sim::modal::ModalForm::new(&cl) {
            Ok(m) => {
                if m.poles().iter().any(|p| p.re >= 0.0) {
                    return f64::INFINITY;
                }
                let plain = self.spec.current_penalty == 0.0 && self.spec.aperture_penalty == 0.0;
                if self.spec.cost == CostKind::Hinf && plain && cl.outputs() == 2 {
                    // Disturbance → (x, y) is exactly this system; reuse its modal form.
                    return match crate::analysis::hinf::hinf_norm_modal(&cl, &m, 1e-6) {
                        Ok(h) => h.norm / self.scale,
                        Err(_) => f64::INFINITY,
                    };
                }
                match m.discretise(self.spec.dt_s) {
                    Ok(sim) => Some(Stepper::Modal(sim)),
                    Err(_) => None,
                }
            }
            Err(_) => None,
        };
        let stepper = match stepper {
            Some(s) => s,
            None => {
                if !matches!(cl.is_stable(), Ok(true)) {
                    return f64::INFINITY;
                }
                match Stepper::new(&cl, self.spec.dt_s) {
                    Ok(s) => s,
                    Err(_) => return f64::INFINITY,
                }
            }
        };
        let mut stepper = stepper;
        if let Stepper::Modal(sim) = &mut stepper {
            if let Some(v) = self.fast_cost(sim) {
                return v / self.scale;
            }
            sim.reset();
        }
        match self.simulate_with(&cl, stepper, false) {
            Ok(r) => r.penalised / self.scale,
            Err(_) => f64::INFINITY,
        }
    }

    /// The integral costs without simulating every sample, for a loop with a modal stepper
    /// and no penalties: ISE and ITSE in closed form ([`crate::sim::step_sums`]); IAE and ITAE by
    /// [`crate::sim::step_sums::StepSeries::absolute_sums`], which evaluates the error sample by
    /// sample only while its sign can change, only over the modes that still matter, and sums
    /// the rest in closed form. The same sums the full simulation accumulates, to
    /// round-off; `None` (simulate instead) when round-off in the closed form could matter.
    fn fast_cost(&self, sim: &mut crate::sim::modal::ModalSim) -> Option<f64> {
        let spec = &self.spec;
        if spec.current_penalty != 0.0 || spec.aperture_penalty != 0.0 {
            return None;
        }
        let u = [spec.disturbance_n.0, spec.disturbance_n.1];
        let series = sim.step_series(&u)?;
        if series.outputs() < 2 {
            return None;
        }
        let dt = spec.dt_s;
        let last = (spec.horizon_s / dt).round() as usize;
        let samples = last as f64 + 1.0;
        match spec.cost {
            CostKind::Ise | CostKind::Itse => {
                let sums = series.quadratic_sums(last);
                let (s0, s1) = (sums[0].0 + sums[1].0, sums[0].1 + sums[1].1);
                let scale = series.scale(0) + series.scale(1);
                // Round-off of the closed form is about ε·scale per sample; keep ~9 digits.
                let ok0 = s0 >= 1e-6 * scale * samples;
                let ok1 = s1 >= 1e-6 * scale * samples * last as f64 / 2.0;
                match spec.cost {
                    CostKind::Ise if ok0 => Some(s0 * dt),
                    CostKind::Itse if ok1 => Some(s1 * dt * dt),
                    _ => None,
                }
            }
            CostKind::Iae | CostKind::Itae => {
                let (s0, s1) = series.absolute_sums(last);
                let v = if spec.cost == CostKind::Iae {
                    s0 * dt
                } else {
                    s1 * dt * dt
                };
                v.is_finite().then_some(v)
            }
            CostKind::Hinf | CostKind::Bandwidth => None,
        }
    }

    fn simulate(&self, cl: &StateSpace, keep_x: bool) -> Result<RunSummary> {
        let stepper = Stepper::new(cl, self.spec.dt_s)?;
        self.simulate_with(cl, stepper, keep_x)
    }

    fn simulate_with(&self, cl: &StateSpace, stepper: Stepper, keep_x: bool) -> Result<RunSummary> {
        let spec = &self.spec;
        if spec.cost == CostKind::Bandwidth {
            let mut r = self.integrate(stepper, keep_x)?;
            r.cost = self.bandwidth_cost(cl, &r)?;
            r.penalised = r.cost;
            return Ok(r);
        }
        if spec.cost == CostKind::Hinf {
            // Disturbance (N) → error (m): outputs x, y of the loop (e = −x, same norm).
            let sub = StateSpace::new(
                cl.a().clone(),
                cl.b().clone(),
                cl.c().rows(0, 2).into_owned(),
                cl.d().rows(0, 2).into_owned(),
            )?;
            let h = crate::analysis::hinf::hinf_norm(&sub, 1e-6)?;
            if !keep_x && spec.current_penalty == 0.0 && spec.aperture_penalty == 0.0 {
                return Ok(RunSummary {
                    cost: h.norm,
                    penalised: h.norm,
                    peak_deflection: f64::NAN,
                    peak_current: f64::NAN,
                    peak_voltage: f64::NAN,
                    xy: None,
                });
            }
            let mut r = self.integrate(stepper, keep_x)?;
            let penalty = r.penalised - r.cost;
            r.cost = h.norm;
            r.penalised = h.norm + penalty * h.norm.max(f64::MIN_POSITIVE);
            return Ok(r);
        }
        self.integrate(stepper, keep_x)
    }

    fn integrate(&self, mut stepper: Stepper, keep_x: bool) -> Result<RunSummary> {
        let spec = &self.spec;
        let dt = spec.dt_s;
        let steps = (spec.horizon_s / dt).round() as usize;
        let u = [spec.disturbance_n.0, spec.disturbance_n.1];
        let coils = &self.template.coils;
        let (mut ise, mut iae, mut itse, mut itae) = (0.0, 0.0, 0.0, 0.0);
        let (mut peak_x, mut peak_i, mut peak_v) = (0.0f64, 0.0f64, 0.0f64);
        let mut prev_i = (0.0, 0.0);
        let mut xs: Option<[Vec<f64>; 4]> =
            keep_x.then(|| std::array::from_fn(|_| Vec::with_capacity(steps + 1)));
        let with_currents =
            spec.current_penalty > 0.0 || keep_x || spec.cost == CostKind::Bandwidth;
        for k in 0..=steps {
            let y = stepper.step(&u);
            let t = k as f64 * dt;
            let (ex, ey) = (y[0], y[1]);
            if let Some([vx, vy, vi, vj]) = xs.as_mut() {
                vx.push(ex);
                vy.push(ey);
                if y.len() >= 4 {
                    vi.push(y[2]);
                    vj.push(y[3]);
                }
            }
            // Rectangle rule on the sampled error (the step is the simulation's).
            let e2 = ex * ex + ey * ey;
            let ea = ex.abs() + ey.abs();
            ise += e2;
            iae += ea;
            itse += t * e2;
            itae += t * ea;
            peak_x = peak_x.max(ex.abs()).max(ey.abs());
            if with_currents && y.len() >= 4 {
                let (icx, icy) = (y[2], y[3]);
                peak_i = peak_i
                    .max(spec.bias_a + icx.abs())
                    .max(spec.bias_a + icy.abs());
                if k > 0 {
                    for (i, di, coil) in [
                        (spec.bias_a + icx, icx - prev_i.0, &coils[0]),
                        (spec.bias_a + icy, icy - prev_i.1, &coils[2]),
                    ] {
                        let v = coil.resistance_ohm * i + coil.inductance_h * di / dt;
                        peak_v = peak_v.max(v.abs());
                    }
                }
                prev_i = (icx, icy);
            }
        }
        let (ise, iae, itse, itae) = (ise * dt, iae * dt, itse * dt, itae * dt);
        if !(ise.is_finite() && iae.is_finite()) {
            return Err(SimError::Numerical("the loop's response overflowed".into()));
        }
        let cost = match spec.cost {
            CostKind::Ise => ise,
            CostKind::Iae => iae,
            CostKind::Itse => itse,
            CostKind::Itae => itae,
            CostKind::Hinf | CostKind::Bandwidth => 0.0,
        };
        let excess_i = (peak_i - spec.max_current_a).max(0.0);
        let excess_x = (peak_x - APERTURE_RADIUS_M).max(0.0) / APERTURE_RADIUS_M;
        let penalty = spec.current_penalty * excess_i * excess_i
            + spec.aperture_penalty * excess_x * excess_x;
        Ok(RunSummary {
            cost,
            penalised: cost * (1.0 + penalty),
            peak_deflection: peak_x,
            peak_current: peak_i,
            peak_voltage: peak_v,
            xy: xs,
        })
    }
}

impl Tuner {
    /// The accelerometer of the closed loop `cl` (outputs x, y, i_cx, i_cy; input 0 the X
    /// disturbance force d = −M·a, eq 1.1): â/a = (k_F·i_cx/M)/(−d/M) = −k_F·i_cx/d (eq 1.2,
    /// linear form), whatever the tip mass.
    fn instrument_of(&self, cl: &StateSpace) -> Result<StateSpace> {
        let kf = self.template.reading.force_per_control_current_n_per_a;
        StateSpace::new(
            cl.a().clone(),
            cl.b().columns(0, 1).into_owned(),
            cl.c().rows(2, 1) * (-kf),
            cl.d().view((2, 0), (1, 1)) * (-kf),
        )
    }

    /// The bandwidth cost of a stable loop `cl` whose step run is `run`: −f₃dB (Hz) when the
    /// loop is feasible, i.e. the DC reading within ±3 dB, each coil's peak current
    /// i_b + |i_c| within the drivers' limit and the tip within the aperture under the step
    /// disturbance; otherwise how far it is from feasible (> 0, so any feasible loop is
    /// better): the DC reading's excess in units of 3 dB plus the current's and the
    /// deflection's relative excesses. The band is credited up to `spec.band_limit_hz`.
    fn bandwidth_cost(&self, cl: &StateSpace, run: &RunSummary) -> Result<f64> {
        if cl.outputs() < 3 {
            return Err(SimError::InvalidArgument(
                "the bandwidth cost needs the loop's control currents".into(),
            ));
        }
        let h = self.instrument_of(cl)?;
        let h0 = h.dc_gain()?[(0, 0)].abs();
        let half_power = 2f64.sqrt().ln();
        let reading_excess = if h0 > 0.0 {
            (h0.ln().abs() - half_power).max(0.0) / half_power
        } else {
            f64::INFINITY
        };
        let current_excess =
            (run.peak_current - self.spec.max_current_a).max(0.0) / self.spec.max_current_a;
        let aperture_excess =
            (run.peak_deflection - APERTURE_RADIUS_M).max(0.0) / APERTURE_RADIUS_M;
        let infeasibility = reading_excess + current_excess + aperture_excess;
        if !infeasibility.is_finite() {
            return Err(SimError::Numerical(
                "the loop's reading or response is not finite".into(),
            ));
        }
        if infeasibility > 0.0 {
            return Ok(infeasibility);
        }
        // The DC reading is inside the band (checked above): where the gain first leaves it.
        let band = crate::analysis::band::band_edge(&h, 0.5f64.sqrt(), 2f64.sqrt())?.edge_hz;
        Ok(-band
            .unwrap_or(crate::analysis::band::BAND_SEARCH_MAX_HZ)
            .min(self.spec.band_limit_hz))
    }
}

#[derive(Debug, Clone)]
struct RunSummary {
    cost: f64,
    penalised: f64,
    peak_deflection: f64,
    peak_current: f64,
    peak_voltage: f64,
    /// The X and Y deflections and control currents at every step, when asked for.
    xy: Option<[Vec<f64>; 4]>,
}

/// One step of the optimisation, for a live display.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Start number (multi-start).
    pub start: usize,
    /// Iteration within the start.
    pub iteration: usize,
    /// Best (penalised) cost so far in this start.
    pub best_cost: f64,
    /// The best parameters so far.
    pub best: Vec<f64>,
}

/// The result of a tuning run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TuneResult {
    /// The best controller's evaluation.
    pub best: Evaluation,
    /// The start points tried.
    pub starts: Vec<Vec<f64>>,
    /// Cost evaluations in all.
    pub evaluations: usize,
    /// Iterations in all.
    pub iterations: usize,
    /// True when the search was stopped by the observer.
    pub cancelled: bool,
}

struct Relay<'a, F: FnMut(&Progress) -> Flow> {
    start: usize,
    sink: &'a mut F,
    cancelled: bool,
}

impl<F: FnMut(&Progress) -> Flow> Observer for Relay<'_, F> {
    fn observe(&mut self, iteration: usize, cost: f64, theta: &[f64]) -> Flow {
        let flow = (self.sink)(&Progress {
            start: self.start,
            iteration,
            best_cost: cost,
            best: theta.to_vec(),
        });
        if flow == Flow::Stop {
            self.cancelled = true;
        }
        flow
    }
}

impl Tuner {
    /// Nelder–Mead (thesis coefficients) from `theta0` and from `extra_starts` random
    /// restarts around it (log-uniform factors of up to 4 on each coefficient, seeded);
    /// `progress` sees every iteration and may stop the search.
    pub fn tune(
        &mut self,
        theta0: &[f64],
        extra_starts: usize,
        seed: u64,
        mut progress: impl FnMut(&Progress) -> Flow,
    ) -> Result<TuneResult> {
        ensure_finite("start point", theta0.iter())?;
        let raw = {
            self.scale = 1.0;
            self.cost(theta0)
        };
        if !raw.is_finite() {
            return Err(SimError::Unstable(
                "the start point gives an unstable loop; start from a stabilising controller"
                    .into(),
            ));
        }
        self.scale = if raw > 0.0 { raw } else { 1.0 };
        let mut noise = NoiseSource::new(seed);
        let mut starts = vec![theta0.to_vec()];
        for _ in 0..extra_starts {
            let s: Vec<f64> = theta0
                .iter()
                .map(|v| v * (4f64).powf(2.0 * noise.uniform() - 1.0))
                .collect();
            starts.push(s);
        }
        let nm = NelderMead {
            tol_x: 1e-4,
            tol_f: 1e-6,
            max_iter_per_param: (self.spec.max_iterations / theta0.len().max(1)).max(1),
            ..NelderMead::default()
        };
        let (mut best_theta, mut best_cost) = (theta0.to_vec(), raw / self.scale);
        let (mut evaluations, mut iterations, mut cancelled) = (0, 0, false);
        for (k, s) in starts.iter().enumerate() {
            if self.cost(s) == f64::INFINITY {
                continue;
            }
            let mut relay = Relay {
                start: k,
                sink: &mut progress,
                cancelled: false,
            };
            let this = &*self;
            let m = nm.minimize_cost(&mut |th: &[f64]| this.cost(th), s, &mut relay)?;
            evaluations += m.evaluations;
            iterations += m.iterations;
            if m.ssr < best_cost {
                best_cost = m.ssr;
                best_theta = m.theta;
            }
            if relay.cancelled {
                cancelled = true;
                break;
            }
        }
        let best = self.evaluate(&best_theta)?;
        Ok(TuneResult {
            best,
            starts,
            evaluations,
            iterations,
            cancelled,
        })
    }
}

/// A tuning run that advances a few iterations at a time (one start), so a browser tab can
/// interleave it with drawing, show its progress and cancel it between chunks.
#[derive(Debug, Clone)]
pub struct TuneRun {
    tuner: Tuner,
    run: NelderMeadRun,
}

impl Tuner {
    /// Starts a resumable run from `theta0` (which must give a stable loop).
    pub fn start(mut self, theta0: &[f64]) -> Result<TuneRun> {
        ensure_finite("start point", theta0.iter())?;
        self.scale = 1.0;
        let raw = self.cost(theta0);
        if !raw.is_finite() {
            return Err(SimError::Unstable(
                "the start point gives an unstable loop; start from a stabilising controller"
                    .into(),
            ));
        }
        self.scale = if raw > 0.0 { raw } else { 1.0 };
        let nm = NelderMead {
            tol_x: 1e-4,
            tol_f: 1e-6,
            max_iter_per_param: (self.spec.max_iterations / theta0.len().max(1)).max(1),
            ..NelderMead::default()
        };
        let this = self.clone();
        let run = NelderMeadRun::new(nm, theta0, &mut |th: &[f64]| this.cost(th))?;
        Ok(TuneRun { tuner: self, run })
    }

    /// A live re-tune (the plant has just changed a little): the search from `theta`, the
    /// last optimum, for at most `iterations` iterations, and the parameters it ends at.
    pub fn retune(mut self, theta: &[f64], iterations: usize) -> Result<Vec<f64>> {
        self.spec.max_iterations = iterations;
        let mut run = self.start(theta)?;
        while run.advance(iterations) == RunState::Running {}
        Ok(run.run.minimum()?.theta)
    }
}

impl TuneRun {
    /// Up to `iterations` more iterations; returns where the run stands.
    pub fn advance(&mut self, iterations: usize) -> RunState {
        let tuner = &self.tuner;
        for _ in 0..iterations {
            if self.run.iterate(&mut |th: &[f64]| tuner.cost(th)) != RunState::Running {
                break;
            }
        }
        self.run.state()
    }

    /// The progress so far (the best cost in the problem's units).
    pub fn progress(&self) -> Progress {
        Progress {
            start: 0,
            iteration: self.run.iterations(),
            best_cost: self.run.best_cost() * self.tuner.scale,
            best: self.run.best(),
        }
    }

    /// The current simplex (parameters, normalised cost), best first.
    pub fn simplex(&self) -> Vec<(Vec<f64>, f64)> {
        self.run.simplex()
    }

    /// Evaluates the best controller so far; `cancelled` records an early stop.
    pub fn finish(&self, cancelled: bool) -> Result<TuneResult> {
        let m = self.run.minimum()?;
        Ok(TuneResult {
            best: self.tuner.evaluate(&m.theta)?,
            starts: vec![],
            evaluations: m.evaluations,
            iterations: m.iterations,
            cancelled,
        })
    }
}

/// A row of the Table 5.6 comparison: the thesis's controller and ours for one cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparisonRow {
    /// The cost.
    pub cost: CostKind,
    /// The printed controller evaluated in this loop.
    pub printed: Evaluation,
    /// The printed settling time, s.
    pub printed_settling_time_s: f64,
    /// Ours, tuned in this loop.
    pub tuned: Evaluation,
}

/// Table 5.6 recomputed: for each cost, the printed coefficients evaluated honestly in
/// `template`, and the controller tuned here from `start`.
pub fn table_5_6(
    template: &ThesisLoop,
    start: &[f64],
    base: TuneSpec,
) -> Result<Vec<ComparisonRow>> {
    crate::control::thesis_table_5_6()
        .iter()
        .map(|row| {
            let spec = TuneSpec {
                cost: row.cost,
                structure: Structure::LeadLag,
                ..base
            };
            let mut tuner = Tuner::new(template.clone(), spec)?;
            let c = row.controller;
            let printed = tuner.evaluate(&[c.a1, c.a2, c.a3, c.a4])?;
            let tuned = tuner.tune(start, 0, 1, |_| Flow::Continue)?.best;
            Ok(ComparisonRow {
                cost: row.cost,
                printed,
                printed_settling_time_s: row.settling_time_s,
                tuned,
            })
        })
        .collect()
}

/// One point of the instrument's trade-off: the widest band the tuner found under one
/// current limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TradeoffPoint {
    /// The drivers' current limit of this point, A.
    pub max_current_a: f64,
    /// The band of the best controller found, Hz (its evaluation's; 1 kHz when wider); `None`
    /// when no controller the search met kept the reading within ±3 dB at DC, the coils
    /// within the limit and the tip within the aperture.
    pub band_hz: Option<f64>,
    /// The best controller's evaluation (its peak current is what the limit allowed).
    pub best: Evaluation,
}

/// Most points a trade-off sweep takes.
pub const MAX_TRADEOFF_POINTS: usize = 24;

/// Most rounds of re-tuning the points from each other's controllers.
const MAX_TRADEOFF_ROUNDS: usize = 3;

/// The instrument's trade-off, bandwidth against coil current: for each limit of `limits_a`
/// (sorted ascending here), the controller of `base.structure` maximising the bandwidth cost
/// under that limit. The searches are local, so the sweep runs twice: up the limits, each
/// search starting from whichever of `start` and the previous point's optimum (which meets a
/// looser limit too) costs less under the new limit; then down, each point re-tuned from any
/// other point's controller that does better under its limit (a design found for a loose limit
/// may draw less current than a tighter one allows). So no point's controller beats another's
/// under that other's limit, and the band never falls as the limit grows. `progress` sees each
/// iteration with the point's index and may stop the sweep; the points finished by then are
/// returned.
pub fn bandwidth_tradeoff(
    template: &ThesisLoop,
    base: TuneSpec,
    start: &[f64],
    limits_a: &[f64],
    mut progress: impl FnMut(usize, &Progress) -> Flow,
) -> Result<Vec<TradeoffPoint>> {
    ensure_finite("current limits", limits_a.iter())?;
    if limits_a.is_empty() || limits_a.len() > MAX_TRADEOFF_POINTS {
        return Err(SimError::InvalidArgument(format!(
            "a trade-off takes 1 to {MAX_TRADEOFF_POINTS} current limits, got {}",
            limits_a.len()
        )));
    }
    if let Some(l) = limits_a.iter().find(|&&l| l <= base.bias_a) {
        return Err(SimError::InvalidArgument(format!(
            "a current limit of {l} A leaves no control current above the {} A bias",
            base.bias_a
        )));
    }
    let mut limits = limits_a.to_vec();
    limits.sort_by(f64::total_cmp);
    let tuners = limits
        .iter()
        .map(|&limit| {
            Tuner::new(
                template.clone(),
                TuneSpec {
                    cost: CostKind::Bandwidth,
                    max_current_a: limit,
                    ..base
                },
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let point = |limit: f64, best: Evaluation| TradeoffPoint {
        max_current_a: limit,
        band_hz: (best.stable && best.cost <= 0.0).then(|| {
            best.instrument_band_hz
                .unwrap_or(crate::analysis::band::BAND_SEARCH_MAX_HZ)
        }),
        best,
    };
    // Up the limits.
    let mut points: Vec<TradeoffPoint> = Vec::with_capacity(limits.len());
    for (k, tuner) in tuners.iter().enumerate() {
        let mut tuner = tuner.clone();
        let from = match points.last() {
            Some(p) if tuner.cost(&p.best.theta) < tuner.cost(start) => p.best.theta.clone(),
            _ => start.to_vec(),
        };
        let r = tuner.tune(&from, 0, 1, |p| progress(k, p))?;
        if r.cancelled {
            return Ok(points);
        }
        points.push(point(limits[k], r.best));
    }
    // Then down and up again, until no point changes (at most MAX_TRADEOFF_ROUNDS rounds):
    // each point re-tuned from the best of the others' controllers under its own limit.
    let n = points.len();
    for _ in 0..MAX_TRADEOFF_ROUNDS {
        let mut changed = false;
        for k in (0..n).rev().chain(0..n) {
            let mut tuner = tuners[k].clone();
            let own = tuner.cost(&points[k].best.theta);
            let better = points
                .iter()
                .map(|p| (tuner.cost(&p.best.theta), &p.best.theta))
                .filter(|(c, _)| *c < own)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, th)| th.clone());
            let Some(from) = better else {
                continue;
            };
            let r = tuner.tune(&from, 0, 1, |p| progress(k, p))?;
            if r.cancelled {
                return Ok(points);
            }
            // The search never ends above its start, which beats the point's own controller.
            points[k] = point(limits[k], r.best);
            changed = true;
        }
        if !changed {
            break;
        }
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::thesis_table_5_6;

    /// A benign, stabilising lead-lag to start from.
    pub(crate) const START: [f64; 4] = [20.0, 100.0, 40.0, 400.0];

    fn tuner(cost: CostKind) -> Tuner {
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(
                crate::jig::DecouplerChoice::Printed,
                thesis_table_5_6()[0].controller,
            )
            .unwrap();
        Tuner::new(
            lp,
            TuneSpec {
                cost,
                horizon_s: 3.0,
                dt_s: 5e-3,
                max_iterations: 120,
                ..TuneSpec::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn tuning_lowers_each_integral_cost_and_keeps_the_loop_stable() {
        for cost in [CostKind::Ise, CostKind::Itae] {
            let mut t = tuner(cost);
            let before = t.evaluate(&START).unwrap();
            let r = t.tune(&START, 0, 1, |_| Flow::Continue).unwrap();
            assert!(r.best.stable, "{cost:?}");
            assert!(
                r.best.cost < before.cost,
                "{cost:?}: {} vs {}",
                r.best.cost,
                before.cost
            );
            assert!(
                r.best.theta[2] > 0.0 && r.best.theta[3] > 0.0,
                "controller stays stable"
            );
            // The reported cost is the cost of the reported controller.
            let again = t.evaluate(&r.best.theta).unwrap();
            assert!((again.cost - r.best.cost).abs() <= 1e-12 * r.best.cost);
        }
    }

    #[test]
    fn closing_the_open_loop_equals_the_interconnected_loop() {
        let t = tuner(CostKind::Ise);
        for theta in [START, [-534.098, 952.1692, 16.1885, 5.2866]] {
            let fast = t.closed_loop(&theta).unwrap();
            let mut lp = t.template.clone();
            let c = Structure::LeadLag.controller(&theta).unwrap();
            lp.controllers = [c, c];
            let slow = lp.linear().unwrap();
            for w in [0.0, 1.0, 13.0, 100.0] {
                let s = Complex64::new(0.0, w);
                let (a, b) = (fast.eval(s).unwrap(), slow.eval(s).unwrap());
                assert!((&a - &b).norm() <= 1e-9 * b.norm().max(1e-12), "ω = {w}");
            }
        }
    }

    #[test]
    fn closed_form_costs_equal_the_simulated_sums() {
        // The default 10 s, 1 kHz horizon, the coupled two-axis loop, several controllers
        // (well damped, lightly damped, slow): the shortcut must give the simulation's sums.
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(
                crate::jig::DecouplerChoice::Printed,
                thesis_table_5_6()[0].controller,
            )
            .unwrap();
        let mut fast_taken = 0;
        for cost in [CostKind::Ise, CostKind::Iae, CostKind::Itse, CostKind::Itae] {
            let t = Tuner::new(
                lp.clone(),
                TuneSpec {
                    cost,
                    disturbance_n: (0.03, -0.01),
                    ..TuneSpec::default()
                },
            )
            .unwrap();
            for theta in [
                START,
                [5.0, 40.0, 40.0, 400.0],
                [60.0, 300.0, 30.0, 300.0],
                [2.0, 9.0, 50.0, 90.0],
            ] {
                let cl = t.needed_outputs(t.closed_loop(&theta).unwrap()).unwrap();
                if !cl.is_stable().unwrap() {
                    continue;
                }
                let m = crate::sim::modal::ModalForm::new(&cl).unwrap();
                let mut sim = m.discretise(t.spec.dt_s).unwrap();
                let slow = t
                    .integrate(Stepper::Modal(m.discretise(t.spec.dt_s).unwrap()), false)
                    .unwrap()
                    .cost;
                if let Some(fast) = t.fast_cost(&mut sim) {
                    fast_taken += 1;
                    assert!(
                        (fast - slow).abs() <= 1e-9 * slow,
                        "{cost:?} {theta:?}: {fast} vs {slow}"
                    );
                }
                assert!((t.cost(&theta) - slow).abs() <= 1e-9 * slow);
            }
        }
        assert!(fast_taken >= 8, "the shortcut was taken {fast_taken} times");
    }

    #[test]
    fn one_simulation_gives_the_evaluation_and_the_trajectory() {
        let t = tuner(CostKind::Iae);
        let (ev, tr) = t.evaluate_with_trajectory(&START).unwrap();
        assert_eq!(ev, t.evaluate(&START).unwrap());
        let tr = tr.unwrap();
        assert_eq!((tr.t_s, tr.x_m, tr.y_m), t.trajectory(&START).unwrap());
        // The currents are the loop's own outputs: the peak matches the evaluation's.
        let (ix, iy) = &tr.control_current_a;
        assert_eq!(ix.len(), iy.len());
        let peak = ix
            .iter()
            .chain(iy)
            .fold(0.0f64, |a, v| a.max(t.spec.bias_a + v.abs()));
        assert!(
            (peak - ev.peak_current_a).abs() <= 1e-12 * peak,
            "{peak} vs {ev:?}"
        );
        let c = thesis_table_5_6()[0].controller;
        let (ev, tr) = t
            .evaluate_with_trajectory(&[c.a1, c.a2, c.a3, c.a4])
            .unwrap();
        assert!(!ev.stable && tr.is_none());
    }

    #[test]
    fn unstable_candidates_are_rejected_by_their_poles() {
        let t = tuner(CostKind::Ise);
        // The printed ISE controller with the printed decoupler: an unstable loop.
        let c = thesis_table_5_6()[0].controller;
        let theta = [c.a1, c.a2, c.a3, c.a4];
        assert_eq!(t.cost(&theta), f64::INFINITY);
        let ev = t.evaluate(&theta).unwrap();
        assert!(!ev.stable && ev.cost.is_infinite());
        assert!(ev.poles.iter().any(|p| p.re > 0.0));
        // An unstable controller is refused outright.
        assert_eq!(t.cost(&[20.0, 100.0, -1.0, 400.0]), f64::INFINITY);
        let mut t = t;
        assert!(t.tune(&theta, 0, 1, |_| Flow::Continue).is_err());
    }

    #[test]
    fn progress_is_streamed_and_can_cancel() {
        let mut t = tuner(CostKind::Iae);
        let mut seen = Vec::new();
        let r = t
            .tune(&START, 2, 7, |p| {
                seen.push(p.clone());
                if seen.len() >= 5 {
                    Flow::Stop
                } else {
                    Flow::Continue
                }
            })
            .unwrap();
        assert!(r.cancelled);
        assert_eq!(seen.len(), 5);
        assert!(seen.windows(2).all(|w| w[1].best_cost <= w[0].best_cost));
    }

    #[test]
    fn a_resumable_run_matches_the_one_shot_search() {
        let mut t = tuner(CostKind::Ise);
        let once = t.tune(&START, 0, 1, |_| Flow::Continue).unwrap();
        let mut run = tuner(CostKind::Ise).start(&START).unwrap();
        let mut chunks = 0;
        while run.advance(7) == RunState::Running {
            chunks += 1;
            assert!(run.progress().iteration <= 7 * chunks + 7);
        }
        let r = run.finish(false).unwrap();
        assert_eq!(
            r.best.theta, once.best.theta,
            "same iterations, same result"
        );
        assert_eq!(r.evaluations, once.evaluations);
        assert_eq!(run.simplex().len(), 5);
    }

    #[test]
    fn hinf_and_pid_and_metrics() {
        let mut t = tuner(CostKind::Hinf);
        let before = t.evaluate(&START).unwrap();
        let r = t.tune(&START, 0, 1, |_| Flow::Continue).unwrap();
        assert!(
            r.best.cost < before.cost,
            "{} vs {}",
            r.best.cost,
            before.cost
        );
        let ev = &r.best;
        assert!(ev.peak_deflection_m > 0.0 && ev.peak_current_a >= 0.2);
        assert!(ev.peak_voltage_v > 0.0 && ev.implied_accel_m_s2.is_finite());
        // A PID baseline: kp, ki, kd, τ_f.
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(
                crate::jig::DecouplerChoice::Printed,
                thesis_table_5_6()[0].controller,
            )
            .unwrap();
        let spec = TuneSpec {
            cost: CostKind::Ise,
            structure: Structure::Pid,
            horizon_s: 3.0,
            dt_s: 5e-3,
            ..TuneSpec::default()
        };
        let t = Tuner::new(lp, spec).unwrap();
        let ev = t.evaluate(&[0.5, 10.0, 0.1, 0.01]).unwrap();
        assert!(ev.stable, "{:?}", ev.poles);
        // With integral action the steady-state error vanishes.
        assert!(
            ev.steady_state_error_m.abs() < 1e-12,
            "{}",
            ev.steady_state_error_m
        );
    }

    #[test]
    fn the_table_5_6_comparison_evaluates_the_printed_rows_honestly() {
        let lp = crate::jig::JigModel::thesis()
            .thesis_loop(
                crate::jig::DecouplerChoice::Printed,
                thesis_table_5_6()[0].controller,
            )
            .unwrap();
        let rows = table_5_6(
            &lp,
            &START,
            TuneSpec {
                horizon_s: 2.0,
                dt_s: 1e-2,
                max_iterations: 20,
                ..TuneSpec::default()
            },
        )
        .unwrap();
        assert_eq!(rows.len(), 5);
        for r in &rows {
            assert!(!r.printed.stable, "{:?} is unstable in this loop", r.cost);
            assert!(r.tuned.stable);
        }
    }

    fn first_principles_loop() -> ThesisLoop {
        crate::jig::JigModel::first_principles()
            .thesis_loop(
                crate::jig::DecouplerChoice::None,
                thesis_table_5_6()[0].controller,
            )
            .unwrap()
    }

    fn bandwidth_spec() -> TuneSpec {
        TuneSpec {
            cost: CostKind::Bandwidth,
            horizon_s: 3.0,
            dt_s: 1e-3,
            max_iterations: 200,
            ..TuneSpec::default()
        }
    }

    #[test]
    fn the_bandwidth_cost_is_minus_the_band_the_instrument_reads() {
        let lp = first_principles_loop();
        let mut t = Tuner::new(lp.clone(), bandwidth_spec()).unwrap();
        let before = t.evaluate(&START).unwrap();
        let r = t.tune(&START, 0, 1, |_| Flow::Continue).unwrap();
        let ev = &r.best;
        assert!(ev.stable);
        assert!(ev.cost < 0.0, "a feasible design was found: {ev:?}");
        assert!(ev.cost <= before.cost, "{} vs {}", ev.cost, before.cost);
        // Feasible: the coils within the limit, the tip within the aperture.
        assert!(ev.peak_current_a <= t.spec.max_current_a + 1e-12, "{ev:?}");
        assert!(!ev.leaves_aperture);
        // The same band from the loop built the other way (interconnection, then the
        // accelerometer's own figures).
        let mut built = lp;
        let c = Structure::LeadLag.controller(&ev.theta).unwrap();
        built.controllers = [c, c];
        let ins = crate::instrument::accelerometer::instrument(&built).unwrap();
        let band = ins.true_band_hz.expect("a band below 1 kHz");
        let credited = band.min(t.spec.band_limit_hz);
        assert!(
            (credited + ev.cost).abs() <= 1e-6 * band,
            "{band} vs {}",
            ev.cost
        );
        let own = ev.instrument_band_hz.expect("the evaluation's band");
        assert!((own - band).abs() <= 1e-9 * band, "{own} vs {band}");
        assert!((0.5f64.sqrt()..=2f64.sqrt()).contains(&ins.scale_factor.abs()));
    }

    #[test]
    fn an_infeasible_loop_costs_more_than_any_feasible_one() {
        // A limit the start exceeds: the cost measures the excess and is positive.
        let spec = TuneSpec {
            max_current_a: 0.2 + 1e-6,
            ..bandwidth_spec()
        };
        let t = Tuner::new(first_principles_loop(), spec).unwrap();
        let ev = t.evaluate(&START).unwrap();
        assert!(ev.stable);
        assert!(ev.peak_current_a > spec.max_current_a);
        assert!(ev.cost > 0.0, "{ev:?}");
        let expected = (ev.peak_current_a - spec.max_current_a) / spec.max_current_a;
        assert!(ev.cost >= expected - 1e-12, "{} vs {expected}", ev.cost);
    }

    #[test]
    fn a_looser_current_limit_never_narrows_the_band() {
        let base = TuneSpec {
            max_iterations: 120,
            ..bandwidth_spec()
        };
        let limits = [0.8, 0.3, 0.5];
        let mut seen = Vec::new();
        let pts = bandwidth_tradeoff(&first_principles_loop(), base, &START, &limits, |k, _| {
            seen.push(k);
            Flow::Continue
        })
        .unwrap();
        assert_eq!(
            pts.iter().map(|p| p.max_current_a).collect::<Vec<_>>(),
            [0.3, 0.5, 0.8]
        );
        assert!(seen.contains(&2));
        let bands: Vec<f64> = pts.iter().map(|p| p.band_hz.unwrap_or(0.0)).collect();
        assert!(bands[2] > 0.0, "{pts:?}");
        for w in bands.windows(2) {
            assert!(w[1] >= w[0] - 1e-9, "{bands:?}");
        }
        // No point's controller does better under another point's limit than that point's.
        for (i, p) in pts.iter().enumerate() {
            let t = Tuner::new(
                first_principles_loop(),
                TuneSpec {
                    max_current_a: p.max_current_a,
                    ..base
                },
            )
            .unwrap();
            for q in &pts {
                assert!(
                    t.cost(&q.best.theta) >= t.cost(&p.best.theta) - 1e-9,
                    "point {i} ({} A) beaten by the {} A controller",
                    p.max_current_a,
                    q.max_current_a
                );
            }
        }
        for p in pts.iter().filter(|p| p.band_hz.is_some()) {
            assert!(p.best.peak_current_a <= p.max_current_a + 1e-12, "{p:?}");
        }
        // A stop after the first iteration returns what was finished: nothing.
        let none = bandwidth_tradeoff(&first_principles_loop(), base, &START, &limits, |_, _| {
            Flow::Stop
        })
        .unwrap();
        assert!(none.is_empty());
        // Limits at or under the bias, or too many, are refused with a message.
        let e = bandwidth_tradeoff(&first_principles_loop(), base, &START, &[0.2], |_, _| {
            Flow::Continue
        })
        .unwrap_err();
        assert!(e.to_string().contains("bias"), "{e}");
        assert!(bandwidth_tradeoff(
            &first_principles_loop(),
            base,
            &START,
            &[0.5; 25],
            |_, _| { Flow::Continue }
        )
        .is_err());
    }
}
