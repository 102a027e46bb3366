//! Loop-shaping numbers of a SISO negative-feedback loop u = −C·y (L = P·C), as data:
//!
//! - the Gang of Four ([`GangOfFour`]): S = 1/(1 + L) (output disturbance to output),
//!   T = L/(1 + L) (reference or sensor noise to output), PS = P/(1 + L) (load disturbance to
//!   output), CS = C/(1 + L) (sensor noise to control), as state-space systems and on a
//!   frequency grid;
//! - their peaks Ms = ‖S‖∞ and Mt = ‖T‖∞, found exactly by the H∞ norm's Hamiltonian
//!   bisection ([`crate::analysis::hinf`]), with where they are;
//! - disk margins ([`DiskMargin`]) in python-control 0.10.2's `disk_margins` conventions
//!   (Seiler, Packard & Gahinet, "An introduction to disk margins", IEEE CSM 2020): the
//!   loop tolerates every simultaneous gain and phase change f in the disk
//!   D(α, σ) = {(1 + (1 − σ)δ/2)/(1 − (1 + σ)δ/2) : |δ| < α} with
//!   α = 1/‖S + (σ − 1)/2‖∞ — skew σ = 1 is the S-based disk, −1 the T-based one and 0 the
//!   balanced one (0.5·‖S − T‖∞). The disk cuts the real axis at
//!   γ_min = (1 − α(1 − σ)/2)/(1 + α(1 + σ)/2) and γ_max = (1 + α(1 − σ)/2)/(1 − α(1 + σ)/2),
//!   which give the disk-based gain margin min(1/γ_min, γ_max) in dB and the phase margin
//!   arccos((1 + γ_min γ_max)/(γ_min + γ_max)) (its limit arccos γ_min when γ_max is
//!   unbounded, where python-control writes 90°).
//!
//! - the root locus of 1 + k·L against a gain multiplier ([`root_locus`]) and the
//!   constant-|T| contours of a Nichols chart ([`nichols_m_contour`]).
//!
//! python-control evaluates the disk margin on a frequency grid the caller gives; here the
//! supremum is exact (the Hamiltonian has imaginary eigenvalues iff the norm exceeds γ), so
//! the margins are never optimistic between grid points. Written here because no Rust crate
//! computes H∞ norms or disk margins. An unstable closed loop has α = 0 (no margin at all).
//! The golden test `tests/loop_shape_golden.rs` checks everything against python-control.

use crate::analysis::hinf::{hinf_norm, HinfNorm};
use crate::error::{Result, SimError};
use crate::lti::freq::{Bode, FreqResponse};
use crate::lti::ss::StateSpace;
use crate::lti::{Continuous, Lti};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// Relative tolerance of the peaks (the H∞ bisection's).
const PEAK_TOL: f64 = 1e-10;

/// One disk margin: the disk of gain and phase changes the loop tolerates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiskMargin {
    /// Skew σ: 1 the S-based disk, −1 the T-based one, 0 balanced.
    pub skew: f64,
    /// The disk margin α = 1/‖S + (σ − 1)/2‖∞ (0 when the closed loop is unstable).
    pub alpha: f64,
    /// Where ‖S + (σ − 1)/2‖ peaks, rad/s (`None` for an unstable closed loop; ∞ when the
    /// supremum is approached as ω → ∞).
    pub omega_rad_s: Option<f64>,
    /// The disk's real-axis intercepts (γ_min, γ_max): every gain in between, with any phase
    /// change the disk allows, keeps the loop stable (γ_max = ∞ when the disk reaches it).
    pub gain_range: (f64, f64),
    /// Disk-based gain margin, dB: 20 log₁₀ min(1/γ_min, γ_max).
    pub gain_margin_db: f64,
    /// Disk-based phase margin, degrees.
    pub phase_margin_deg: f64,
}

impl DiskMargin {
    /// The gain and phase margins of the disk D(α, σ) (python-control's formulas; see the
    /// module's documentation).
    pub fn from_alpha(alpha: f64, skew: f64, omega_rad_s: Option<f64>) -> Self {
        let gamma_min = (1.0 - 0.5 * alpha * (1.0 - skew)) / (1.0 + 0.5 * alpha * (1.0 + skew));
        let den = 1.0 - 0.5 * alpha * (1.0 + skew);
        let gamma_max = if den <= 0.0 {
            f64::INFINITY
        } else {
            (1.0 + 0.5 * alpha * (1.0 - skew)) / den
        };
        let g = (1.0 / gamma_min).min(gamma_max);
        // A disk that reaches past 0 (γ_min ≤ 0) or to ∞ bounds no gain change on that side;
        // python-control's mag2db of a non-positive number is NaN, which it reports as ∞.
        let gain_margin_db = if g > 0.0 && g.is_finite() {
            20.0 * g.log10()
        } else {
            f64::INFINITY
        };
        let phase_margin_deg = if alpha == 0.0 {
            // No disk at all (an unstable closed loop): no phase margin either.
            0.0
        } else if gamma_max.is_infinite() {
            // The disk is the half-plane Re f > γ_min: the unit circle leaves it at
            // arccos γ_min (the limit of the formula below as γ_max → ∞; python-control
            // writes 90° here, which is that limit only for γ_min = 0).
            if gamma_min.abs() < 1.0 {
                gamma_min.acos().to_degrees()
            } else {
                f64::INFINITY
            }
        } else {
            let c = (1.0 + gamma_min * gamma_max) / (gamma_min + gamma_max);
            if c.abs() >= 1.0 {
                f64::INFINITY
            } else {
                c.acos().to_degrees()
            }
        };
        Self {
            skew,
            alpha,
            omega_rad_s,
            gain_range: (gamma_min, gamma_max),
            gain_margin_db,
            phase_margin_deg,
        }
    }
}

/// The disk margin of skew `skew` of the loop gain `l` (SISO, negative feedback).
pub fn disk_margin(l: &StateSpace<Continuous>, skew: f64) -> Result<DiskMargin> {
    if !skew.is_finite() {
        return Err(SimError::InvalidArgument(format!(
            "the skew must be finite, got {skew}"
        )));
    }
    let s = sensitivity(l)?;
    disk_margin_of_sensitivity(&s, skew)
}

/// The Gang of Four on a grid from the loop gain's and the controller's values there:
/// S = 1/(1 + L), T = L/(1 + L), PS = (L/C)·S, CS = C·S (no system is evaluated again).
/// `omega_rad_s`, `l` and `c` are of one length; a frequency where C vanishes has no PS
/// (NaN, which plots skip).
pub fn gang_from_loop(omega_rad_s: &[f64], l: &[Complex64], c: &[Complex64]) -> Result<[Bode; 4]> {
    if l.len() != omega_rad_s.len() || c.len() != omega_rad_s.len() {
        return Err(SimError::Dimension(format!(
            "{} frequencies, {} loop values, {} controller values",
            omega_rad_s.len(),
            l.len(),
            c.len()
        )));
    }
    let one = Complex64::new(1.0, 0.0);
    let mut out: [Vec<Complex64>; 4] = Default::default();
    for (lv, cv) in l.iter().zip(c) {
        let s = one / (one + lv);
        out[0].push(s);
        out[1].push(lv * s);
        out[2].push(if cv.norm() > 0.0 {
            lv / cv * s
        } else {
            Complex64::new(f64::NAN, f64::NAN)
        });
        out[3].push(cv * s);
    }
    let bode = |v: Vec<Complex64>| FreqResponse::siso(omega_rad_s.to_vec(), v)?.bode(0, 0);
    let [s, t, ps, cs] = out;
    Ok([bode(s)?, bode(t)?, bode(ps)?, bode(cs)?])
}

fn disk_margin_of_sensitivity(s: &StateSpace<Continuous>, skew: f64) -> Result<DiskMargin> {
    let shift = StateSpace::gain(DMatrix::from_element(1, 1, 0.5 * (skew - 1.0)), Continuous)?;
    let j = hinf_norm(&s.parallel(&shift)?, PEAK_TOL)?;
    let alpha = if j.norm.is_finite() && j.norm > 0.0 {
        1.0 / j.norm
    } else if j.norm == 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    Ok(DiskMargin::from_alpha(alpha, skew, j.peak_omega_rad_s))
}

fn check_siso(name: &str, sys: &StateSpace<Continuous>) -> Result<()> {
    if sys.inputs() != 1 || sys.outputs() != 1 {
        return Err(SimError::Dimension(format!(
            "{name} must be SISO, got {}×{}",
            sys.outputs(),
            sys.inputs()
        )));
    }
    Ok(())
}

/// S = 1/(1 + L) of a SISO loop gain.
pub fn sensitivity(l: &StateSpace<Continuous>) -> Result<StateSpace<Continuous>> {
    check_siso("the loop gain", l)?;
    let one = StateSpace::gain(DMatrix::identity(1, 1), Continuous)?;
    one.feedback(l, -1.0)
}

/// The four closed-loop transfer functions of plant P and controller C.
#[derive(Debug, Clone, PartialEq)]
pub struct GangOfFour {
    /// S = 1/(1 + PC).
    pub s: StateSpace<Continuous>,
    /// T = PC/(1 + PC).
    pub t: StateSpace<Continuous>,
    /// PS = P/(1 + PC).
    pub ps: StateSpace<Continuous>,
    /// CS = C/(1 + PC).
    pub cs: StateSpace<Continuous>,
}

impl GangOfFour {
    /// The Gang of Four of the loop u = −C·y around the plant P (both SISO).
    pub fn new(p: &StateSpace<Continuous>, c: &StateSpace<Continuous>) -> Result<Self> {
        check_siso("the plant", p)?;
        check_siso("the controller", c)?;
        let l = p.series(c)?;
        let one = StateSpace::gain(DMatrix::identity(1, 1), Continuous)?;
        Ok(Self {
            s: one.feedback(&l, -1.0)?,
            t: l.feedback(&one, -1.0)?,
            ps: p.feedback(c, -1.0)?,
            cs: c.feedback(p, -1.0)?,
        })
    }

    /// Bode data of S, T, PS and CS on `omega_rad_s`, in that order.
    pub fn bode(&self, omega_rad_s: &[f64]) -> Result<[Bode; 4]> {
        let b = |g: &StateSpace<Continuous>| g.freq_response(omega_rad_s)?.bode(0, 0);
        Ok([b(&self.s)?, b(&self.t)?, b(&self.ps)?, b(&self.cs)?])
    }
}

/// The loop-shaping numbers of one loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoopShape {
    /// Ms = ‖S‖∞ and where (∞ when the closed loop is unstable).
    pub ms: HinfNorm,
    /// Mt = ‖T‖∞ and where.
    pub mt: HinfNorm,
    /// Disk margins of skew −1 (T-based), 0 (balanced) and 1 (S-based).
    pub disk: [DiskMargin; 3],
}

impl LoopShape {
    /// The peaks and disk margins of the Gang of Four `g`.
    pub fn of(g: &GangOfFour) -> Result<Self> {
        Self::of_s_and_t(&g.s, &g.t)
    }

    /// The peaks and disk margins of the loop gain `l` alone (S and T need no more).
    pub fn of_loop_gain(l: &StateSpace<Continuous>) -> Result<Self> {
        let s = sensitivity(l)?;
        let one = StateSpace::gain(DMatrix::identity(1, 1), Continuous)?;
        Self::of_s_and_t(&s, &l.feedback(&one, -1.0)?)
    }

    /// Three H∞ norms: S + (σ − 1)/2 is S for σ = 1 and S − 1 = −T for σ = −1, so those
    /// disks are 1/Ms and 1/Mt; only the balanced one needs its own.
    fn of_s_and_t(s: &StateSpace<Continuous>, t: &StateSpace<Continuous>) -> Result<Self> {
        let ms = hinf_norm(s, PEAK_TOL)?;
        let mt = hinf_norm(t, PEAK_TOL)?;
        let of_peak = |p: &HinfNorm, skew: f64| {
            let alpha = if p.norm.is_finite() && p.norm > 0.0 {
                1.0 / p.norm
            } else if p.norm == 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            DiskMargin::from_alpha(alpha, skew, p.peak_omega_rad_s)
        };
        Ok(Self {
            ms,
            mt,
            disk: [
                of_peak(&mt, -1.0),
                disk_margin_of_sensitivity(s, 0.0)?,
                of_peak(&ms, 1.0),
            ],
        })
    }

    /// The balanced disk margin (skew 0).
    pub fn balanced(&self) -> &DiskMargin {
        &self.disk[1]
    }
}

/// Ms = ‖S‖∞ and the balanced disk margin of the loop gain `l` alone: two of
/// [`LoopShape::of_loop_gain`]'s three H∞ norms, for a Monte Carlo that needs no Mt.
pub fn ms_and_balanced(l: &StateSpace<Continuous>) -> Result<(HinfNorm, DiskMargin)> {
    let s = sensitivity(l)?;
    Ok((
        hinf_norm(&s, PEAK_TOL)?,
        disk_margin_of_sensitivity(&s, 0.0)?,
    ))
}

/// What a root locus of a SISO loop gain L = (A, B, C, D) needs: A, the product BC and D
/// (column-major), so the closed-loop poles of 1 + k·L = 0 at any k are the eigenvalues of
/// A − BC·k/(1 + kD) (the loop u = −k·L·u closed around L's realisation). Serialisable, so
/// the page can follow a drag with the form a worker built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocusForm {
    n: usize,
    a: Vec<f64>,
    bc: Vec<f64>,
    d: f64,
}

impl LocusForm {
    /// The form of the loop gain `l` (SISO).
    pub fn of(l: &StateSpace<Continuous>) -> Result<Self> {
        check_siso("the loop gain", l)?;
        let bc = l.b() * l.c();
        Ok(Self {
            n: l.nstates(),
            a: l.a().as_slice().to_vec(),
            bc: bc.as_slice().to_vec(),
            d: l.d()[(0, 0)],
        })
    }

    /// The closed-loop poles of 1 + k·L = 0; a gain where 1 + kD = 0 (an algebraic loop with
    /// no solution) is an error.
    pub fn poles(&self, k: f64) -> Result<Vec<Complex64>> {
        crate::error::ensure_finite("gain", [k].iter())?;
        let den = 1.0 + k * self.d;
        if den.abs() < 1e-12 {
            return Err(SimError::InvalidArgument(format!(
                "at gain {k} the loop 1 + kD is singular"
            )));
        }
        if self.a.len() != self.n * self.n || self.bc.len() != self.a.len() {
            return Err(SimError::Dimension(
                "a locus form of mismatched sizes".into(),
            ));
        }
        let f = k / den;
        let m = DMatrix::from_iterator(
            self.n,
            self.n,
            self.a.iter().zip(&self.bc).map(|(a, bc)| a - bc * f),
        );
        crate::numerics::linalg::eigenvalues(&m)
    }

    /// The gain multiplier at which a closed-loop pole passes nearest `target` (a point a
    /// person dragged to on the root locus): the nearest point of the locus `loci` drawn at
    /// `gains` (ascending, > 0; [`root_locus`]), then a golden-section search in ln k between
    /// that gain's neighbours. Distances weigh the real and imaginary parts by `weight` (e.g.
    /// a plot's pixels per unit on each axis), so "nearest" is what the eye sees.
    pub fn gain_nearest(
        &self,
        gains: &[f64],
        loci: &[Vec<Complex64>],
        target: Complex64,
        weight: (f64, f64),
    ) -> Result<f64> {
        crate::error::ensure_finite("target", [target.re, target.im, weight.0, weight.1].iter())?;
        if gains.is_empty()
            || gains.len() != loci.len()
            || gains.iter().any(|k| k.is_nan() || *k <= 0.0)
        {
            return Err(SimError::InvalidArgument(
                "a locus needs one set of poles for each positive gain".into(),
            ));
        }
        let dist = |poles: &[Complex64]| {
            poles
                .iter()
                .map(|p| (weight.0 * (p.re - target.re)).hypot(weight.1 * (p.im - target.im)))
                .filter(|d| d.is_finite())
                .fold(f64::INFINITY, f64::min)
        };
        let i = (0..gains.len())
            .min_by(|&a, &b| dist(&loci[a]).total_cmp(&dist(&loci[b])))
            .unwrap_or(0);
        let (mut a, mut b) = (
            gains[i.saturating_sub(1)].ln(),
            gains[(i + 1).min(gains.len() - 1)].ln(),
        );
        let at = |x: f64| -> Result<f64> { Ok(dist(&self.poles(x.exp())?)) };
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
        let (mut fc, mut fd) = (at(c)?, at(d)?);
        for _ in 0..40 {
            if fc <= fd {
                (b, d, fd) = (d, c, fc);
                c = b - r * (b - a);
                fc = at(c)?;
            } else {
                (a, c, fc) = (c, d, fd);
                d = a + r * (b - a);
                fd = at(d)?;
            }
        }
        let best = 0.5 * (a + b);
        // The grid's own point when the search found nothing nearer (the bracket's ends).
        Ok(if at(best)? <= dist(&loci[i]) {
            best.exp()
        } else {
            gains[i]
        })
    }
}

/// The root locus of the loop gain `l` (SISO, negative feedback) against a gain multiplier:
/// for each k of `gains` the closed-loop poles of 1 + k·L = 0 ([`LocusForm::poles`]).
pub fn root_locus(l: &StateSpace<Continuous>, gains: &[f64]) -> Result<Vec<Vec<Complex64>>> {
    crate::error::ensure_finite("gains", gains.iter())?;
    let form = LocusForm::of(l)?;
    gains.iter().map(|&k| form.poles(k)).collect()
}

/// Gains for a root locus: `n` logarithmically spaced from 10⁻² to 10² with 1 (the loop as it
/// is) among them.
pub fn locus_gains(n: usize) -> Vec<f64> {
    let mut g = crate::lti::freq::logspace(-2.0, 2.0, n.max(2));
    if !g.iter().any(|k| (k - 1.0).abs() < 1e-12) {
        g.push(1.0);
        g.sort_by(f64::total_cmp);
    }
    g
}

/// Points (x, y) joined in order.
pub type Polyline = Vec<(f64, f64)>;

/// A constant-|T| contour of a Nichols chart: its M and its lines of (deg, dB).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MContour {
    /// |T| on the contour, dB.
    pub m_db: f64,
    /// Its polylines ([`nichols_m_contour`]).
    pub lines: Vec<Polyline>,
}

/// A constant-|T| contour of the Nichols chart (an "M-circle"): the points (∠L in degrees,
/// |L| in dB) where |L/(1 + L)| = M, for each phase of `phases_deg` (in order). From
/// L = r e^{jφ}, r² = M²|1 + L|² gives r²(1 − M²) − 2M² r cos φ − M² = 0; each positive root r
/// is a point: one for M < 1, two near φ = −180° (mod 360°) for M > 1, where the contour is a
/// closed curve, and none elsewhere. Returned as polylines: each run of phases with the same
/// number of roots gives one line per root, so no line jumps a gap.
pub fn nichols_m_contour(m: f64, phases_deg: &[f64]) -> Result<Vec<Polyline>> {
    if !(m.is_finite() && m > 0.0) {
        return Err(SimError::InvalidArgument(format!(
            "an M contour needs M > 0, got {m}"
        )));
    }
    crate::error::ensure_finite("phases", phases_deg.iter())?;
    let m2 = m * m;
    let mut out: Vec<Polyline> = Vec::new();
    let mut run: Vec<Polyline> = Vec::new();
    for &p in phases_deg {
        let cos = p.to_radians().cos();
        let roots: Vec<f64> = if (1.0 - m2).abs() < 1e-12 {
            // M = 1: linear, −2r cos φ − 1 = 0.
            vec![-1.0 / (2.0 * cos)]
        } else {
            let (qa, qb, qc) = (1.0 - m2, -2.0 * m2 * cos, -m2);
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                Vec::new()
            } else {
                let sq = disc.sqrt();
                vec![(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)]
            }
        };
        let mut pos: Vec<f64> = roots
            .into_iter()
            .filter(|r| r.is_finite() && *r > 0.0)
            .collect();
        pos.sort_by(f64::total_cmp);
        if pos.len() != run.len() {
            out.append(&mut run);
            run = vec![Vec::new(); pos.len()];
        }
        for (line, r) in run.iter_mut().zip(&pos) {
            line.push((p, 20.0 * r.log10()));
        }
    }
    out.append(&mut run);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dragged_point_on_the_locus_gives_its_gain() {
        // L = 1/(s(s + 2)): s² + 2s + k = 0 puts the poles at −1 ± j√(k − 1) for k > 1.
        let l = crate::lti::tf::TransferFunction::from_coeffs(&[1.0], &[1.0, 2.0, 0.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let gains = locus_gains(41);
        let loci = root_locus(&l, &gains).unwrap();
        let form = LocusForm::of(&l).unwrap();
        let k = form
            .gain_nearest(&gains, &loci, Complex64::new(-1.0, 2.0), (1.0, 1.0))
            .unwrap();
        assert!((k - 5.0).abs() < 1e-6, "{k}");
        // Off the locus: the nearest pole is the branch's point with the same imaginary part.
        let k = form
            .gain_nearest(&gains, &loci, Complex64::new(-0.5, -3.0), (1.0, 1.0))
            .unwrap();
        assert!((k - 10.0).abs() < 1e-6, "{k}");
        assert!(form
            .gain_nearest(&gains, &loci[..3], Complex64::new(0.0, 0.0), (1.0, 1.0))
            .is_err());
        // The form survives a round trip (the page gets it from a worker).
        let back: LocusForm = serde_json::from_str(&serde_json::to_string(&form).unwrap()).unwrap();
        assert_eq!(back.poles(5.0).unwrap(), form.poles(5.0).unwrap());
    }
    use crate::lti::tf::TransferFunction;

    fn ss(num: &[f64], den: &[f64]) -> StateSpace<Continuous> {
        TransferFunction::from_coeffs(num, den)
            .unwrap()
            .to_ss()
            .unwrap()
    }

    #[test]
    fn s_plus_t_is_one_and_the_balanced_disk_is_half_s_minus_t() {
        let p = ss(&[3.197], &[1.0, 0.4902, 171.2]);
        let c = ss(&[400.0, 2000.0], &[1.0, 50.0]);
        let g = GangOfFour::new(&p, &c).unwrap();
        let w: Vec<f64> = (0..50).map(|k| 0.1 * 1.2f64.powi(k)).collect();
        let s = g.s.freq_response(&w).unwrap();
        let t = g.t.freq_response(&w).unwrap();
        let mut peak_half_diff = 0.0f64;
        for k in 0..w.len() {
            let (sv, tv) = (s.at(k, 0, 0), t.at(k, 0, 0));
            assert!((sv + tv - 1.0).norm() < 1e-9, "{k}");
            peak_half_diff = peak_half_diff.max(0.5 * (sv - tv).norm());
        }
        let shape = LoopShape::of(&g).unwrap();
        // On the grid the balanced peak is below the exact one, never above.
        assert!(peak_half_diff <= 1.0 / shape.balanced().alpha * (1.0 + 1e-9));
        assert!(peak_half_diff > 0.9 / shape.balanced().alpha);
    }

    #[test]
    fn an_unstable_loop_has_no_disk_margin_and_bad_shapes_are_errors() {
        // L = −2/(s − 1): 1 + L = (s − 3)/(s − 1), a closed-loop pole at +3.
        let l = ss(&[-2.0], &[1.0, -1.0]);
        let d = disk_margin(&l, 0.0).unwrap();
        assert_eq!(d.alpha, 0.0);
        assert!(d.gain_margin_db.abs() < 1e-12, "{d:?}");
        assert_eq!(d.phase_margin_deg, 0.0);
        assert!(disk_margin(&l, f64::NAN).is_err());
        let two = StateSpace::gain(DMatrix::identity(2, 2), Continuous).unwrap();
        assert!(disk_margin(&two, 0.0).is_err());
        assert!(GangOfFour::new(&two, &l).is_err());
    }

    #[test]
    fn the_disk_formulas_match_the_classic_limits() {
        // α = 1 with σ = 1 (the S-based disk of a loop with Ms = 1): γ_min = 1/2 and γ_max
        // unbounded, the half-plane Re f > 1/2: 60° (the limit of α → 1⁻) and the gain
        // margin of 1/γ_min.
        let d = DiskMargin::from_alpha(1.0, 1.0, None);
        assert!((d.gain_range.0 - 0.5).abs() < 1e-15);
        assert!(d.gain_range.1.is_infinite());
        assert!((d.phase_margin_deg - 60.0).abs() < 1e-12);
        let just_below = DiskMargin::from_alpha(1.0 - 1e-12, 1.0, None);
        assert!((just_below.phase_margin_deg - 60.0).abs() < 1e-3);
        assert!((d.gain_margin_db - 20.0 * 2f64.log10()).abs() < 1e-12);
        // Balanced α = 2/3: γ = (1 ∓ 1/3)/(1 ± 1/3) = 1/2, 2: 6.02 dB and 36.87°.
        let b = DiskMargin::from_alpha(2.0 / 3.0, 0.0, None);
        assert!((b.gain_range.0 - 0.5).abs() < 1e-12 && (b.gain_range.1 - 2.0).abs() < 1e-12);
        assert!((b.phase_margin_deg - (0.8f64).acos().to_degrees()).abs() < 1e-9);
    }

    #[test]
    fn the_root_locus_starts_at_the_open_loop_poles_and_is_the_closed_loop_at_one() {
        // L = 25/(s³ + 10s² + 10s + 10): at k = 1 the closed loop s³ + 10s² + 10s + 35.
        let l = ss(&[25.0], &[1.0, 10.0, 10.0, 10.0]);
        let gains = locus_gains(41);
        assert!(gains.contains(&1.0) && gains[0] == 0.01 && *gains.last().unwrap() == 100.0);
        let loci = root_locus(&l, &gains).unwrap();
        let one = gains.iter().position(|k| *k == 1.0).unwrap();
        let closed = TransferFunction::from_coeffs(&[1.0], &[1.0, 10.0, 10.0, 35.0])
            .unwrap()
            .poles()
            .unwrap();
        for p in &loci[one] {
            assert!(closed.iter().any(|q| (p - q).norm() < 1e-9), "{p}");
        }
        // k → 0: the open-loop poles.
        let open = l.poles().unwrap();
        for p in &loci[0] {
            assert!(open.iter().any(|q| (p - q).norm() < 0.05), "{p}");
        }
        assert!(root_locus(&l, &[f64::NAN]).is_err());
        // A biproper loop with D = −1 at k = 1: 1 + kD = 0.
        assert!(root_locus(&ss(&[-1.0, 0.0], &[1.0, 1.0]), &[1.0]).is_err());
    }

    #[test]
    fn m_contours_are_where_the_closed_loop_has_that_gain() {
        let phases: Vec<f64> = (0..=360).map(|k| -360.0 + k as f64).collect();
        for m in [0.5, 1.0, 1.4125, 2.0] {
            let branches = nichols_m_contour(m, &phases).unwrap();
            assert!(!branches.is_empty(), "{m}");
            for (p, db) in branches.iter().flatten() {
                let l = Complex64::from_polar(10f64.powf(db / 20.0), p.to_radians());
                let t = (l / (1.0 + l)).norm();
                assert!((t - m).abs() < 1e-9 * m, "M {m}: |T| {t} at {p}°, {db} dB");
            }
        }
        // M > 1 closes around −180° with two branches and around +0°… only there: over
        // −360…0° one window, so two lines; M < 1 is one line over every phase.
        assert_eq!(nichols_m_contour(2.0, &phases).unwrap().len(), 2);
        assert_eq!(nichols_m_contour(0.5, &phases).unwrap().len(), 1);
        // Two windows (−540° and −180°) give four lines, none across the gap.
        let wide: Vec<f64> = (0..=720).map(|k| -720.0 + k as f64).collect();
        let lines = nichols_m_contour(2.0, &wide).unwrap();
        assert_eq!(lines.len(), 4);
        for l in &lines {
            assert!(l.windows(2).all(|w| (w[1].0 - w[0].0 - 1.0).abs() < 1e-9));
        }
        assert!(nichols_m_contour(0.0, &phases).is_err());
    }
}
