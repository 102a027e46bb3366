//! Randomised robustness checks of the numerics (issue 13, "numerics never fail on valid
//! input"): on random well-posed problems every routine returns a value, or a typed error that
//! says why (unstable, improper, …) — never a non-convergence, never a panic, never a hang.
//!
//! The H∞ check runs on random stable MIMO systems shaped like python-control's `rss` (random
//! real and complex-pair poles in the left half-plane, a random similarity, B, C, D with some
//! entries zeroed), plus lightly damped systems and systems with poles within 10⁻³ of the
//! imaginary axis, and compares every norm with an independent dense σ_max(jω) scan evaluated
//! from the known modal form.
//!
//! Case counts (every case is seeded by its index, so a failure names a reproducible case):
//! - `FOA_FUZZ_CASES`: H∞ cases (default 600 in a debug build, 10 000 in release);
//! - `FOA_FUZZ_OTHER_CASES`: cases of each other check (default 150 / 10 000);
//! - `FOA_FUZZ_START`: first case index (to split a long run).
//!
//! Long runs, in release:
//! `FOA_FUZZ_CASES=1000000 cargo test -p sim-core --release --test numerics_fuzz -- --nocapture hinf`

use nalgebra::DMatrix;
use sim_core::analysis::hinf::{hinf_norm, hinf_norm_modal};
use sim_core::analysis::margins::{margins, margins_ss};
use sim_core::analysis::{step_info, suggest_horizon_s, StepInfoOptions};
use sim_core::control::tune::{Structure, TuneSpec, Tuner};
use sim_core::control::{CostKind, LeadLag, Pid};
use sim_core::sim::modal::ModalForm;
use sim_core::{Complex64, Lti, Polynomial, SimError, StateSpace, TransferFunction};
use std::time::Instant;

/// SplitMix64: a tiny seeded generator, so every case is reproducible from its seed.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        let mut r = Rng(seed ^ 0x9E37_79B9_7F4A_7C15);
        r.next();
        r
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in lo..=hi.
    fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next() % (hi - lo + 1) as u64) as usize
    }

    fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

fn env_count(name: &str, debug: usize, release: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if cfg!(debug_assertions) {
            debug
        } else {
            release
        })
}

fn start_index() -> u64 {
    std::env::var("FOA_FUZZ_START")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

/// The seed of case `i` of the check `salt`.
fn case_seed(salt: u64, i: u64) -> u64 {
    Rng::new(salt.wrapping_mul(0x1000_0000_01B3) ^ i).next()
}

/// One real pole or one complex pair re ± j·im (im > 0) of the block-diagonal Λ.
#[derive(Debug, Clone, Copy)]
enum Block {
    Real(f64),
    Pair(f64, f64),
}

/// How the poles of a random system are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Flavour {
    /// python-control's `rss`: re = −e^N, im = 3e^N, 60 % real, 5 % repeated.
    Rss,
    /// Complex pairs with damping ratios down to 10⁻⁴.
    LightlyDamped,
    /// Some poles (real or complex) within 10⁻³ of the imaginary axis.
    NearAxis,
    /// Poles spread over six decades of frequency.
    Wide,
}

/// A random system with its modal data: A = T⁻¹ΛT, so G(s) = Ĉ(sI − Λ)⁻¹B̂ + D with
/// Ĉ = CT⁻¹, B̂ = TB (the oracle, evaluated block by block).
struct Random {
    sys: StateSpace,
    blocks: Vec<Block>,
    bh: DMatrix<f64>,
    ch: DMatrix<f64>,
    d: DMatrix<f64>,
    flavour: Flavour,
    /// Relative sensitivity of the gain near the slowest-decaying mode to a normwise
    /// perturbation of A by ε‖A‖ (rounding A = T⁻¹ΛT, or any backward-stable evaluation):
    /// ε‖A‖·cond(T)/min|Re λ|.
    sensitivity: f64,
}

fn random_poles(rng: &mut Rng, n: usize, flavour: Flavour, stable: bool) -> Vec<Block> {
    let mut blocks: Vec<Block> = Vec::new();
    let mut count = 0;
    let sign = |rng: &mut Rng, re: f64| {
        if stable || rng.chance(0.7) {
            re
        } else {
            -re
        }
    };
    while count < n {
        let left = n - count;
        if let Some(&last) = blocks.last() {
            let fits = match last {
                Block::Real(_) => 1,
                Block::Pair(..) => 2,
            };
            if rng.chance(0.05) && fits <= left && count > 0 && left > 1 {
                blocks.push(last);
                count += fits;
                continue;
            }
        }
        let real = left == 1
            || rng.chance(match flavour {
                Flavour::LightlyDamped => 0.2,
                _ => 0.6,
            });
        let mag = match flavour {
            Flavour::Wide => 10f64.powf(rng.range(-3.0, 3.0)),
            _ => rng.normal().exp(),
        };
        let near_axis = flavour == Flavour::NearAxis && rng.chance(0.4);
        if real {
            let re = if near_axis {
                -10f64.powf(rng.range(-6.0, -3.0))
            } else {
                -mag
            };
            blocks.push(Block::Real(sign(rng, re)));
            count += 1;
        } else {
            let im = match flavour {
                Flavour::Wide => mag,
                _ => 3.0 * rng.normal().exp(),
            };
            let re = if near_axis {
                -10f64.powf(rng.range(-6.0, -3.0))
            } else {
                match flavour {
                    Flavour::LightlyDamped => -im * 10f64.powf(rng.range(-4.0, -1.0)),
                    Flavour::Wide => -im * 10f64.powf(rng.range(-3.0, 0.0)),
                    _ => -mag,
                }
            };
            blocks.push(Block::Pair(sign(rng, re), im));
            count += 2;
        }
    }
    blocks
}

fn block_matrix(blocks: &[Block], n: usize) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(n, n);
    let mut i = 0;
    for b in blocks {
        match *b {
            Block::Real(r) => {
                a[(i, i)] = r;
                i += 1;
            }
            Block::Pair(re, im) => {
                a[(i, i)] = re;
                a[(i + 1, i + 1)] = re;
                a[(i, i + 1)] = im;
                a[(i + 1, i)] = -im;
                i += 2;
            }
        }
    }
    a
}

fn masked(rng: &mut Rng, rows: usize, cols: usize, keep: f64) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| {
        let v = rng.normal();
        if rng.chance(keep) {
            v
        } else {
            0.0
        }
    })
}

/// A random orthogonal matrix (Q of the QR factors of a Gaussian matrix).
fn orthogonal(rng: &mut Rng, n: usize) -> DMatrix<f64> {
    let g = DMatrix::from_fn(n, n, |_, _| rng.normal());
    g.qr().q()
}

/// A random system of `n` states, `p`×`m`; `stable` false lets 30 % of the poles into the
/// right half-plane.
fn random_system(
    rng: &mut Rng,
    (n, p, m): (usize, usize, usize),
    flavour: Flavour,
    stable: bool,
) -> Random {
    let blocks = random_poles(rng, n, flavour, stable);
    let lambda = block_matrix(&blocks, n);
    // rss's similarity is a Gaussian T (half the cases), the other half an orthogonal one;
    // a Gaussian T too ill-conditioned to serve as an oracle (rare) is drawn again.
    let mut cond = 1.0;
    let (t, t_inv) = if rng.chance(0.5) {
        let q = orthogonal(rng, n);
        (q.transpose(), q)
    } else {
        loop {
            let t = DMatrix::from_fn(n, n, |_, _| rng.normal());
            let sv = t.singular_values();
            let (hi, lo) = (sv.max(), sv.min());
            if lo > 0.0 && hi / lo < 1e3 {
                cond = hi / lo;
                if let Some(ti) = t.clone().try_inverse() {
                    break (t, ti);
                }
            }
        }
    };
    let a = &t_inv * &lambda * &t;
    let mut b = masked(rng, n, m, 0.8);
    let mut c = masked(rng, p, n, 0.8);
    if b.iter().all(|v| *v == 0.0) {
        b[(0, 0)] = 1.0;
    }
    if c.iter().all(|v| *v == 0.0) {
        c[(0, 0)] = 1.0;
    }
    let d = if rng.chance(0.5) {
        DMatrix::zeros(p, m)
    } else {
        masked(rng, p, m, 0.3)
    };
    let bh = &t * &b;
    let ch = &c * &t_inv;
    let min_re = blocks
        .iter()
        .map(|b| match *b {
            Block::Real(r) => r.abs(),
            Block::Pair(re, _) => re.abs(),
        })
        .fold(f64::INFINITY, f64::min);
    let sensitivity = f64::EPSILON * a.norm() * cond / min_re;
    let sys = StateSpace::new(a, b, c, d.clone()).expect("finite matrices");
    Random {
        sensitivity,
        sys,
        blocks,
        bh,
        ch,
        d,
        flavour,
    }
}

/// Largest eigenvalue of a Hermitian positive semi-definite k×k matrix (k ≤ 3) from its
/// characteristic polynomial, by Newton from above (the trace bounds it).
fn hermitian_max_eig(h: &[[Complex64; 3]; 3], k: usize) -> f64 {
    match k {
        1 => h[0][0].re,
        2 => {
            let (a, d) = (h[0][0].re, h[1][1].re);
            let b2 = h[0][1].norm_sqr();
            0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b2).sqrt()
        }
        _ => {
            let (a, b, c) = (h[0][0].re, h[1][1].re, h[2][2].re);
            let (x, y, z) = (h[0][1], h[0][2], h[1][2]);
            let c2 = a + b + c;
            let c1 = a * b + a * c + b * c - x.norm_sqr() - y.norm_sqr() - z.norm_sqr();
            let c0 = a * b * c + 2.0 * (x * z * y.conj()).re
                - a * z.norm_sqr()
                - b * y.norm_sqr()
                - c * x.norm_sqr();
            let f = |l: f64| ((l - c2) * l + c1) * l - c0;
            let df = |l: f64| (3.0 * l - 2.0 * c2) * l + c1;
            let mut l = c2.max(0.0);
            for _ in 0..200 {
                let d = df(l);
                if d <= 0.0 {
                    break;
                }
                let step = f(l) / d;
                let next = l - step;
                if next.is_nan() || next >= l {
                    break;
                }
                l = next;
                if step <= 1e-15 * l.abs() {
                    break;
                }
            }
            l
        }
    }
}

impl Random {
    /// σ_max(G(jω)) from the modal data; ω = ∞ gives σ_max(D).
    fn sigma(&self, w: f64) -> f64 {
        let (p, m) = (self.d.nrows(), self.d.ncols());
        let mut g = [[Complex64::new(0.0, 0.0); 3]; 3];
        for (i, row) in g.iter_mut().enumerate().take(p) {
            for (j, e) in row.iter_mut().enumerate().take(m) {
                *e = Complex64::new(self.d[(i, j)], 0.0);
            }
        }
        if w.is_finite() {
            let s = Complex64::new(0.0, w);
            let mut k = 0;
            for blk in &self.blocks {
                match *blk {
                    Block::Real(r) => {
                        let f = 1.0 / (s - r);
                        for (i, row) in g.iter_mut().enumerate().take(p) {
                            let ci = self.ch[(i, k)] * f;
                            for (j, e) in row.iter_mut().enumerate().take(m) {
                                *e += ci * self.bh[(k, j)];
                            }
                        }
                        k += 1;
                    }
                    Block::Pair(re, im) => {
                        // (sI − [[re, im], [−im, re]])⁻¹ = [[s−re, im], [−im, s−re]] / det.
                        let sr = s - re;
                        let inv_det = 1.0 / (sr * sr + im * im);
                        let (r00, r01, r10, r11) =
                            (sr * inv_det, im * inv_det, -im * inv_det, sr * inv_det);
                        for (i, row) in g.iter_mut().enumerate().take(p) {
                            let (c0, c1) = (self.ch[(i, k)], self.ch[(i, k + 1)]);
                            let u0 = r00 * c0 + r10 * c1;
                            let u1 = r01 * c0 + r11 * c1;
                            for (j, e) in row.iter_mut().enumerate().take(m) {
                                *e += u0 * self.bh[(k, j)] + u1 * self.bh[(k + 1, j)];
                            }
                        }
                        k += 2;
                    }
                }
            }
        }
        // GᴴG (m×m) or GGᴴ (p×p), whichever is smaller.
        let mut h = [[Complex64::new(0.0, 0.0); 3]; 3];
        let kdim = p.min(m);
        for (a, row) in h.iter_mut().enumerate().take(kdim) {
            for (b, e) in row.iter_mut().enumerate().take(kdim) {
                *e = if m <= p {
                    (0..p).map(|i| g[i][a].conj() * g[i][b]).sum()
                } else {
                    (0..m).map(|j| g[a][j] * g[b][j].conj()).sum()
                };
            }
        }
        hermitian_max_eig(&h, kdim).max(0.0).sqrt()
    }

    /// The largest σ on a dense grid (40 points a decade from 10⁻³ below the slowest pole to
    /// 10³ above the fastest, plus 0, ∞ and a comb around every pole's frequency), and the
    /// same refined by golden section around each of the grid's local maxima.
    fn scan(&self) -> (f64, f64, f64) {
        let mags: Vec<f64> = self
            .blocks
            .iter()
            .map(|b| match *b {
                Block::Real(r) => r.abs(),
                Block::Pair(re, im) => re.hypot(im),
            })
            .collect();
        let lo = mags.iter().copied().fold(f64::INFINITY, f64::min) * 1e-3;
        let hi = mags.iter().copied().fold(0.0, f64::max) * 1e3;
        let mut grid: Vec<f64> = Vec::new();
        let decades = (hi / lo).log10();
        let count = (decades * 40.0).ceil() as usize;
        for i in 0..=count {
            grid.push(lo * 10f64.powf(decades * i as f64 / count as f64));
        }
        for b in &self.blocks {
            if let Block::Pair(re, im) = *b {
                for t in [
                    -8.0, -4.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0,
                ] {
                    let w = im + t * re.abs();
                    if w > 0.0 {
                        grid.push(w);
                    }
                }
                grid.push(re.hypot(im));
            }
        }
        grid.push(0.0);
        grid.sort_by(f64::total_cmp);
        // Points a rounding apart would make a peak's bracket empty.
        grid.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * y.abs());
        let vals: Vec<f64> = grid.iter().map(|&w| self.sigma(w)).collect();
        let s_inf = self.sigma(f64::INFINITY);
        let mut best = vals.iter().copied().fold(s_inf, f64::max);
        let raw = best;
        let mut best_w = f64::INFINITY;
        if let Some(k) = (0..vals.len()).max_by(|&a, &b| vals[a].total_cmp(&vals[b])) {
            if vals[k] >= s_inf {
                best_w = grid[k];
            }
        }
        // Golden section on ω between the neighbours of every local maximum of the grid.
        let mut peaks: Vec<usize> = (0..vals.len())
            .filter(|&k| {
                (k == 0 || vals[k] >= vals[k - 1])
                    && (k + 1 == vals.len() || vals[k] >= vals[k + 1])
            })
            .collect();
        peaks.sort_by(|&a, &b| vals[b].total_cmp(&vals[a]));
        peaks.truncate(8);
        for k in peaks {
            let a0 = if k == 0 { grid[0] } else { grid[k - 1] };
            let b0 = if k + 1 == grid.len() {
                grid[k] * 2.0
            } else {
                grid[k + 1]
            };
            let (s, w) = golden_max(|w| self.sigma(w), a0, b0);
            if s > best {
                best = s;
                best_w = w;
            }
        }
        (raw, best, best_w)
    }
}

/// σ_max(G(jω)) of the system itself by a dense complex LU of jωI − A (ω = ∞: σ_max(D)).
fn dense_sigma(sys: &StateSpace, w: f64) -> f64 {
    let g = if w.is_finite() {
        sys.eval(Complex64::new(0.0, w))
            .expect("stable system, finite ω")
    } else {
        sys.d().map(|v| Complex64::new(v, 0.0))
    };
    g.singular_values().max()
}

/// Golden-section maximum of `f` on [a, b] (to 10⁻¹⁴ relative in ω).
fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_8;
    let mut x1 = b - R * (b - a);
    let mut x2 = a + R * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if (b - a) <= 1e-14 * b.abs().max(1e-300) {
            break;
        }
        if f1 < f2 {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + R * (b - a);
            f2 = f(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - R * (b - a);
            f1 = f(x1);
        }
    }
    if f1 > f2 {
        (f1, x1)
    } else {
        (f2, x2)
    }
}

fn flavour_of(rng: &mut Rng) -> Flavour {
    match rng.int(0, 9) {
        0..=4 => Flavour::Rss,
        5 | 6 => Flavour::LightlyDamped,
        7 | 8 => Flavour::NearAxis,
        _ => Flavour::Wide,
    }
}

/// The H∞ of case `seed`: Ok((relative shortfall below the scan, relative excess over the
/// refined scan, the case's tolerance)) or a description of the failure.
fn hinf_case(seed: u64) -> Result<(f64, f64, f64), String> {
    let mut rng = Rng::new(seed);
    let n = rng.int(2, 20);
    let (p, m) = (rng.int(1, 3), rng.int(1, 3));
    let flavour = flavour_of(&mut rng);
    let r = random_system(&mut rng, (n, p, m), flavour, true);
    let use_modal = rng.chance(0.25);
    let tol = 1e-8;
    let h = if use_modal {
        match ModalForm::new(&r.sys) {
            Ok(mf) => hinf_norm_modal(&r.sys, &mf, tol),
            Err(_) => hinf_norm(&r.sys, tol),
        }
    } else {
        hinf_norm(&r.sys, tol)
    }
    .map_err(|e| format!("seed {seed} ({n} states, {p}x{m}, {:?}): {e}", r.flavour))?;
    let (raw, refined, w_ref) = r.scan();
    if !h.norm.is_finite() {
        return Err(format!("seed {seed}: norm {} of a stable system", h.norm));
    }
    let peak_w = h.peak_omega_rad_s.unwrap_or(f64::NAN);
    // The rounded A differs from T⁻¹ΛT by ε‖A‖, which moves a pole 10⁻⁶ from the axis by a
    // visible fraction: the referee at single frequencies is a dense solve on the system
    // itself, and the modal oracle's own disagreement with it widens the tolerance.
    let dense_ref = dense_sigma(&r.sys, w_ref);
    let dense_peak = dense_sigma(&r.sys, peak_w);
    let oracle_gap = ((dense_ref - refined) / refined.max(f64::MIN_POSITIVE)).abs();
    let tol = 1e-6 + 2.0 * oracle_gap + 100.0 * r.sensitivity;
    let top = refined.max(dense_ref).max(raw);
    let short = (top - h.norm) / top.max(f64::MIN_POSITIVE);
    let excess = (h.norm - refined.max(dense_ref)) / top.max(f64::MIN_POSITIVE);
    // The norm is σ at the reported frequency.
    let attained = (dense_peak - h.norm).abs() <= tol * h.norm.max(f64::MIN_POSITIVE);
    if short > tol || excess > tol || !attained {
        return Err(format!(
            "seed {seed} ({n} states, {p}x{m}, {:?}, modal {use_modal}): H∞ {} at {peak_w} \
             (σ there: modal {} dense {dense_peak}), scan {raw}, refined {refined} at {w_ref} \
             (dense there {dense_ref}), tolerance {tol:.2e}",
            r.flavour,
            h.norm,
            r.sigma(peak_w),
        ));
    }
    Ok((short, excess, tol))
}

/// Seeds that once failed, run on every test run.
const HINF_REGRESSIONS: &[u64] = &[
    // A triple (or quadruple) real pole of a random similarity: every eigenvalue solver
    // stalled on A itself ("eigenvalue iteration did not converge") before the norm-wise
    // deflation fallback.
    5566282956323132467,
    15241719648067549935,
    5964174404235454006,
    13099244986967507994,
    15879657797778918349,
    // The same, where only the norm-wise test at n·ε·max|hᵢⱼ| on the unbalanced matrix
    // converged.
    9645031181636496294,
    // σ(D) dominant with a bump 2·10⁻⁴ above it at 1.35 rad/s: the feed-through scan
    // polished only its highest point (near ∞).
    13442837437634381038,
];

#[test]
fn hinf_of_random_stable_systems_matches_a_dense_scan() {
    let cases = env_count("FOA_FUZZ_CASES", 600, 10_000) as u64;
    let start = start_index();
    let t0 = Instant::now();
    let mut failures = Vec::new();
    let (mut worst_short, mut worst_excess) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let (mut worst_plain, mut widened) = (0.0f64, 0usize);
    let seeds = HINF_REGRESSIONS
        .iter()
        .copied()
        .chain((start..start + cases).map(|i| case_seed(1, i)));
    for seed in seeds {
        match hinf_case(seed) {
            Ok((s, e, tol)) => {
                worst_short = worst_short.max(s);
                worst_excess = worst_excess.max(e);
                if tol <= 2e-6 {
                    worst_plain = worst_plain.max(s.abs()).max(e.abs());
                } else {
                    widened += 1;
                }
            }
            Err(msg) => {
                eprintln!("{msg}");
                failures.push(msg);
            }
        }
    }
    eprintln!(
        "H∞: {cases} cases from {start} in {:.1} s, {} failures; worst shortfall below the \
         scan {worst_short:.3e}, worst excess over the refined scan {worst_excess:.3e}; \
         worst |disagreement| {worst_plain:.3e} over the cases judged at ≤ 2e-6 ({widened} \
         ill-conditioned cases had a wider tolerance)",
        t0.elapsed().as_secs_f64(),
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} failures: {:?}",
        failures.len(),
        &failures[..failures.len().min(5)]
    );
}

/// Runs `cases` cases of the check `salt` (plus the regression seeds), collecting failures.
fn run_check(
    name: &str,
    salt: u64,
    regressions: &[u64],
    mut case: impl FnMut(u64) -> Result<&'static str, String>,
) {
    let cases = env_count("FOA_FUZZ_OTHER_CASES", 150, 10_000) as u64;
    let start = start_index();
    let t0 = Instant::now();
    let mut failures = Vec::new();
    let seeds = regressions
        .iter()
        .copied()
        .chain((start..start + cases).map(|i| case_seed(salt, i)));
    let mut outcomes: std::collections::BTreeMap<&str, usize> = Default::default();
    for seed in seeds {
        match case(seed) {
            Ok(label) => *outcomes.entry(label).or_default() += 1,
            Err(msg) => {
                eprintln!("{name}: {msg}");
                failures.push(msg);
            }
        }
    }
    eprintln!(
        "{name}: {cases} cases from {start} in {:.1} s, {} failures; outcomes {outcomes:?}",
        t0.elapsed().as_secs_f64(),
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{name}: {} failures: {:?}",
        failures.len(),
        &failures[..failures.len().min(5)]
    );
}

/// Any error of a well-posed problem that is a numerical failure is a bug; the others
/// (unstable, improper, invalid argument, …) say why the problem has no answer.
fn typed(seed: u64, what: &str, e: &SimError) -> Result<&'static str, String> {
    match e {
        SimError::Numerical(_) => Err(format!("seed {seed}: {what}: {e}")),
        SimError::Unstable(_) => Ok("unstable"),
        SimError::Improper { .. } => Ok("improper"),
        SimError::InvalidArgument(_) => Ok("invalid argument"),
        _ => Ok("other typed error"),
    }
}

/// A random system of any stability, with its flavour and dimensions.
fn any_system(rng: &mut Rng, max_n: usize) -> Random {
    let n = rng.int(1, max_n);
    let (p, m) = (rng.int(1, 3), rng.int(1, 3));
    let flavour = flavour_of(rng);
    let stable = rng.chance(0.5);
    random_system(rng, (n, p, m), flavour, stable)
}

fn true_poles(blocks: &[Block]) -> Vec<Complex64> {
    let mut v = Vec::new();
    for b in blocks {
        match *b {
            Block::Real(r) => v.push(Complex64::new(r, 0.0)),
            Block::Pair(re, im) => {
                v.push(Complex64::new(re, im));
                v.push(Complex64::new(re, -im));
            }
        }
    }
    v
}

#[test]
fn poles_of_random_systems() {
    run_check("poles", 2, &[], |seed| {
        let mut rng = Rng::new(seed);
        let r = any_system(&mut rng, 20);
        let got = r
            .sys
            .poles()
            .map_err(|e| format!("seed {seed}: poles: {e}"))?;
        let want = true_poles(&r.blocks);
        if got.len() != want.len() {
            return Err(format!(
                "seed {seed}: {} poles of {}",
                got.len(),
                want.len()
            ));
        }
        // Each true pole has a computed one within its perturbation bound (a multiple pole
        // of a non-normal A splits by up to √(ε‖A‖·cond)).
        let scale = r.sys.a().norm();
        let cond = r.sensitivity
            * want
                .iter()
                .map(|z| z.re.abs())
                .fold(f64::INFINITY, f64::min)
            / (f64::EPSILON * scale.max(f64::MIN_POSITIVE));
        let tol =
            1e3 * f64::EPSILON * scale * cond + (f64::EPSILON * scale * cond).sqrt() * scale.sqrt();
        for w in &want {
            let d = got
                .iter()
                .map(|g| (g - w).norm())
                .fold(f64::INFINITY, f64::min);
            if d > tol {
                return Err(format!(
                    "seed {seed}: pole {w} missed by {d:.2e} (tol {tol:.2e})"
                ));
            }
        }
        // Polynomial roots: the characteristic polynomial of the same poles (n ≤ 10, where
        // its coefficients still determine the roots).
        if want.len() <= 10 {
            let poly = Polynomial::from_roots(&want, 1.0).map_err(|e| format!("{e}"))?;
            let roots = poly
                .roots()
                .map_err(|e| format!("seed {seed}: polynomial roots: {e}"))?;
            if roots.len() != want.len() || roots.iter().any(|z| !z.re.is_finite()) {
                return Err(format!(
                    "seed {seed}: {} roots of {}",
                    roots.len(),
                    want.len()
                ));
            }
        }
        Ok("value")
    });
}

#[test]
fn zeros_of_random_systems() {
    run_check("zeros", 3, &[], |seed| {
        let mut rng = Rng::new(seed);
        let r = any_system(&mut rng, 12);
        let sys = &r.sys;
        let o = rng.int(0, sys.outputs() - 1);
        let i = rng.int(0, sys.inputs() - 1);
        let siso = match sys.channel_zeros(o, i) {
            Ok(z) if z.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => "value",
            Ok(z) => return Err(format!("seed {seed}: channel zeros not finite: {z:?}")),
            Err(e) => typed(seed, "channel zeros", &e)?,
        };
        let mimo = match sys.transmission_zeros() {
            Ok(z) if z.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => "value",
            Ok(z) => return Err(format!("seed {seed}: transmission zeros not finite: {z:?}")),
            Err(e) => typed(seed, "transmission zeros", &e)?,
        };
        Ok(match (siso, mimo) {
            ("value", "value") => "values",
            ("value", _) => "SISO value, MIMO typed error",
            _ => "SISO typed error",
        })
    });
}

/// A random SISO loop transfer function: poles as a random system's (either half-plane),
/// numerator of random degree ≤ the denominator's with random coefficients.
fn random_loop(rng: &mut Rng) -> TransferFunction {
    let n = rng.int(1, 8);
    let flavour = flavour_of(rng);
    let stable = rng.chance(0.5);
    let poles = true_poles(&random_poles(rng, n, flavour, stable));
    let den = Polynomial::from_roots(&poles, 1.0).expect("finite roots");
    let deg = rng.int(0, n);
    let gain = 10f64.powf(rng.range(-2.0, 3.0));
    let mut num: Vec<f64> = (0..=deg).map(|_| gain * rng.normal()).collect();
    if num.iter().all(|v| *v == 0.0) {
        num[0] = 1.0;
    }
    TransferFunction::new(Polynomial::new(num).expect("finite"), den).expect("valid loop")
}

#[test]
fn margins_of_random_loops() {
    run_check("margins", 4, &[], |seed| {
        let mut rng = Rng::new(seed);
        let l = random_loop(&mut rng);
        let tf = match margins(&l) {
            Ok(m) => {
                if m.gain_margin.is_nan() || m.phase_margin_deg.is_nan() {
                    return Err(format!("seed {seed}: NaN margin: {m:?}"));
                }
                "value"
            }
            Err(e) => typed(seed, "margins", &e)?,
        };
        // The same loop through a random SISO state-space realisation.
        let n = rng.int(1, 10);
        let flavour = flavour_of(&mut rng);
        let stable = rng.chance(0.5);
        let r = random_system(&mut rng, (n, 1, 1), flavour, stable);
        let ss = match margins_ss(&r.sys) {
            Ok(_) => "value",
            Err(e) => typed(seed, "margins_ss", &e)?,
        };
        Ok(if tf == "value" && ss == "value" {
            "values"
        } else {
            "a typed error"
        })
    });
}

#[test]
fn stepinfo_of_random_systems() {
    run_check("stepinfo", 5, &[], |seed| {
        let mut rng = Rng::new(seed);
        let n = rng.int(1, 10);
        let flavour = match rng.int(0, 2) {
            0 => Flavour::Rss,
            1 => Flavour::LightlyDamped,
            _ => Flavour::Wide,
        };
        let stable = rng.chance(0.9);
        let r = random_system(&mut rng, (n, 1, 1), flavour, stable);
        let horizon = match suggest_horizon_s(&r.sys) {
            Ok(h) => h,
            Err(e) => return typed(seed, "horizon", &e),
        };
        let samples = rng.int(100, 2000);
        match step_info(&r.sys, 0, 0, horizon, samples, StepInfoOptions::default()) {
            Ok(si) => {
                if !(si.peak.is_finite() && si.y_final.is_finite()) {
                    return Err(format!("seed {seed}: non-finite step metrics {si:?}"));
                }
                if !stable
                    && r.blocks.iter().any(|b| match *b {
                        Block::Real(x) => x > 0.0,
                        Block::Pair(x, _) => x > 0.0,
                    })
                {
                    return Err(format!("seed {seed}: step metrics of an unstable system"));
                }
                Ok("value")
            }
            Err(e) => typed(seed, "stepinfo", &e),
        }
    });
}

#[test]
fn tuner_evaluates_random_coefficients() {
    let template = |pid: bool| {
        if pid {
            sim_core::jig::JigModel::thesis().thesis_loop(
                sim_core::jig::DecouplerChoice::Printed,
                Pid {
                    kp: 100.0,
                    ki: 10.0,
                    kd: 1.0,
                    filter_s: 0.01,
                },
            )
        } else {
            sim_core::jig::JigModel::thesis().thesis_loop(
                sim_core::jig::DecouplerChoice::Printed,
                LeadLag {
                    a1: 2.0,
                    a2: 1.0,
                    a3: 2000.0,
                    a4: 1e6,
                },
            )
        }
        .expect("thesis loop")
    };
    let tuners: Vec<Tuner> = [CostKind::Iae, CostKind::Ise, CostKind::Itae, CostKind::Hinf]
        .iter()
        .flat_map(|&cost| {
            [false, true].map(|pid| {
                let spec = TuneSpec {
                    cost,
                    structure: if pid {
                        Structure::Pid
                    } else {
                        Structure::LeadLag
                    },
                    horizon_s: 1.0,
                    dt_s: 2e-3,
                    ..TuneSpec::default()
                };
                Tuner::new(template(pid), spec).expect("tuner")
            })
        })
        .collect();
    run_check("tuner", 6, &[], |seed| {
        let mut rng = Rng::new(seed);
        let tuner = &tuners[rng.int(0, tuners.len() - 1)];
        let theta: Vec<f64> = (0..4)
            .map(|_| {
                let v = 10f64.powf(rng.range(-3.0, 6.0));
                if rng.chance(0.1) {
                    -v
                } else {
                    v
                }
            })
            .collect();
        let label = match tuner.evaluate(&theta) {
            Ok(ev) => {
                if ev.stable && !ev.cost.is_finite() {
                    return Err(format!("seed {seed}: stable loop with cost {}", ev.cost));
                }
                if ev.stable {
                    "stable loop, finite cost"
                } else {
                    "unstable loop, infinite cost"
                }
            }
            Err(e) => typed(seed, &format!("evaluate {theta:?}"), &e)?,
        };
        let c = tuner.cost(&theta);
        if c.is_nan() {
            return Err(format!("seed {seed}: cost NaN at {theta:?}"));
        }
        Ok(label)
    });
}
