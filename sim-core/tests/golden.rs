//! Golden tests against python-control / scipy reference values computed once by
//! `tests/golden/make_golden.py` and committed as `tests/golden/golden.json` (no Python in CI).
//!
//! Tolerances are those of the linear-systems issue: relative 1e-9 on responses, 1e-6 on
//! margins and H∞ norms, exact crossings refined rather than read off a grid. The same tests
//! run compiled to wasm32 under Node, so the browser's numbers are checked too.

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

use nalgebra::DMatrix;
use serde_json::Value;
use sim_core::analysis::{step_info, StepInfoOptions};
use sim_core::{
    impulse_response, step_response, Complex64, Lti, SimError, StateSpace, TransferFunction,
};

fn golden() -> Value {
    let text = include_str!("golden/golden.json");
    serde_json::from_str(text).expect("golden.json parses")
}

fn num(v: &Value) -> f64 {
    match v {
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        _ => v.as_f64().expect("a number"),
    }
}

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(num).collect()
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(vecf).collect();
    let r = rows.len();
    let c = rows.first().map(Vec::len).unwrap_or(0);
    DMatrix::from_fn(r, c, |i, j| rows[i][j])
}

fn complex_list(v: &Value) -> Vec<Complex64> {
    v.as_array()
        .expect("list")
        .iter()
        .map(|p| {
            let p = vecf(p);
            Complex64::new(p[0], p[1])
        })
        .collect()
}

/// A case's system as (state space, transfer function if SISO tf).
fn build(case: &Value) -> (StateSpace, Option<TransferFunction>) {
    let s = &case["system"];
    match s["kind"].as_str().expect("kind") {
        "tf" => {
            let g = TransferFunction::from_coeffs(&vecf(&s["num"]), &vecf(&s["den"])).expect("tf");
            (g.to_ss().expect("proper"), Some(g))
        }
        _ => (
            StateSpace::new(mat(&s["a"]), mat(&s["b"]), mat(&s["c"]), mat(&s["d"])).expect("ss"),
            None,
        ),
    }
}

fn cases() -> Vec<Value> {
    golden()["cases"].as_array().expect("cases").clone()
}

fn proper_cases() -> Vec<Value> {
    cases()
        .into_iter()
        .filter(|c| c["proper"].as_bool() == Some(true))
        .collect()
}

/// Every expected root has a distinct computed root within `tol·max(1, |root|)`.
fn assert_roots_match(name: &str, what: &str, got: &[Complex64], want: &[Complex64], tol: f64) {
    assert_eq!(
        got.len(),
        want.len(),
        "{name}: {what} count {got:?} vs {want:?}"
    );
    let mut used = vec![false; got.len()];
    for w in want {
        let (k, d) = got
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, g)| (k, (g - w).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a root left");
        assert!(
            d <= tol * w.norm().max(1.0),
            "{name}: {what} {w} matched {} (err {d:e})",
            got[k]
        );
        used[k] = true;
    }
}

#[test]
fn golden_file_has_enough_cases() {
    let n = proper_cases().len();
    assert!(n >= 20, "only {n} proper golden cases");
}

#[test]
fn improper_systems_are_rejected() {
    let mut seen = 0;
    for case in cases()
        .iter()
        .filter(|c| c["proper"].as_bool() == Some(false))
    {
        let s = &case["system"];
        let g = TransferFunction::from_coeffs(&vecf(&s["num"]), &vecf(&s["den"])).expect("tf");
        assert!(
            matches!(g.to_ss(), Err(SimError::Improper { .. })),
            "{}",
            case["name"]
        );
        assert!(g.peak_gain().is_err());
        seen += 1;
    }
    assert!(seen >= 2);
}

#[test]
fn realisation_matches_scipy_tf2ss() {
    for case in proper_cases() {
        let (ss, tf) = build(&case);
        if tf.is_none() {
            continue;
        }
        let r = &case["expect"]["ss_realisation"];
        for (name, got, want) in [
            ("A", ss.a(), mat(&r["a"])),
            ("B", ss.b(), mat(&r["b"])),
            ("C", ss.c(), mat(&r["c"])),
            ("D", ss.d(), mat(&r["d"])),
        ] {
            assert_eq!(got.shape(), want.shape(), "{} {name}", case["name"]);
            let err = (got - &want).abs().max();
            assert!(
                err <= 1e-12 * want.abs().max().max(1.0),
                "{} {name}: {err:e}",
                case["name"]
            );
        }
    }
}

#[test]
fn poles_zeros_and_dc_gain() {
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let e = &case["expect"];
        let (ss, tf) = build(&case);
        let want = complex_list(&e["poles"]);
        // Repeated poles are only determined to about sqrt(eps); allow for it there.
        let repeated = want.iter().enumerate().any(|(i, a)| {
            want.iter()
                .skip(i + 1)
                .any(|b| (a - b).norm() < 1e-6 * a.norm().max(1.0))
        });
        let tol = if repeated { 1e-7 } else { 1e-9 };
        assert_roots_match(name, "pole", &ss.poles().expect("poles"), &want, tol);
        if tf.is_some() && e["zeros"].is_array() {
            let wz = complex_list(&e["zeros"]);
            assert_roots_match(
                name,
                "ss zero",
                &ss.channel_zeros(0, 0).expect("zeros"),
                &wz,
                1e-7,
            );
        }
        if let Some(g) = &tf {
            assert_roots_match(name, "tf pole", &g.poles().expect("poles"), &want, tol);
            if e["zeros"].is_array() {
                let wz = complex_list(&e["zeros"]);
                assert_roots_match(name, "zero", &g.zeros().expect("zeros"), &wz, 1e-9);
            }
        }
        let dc_want = mat(&e["dcgain"]);
        let dc: DMatrix<f64> = match &tf {
            Some(g) => g.dc_gain().expect("dc"),
            None => ss.dc_gain().expect("dc"),
        };
        for (g, w) in dc.iter().zip(dc_want.iter()) {
            if w.is_infinite() {
                assert!(g.is_infinite(), "{name}: dc gain {g} vs ∞");
            } else {
                assert!(
                    (g - w).abs() <= 1e-9 * w.abs().max(1e-12),
                    "{name}: dc {g} vs {w}"
                );
            }
        }
    }
}

#[test]
fn frequency_response_and_bode() {
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let e = &case["expect"];
        let (ss, tf) = build(&case);
        let omega = vecf(&e["freq"]["omega_rad_s"]);
        let fr = ss.freq_response(&omega).expect("freq");
        let fr_tf = tf.as_ref().map(|g| g.freq_response(&omega).expect("freq"));
        let re = e["freq"]["re"].as_array().expect("re");
        let im = e["freq"]["im"].as_array().expect("im");
        for i in 0..fr.outputs() {
            for j in 0..fr.inputs() {
                let wre = vecf(&re[i][j]);
                let wim = vecf(&im[i][j]);
                for k in 0..omega.len() {
                    let want = Complex64::new(wre[k], wim[k]);
                    let got = fr.at(k, i, j);
                    let tol = 1e-9 * want.norm().max(1e-300);
                    assert!(
                        (got - want).norm() <= tol,
                        "{name} ({i},{j}) ω={}: {got} vs {want}",
                        omega[k]
                    );
                    if let Some(f) = &fr_tf {
                        assert!(
                            (f.at(k, 0, 0) - want).norm() <= tol,
                            "{name} tf ω={}",
                            omega[k]
                        );
                    }
                }
                let bode = fr.bode(i, j).expect("bode");
                let mag = vecf(&e["bode"]["mag_db"][i][j]);
                let ph = vecf(&e["bode"]["phase_deg"][i][j]);
                let modulo = name == "undamped_oscillator";
                for k in 0..omega.len() {
                    assert!((bode.mag_db[k] - mag[k]).abs() < 1e-8, "{name} dB at {k}");
                    let mut d = bode.phase_deg[k] - ph[k];
                    if modulo {
                        d = (d + 180.0).rem_euclid(360.0) - 180.0;
                    }
                    assert!(
                        d.abs() < 1e-7,
                        "{name} phase at ω={}: {} vs {}",
                        omega[k],
                        bode.phase_deg[k],
                        ph[k]
                    );
                }
            }
        }
    }
}

fn assert_response(name: &str, what: &str, got: &[f64], want: &[f64]) {
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-9 * scale,
            "{name} {what} sample {k}: {g} vs {w} (scale {scale})"
        );
    }
}

#[test]
fn step_and_impulse_responses() {
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let e = &case["expect"];
        let (ss, _) = build(&case);
        let t = vecf(&e["step"]["t"]);
        let horizon = *t.last().expect("times");
        for j in 0..ss.inputs() {
            let st = step_response(&ss, j, horizon, t.len()).expect("step");
            let imp = impulse_response(&ss, j, horizon, t.len()).expect("impulse");
            for (k, tk) in st.t_s.iter().enumerate() {
                assert!((tk - t[k]).abs() <= 1e-12 * horizon, "{name}: time grid");
            }
            for i in 0..ss.outputs() {
                assert_response(name, "step", &st.y[i], &vecf(&e["step"]["y"][i][j]));
                assert_response(name, "impulse", &imp.y[i], &vecf(&e["impulse"]["y"][i][j]));
            }
        }
    }
}

#[test]
fn zero_order_hold_discretisation() {
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let z = &case["expect"]["zoh"];
        let (ss, _) = build(&case);
        let d = ss.c2d_zoh(num(&z["dt"])).expect("c2d");
        for (what, got, want) in [("Ad", d.a(), mat(&z["ad"])), ("Bd", d.b(), mat(&z["bd"]))] {
            let err = (got - &want).abs().max();
            assert!(
                err <= 1e-12 * want.abs().max().max(1.0),
                "{name} {what}: {err:e}"
            );
        }
        assert_eq!(d.c(), &mat(&z["cd"]));
        assert_eq!(d.d(), &mat(&z["dd"]));
    }
}

#[test]
fn step_metrics_match_exact_reference() {
    let mut checked = 0;
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let e = &case["expect"];
        let Some(si) = e["stepinfo"].as_object() else {
            continue;
        };
        let (ss, _) = build(&case);
        let ts_ref = num(&si["settling_time"]);
        let horizon = (1.5 * ts_ref).max(vecf(&e["step"]["t"]).last().copied().unwrap_or(1.0));
        // Enough samples that no oscillation hides between them (≥ 60 per period).
        let wmax = ss
            .poles()
            .expect("poles")
            .iter()
            .map(|p| p.im.abs())
            .fold(0.0, f64::max);
        let samples = ((horizon * wmax.max(1.0) / std::f64::consts::TAU * 60.0) as usize)
            .clamp(4000, 200_000);
        let info =
            step_info(&ss, 0, 0, horizon, samples, StepInfoOptions::default()).expect("stepinfo");
        let close = |what: &str, got: f64, want: f64| {
            assert!(
                (got - want).abs() <= 1e-6 * want.abs().max(1e-3),
                "{name} {what}: {got} vs {want}"
            );
        };
        close(
            "rise time",
            info.rise_time_s.expect("rose"),
            num(&si["rise_time"]),
        );
        close(
            "settling time",
            info.settling_time_s.expect("settled"),
            ts_ref,
        );
        close("overshoot", info.overshoot_pct, num(&si["overshoot"]));
        close("undershoot", info.undershoot_pct, num(&si["undershoot"]));
        // A monotone approach has no attained peak (reference peak time ∞, peak = sup = |y_final|);
        // on a finite horizon the largest sample is reported instead, so compare attained peaks only.
        if num(&si["peak_time"]).is_finite() {
            close("peak", info.peak, num(&si["peak"]));
        }
        close("final value", info.y_final, num(&si["steady_state"]));
        let tp = num(&si["peak_time"]);
        if tp.is_finite() {
            close("peak time", info.peak_time_s, tp);
        }
        checked += 1;
    }
    assert!(checked >= 12, "only {checked} step-info cases");
}

#[test]
fn ise_of_step_error_matches_lyapunov_value() {
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let Some(want) = case["expect"]["ise_step_error"].as_f64() else {
            continue;
        };
        let (ss, _) = build(&case);
        let yf = ss.dc_gain().expect("dc")[(0, 0)];
        let ts = case["expect"]["stepinfo"]["settling_time"]
            .as_f64()
            .unwrap_or(10.0);
        let horizon = 8.0 * ts.max(1.0);
        let n = 200_001;
        let r = step_response(&ss, 0, horizon, n).expect("step");
        let err: Vec<f64> = r.y[0].iter().map(|y| y - yf).collect();
        let c = sim_core::CostIntegrals::from_error(&r.t_s, &err).expect("costs");
        // Trapezoid error is O(h²); this checks the cost integral, not the reference.
        assert!(
            (c.ise - want).abs() <= 2e-4 * want,
            "{name}: ISE {} vs {want}",
            c.ise
        );
    }
}

#[test]
fn margins_match_exact_reference() {
    let mut checked = 0;
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let Some(mg) = case["expect"]["margins"].as_object() else {
            continue;
        };
        let (_, tf) = build(&case);
        let g = tf.expect("margins cases are transfer functions");
        let m = sim_core::analysis::margins::margins(&g).expect("margins");
        let close = |what: &str, got: f64, want: f64| {
            let ok = if want.is_infinite() {
                got.is_infinite()
            } else {
                (got - want).abs() <= 1e-6 * want.abs().max(1e-6)
            };
            assert!(ok, "{name} {what}: {got} vs {want}");
        };
        match &mg["gm"] {
            Value::Null => assert!(
                !m.gain_margin_defined,
                "{name}: gain margin should be undefined"
            ),
            v => close("gm", m.gain_margin, num(v)),
        }
        close("pm", m.phase_margin_deg, num(&mg["pm_deg"]));
        let gc: Vec<f64> = m.gain_crossings.iter().map(|c| c.omega_rad_s).collect();
        let want_gc = vecf(&mg["all_gain_crossings_rad_s"]);
        assert_eq!(
            gc.len(),
            want_gc.len(),
            "{name}: gain crossings {gc:?} vs {want_gc:?}"
        );
        for (a, b) in gc.iter().zip(&want_gc) {
            close("gain crossing", *a, *b);
        }
        let pc: Vec<f64> = m.phase_crossings.iter().map(|c| c.omega_rad_s).collect();
        let want_pc = vecf(&mg["all_phase_crossings_rad_s"]);
        assert_eq!(
            pc.len(),
            want_pc.len(),
            "{name}: phase crossings {pc:?} vs {want_pc:?}"
        );
        for (a, b) in pc.iter().zip(&want_pc) {
            close("phase crossing", *a, *b);
        }
        for (a, b) in m.gain_crossings.iter().zip(vecf(&mg["pm_all_deg"])) {
            close("pm at crossing", a.phase_margin_deg, b);
        }
        assert_eq!(
            m.closed_loop_stable,
            mg["closed_loop_stable"].as_bool().expect("bool"),
            "{name}"
        );
        if let Some(n) = mg["nyquist_cw_encirclements"].as_i64() {
            assert_eq!(m.nyquist_cw_encirclements, Some(n), "{name}: Nyquist count");
        }
        checked += 1;
    }
    assert!(checked >= 15, "only {checked} margin cases");
}

#[test]
fn hinf_norm_matches_reference() {
    let mut checked = 0;
    for case in proper_cases() {
        let name = case["name"].as_str().unwrap_or("?");
        let h = &case["expect"]["hinf"];
        let (ss, _) = build(&case);
        let got = sim_core::hinf_norm(&ss, 1e-10).expect("hinf");
        let want = num(&h["norm"]);
        if want.is_infinite() {
            assert!(got.norm.is_infinite(), "{name}: {got:?} should be infinite");
        } else {
            assert!(
                (got.norm - want).abs() <= 1e-6 * want,
                "{name}: H∞ {} vs {want}",
                got.norm
            );
        }
        checked += 1;
    }
    assert!(checked >= 20);
}

/// The thesis loop (per-axis lead-lag → decoupler → 2×2 plant, disturbance at the plant input)
/// assembled by naming blocks, compared with the reference closed loops built by hand.
#[test]
fn interconnected_thesis_loop_matches_reference() {
    use sim_core::{Continuous, Interconnect};
    let tf = |c: f64, w2: f64| TransferFunction::second_order(3197.0, c, w2).expect("tf");
    let plant = sim_core::TransferMatrix::new(vec![
        vec![tf(0.4902, 171.2), tf(0.4552, 382.4)],
        vec![tf(0.327, 236.8), tf(0.4552, 382.4)],
    ])
    .expect("plant")
    .to_ss()
    .expect("realisation");
    let decoupler = DMatrix::from_row_slice(2, 2, &[1.0, -0.7002, -1.005, 1.0]);
    for (case_name, a) in [
        (
            "thesis_closed_loop_tdy_thesis_controller",
            [-534.0980, 952.1692, 16.1885, 5.2866],
        ),
        (
            "thesis_closed_loop_tdy_leadlag_5_10_20_100",
            [5.0, 10.0, 20.0, 100.0],
        ),
        (
            "thesis_closed_loop_tdy_stable_leadlag",
            [2.0, 1.0, 2000.0, 1e6],
        ),
    ] {
        let c = TransferFunction::from_coeffs(&[1.0, a[0], a[1]], &[1.0, a[2], a[3]])
            .expect("lead-lag")
            .to_ss()
            .expect("proper");
        let mut ic = Interconnect::new(Continuous);
        ic.input("d_x")
            .and_then(|i| i.input("d_y"))
            .expect("inputs");
        ic.sum("e_x", &[("y_x", -1.0)]).expect("sum");
        ic.sum("e_y", &[("y_y", -1.0)]).expect("sum");
        ic.block("C_x", c.clone(), &["e_x"], &["v_x"])
            .expect("block");
        ic.block("C_y", c, &["e_y"], &["v_y"]).expect("block");
        ic.gain("Dec", decoupler.clone(), &["v_x", "v_y"], &["u_x", "u_y"])
            .expect("gain");
        ic.sum("p_x", &[("u_x", 1.0), ("d_x", 1.0)]).expect("sum");
        ic.sum("p_y", &[("u_y", 1.0), ("d_y", 1.0)]).expect("sum");
        ic.block("G", plant.clone(), &["p_x", "p_y"], &["y_x", "y_y"])
            .expect("block");
        let cl = ic.build(&["y_x", "y_y"]).expect("closed loop");
        let case = cases()
            .into_iter()
            .find(|c| c["name"] == case_name)
            .expect("case present");
        let e = &case["expect"];
        let omega = vecf(&e["freq"]["omega_rad_s"]);
        let fr = cl.freq_response(&omega).expect("freq");
        for i in 0..2 {
            for j in 0..2 {
                let re = vecf(&e["freq"]["re"][i][j]);
                let im = vecf(&e["freq"]["im"][i][j]);
                for k in 0..omega.len() {
                    let want = Complex64::new(re[k], im[k]);
                    let got = fr.at(k, i, j);
                    assert!(
                        (got - want).norm() <= 1e-8 * want.norm().max(1e-12),
                        "{case_name} ({i},{j}) ω={}: {got} vs {want}",
                        omega[k]
                    );
                }
            }
        }
        let stable = cl.is_stable().expect("poles");
        let hinf = sim_core::hinf_norm(&cl, 1e-10).expect("hinf");
        let want = num(&e["hinf"]["norm"]);
        assert_eq!(stable, want.is_finite(), "{case_name}: stability");
        if want.is_finite() {
            assert!(
                (hinf.norm - want).abs() <= 1e-6 * want,
                "{case_name}: {} vs {want}",
                hinf.norm
            );
        }
    }
}
