//! Property tests of the invariants of the linear-systems toolkit: tf → ss → tf round trips,
//! ZOH discretisation against the exact solution, and the algebra of series, parallel and
//! feedback interconnections.

#![cfg(not(target_arch = "wasm32"))]

use proptest::prelude::*;
use sim_core::{Complex64, Lti, Polynomial, StateSpace, TransferFunction};

/// A stable, proper transfer function with distinct poles: poles drawn in the left half-plane
/// (real or complex pairs), a numerator of degree ≤ the denominator's.
fn stable_tf() -> impl Strategy<Value = TransferFunction> {
    let pole = prop_oneof![
        (-20.0f64..-0.05).prop_map(|r| vec![Complex64::new(r, 0.0)]),
        ((-5.0f64..-0.05), (0.1f64..30.0))
            .prop_map(|(r, i)| vec![Complex64::new(r, i), Complex64::new(r, -i)]),
    ];
    (
        prop::collection::vec(pole, 1..4),
        prop::collection::vec(-10.0f64..10.0, 1..3),
        0.1f64..50.0,
    )
        .prop_filter_map(
            "distinct poles and a proper numerator",
            |(groups, num, gain)| {
                let poles: Vec<Complex64> = groups.into_iter().flatten().collect();
                for (i, a) in poles.iter().enumerate() {
                    if poles.iter().skip(i + 1).any(|b| (a - b).norm() < 0.05) {
                        return None;
                    }
                }
                let den = Polynomial::from_roots(&poles, 1.0).ok()?;
                let mut num = num;
                num.truncate(den.degree() + 1);
                let num = Polynomial::new(num.iter().map(|c| c * gain).collect()).ok()?;
                if num.is_zero() {
                    return None;
                }
                TransferFunction::new(num, den).ok()
            },
        )
}

fn close(a: Complex64, b: Complex64, rel: f64) -> bool {
    (a - b).norm() <= rel * a.norm().max(b.norm()).max(1e-9)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn tf_to_ss_to_tf_round_trip(g in stable_tf(), w in 0.01f64..100.0) {
        // ss → tf goes through characteristic polynomials (as MATLAB's ss2tf), so its error is
        // relative to the system's scale: deep in a roll-off it is judged against 1e-4 of the peak.
        let back = g.to_ss().unwrap().to_tf(0, 0).unwrap();
        let s = Complex64::new(0.0, w);
        let (a, b) = (g.eval_at(s), back.eval_at(s));
        let scale = a.norm().max(1e-4 * g.peak_gain().unwrap().gain);
        prop_assert!((a - b).norm() <= 1e-7 * scale, "{} vs {}", a, b);
        prop_assert_eq!(back.den().degree(), g.den().degree());
    }

    #[test]
    fn ss_frequency_response_equals_tf(g in stable_tf(), w in 0.0f64..200.0) {
        let ss = g.to_ss().unwrap();
        let s = Complex64::new(0.0, w);
        prop_assert!(close(ss.eval(s).unwrap()[(0, 0)], g.eval_at(s), 1e-9));
    }

    #[test]
    fn zoh_step_matches_exact_solution(g in stable_tf(), dt in 0.001f64..0.5) {
        // For a step input ZOH is exact: y(k·dt) of the discrete model equals the continuous
        // step response evaluated by the matrix exponential.
        let ss = g.to_ss().unwrap();
        let d = ss.c2d_zoh(dt).unwrap();
        let mut ws = sim_core::SimWorkspace::new(&d);
        let exact = sim_core::sim::ExactStep::new(&ss, 0, 0).unwrap();
        let scale = g.peak_gain().unwrap().gain.max(1e-9);
        for k in 0..60 {
            let y = ws.step(&d, &[1.0])[0];
            let e = exact.value(k as f64 * dt).unwrap();
            prop_assert!((y - e).abs() <= 1e-9 * scale.max(e.abs()), "k={} {} vs {}", k, y, e);
        }
    }

    #[test]
    fn feedback_identity(g in stable_tf(), h in stable_tf(), w in 0.01f64..100.0) {
        // T = G/(1 + GH) for negative feedback, in state space and in polynomial algebra.
        let s = Complex64::new(0.0, w);
        let (gv, hv) = (g.eval_at(s), h.eval_at(s));
        let want = gv / (1.0 + gv * hv);
        let tf = g.feedback(&h, -1.0).unwrap();
        prop_assume!(want.norm().is_finite() && (1.0 + gv * hv).norm() > 1e-6);
        prop_assert!(close(tf.eval_at(s), want, 1e-7));
        let ss = g.to_ss().unwrap().feedback(&h.to_ss().unwrap(), -1.0).unwrap();
        prop_assert!(close(ss.eval(s).unwrap()[(0, 0)], want, 1e-7));
    }

    #[test]
    fn series_and_parallel_identities(g in stable_tf(), h in stable_tf(), w in 0.01f64..100.0) {
        let s = Complex64::new(0.0, w);
        let (gv, hv) = (g.eval_at(s), h.eval_at(s));
        let (gs, hs) = (g.to_ss().unwrap(), h.to_ss().unwrap());
        prop_assert!(close(gs.series(&hs).unwrap().eval(s).unwrap()[(0, 0)], gv * hv, 1e-9));
        prop_assert!(close(gs.parallel(&hs).unwrap().eval(s).unwrap()[(0, 0)], gv + hv, 1e-9));
        prop_assert!(close(g.series(&h).unwrap().eval_at(s), gv * hv, 1e-9));
        prop_assert!(close(g.parallel(&h).unwrap().eval_at(s), gv + hv, 1e-9));
    }

    #[test]
    fn hinf_bounds_every_sampled_gain(g in stable_tf()) {
        let ss = g.to_ss().unwrap();
        let h = sim_core::hinf_norm(&ss, 1e-9).unwrap();
        let pk = g.peak_gain().unwrap();
        prop_assert!((h.norm - pk.gain).abs() <= 1e-6 * pk.gain, "{:?} vs {:?}", h, pk);
        for w in sim_core::lti::freq::logspace(-3.0, 3.0, 300) {
            prop_assert!(g.eval_at(Complex64::new(0.0, w)).norm() <= h.norm * (1.0 + 1e-8));
        }
    }

    #[test]
    fn hinf_of_mimo_systems_bounds_a_dense_scan(
        g in stable_tf(), h in stable_tf(), k in stable_tf(), mix in -2.0f64..2.0
    ) {
        // A 2×2 system with shared, coupled modes: G driven by u₁ + mix·u₂, H by u₂, K by
        // u₁ − u₂; y₁ = G-part + H-part, y₂ = K-part + mix·G-part.
        let (gs, hs, ks) = (g.to_ss().unwrap(), h.to_ss().unwrap(), k.to_ss().unwrap());
        let (ng, nh, nk) = (gs.nstates(), hs.nstates(), ks.nstates());
        let n = ng + nh + nk;
        let a = sim_core::lti::ss::block_diag(&sim_core::lti::ss::block_diag(gs.a(), hs.a()), ks.a());
        let mut b = nalgebra::DMatrix::zeros(n, 2);
        let mut c = nalgebra::DMatrix::zeros(2, n);
        for i in 0..ng {
            b[(i, 0)] = gs.b()[(i, 0)];
            b[(i, 1)] = mix * gs.b()[(i, 0)];
            c[(0, i)] = gs.c()[(0, i)];
            c[(1, i)] = mix * gs.c()[(0, i)];
        }
        for i in 0..nh {
            b[(ng + i, 1)] = hs.b()[(i, 0)];
            c[(0, ng + i)] = hs.c()[(0, i)];
        }
        for i in 0..nk {
            b[(ng + nh + i, 0)] = ks.b()[(i, 0)];
            b[(ng + nh + i, 1)] = -ks.b()[(i, 0)];
            c[(1, ng + nh + i)] = ks.c()[(0, i)];
        }
        let (dg, dh, dk) = (gs.d()[(0, 0)], hs.d()[(0, 0)], ks.d()[(0, 0)]);
        let d = nalgebra::DMatrix::from_row_slice(
            2,
            2,
            &[dg, mix * dg + dh, dk + mix * dg, -dk + mix * mix * dg],
        );
        let sys: StateSpace = StateSpace::new(a, b, c, d).unwrap();
        let hn = sim_core::hinf_norm(&sys, 1e-9).unwrap();
        let mut scan_max = 0.0f64;
        for w in sim_core::lti::freq::logspace(-3.0, 3.0, 2000) {
            let s = sim_core::analysis::hinf::sigma_max(&sys, w).unwrap();
            prop_assert!(s <= hn.norm * (1.0 + 1e-8), "σ({w}) = {s} > {:?}", hn);
            scan_max = scan_max.max(s);
        }
        // The norm is attained (σ at the reported peak equals it) and no sample exceeds it;
        // the scan itself may miss a sharp peak, so it bounds from below only.
        prop_assert!(scan_max <= hn.norm * (1.0 + 1e-8));
        let at_peak = sim_core::analysis::hinf::sigma_max(&sys, hn.peak_omega_rad_s.unwrap()).unwrap();
        prop_assert!(
            hn.peak_omega_rad_s == Some(f64::INFINITY) || (at_peak - hn.norm).abs() <= 1e-9 * hn.norm,
            "{:?}: σ at the peak {at_peak}", hn
        );
        if let Ok(m) = sim_core::sim::modal::ModalForm::new(&sys) {
            let hm = sim_core::analysis::hinf::hinf_norm_modal(&sys, &m, 1e-9).unwrap();
            prop_assert!((hm.norm - hn.norm).abs() <= 1e-7 * hn.norm, "{:?} vs {:?}", hm, hn);
        }
    }

    #[test]
    fn minimal_realization_preserves_response(g in stable_tf(), h in stable_tf(), w in 0.01f64..100.0) {
        // A parallel connection of G with itself has duplicated modes; the minimal
        // realisation drops them and keeps the response.
        let gs = g.to_ss().unwrap();
        let dup = gs.parallel(&gs).unwrap().parallel(&h.to_ss().unwrap()).unwrap();
        let min = dup.minimal_realization(1e-9).unwrap();
        prop_assert!(min.nstates() <= gs.nstates() + h.to_ss().unwrap().nstates());
        let s = Complex64::new(0.0, w);
        prop_assert!(close(min.eval(s).unwrap()[(0, 0)], dup.eval(s).unwrap()[(0, 0)], 1e-7));
    }

    #[test]
    fn modal_form_agrees_with_dense(g in stable_tf(), h in stable_tf(), w in 0.0f64..100.0) {
        let sys: StateSpace = g.to_ss().unwrap().series(&h.to_ss().unwrap()).unwrap();
        if let Ok(m) = sim_core::sim::modal::ModalForm::new(&sys) {
            let s = Complex64::new(0.0, w);
            let mut out = nalgebra::DMatrix::zeros(1, 1);
            m.eval_into(s, &mut out);
            // The modal sum's round-off is relative to the system's gain scale, not to |G(jω)|:
            // deep in a roll-off the terms cancel (a documented limit of the modal path), so
            // the error is judged against the peak gain there.
            let tol = (1e-12 * m.condition().max(1.0) * 1e3).max(1e-9);
            let want = sys.eval(s).unwrap()[(0, 0)];
            let peak = g.series(&h).unwrap().peak_gain().unwrap().gain;
            let err = (out[(0, 0)] - want).norm();
            prop_assert!(err <= tol * want.norm().max(peak), "{} vs {}", out[(0, 0)], want);
        }
    }

    #[test]
    fn eigenvalues_are_backward_stable(n in 1usize..24, seed in prop::collection::vec(-1.0f64..1.0, 576),
                                       log_scale in -6.0f64..6.0, zeros in 0usize..4) {
        // Every computed eigenvalue λ makes A − λI numerically singular (σ_min ≤ c·ε·‖A‖),
        // and their sum is the trace: a check that does not depend on eigenvalue conditioning.
        let scale = 10f64.powf(log_scale);
        let a = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            let v = seed[i * 24 + j];
            if (i + j) % 5 < zeros { 0.0 } else { v * scale * (1.0 + (i as f64 - j as f64).abs()) }
        });
        let ev = sim_core::numerics::linalg::eigenvalues(&a).unwrap();
        prop_assert_eq!(ev.len(), n);
        let norm = a.norm().max(f64::MIN_POSITIVE);
        let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
        let sum: Complex64 = ev.iter().sum();
        prop_assert!((sum.re - trace).abs() <= 1e-9 * norm * n as f64, "{} vs {}", sum, trace);
        prop_assert!(sum.im.abs() <= 1e-9 * norm * n as f64);
        let ac = a.map(|v| Complex64::new(v, 0.0));
        for lam in &ev {
            let m = &ac - nalgebra::DMatrix::<Complex64>::identity(n, n) * *lam;
            let smin = m.singular_values().iter().copied().fold(f64::INFINITY, f64::min);
            prop_assert!(smin <= 1e-10 * norm * n as f64, "σ_min {} at {} (‖A‖ {})", smin, lam, norm);
        }
    }

    #[test]
    fn garbage_never_panics(coeffs in prop::collection::vec(prop::num::f64::ANY, 1..6),
                            den in prop::collection::vec(prop::num::f64::ANY, 1..6)) {
        // Any numbers at all: an error or a value, never a panic or a hang.
        if let Ok(g) = TransferFunction::from_coeffs(&coeffs, &den) {
            let _ = g.poles();
            let _ = g.peak_gain();
            if let Ok(ss) = g.to_ss() {
                let _ = sim_core::hinf_norm(&ss, 1e-8);
                let _ = sim_core::step_response(&ss, 0, 1.0, 50);
                let _ = sim_core::analysis::margins::margins(&g);
            }
        }
    }
}

/// Text shaped like an experiment file, with every kind of damage: unknown or repeated
/// columns, missing fields, garbage numbers, NaN, non-monotonic times, stray commas, comments.
fn csv_like() -> impl Strategy<Value = String> {
    let header_token = prop_oneof![
        Just("time_s"),
        Just("t_s"),
        Just("time"),
        Just("x_mm"),
        Just("y_cm"),
        Just("x_m"),
        Just("x"),
        Just("y"),
        Just("raw_x"),
        Just("raw_y"),
        Just("i_x_a"),
        Just("u_y"),
        Just("x_furlong"),
        Just(""),
        Just("\"x_mm\""),
    ];
    let field = prop_oneof![
        (-1e3f64..1e3).prop_map(|v| v.to_string()),
        (0u32..1000).prop_map(|v| (v as f64 * 0.01).to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("".to_string()),
        Just("1e309".to_string()),
        Just("abc".to_string()),
        Just("\"".to_string()),
        "[ -~]{0,6}",
    ];
    let row = prop::collection::vec(field, 0..6).prop_map(|f| f.join(","));
    (
        prop::collection::vec(header_token, 0..6),
        prop::collection::vec(row, 0..40),
        any::<bool>(),
    )
        .prop_map(|(h, rows, comment)| {
            let mut s = String::new();
            if comment {
                s.push_str("# name: fuzz\n");
            }
            s.push_str(&h.join(","));
            s.push('\n');
            for r in rows {
                s.push_str(&r);
                s.push('\n');
            }
            s
        })
}

fn check_parsed(text: &str) -> Result<(), TestCaseError> {
    use sim_core::identify::data::{parse_experiment, ImportOptions};
    match parse_experiment(text, "fuzz", &ImportOptions::default()) {
        Ok(e) => {
            prop_assert!(e.t_s.len() >= 2);
            prop_assert!(e.t_s.windows(2).all(|w| w[1] > w[0]));
            for v in [&e.x_m, &e.y_m].into_iter().flatten() {
                prop_assert_eq!(v.len(), e.t_s.len());
                prop_assert!(v.iter().all(|x| x.is_finite()));
            }
        }
        Err(sim_core::SimError::Data { message, .. }) => prop_assert!(!message.is_empty()),
        Err(other) => prop_assert!(false, "unexpected error kind {:?}", other),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn csv_parser_never_panics_on_damaged_files(text in csv_like()) {
        check_parsed(&text)?;
    }

    #[test]
    fn csv_parser_never_panics_on_any_text(text in "\\PC{0,400}") {
        check_parsed(&text)?;
    }
}

/// The long fuzz run: a million inputs (`cargo test --release -p sim-core --test properties
/// -- --ignored csv_parser_million`).
#[test]
#[ignore]
fn csv_parser_million() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(1_000_000));
    runner
        .run(&csv_like(), |text| check_parsed(&text))
        .expect("the parser held");
}
