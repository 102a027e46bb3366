//! Uncertainty from your own fit: Monte Carlo over an identified model's parameter
//! covariance, for a fixed controller and decoupler.
//!
//! An identified channel carries its fit's covariance Σ = s²(JᵀJ)⁻¹ of (k, c, ωₙ²)
//! (`jig::model::ChannelFit`; a model written before covariances were kept has the standard
//! errors alone, and then Σ is their diagonal). Each draw takes every identified channel's
//! parameters as θ = θ̂ + L z, with LLᵀ = Σ (Cholesky) and z standard normal from a seeded
//! source, centred on the model's channel as it is now; the other channels, the coils, the
//! decoupler (the nominal model's matrix, held fixed: a decoupler is computed once, from the
//! model, and then meets the true plant) and the controllers stay. For each draw:
//!
//! - whether the two-axis closed loop is stable (its poles);
//! - for a stable one, the X loop's classic gain and phase margins (`analysis::margins`),
//!   its balanced disk margin and Ms (`analysis::loop_shape`);
//! - the X deflection after a step disturbance force on X, on a fixed time grid;
//! - |L(jω)| of the X loop and the accelerometer's |â/a|(jω) on a frequency grid, and the
//!   accelerometer's bandwidth (`instrument::accelerometer`).
//!
//! The report gives P(stable), the margins' worst case, 5th percentile and median over the
//! stable draws, and the bands (5th, 50th and 95th percentiles at each time or frequency)
//! of the deflection, the loop gain and the instrument's response.
//! A draw whose channel is not a string (ωₙ² ≤ 0 or c < 0) or leaves the model's limits is
//! counted apart and not simulated. Percentiles are linear between order statistics (numpy's default).

use crate::analysis::margins::margins_ss;
use crate::control::closed_loop::{Controller, ThesisLoop};
use crate::error::{Result, SimError};
use crate::jig::model::{Channel, ChannelId, DecouplerChoice, JigModel, Origin};
use crate::lti::Lti;
use crate::physics::sensor::NoiseSource;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// What to draw and simulate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobustOptions {
    /// Number of draws (1 to 10 000).
    pub draws: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// Length of the disturbance response, s.
    pub horizon_s: f64,
    /// Samples of the disturbance response.
    pub samples: usize,
    /// Step disturbance force on X, N.
    pub disturbance_n: f64,
}

impl Default for RobustOptions {
    /// 200 draws, seed 1, 10 s of response at 201 samples, 0.03 N (the CLI's `simulate`).
    fn default() -> Self {
        Self {
            draws: 200,
            seed: 1,
            horizon_s: 10.0,
            samples: 201,
            disturbance_n: 0.03,
        }
    }
}

/// A number's spread over the stable draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// The worst draw (the smallest margin; the largest Ms).
    pub worst: f64,
    /// The 5th percentile on the bad side (the 95th for Ms).
    pub p05: f64,
    /// The median.
    pub median: f64,
}

/// A curve's band over the stable draws: its 5th, 50th and 95th percentiles at each x.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Band {
    /// Where the curve is sampled (times in s, or frequencies in rad/s).
    pub x: Vec<f64>,
    /// 5th percentile at each x.
    pub p05: Vec<f64>,
    /// Median.
    pub median: Vec<f64>,
    /// 95th percentile.
    pub p95: Vec<f64>,
}

impl Band {
    /// The band of `curves` (one a draw, each sampled at `x`).
    fn of(x: Vec<f64>, curves: &[Vec<f64>]) -> Self {
        let mut b = Band {
            x,
            ..Band::default()
        };
        if curves.is_empty() {
            return b;
        }
        let mut col = vec![0.0; curves.len()];
        for k in 0..b.x.len() {
            for (c, r) in col.iter_mut().zip(curves) {
                *c = r[k];
            }
            col.sort_by(f64::total_cmp);
            b.p05.push(percentile(&col, 0.05));
            b.median.push(percentile(&col, 0.5));
            b.p95.push(percentile(&col, 0.95));
        }
        b
    }
}

/// Frequencies of the frequency-response bands: 100 from 0.1 to 1000 rad/s.
pub const BAND_POINTS: usize = 100;

/// What the draws give.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustReport {
    /// Draws made.
    pub draws: usize,
    /// The channels drawn (those with a fit record).
    pub channels: Vec<ChannelId>,
    /// Draws whose closed loop is stable.
    pub stable_draws: usize,
    /// Draws with a channel that is not a string (ωₙ² ≤ 0 or c < 0).
    pub non_physical_draws: usize,
    /// stable_draws / draws.
    pub p_stable: f64,
    /// The X loop's classic gain margin, dB (∞ where there is no phase crossover).
    pub gain_margin_db: Option<Spread>,
    /// The X loop's classic phase margin, degrees.
    pub phase_margin_deg: Option<Spread>,
    /// The X loop's balanced disk margin α.
    pub disk_alpha: Option<Spread>,
    /// Ms = ‖S‖∞ of the X loop (worst: the largest).
    pub ms: Option<Spread>,
    /// The X deflection after the disturbance, m (x: time, s).
    pub fan: Band,
    /// |L(jω)| of the X loop, dB (x: ω, rad/s).
    pub loop_gain_db: Band,
    /// The accelerometer's |â/a|(jω), dB (x: ω, rad/s; `instrument::accelerometer`).
    pub instrument_db: Band,
    /// The accelerometer's bandwidth, Hz (worst: the narrowest), over the draws whose
    /// response leaves the band below 1 kHz.
    pub bandwidth_hz: Option<Spread>,
    /// True for a report of [`RobustRun::fans`] alone: the margins, Ms and bandwidth are
    /// still being computed (their spreads are `None`).
    #[serde(default)]
    pub margins_pending: bool,
}

/// Linear interpolation between order statistics of sorted `v` at fraction `q` (0…1).
fn percentile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let x = q * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    if v[hi] == v[lo] {
        // Equal neighbours, ∞ among them (a margin with no crossing), need no weighing.
        return v[lo];
    }
    v[lo] + (x - lo as f64) * (v[hi] - v[lo])
}

fn spread(mut v: Vec<f64>, larger_is_worse: bool) -> Option<Spread> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(if larger_is_worse {
        Spread {
            worst: v[v.len() - 1],
            p05: percentile(&v, 0.95),
            median: percentile(&v, 0.5),
        }
    } else {
        Spread {
            worst: v[0],
            p05: percentile(&v, 0.05),
            median: percentile(&v, 0.5),
        }
    })
}

/// The parameter names of a second-order fit, in `Channel` order.
const NAMES: [&str; 3] = [
    "gain_m_s2_per_unit",
    "damping_coeff_per_s",
    "omega_sq_rad2_s2",
];

/// One identified channel's draw: its centre (fit units: k in m·s⁻² per A) and Cholesky
/// factor.
struct Uncertain {
    channel: ChannelId,
    centre: DVector<f64>,
    factor: DMatrix<f64>,
}

fn uncertain_channels(model: &JigModel) -> Result<Vec<Uncertain>> {
    let Origin::Identified(id) = &model.provenance.origin else {
        return Err(SimError::InvalidArgument(
            "the model carries no fit uncertainty (it is a preset): identify its channels \
             from your data first"
                .into(),
        ));
    };
    let mut out = Vec::new();
    for fit in &id.channels {
        let idx: Option<Vec<usize>> = NAMES
            .iter()
            .map(|n| fit.params.iter().position(|p| p.name == *n))
            .collect();
        let Some(idx) = idx else { continue };
        let p = fit.params.len();
        let sigma = match &fit.covariance {
            Some(cov) if cov.len() == p * p => {
                DMatrix::from_fn(3, 3, |i, j| cov[idx[i] * p + idx[j]])
            }
            _ => {
                let se: Option<Vec<f64>> = idx.iter().map(|&i| fit.params[i].std_err).collect();
                let Some(se) = se else { continue };
                DMatrix::from_fn(3, 3, |i, j| if i == j { se[i] * se[i] } else { 0.0 })
            }
        };
        let ch = model.channels[fit.channel.index()];
        let centre = DVector::from_vec(vec![ch.gain * 1e-3, ch.damping_per_s, ch.stiffness_per_s2]);
        // A covariance that is not positive definite (a parameter the data did not fix)
        // falls back to its diagonal.
        let factor = nalgebra::Cholesky::new(sigma.clone())
            .map(|c| c.l())
            .or_else(|| {
                nalgebra::Cholesky::new(DMatrix::from_diagonal(&sigma.diagonal())).map(|c| c.l())
            })
            .ok_or_else(|| {
                SimError::InvalidArgument(format!(
                    "the fit of {} has a negative variance",
                    fit.channel.name()
                ))
            })?;
        out.push(Uncertain {
            channel: fit.channel,
            centre,
            factor,
        });
    }
    if out.is_empty() {
        return Err(SimError::InvalidArgument(
            "no identified channel of the model records its parameters' uncertainty".into(),
        ));
    }
    Ok(out)
}

/// `draws` models drawn from `uncertain`'s channels of `model` (seeded): `None` for a draw
/// outside what a string can be (ωₙ² ≤ 0 or c < 0) or outside the model's limits (a draw far
/// in a wide interval's tail), which is not a jig to simulate.
fn draw_models(
    model: &JigModel,
    uncertain: &[Uncertain],
    draws: usize,
    seed: u64,
) -> Result<Vec<Option<JigModel>>> {
    let mut noise = NoiseSource::new(seed);
    let mut out = Vec::with_capacity(draws);
    for _ in 0..draws {
        let mut drawn = model.clone();
        let mut physical = true;
        for u in uncertain {
            let z = DVector::from_fn(3, |_, _| noise.normal());
            let th = &u.centre + &u.factor * z;
            if !(th[1] >= 0.0 && th[2] > 0.0 && th.iter().all(|v| v.is_finite())) {
                physical = false;
            }
            drawn.channels[u.channel.index()] = Channel {
                gain: th[0] * 1e3,
                damping_per_s: th[1],
                stiffness_per_s2: th[2],
            };
        }
        out.push((physical && drawn.validate().is_ok()).then_some(drawn));
    }
    Ok(out)
}

/// How a robust tuning weighs the draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobustTuneOptions {
    /// Draws of the identified channels (1 to 1000; each costs a simulation per candidate).
    pub draws: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// The quantile of the draws' costs minimised (0.9: the cost's 90th percentile). An
    /// unstable draw costs ∞, so a candidate whose share of unstable draws exceeds 1 − q is
    /// rejected like an unstable nominal loop.
    pub quantile: f64,
}

impl Default for RobustTuneOptions {
    /// 40 draws, seed 1, the 90th percentile.
    fn default() -> Self {
        Self {
            draws: 40,
            seed: 1,
            quantile: 0.9,
        }
    }
}

/// A controller tuned on the draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustTuneResult {
    /// The controller's parameters.
    pub theta: Vec<f64>,
    /// The quantile of the draws' costs at the start.
    pub start_quantile_cost: f64,
    /// The quantile of the draws' costs at the result (what was minimised).
    pub quantile_cost: f64,
    /// The share of the (physical) draws whose loop is stable with the result.
    pub p_stable: f64,
    /// Draws used (the physical ones).
    pub draws_used: usize,
    /// The nominal model's evaluation of the result.
    pub nominal: crate::control::tune::Evaluation,
    /// Nelder–Mead iterations.
    pub iterations: usize,
    /// Evaluations of the quantile cost.
    pub evaluations: usize,
}

/// The `q` quantile (0…1) of `costs` by the nearest rank from below (∞ sorts last).
fn quantile_of(costs: &mut [f64], q: f64) -> f64 {
    costs.sort_by(f64::total_cmp);
    let k = ((q * costs.len() as f64).ceil() as usize).clamp(1, costs.len());
    costs[k - 1]
}

/// A robust tuning (issue: "minimise the cost's 90th percentile over the draws"): the
/// controller of `spec.structure` minimising the `opts.quantile` of `spec.cost` over draws
/// of `model`'s identified channels from their fit covariance, the decoupler `decoupler` of
/// the nominal model held, by Nelder–Mead from `start`; `progress` sees each iteration (the
/// normalised quantile cost) and may stop it.
pub fn robust_tune(
    model: &JigModel,
    decoupler: DecouplerChoice,
    spec: crate::control::tune::TuneSpec,
    opts: &RobustTuneOptions,
    start: &[f64],
    progress: &mut impl crate::numerics::optimise::Observer,
) -> Result<RobustTuneResult> {
    use crate::control::tune::Tuner;
    if !(1..=1000).contains(&opts.draws) {
        return Err(SimError::InvalidArgument(format!(
            "a robust tuning takes 1 to 1000 draws, got {}",
            opts.draws
        )));
    }
    if !(opts.quantile > 0.0 && opts.quantile <= 1.0) {
        return Err(SimError::InvalidArgument(format!(
            "the quantile must be in (0, 1], got {}",
            opts.quantile
        )));
    }
    crate::error::ensure_finite("start point", start.iter())?;
    let uncertain = uncertain_channels(model)?;
    let placeholder = spec.structure.controller(start)?;
    let nominal = model.thesis_loop(decoupler, placeholder)?;
    let mut tuners = Vec::new();
    for drawn in draw_models(model, &uncertain, opts.draws, opts.seed)?
        .into_iter()
        .flatten()
    {
        let mut lp = nominal.clone();
        lp.plant = drawn.plant_channels()?;
        tuners.push(Tuner::new(lp, spec)?);
    }
    if tuners.is_empty() {
        return Err(SimError::InvalidArgument(
            "no draw of the fit is a string to tune for: the intervals are too wide".into(),
        ));
    }
    let mut costs = vec![0.0; tuners.len()];
    let mut quantile = |theta: &[f64]| {
        for (c, t) in costs.iter_mut().zip(&tuners) {
            *c = t.cost(theta);
        }
        quantile_of(&mut costs, opts.quantile)
    };
    let start_cost = quantile(start);
    if !start_cost.is_finite() {
        return Err(SimError::Unstable(format!(
            "the start point's loop is unstable in more than {:.0} % of the draws; start from a \
             controller that holds them",
            100.0 * (1.0 - opts.quantile)
        )));
    }
    let scale = if start_cost > 0.0 { start_cost } else { 1.0 };
    let nm = crate::numerics::optimise::NelderMead {
        tol_x: 1e-4,
        tol_f: 1e-6,
        max_iter_per_param: (spec.max_iterations / start.len().max(1)).max(1),
        ..crate::numerics::optimise::NelderMead::default()
    };
    let m = nm.minimize_cost(&mut |th: &[f64]| quantile(th) / scale, start, progress)?;
    let (best, best_cost) = if m.ssr * scale <= start_cost {
        (m.theta, m.ssr * scale)
    } else {
        (start.to_vec(), start_cost)
    };
    let stable = tuners.iter().filter(|t| t.cost(&best).is_finite()).count();
    let nominal_eval = Tuner::new(nominal, spec)?.evaluate(&best)?;
    Ok(RobustTuneResult {
        theta: best,
        start_quantile_cost: start_cost,
        quantile_cost: best_cost,
        p_stable: stable as f64 / tuners.len() as f64,
        draws_used: tuners.len(),
        nominal: nominal_eval,
        iterations: m.iterations,
        evaluations: m.evaluations,
    })
}

/// Monte Carlo over `model`'s fit uncertainty with `controller` on both axes and the
/// decoupler `decoupler` of the nominal model (see the module's documentation).
pub fn robust(
    model: &JigModel,
    decoupler: DecouplerChoice,
    controller: impl Into<Controller>,
    opts: &RobustOptions,
) -> Result<RobustReport> {
    let whole = robust_part(model, decoupler, controller, opts, Part::WHOLE)?;
    RobustReport::from_parts(opts, &[whole])
}

/// A share of the draws: those whose number i (0-based, in the seeded order) has
/// i mod `of` = `index`, so that parts of one Monte Carlo can run side by side (two Web
/// Workers on two cores) and merge into the report the whole run gives, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Part {
    /// Which share, 0 ≤ index < of.
    pub index: usize,
    /// Into how many shares the draws are dealt (1 to 64).
    pub of: usize,
}

impl Part {
    /// Every draw.
    pub const WHOLE: Part = Part { index: 0, of: 1 };
}

/// What one [`Part`] of the draws gave, before the percentiles: every stable draw's numbers
/// and curves (unordered: a report sorts them, so the parts' order does not matter).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobustDraws {
    /// The channels drawn.
    pub channels: Vec<ChannelId>,
    /// Draws this part made.
    pub draws: usize,
    /// Of them, those with a closed loop that is stable.
    pub stable_draws: usize,
    /// Of them, those that are not a string.
    pub non_physical_draws: usize,
    /// Each stable draw's gain margin (dB), phase margin (deg), balanced α and Ms.
    pub margins: Vec<[f64; 4]>,
    /// The stable draws' bandwidths, Hz (those whose response leaves its band below 1 kHz).
    pub bandwidth_hz: Vec<f64>,
    /// The response's times, s (empty when no draw was stable).
    pub t_s: Vec<f64>,
    /// Each stable draw's X deflection, m.
    pub responses: Vec<Vec<f64>>,
    /// Each stable draw's |L(jω)|, dB, on [`BAND_POINTS`] frequencies from 0.1 to 1000 rad/s.
    pub loop_db: Vec<Vec<f64>>,
    /// Each stable draw's |â/a|(jω), dB, on the same frequencies.
    pub instrument_db: Vec<Vec<f64>>,
    /// Whether `margins` and `bandwidth_hz` are computed ([`RobustRun::finish`]).
    pub margins_done: bool,
}

fn check_options(opts: &RobustOptions) -> Result<()> {
    if !(1..=10_000).contains(&opts.draws) {
        return Err(SimError::InvalidArgument(format!(
            "1 to 10 000 draws, got {}",
            opts.draws
        )));
    }
    crate::error::ensure_finite(
        "robust options",
        [opts.horizon_s, opts.disturbance_n].iter(),
    )?;
    if opts.horizon_s <= 0.0 || !(2..=100_000).contains(&opts.samples) {
        return Err(SimError::InvalidArgument(
            "the response needs a positive horizon and 2 to 100 000 samples".into(),
        ));
    }
    Ok(())
}

/// The draws of `part` of [`robust`]'s Monte Carlo (every part draws the same seeded models
/// and evaluates its share of them).
pub fn robust_part(
    model: &JigModel,
    decoupler: DecouplerChoice,
    controller: impl Into<Controller>,
    opts: &RobustOptions,
    part: Part,
) -> Result<RobustDraws> {
    RobustRun::new(model, decoupler, controller, opts, part)?.finish()
}

/// One stable draw between the two stages of a [`RobustRun`].
#[derive(Debug, Clone)]
struct Closed {
    l: crate::lti::ss::StateSpace,
    h: crate::lti::ss::StateSpace,
}

/// A part of the Monte Carlo in two stages, so that the curves can be shown before the
/// margins are found: [`RobustRun::fans`] closes each draw's loop, checks its poles and
/// computes its deflection, |L| and |â/a| (about 40 % of the work), [`RobustRun::finish`]
/// adds the classic and disk margins, Ms and the bandwidth.
#[derive(Debug, Clone)]
pub struct RobustRun {
    out: RobustDraws,
    closed: Vec<Closed>,
}

impl RobustRun {
    /// Draws the models of `part` (nothing is closed yet).
    pub fn new(
        model: &JigModel,
        decoupler: DecouplerChoice,
        controller: impl Into<Controller>,
        opts: &RobustOptions,
        part: Part,
    ) -> Result<Self> {
        check_options(opts)?;
        if !(1..=64).contains(&part.of) || part.index >= part.of {
            return Err(SimError::InvalidArgument(format!(
                "part {} of {} of the draws",
                part.index, part.of
            )));
        }
        let uncertain = uncertain_channels(model)?;
        let nominal: ThesisLoop = model.thesis_loop(decoupler, controller)?;
        let drawn_models = draw_models(model, &uncertain, opts.draws, opts.seed)?;
        let mut out = RobustDraws {
            channels: uncertain.iter().map(|u| u.channel).collect(),
            ..RobustDraws::default()
        };
        let omega = crate::lti::freq::logspace(-1.0, 3.0, BAND_POINTS);
        let db = |b: crate::lti::freq::Bode| b.mag_db;
        let mut closed = Vec::new();
        for (i, drawn) in drawn_models.into_iter().enumerate() {
            if i % part.of != part.index {
                continue;
            }
            out.draws += 1;
            let Some(drawn) = drawn else {
                out.non_physical_draws += 1;
                continue;
            };
            let mut lp = nominal.clone();
            lp.plant = drawn.plant_channels()?;
            let cl = lp.linear()?;
            if !cl.is_stable()? {
                continue;
            }
            out.stable_draws += 1;
            let l = lp.axis_loop_gain(0)?;
            out.loop_db.push(db(l.freq_response(&omega)?.bode(0, 0)?));
            // The instrument from the linear form built already.
            let h = crate::instrument::accelerometer::instrument_of_linear(
                &cl,
                lp.reading.force_per_control_current_n_per_a,
            )?;
            out.instrument_db
                .push(db(h.freq_response(&omega)?.bode(0, 0)?));
            let r = crate::sim::step_response(&cl, 0, opts.horizon_s, opts.samples)?;
            if out.t_s.is_empty() {
                out.t_s = r.t_s.clone();
            }
            out.responses.push(
                r.output(0)?
                    .iter()
                    .map(|x| x * opts.disturbance_n)
                    .collect(),
            );
            closed.push(Closed { l, h });
        }
        Ok(Self { out, closed })
    }

    /// The first stage's draws: P(stable) and the curves, no margins yet
    /// ([`RobustDraws::margins_done`] false).
    pub fn fans(&self) -> RobustDraws {
        self.out.clone()
    }

    /// Every draw's numbers: the first stage's with each stable draw's margins, Ms and
    /// bandwidth.
    pub fn finish(mut self) -> Result<RobustDraws> {
        for c in &self.closed {
            let m = margins_ss(&c.l)?;
            // Two H∞ norms: Mt is not reported; the loop is known stable.
            let (s_peak, balanced) = crate::analysis::loop_shape::ms_and_balanced(&c.l)?;
            self.out.margins.push([
                20.0 * m.gain_margin.log10(),
                m.phase_margin_deg,
                balanced.alpha,
                s_peak.norm,
            ]);
            if let Some(bw) = crate::instrument::accelerometer::relative_band(&c.h)?
                .1
                .edge_hz
            {
                self.out.bandwidth_hz.push(bw);
            }
        }
        self.out.margins_done = true;
        Ok(self.out)
    }
}

impl RobustReport {
    /// The report of the parts of one Monte Carlo (made with the same model, controller and
    /// `opts`; together they hold every draw once).
    pub fn from_parts(opts: &RobustOptions, parts: &[RobustDraws]) -> Result<Self> {
        check_options(opts)?;
        let made: usize = parts.iter().map(|p| p.draws).sum();
        if made != opts.draws {
            return Err(SimError::InvalidArgument(format!(
                "the parts hold {made} draws of {}",
                opts.draws
            )));
        }
        let channels = parts
            .first()
            .map(|p| p.channels.clone())
            .unwrap_or_default();
        if parts.iter().any(|p| p.channels != channels) {
            return Err(SimError::InvalidArgument(
                "the parts drew different channels".into(),
            ));
        }
        let sum = |f: fn(&RobustDraws) -> usize| parts.iter().map(f).sum::<usize>();
        let stable_draws = sum(|p| p.stable_draws);
        let all = |f: fn(&RobustDraws) -> &Vec<Vec<f64>>| {
            parts.iter().flat_map(f).cloned().collect::<Vec<_>>()
        };
        let margin = |k: usize| {
            parts
                .iter()
                .flat_map(|p| p.margins.iter().map(move |m| m[k]))
                .collect::<Vec<f64>>()
        };
        let t_s = parts
            .iter()
            .find(|p| !p.t_s.is_empty())
            .map(|p| p.t_s.clone())
            .unwrap_or_default();
        let omega = crate::lti::freq::logspace(-1.0, 3.0, BAND_POINTS);
        let margins_done = parts.iter().all(|p| p.margins_done);
        let margin = |k: usize| {
            if margins_done {
                margin(k)
            } else {
                Vec::new()
            }
        };
        Ok(RobustReport {
            margins_pending: !margins_done,
            draws: opts.draws,
            channels,
            stable_draws,
            non_physical_draws: sum(|p| p.non_physical_draws),
            p_stable: stable_draws as f64 / opts.draws as f64,
            gain_margin_db: spread(margin(0), false),
            phase_margin_deg: spread(margin(1), false),
            disk_alpha: spread(margin(2), false),
            ms: spread(margin(3), true),
            fan: Band::of(t_s, &all(|p| &p.responses)),
            loop_gain_db: Band::of(omega.clone(), &all(|p| &p.loop_db)),
            instrument_db: Band::of(omega, &all(|p| &p.instrument_db)),
            bandwidth_hz: if margins_done {
                spread(
                    parts
                        .iter()
                        .flat_map(|p| p.bandwidth_hz.iter().copied())
                        .collect(),
                    false,
                )
            } else {
                None
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::loop_shape::LoopShape;
    use crate::control::LeadLag;
    use crate::identify::data::InputKind;
    use crate::identify::fit::{fit_experiment, FitOptions};
    use crate::identify::models::ModelKind;
    use crate::jig::model::Estimator;
    use crate::jig::virtual_jig::{Excitation, Jig};

    const C: LeadLag = LeadLag {
        a1: 20.0,
        a2: 100.0,
        a3: 40.0,
        a4: 400.0,
    };

    /// The thesis model with G_XX identified from a virtual-jig step with `noise_m` of
    /// sensor noise.
    fn identified(noise_m: f64) -> JigModel {
        let m = JigModel::thesis();
        let jig = Jig::from_model(&m, noise_m, 5).unwrap();
        let e = jig
            .run("X step", true, Excitation::THESIS_STEP, 60.0)
            .unwrap();
        let f = fit_experiment(&e, ModelKind::SecondOrder, &FitOptions::default()).unwrap();
        assert!(f.covariance.is_some());
        m.with_fitted_channels(
            &f,
            InputKind::CurrentA,
            Estimator::StepLeastSquares,
            &[ChannelId::Gxx],
        )
        .unwrap()
    }

    #[test]
    fn parts_side_by_side_make_the_whole_report_bit_for_bit() {
        let model = identified(5e-5);
        let opts = RobustOptions {
            draws: 25,
            ..RobustOptions::default()
        };
        let whole = robust(&model, DecouplerChoice::Printed, C, &opts).unwrap();
        let parts: Vec<RobustDraws> = (0..3)
            .map(|k| {
                robust_part(
                    &model,
                    DecouplerChoice::Printed,
                    C,
                    &opts,
                    Part { index: k, of: 3 },
                )
                .unwrap()
            })
            .collect();
        assert_eq!(parts.iter().map(|p| p.draws).collect::<Vec<_>>(), [9, 8, 8]);
        // In any order.
        let reversed: Vec<RobustDraws> = parts.iter().rev().cloned().collect();
        assert_eq!(RobustReport::from_parts(&opts, &reversed).unwrap(), whole);
        assert_eq!(RobustReport::from_parts(&opts, &parts).unwrap(), whole);
        // A missing part, a part out of range, another run's part: refused.
        assert!(RobustReport::from_parts(&opts, &parts[..2]).is_err());
        let bad = Part { index: 3, of: 3 };
        assert!(robust_part(&model, DecouplerChoice::Printed, C, &opts, bad).is_err());
        let mut other = parts.clone();
        other[0].channels.clear();
        assert!(RobustReport::from_parts(&opts, &other).is_err());
        // The first stage alone: the same curves and P(stable), the margins pending.
        let fans: Vec<RobustDraws> = (0..2)
            .map(|k| {
                RobustRun::new(
                    &model,
                    DecouplerChoice::Printed,
                    C,
                    &opts,
                    Part { index: k, of: 2 },
                )
                .unwrap()
                .fans()
            })
            .collect();
        let early = RobustReport::from_parts(&opts, &fans).unwrap();
        assert!(early.margins_pending && !whole.margins_pending);
        assert_eq!(
            (early.fan.clone(), early.p_stable),
            (whole.fan.clone(), whole.p_stable)
        );
        assert_eq!(early.instrument_db, whole.instrument_db);
        assert!(early.ms.is_none() && early.bandwidth_hz.is_none() && whole.ms.is_some());
    }

    #[test]
    fn draws_spread_with_the_fit_and_the_median_is_the_nominal_loop() {
        let model = identified(5e-5);
        let opts = RobustOptions {
            draws: 60,
            ..RobustOptions::default()
        };
        let r = robust(&model, DecouplerChoice::Printed, C, &opts).unwrap();
        assert_eq!(r.channels, vec![ChannelId::Gxx]);
        assert_eq!(r.draws, 60);
        assert_eq!(r.stable_draws + r.non_physical_draws, 60);
        // The fit pins the channel to a fraction of a per cent: every draw holds, and the
        // margins barely move about the nominal loop's.
        let lp = model.thesis_loop(DecouplerChoice::Printed, C).unwrap();
        let nominal = LoopShape::of_loop_gain(&lp.axis_loop_gain(0).unwrap()).unwrap();
        let a = r.disk_alpha.unwrap();
        assert!(a.worst <= a.p05 && a.p05 <= a.median);
        assert!((a.median - nominal.balanced().alpha).abs() < 0.01 * nominal.balanced().alpha);
        let ms = r.ms.unwrap();
        assert!(ms.worst >= ms.p05 && ms.p05 >= ms.median);
        // The fan: ordered bands about a median that starts at rest.
        assert_eq!(r.fan.x.len(), opts.samples);
        assert_eq!(r.fan.median[0], 0.0);
        for b in [&r.fan, &r.loop_gain_db, &r.instrument_db] {
            assert_eq!(b.p95.len(), b.x.len());
            for k in 0..b.x.len() {
                assert!(b.p05[k] <= b.median[k] && b.median[k] <= b.p95[k], "{k}");
            }
        }
        // The loop gain's median is the nominal loop's |L| (the draws centre on it).
        let nominal_l = lp
            .axis_loop_gain(0)
            .unwrap()
            .freq_response(&r.loop_gain_db.x)
            .unwrap()
            .bode(0, 0)
            .unwrap();
        for (m, n) in r.loop_gain_db.median.iter().zip(&nominal_l.mag_db) {
            assert!((m - n).abs() < 0.05, "{m} dB vs {n} dB");
        }
        // And the instrument's bandwidth spread brackets the nominal one.
        let bw = crate::instrument::accelerometer::instrument(&lp)
            .unwrap()
            .bandwidth_hz;
        let (s, bw) = (
            r.bandwidth_hz.expect("a bandwidth"),
            bw.expect("a bandwidth"),
        );
        assert!(
            s.worst <= bw * 1.01 && (s.median - bw).abs() < 0.01 * bw,
            "{s:?} vs {bw}"
        );
        // Reproducible from its seed; another seed gives other draws.
        assert_eq!(
            robust(&model, DecouplerChoice::Printed, C, &opts).unwrap(),
            r
        );
        let other = robust(
            &model,
            DecouplerChoice::Printed,
            C,
            &RobustOptions { seed: 2, ..opts },
        )
        .unwrap();
        assert!(other.disk_alpha != r.disk_alpha);
    }

    #[test]
    fn a_noisier_fit_spreads_the_margins_wider() {
        let opts = RobustOptions {
            draws: 60,
            samples: 11,
            ..RobustOptions::default()
        };
        let width = |noise: f64| {
            let r = robust(&identified(noise), DecouplerChoice::Printed, C, &opts).unwrap();
            let a = r.disk_alpha.unwrap();
            a.median - a.p05
        };
        let (quiet, noisy) = (width(5e-5), width(5e-4));
        assert!(noisy > 5.0 * quiet, "{quiet} vs {noisy}");
    }

    #[test]
    fn a_preset_or_bad_options_are_messages() {
        let e = robust(
            &JigModel::thesis(),
            DecouplerChoice::Printed,
            C,
            &RobustOptions::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("identify"), "{e}");
        let model = identified(5e-5);
        for bad in [
            RobustOptions {
                draws: 0,
                ..RobustOptions::default()
            },
            RobustOptions {
                horizon_s: f64::NAN,
                ..RobustOptions::default()
            },
            RobustOptions {
                samples: 1,
                ..RobustOptions::default()
            },
        ] {
            assert!(robust(&model, DecouplerChoice::Printed, C, &bad).is_err());
        }
        assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
        assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.05), 1.2);
    }

    #[test]
    fn a_robust_tuning_lowers_the_quantile_over_the_same_draws() {
        let model = identified(5e-4);
        let spec = crate::control::tune::TuneSpec {
            horizon_s: 3.0,
            dt_s: 5e-3,
            max_iterations: 60,
            ..crate::control::tune::TuneSpec::default()
        };
        let opts = RobustTuneOptions {
            draws: 12,
            ..RobustTuneOptions::default()
        };
        let start = [C.a1, C.a2, C.a3, C.a4];
        struct Count(usize);
        impl crate::numerics::optimise::Observer for Count {
            fn observe(&mut self, _: usize, _: f64, _: &[f64]) -> crate::numerics::optimise::Flow {
                self.0 += 1;
                crate::numerics::optimise::Flow::Continue
            }
        }
        let mut seen = Count(0);
        let r = robust_tune(
            &model,
            DecouplerChoice::Printed,
            spec,
            &opts,
            &start,
            &mut seen,
        )
        .unwrap();
        assert!(seen.0 > 0);
        assert!(r.quantile_cost <= r.start_quantile_cost, "{r:?}");
        assert!(r.quantile_cost.is_finite() && r.nominal.stable);
        assert!(r.p_stable >= 0.9, "{}", r.p_stable);
        // The same quantile from the draws rebuilt here.
        let uncertain = uncertain_channels(&model).unwrap();
        let nominal = model.thesis_loop(DecouplerChoice::Printed, C).unwrap();
        let mut costs: Vec<f64> = draw_models(&model, &uncertain, opts.draws, opts.seed)
            .unwrap()
            .into_iter()
            .flatten()
            .map(|d| {
                let mut lp = nominal.clone();
                lp.plant = d.plant_channels().unwrap();
                crate::control::tune::Tuner::new(lp, spec)
                    .unwrap()
                    .cost(&r.theta)
            })
            .collect();
        assert_eq!(costs.len(), r.draws_used);
        assert_eq!(quantile_of(&mut costs, opts.quantile), r.quantile_cost);
        // The 90th percentile of 12 is the 11th smallest.
        assert_eq!(quantile_of(&mut [3.0, 1.0, 2.0], 0.5), 2.0);
        assert_eq!(quantile_of(&mut [f64::INFINITY, 1.0], 0.9), f64::INFINITY);
        // A preset has no draws; bad options are refused.
        let e = robust_tune(
            &JigModel::thesis(),
            DecouplerChoice::Printed,
            spec,
            &opts,
            &start,
            &mut crate::numerics::optimise::Silent,
        )
        .unwrap_err();
        assert!(e.to_string().contains("no fit uncertainty"), "{e}");
        for bad in [
            RobustTuneOptions { draws: 0, ..opts },
            RobustTuneOptions {
                quantile: 0.0,
                ..opts
            },
        ] {
            assert!(robust_tune(
                &model,
                DecouplerChoice::Printed,
                spec,
                &bad,
                &start,
                &mut crate::numerics::optimise::Silent
            )
            .is_err());
        }
    }
}
