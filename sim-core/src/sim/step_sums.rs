//! Exact sums over the samples of a step response, without simulating it.
//!
//! A ZOH-discretised modal system started from rest under a constant input u has, at sample
//! k (t = k·h), the outputs
//!
//! y_{k,i} = c_i + Σ_m Re(g_{im} e^{a_m k}),  a_m = λ_m h,
//!
//! with c = C(I − Φ)⁻¹Γu + Du the final value. Every sum the cost integrals of eqs 4.9–4.12 need
//! on the sampled error (Σ y², Σ k·y², and Σ |y|, Σ k·|y| once the sign of y is settled) is then
//! a finite geometric series, summed here in closed form: O(modes²) instead of O(samples·modes).
//! The sums are the same numbers a sample-by-sample simulation accumulates (rectangle rule at
//! the simulation step), up to round-off.
//!
//! Written here: this is specific to the modal stepper of [`crate::sim::modal`].

use num_complex::Complex64;

/// e^z − 1 without cancellation for small |z|.
pub(crate) fn expm1_c(z: Complex64) -> Complex64 {
    let (x, y) = (z.re, z.im);
    if y == 0.0 {
        return Complex64::new(x.exp_m1(), 0.0);
    }
    let s = (0.5 * y).sin();
    Complex64::new(x.exp_m1() * y.cos() - 2.0 * s * s, x.exp() * y.sin())
}

/// Σ_{j=0}^{M−1} j^p for p = 1..4 (Faulhaber), as f64.
fn power_sums(m: f64) -> [f64; 4] {
    let n = m - 1.0;
    let p1 = n * (n + 1.0) / 2.0;
    let p2 = n * (n + 1.0) * (2.0 * n + 1.0) / 6.0;
    let p3 = p1 * p1;
    let p4 = n * (n + 1.0) * (2.0 * n + 1.0) * (3.0 * n * n + 3.0 * n - 1.0) / 30.0;
    [p1, p2, p3, p4]
}

/// (Σ_{j=0}^{M−1} e^{aj}, Σ_{j=0}^{M−1} j e^{aj}) for M ≥ 1 terms.
fn geometric(a: Complex64, m: usize) -> (Complex64, Complex64) {
    let mf = m as f64;
    if a == Complex64::new(0.0, 0.0) {
        return (
            Complex64::new(mf, 0.0),
            Complex64::new(mf * (mf - 1.0) / 2.0, 0.0),
        );
    }
    let am = a * mf;
    let e1 = expm1_c(a);
    let em = expm1_c(am);
    let s0 = em / e1;
    let s1 = if am.norm() < 1e-3 {
        // Taylor in a: Σ j e^{aj} = P₁ + a P₂ + a²/2 P₃ + a³/6 P₄ + O((aM)⁴·M²).
        let [p1, p2, p3, p4] = power_sums(mf);
        p1 + a * (p2 + a * (p3 / 2.0 + a * p4 / 6.0))
    } else {
        // d/da of s0 = (e^{aM} − 1)/(e^a − 1).
        (mf * (em + 1.0) * e1 - em * (e1 + 1.0)) / (e1 * e1)
    };
    (s0, s1)
}

/// (Σ_{k=K}^{N} e^{ak}, Σ_{k=K}^{N} k e^{ak}); zero when K > N.
fn geometric_range(a: Complex64, from: usize, to: usize) -> (Complex64, Complex64) {
    if from > to {
        return (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    }
    let (s0, s1) = geometric(a, to - from + 1);
    let lead = (a * from as f64).exp();
    (lead * s0, lead * (s1 + s0 * from as f64))
}

/// The sampled step response of a stable modal system as a sum of geometric sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSeries {
    /// Per mode: a = λh (one entry per real mode or complex pair).
    pub exponents: Vec<Complex64>,
    /// Per output: the final value c_i.
    pub final_value: Vec<f64>,
    /// Per output, per mode: g_{im} (row-major outputs × modes).
    pub coefficients: Vec<Complex64>,
}

impl StepSeries {
    fn g(&self, i: usize) -> &[Complex64] {
        let nm = self.exponents.len();
        &self.coefficients[i * nm..(i + 1) * nm]
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.final_value.len()
    }

    /// y_{k,i} evaluated directly (for checks).
    pub fn value(&self, i: usize, k: usize) -> f64 {
        let kf = k as f64;
        self.final_value[i]
            + self
                .g(i)
                .iter()
                .zip(&self.exponents)
                .map(|(g, a)| (g * (a * kf).exp()).re)
                .sum::<f64>()
    }

    /// Per output, (Σ_{k=0}^{N} y_k², Σ_{k=0}^{N} k·y_k²).
    pub fn quadratic_sums(&self, last: usize) -> Vec<(f64, f64)> {
        let p = self.outputs();
        let nm = self.exponents.len();
        let mut out: Vec<(f64, f64)> = (0..p)
            .map(|i| {
                let c = self.final_value[i];
                let cnt = last as f64 + 1.0;
                let mut s0 = c * c * cnt;
                let mut s1 = c * c * cnt * last as f64 / 2.0;
                for (g, a) in self.g(i).iter().zip(&self.exponents) {
                    let (e0, e1) = geometric_range(*a, 0, last);
                    s0 += 2.0 * c * (g * e0).re;
                    s1 += 2.0 * c * (g * e1).re;
                }
                (s0, s1)
            })
            .collect();
        for m in 0..nm {
            for n in m..nm {
                let (am, an) = (self.exponents[m], self.exponents[n]);
                let (p0, p1) = geometric_range(am + an, 0, last);
                let (q0, q1) = geometric_range(am + an.conj(), 0, last);
                let w = if m == n { 0.5 } else { 1.0 };
                for (i, o) in out.iter_mut().enumerate() {
                    let g = self.g(i);
                    let (gm, gn) = (g[m], g[n]);
                    let (x, y) = (gm * gn, gm * gn.conj());
                    o.0 += w * (x * p0 + y * q0).re;
                    o.1 += w * (x * p1 + y * q1).re;
                }
            }
        }
        out
    }

    /// (Σ_{k=K}^{N} y_k, Σ_{k=K}^{N} k·y_k) for output i.
    pub fn linear_sums(&self, i: usize, from: usize, last: usize) -> (f64, f64) {
        if from > last {
            return (0.0, 0.0);
        }
        let c = self.final_value[i];
        let cnt = (last - from + 1) as f64;
        let mut s0 = c * cnt;
        let mut s1 = c * cnt * (from + last) as f64 / 2.0;
        for (g, a) in self.g(i).iter().zip(&self.exponents) {
            let (e0, e1) = geometric_range(*a, from, last);
            s0 += (g * e0).re;
            s1 += (g * e1).re;
        }
        (s0, s1)
    }

    /// Σ_m |g_{im}| |e^{a_m k}|: a bound on |y_{k,i} − c_i| that only decreases with k.
    pub fn transient_bound(&self, i: usize, k: usize) -> f64 {
        let kf = k as f64;
        self.g(i)
            .iter()
            .zip(&self.exponents)
            .map(|(g, a)| g.norm() * (a.re * kf).exp())
            .sum()
    }

    /// Bounds on Σ_{k≥K} |y_k − c| and Σ_{k≥K} k·|y_k − c| for output i (the transient's tail).
    pub fn tail_bounds(&self, i: usize, from: usize) -> (f64, f64) {
        let kf = from as f64;
        let (mut b0, mut b1) = (0.0, 0.0);
        for (g, a) in self.g(i).iter().zip(&self.exponents) {
            let r = a.re.exp();
            if r >= 1.0 {
                return (f64::INFINITY, f64::INFINITY);
            }
            let lead = g.norm() * (a.re * kf).exp();
            let one = -a.re.exp_m1();
            // Σ_{j≥0} r^j = 1/(1−r), Σ_{j≥0} (K+j) r^j = K/(1−r) + r/(1−r)².
            b0 += lead / one;
            b1 += lead * (kf / one + r / (one * one));
        }
        (b0, b1)
    }

    /// (Σ_{k=0}^{N} |y_k|, Σ_{k=0}^{N} k·|y_k|) summed over all outputs: the sampled IAE and
    /// ITAE sums (eqs 4.10, 4.12) of a step response, without the state-space stepper.
    ///
    /// While an output's sign can still change it is evaluated sample by sample from the
    /// geometric sequences (one complex multiply per live mode and sample). Every `CHUNK`
    /// samples: an output whose transient bound has fallen below |c_i| has a settled sign and
    /// its remaining sums are added in closed form ([`Self::linear_sums`]); a mode whose whole
    /// remaining contribution to every output's sums is below `1e-14` of the running total
    /// stops being evaluated (so the fast coil modes cost nothing after a few time constants);
    /// an output whose whole transient tail is that small is finished as |c_i| per sample.
    /// Each shortcut changes the sums by at most its bound, so the result equals the
    /// sample-by-sample sums to about 1e-13 relative.
    pub fn absolute_sums(&self, last: usize) -> (f64, f64) {
        const CHUNK: usize = 64;
        const DROP: f64 = 1e-14;
        let p = self.outputs();
        let nm = self.exponents.len();
        if self.exponents.iter().any(|a| a.re.is_nan() || a.re >= 0.0) {
            // Not decaying: no bounds apply; plain sample-by-sample sums.
            let mut out = (0.0, 0.0);
            for k in 0..=last {
                for i in 0..p {
                    let v = self.value(i, k).abs();
                    out.0 += v;
                    out.1 += k as f64 * v;
                }
            }
            return out;
        }
        // Per mode: z = e^a, |z| = r, r^CHUNK, and the constants of the geometric tails;
        // rk = r^k at the current chunk start, kept by multiplication (no exp per chunk).
        let z: Vec<Complex64> = self.exponents.iter().map(|a| a.exp()).collect();
        let r: Vec<f64> = self.exponents.iter().map(|a| a.re.exp()).collect();
        let r_chunk: Vec<f64> = self
            .exponents
            .iter()
            .map(|a| (a.re * CHUNK as f64).exp())
            .collect();
        let inv_one: Vec<f64> = self
            .exponents
            .iter()
            .map(|a| 1.0 / -a.re.exp_m1())
            .collect();
        let lag: Vec<f64> = (0..nm).map(|m| r[m] * inv_one[m] * inv_one[m]).collect();
        let gnorm: Vec<f64> = self.coefficients.iter().map(|g| g.norm()).collect();
        let mut rk = vec![1.0; nm];
        let mut live: Vec<usize> = (0..nm).collect();
        let mut open: Vec<usize> = (0..p).collect();
        let (mut s0, mut s1) = (0.0f64, 0.0f64);
        // The sample loop runs over terms u_k = Re(g_{im} z_m^k) of the open outputs and live
        // modes, each by the real two-step recurrence u_{k+2} = 2Re(z)·u_{k+1} − |z|²·u_k
        // (one multiply-add pair per term and sample, no complex arithmetic).
        let (mut ua, mut ub, mut tp, mut tq) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut lc: Vec<f64> = Vec::new();
        let mut dirty = true;
        let mut k = 0usize;
        while k <= last && !open.is_empty() {
            let kf = k as f64;
            // Settled or negligible outputs leave with their closed-form remainder.
            let mut idx = 0;
            while idx < open.len() {
                let i = open[idx];
                let c = self.final_value[i];
                let g = &gnorm[i * nm..(i + 1) * nm];
                let bound: f64 = (0..nm).map(|m| g[m] * rk[m]).sum();
                if bound < c.abs() {
                    let (l0, l1) = self.linear_sums(i, k, last);
                    s0 += c.signum() * l0;
                    s1 += c.signum() * l1;
                    open.swap_remove(idx);
                    dirty = true;
                    continue;
                }
                let b0: f64 = (0..nm).map(|m| g[m] * rk[m] * inv_one[m]).sum();
                let b1: f64 = (0..nm)
                    .map(|m| g[m] * rk[m] * (kf * inv_one[m] + lag[m]))
                    .sum();
                if b0 <= DROP * s0 && b1 <= DROP * s1 {
                    let cnt = (last - k + 1) as f64;
                    s0 += c.abs() * cnt;
                    s1 += c.abs() * cnt * (k + last) as f64 / 2.0;
                    open.swap_remove(idx);
                    dirty = true;
                    continue;
                }
                idx += 1;
            }
            if open.is_empty() {
                break;
            }
            // Modes whose remaining contribution is negligible for every open output.
            let before = live.len();
            live.retain(|&m| {
                let gsum: f64 = open.iter().map(|&i| gnorm[i * nm + m]).sum();
                let t0 = gsum * rk[m] * inv_one[m];
                let t1 = gsum * rk[m] * (kf * inv_one[m] + lag[m]);
                !(t0 <= DROP * s0 && t1 <= DROP * s1)
            });
            if dirty || live.len() != before {
                ua.clear();
                ub.clear();
                tp.clear();
                tq.clear();
                for &i in &open {
                    for &m in &live {
                        let wk = (self.exponents[m] * kf).exp();
                        let g = self.coefficients[i * nm + m];
                        ua.push((g * wk).re);
                        ub.push((g * wk * z[m]).re);
                        tp.push(2.0 * z[m].re);
                        tq.push(z[m].norm_sqr());
                    }
                }
                lc = open.iter().map(|&i| self.final_value[i]).collect();
                dirty = false;
            }
            let nl = live.len();
            let end = (k + CHUNK).min(last + 1);
            // Two samples per pass: each term gives u_k and u_{k+1} and advances to
            // u_{k+2}, u_{k+3} (fewer passes over the terms, two independent sums).
            let mut kk = k;
            while kk < end {
                let two = kk + 1 < end;
                let kf = kk as f64;
                for (o, c) in lc.iter().enumerate() {
                    let span = o * nl..(o + 1) * nl;
                    let (mut y0, mut y1) = (*c, *c);
                    for (((a, b), p), q) in ua[span.clone()]
                        .iter_mut()
                        .zip(ub[span.clone()].iter_mut())
                        .zip(&tp[span.clone()])
                        .zip(&tq[span])
                    {
                        y0 += *a;
                        y1 += *b;
                        let a2 = p * *b - q * *a;
                        if two {
                            *b = p * a2 - q * *b;
                            *a = a2;
                        } else {
                            *a = *b;
                            *b = a2;
                        }
                    }
                    let e0 = y0.abs();
                    s0 += e0;
                    s1 += kf * e0;
                    if two {
                        let e1 = y1.abs();
                        s0 += e1;
                        s1 += (kf + 1.0) * e1;
                    }
                }
                kk += if two { 2 } else { 1 };
            }
            for (x, rc) in rk.iter_mut().zip(&r_chunk) {
                *x *= rc;
            }
            k = end;
        }
        (s0, s1)
    }

    /// A measure of cancellation among the modal terms: (|c| + Σ|g|)² for output i. Closed-form
    /// quadratic sums lose about ε times this (times the sample count) to round-off.
    pub fn scale(&self, i: usize) -> f64 {
        let s = self.final_value[i].abs() + self.g(i).iter().map(|g| g.norm()).sum::<f64>();
        s * s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(a: Complex64, from: usize, to: usize) -> (Complex64, Complex64) {
        let (mut s0, mut s1) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        for k in from..=to {
            let z = (a * k as f64).exp();
            s0 += z;
            s1 += z * k as f64;
        }
        (s0, s1)
    }

    #[test]
    fn series_and_sums_match_a_simulation() {
        use crate::lti::ss::StateSpace;
        use nalgebra::DMatrix;
        // Two lightly damped pairs and a slow real mode, two inputs, two outputs, feed-through.
        let a = DMatrix::from_row_slice(
            5,
            5,
            &[
                -0.3, 12.0, 0.0, 0.0, 0.0, //
                -12.0, -0.3, 0.0, 0.0, 0.0, //
                0.0, 0.0, -4.0, 40.0, 0.0, //
                0.0, 0.0, -40.0, -4.0, 0.0, //
                0.0, 0.0, 0.0, 0.0, -0.05,
            ],
        );
        let t = DMatrix::from_fn(5, 5, |i, j| {
            if i == j {
                1.0
            } else {
                0.1 * ((i * 5 + j) as f64).sin()
            }
        });
        let a = &t * a * t.clone().try_inverse().unwrap();
        let b = DMatrix::from_row_slice(5, 2, &[1.0, 0.0, 0.5, 1.0, -1.0, 0.3, 0.0, 2.0, 0.7, 0.1]);
        let c =
            DMatrix::from_row_slice(2, 5, &[1.0, 0.2, 0.0, -0.4, 0.3, 0.0, 1.0, 0.5, 0.0, -0.2]);
        let d = DMatrix::from_row_slice(2, 2, &[0.1, 0.0, 0.0, -0.05]);
        let sys = StateSpace::new(a, b, c, d).unwrap();
        let mut sim = crate::sim::modal::ModalForm::new(&sys)
            .unwrap()
            .discretise(1e-3)
            .unwrap();
        let u = [0.7, -0.4];
        let series = sim.step_series(&u).unwrap();
        let last = 10_000;
        let mut want = [(0.0, 0.0, 0.0, 0.0); 2];
        let mut abs_sums = (0.0, 0.0);
        let mut sign_changes = 0;
        let mut prev = [0.0f64; 2];
        for k in 0..=last {
            let y = sim.step(&u).to_vec();
            for i in 0..2 {
                abs_sums.0 += y[i].abs();
                abs_sums.1 += k as f64 * y[i].abs();
                if y[i] * prev[i] < 0.0 {
                    sign_changes += 1;
                }
                prev[i] = y[i];
                if k % 997 == 0 {
                    assert!((series.value(i, k) - y[i]).abs() < 1e-12 * series.scale(i).sqrt());
                }
                let w = &mut want[i];
                w.0 += y[i] * y[i];
                w.1 += k as f64 * y[i] * y[i];
                if k >= 5000 {
                    w.2 += y[i];
                    w.3 += k as f64 * y[i];
                }
            }
        }
        assert!(sign_changes >= 1, "{sign_changes}");
        let got = series.absolute_sums(last);
        assert!((got.0 - abs_sums.0).abs() <= 1e-11 * abs_sums.0);
        assert!((got.1 - abs_sums.1).abs() <= 1e-11 * abs_sums.1);
        let q = series.quadratic_sums(last);
        for i in 0..2 {
            let (l0, l1) = series.linear_sums(i, 5000, last);
            for (got, want) in [
                (q[i].0, want[i].0),
                (q[i].1, want[i].1),
                (l0, want[i].2),
                (l1, want[i].3),
            ] {
                assert!((got - want).abs() <= 1e-10 * want.abs(), "{got} vs {want}");
            }
            // The bounds bound.
            let e = (series.value(i, 3000) - series.final_value[i]).abs();
            assert!(e <= series.transient_bound(i, 3000));
        }
    }

    #[test]
    fn absolute_sums_match_brute_force_through_sign_changes() {
        // Oscillations far larger than the final values (many sign changes), a fast real mode
        // that gets dropped early, one output settling to zero.
        let h = 1e-3;
        let lam = [
            Complex64::new(-0.3, 12.0),
            Complex64::new(-2.0, 40.0),
            Complex64::new(-1000.0, 0.0),
            Complex64::new(-0.05, 3.0),
        ];
        let series = StepSeries {
            exponents: lam.iter().map(|l| l * h).collect(),
            final_value: vec![0.1, 0.0],
            coefficients: vec![
                Complex64::new(1.0, 0.5),
                Complex64::new(-0.3, 0.2),
                Complex64::new(-0.8, 0.0),
                Complex64::new(0.0, 0.0),
                Complex64::new(0.2, -0.1),
                Complex64::new(0.0, 0.7),
                Complex64::new(0.5, 0.0),
                Complex64::new(0.05, 0.02),
            ],
        };
        for last in [10_000, 2_000, 37, 0] {
            let got = series.absolute_sums(last);
            let (mut brute, mut changes) = ((0.0, 0.0), 0);
            for i in 0..2 {
                let mut prev = 0.0;
                for k in 0..=last {
                    let v = series.value(i, k);
                    brute.0 += v.abs();
                    brute.1 += k as f64 * v.abs();
                    if v * prev < 0.0 {
                        changes += 1;
                    }
                    prev = v;
                }
            }
            if last == 10_000 {
                assert!(changes > 50, "{changes}");
            }
            assert!(
                (got.0 - brute.0).abs() <= 1e-11 * brute.0,
                "{got:?} vs {brute:?}"
            );
            assert!(
                (got.1 - brute.1).abs() <= 1e-11 * brute.1.max(1e-300),
                "{got:?} vs {brute:?}"
            );
        }
    }

    #[test]
    fn geometric_sums_match_brute_force_from_slow_to_fast_modes() {
        for &a in &[
            Complex64::new(0.0, 0.0),
            Complex64::new(-1e-9, 0.0),
            Complex64::new(-3e-7, 2e-7),
            Complex64::new(-2e-4, 0.0),
            Complex64::new(-2e-4, 0.013),
            Complex64::new(-0.05, -0.9),
            Complex64::new(-3.0, 0.5),
            Complex64::new(-800.0, 0.0),
        ] {
            for &(from, to) in &[
                (0usize, 0usize),
                (0, 1),
                (0, 10_000),
                (137, 10_000),
                (9_999, 10_000),
            ] {
                let (g0, g1) = geometric_range(a, from, to);
                let (b0, b1) = brute(a, from, to);
                assert!(
                    (g0 - b0).norm() <= 1e-11 * b0.norm().max(1.0),
                    "{a} {from} {to}: {g0} vs {b0}"
                );
                assert!(
                    (g1 - b1).norm() <= 1e-11 * b1.norm().max(1.0),
                    "{a} {from} {to}: {g1} vs {b1}"
                );
            }
        }
    }
}
