//! The python-control script of `foa export --format python` checked once against
//! python-control: `tests/golden/export_loop_iae_100hz.py` is the script sim-core generates
//! for the IAE controller of Table 5.6 on the coupled printed plant without a decoupler, at
//! 100 Hz by Tustin pre-warped at 2 Hz; `export_loop_iae_100hz.json` is what it printed
//! (the versions of `tests/golden/requirements.txt`). Rerun: `python3 export_loop_iae_100hz.py >
//! export_loop_iae_100hz.json` in `tests/golden` with those packages installed.

use serde_json::Value;
use sim_core::control::closed_loop::{LoopFigures, SampledDataOptions, ThesisLoop};
use sim_core::control::digital::Discretisation;
use sim_core::control::export::python_script;

fn setup() -> (ThesisLoop, SampledDataOptions) {
    let mut lp = sim_core::jig::JigModel::thesis()
        .thesis_loop(
            sim_core::jig::DecouplerChoice::Printed,
            sim_core::control::thesis_table_5_6()[1].controller,
        )
        .unwrap();
    lp.decoupler = [[1.0, 0.0], [0.0, 1.0]];
    let opts = SampledDataOptions {
        rate_hz: 100.0,
        method: Discretisation::Tustin {
            prewarp_hz: Some(2.0),
        },
        horizon_s: 60.0,
    };
    (lp, opts)
}

#[test]
fn the_committed_script_is_what_sim_core_generates() {
    let (lp, o) = setup();
    let script = python_script(&lp, o.rate_hz, o.method, o.horizon_s).unwrap();
    assert_eq!(
        script,
        include_str!("golden/export_loop_iae_100hz.py"),
        "the generator changed: regenerate the golden script and rerun it"
    );
}

#[test]
fn python_control_agrees_with_the_sampled_data_report() {
    let (lp, o) = setup();
    let r = lp.sampled_data(&o).unwrap();
    let golden: Value =
        serde_json::from_str(include_str!("golden/export_loop_iae_100hz.json")).unwrap();
    let check = |name: &str, f: &LoopFigures, tol_settle_s: f64| {
        let g = &golden[name];
        assert_eq!(g["stable"].as_bool().unwrap(), f.stable, "{name}");
        for (axis, key) in ["x", "y"].iter().enumerate() {
            let m = &f.margins[axis];
            let gm_db = 20.0 * m.gain_margin.log10();
            let want_gm = g[key]["gain_margin_db"].as_f64().unwrap();
            let want_pm = g[key]["phase_margin_deg"].as_f64().unwrap();
            let want_wc = g[key]["crossover_rad_s"].as_f64().unwrap();
            assert!(
                (gm_db - want_gm).abs() < 1e-7,
                "{name} {key}: GM {gm_db} vs {want_gm}"
            );
            assert!(
                (m.phase_margin_deg - want_pm).abs() < 1e-7,
                "{name} {key}: PM {} vs {want_pm}",
                m.phase_margin_deg
            );
            let wc = m.phase_margin_omega_rad_s.unwrap();
            assert!(
                (wc - want_wc).abs() < 1e-8 * want_wc,
                "{name} {key}: ωc {wc} vs {want_wc}"
            );
        }
        let ts = f.settling_time_s.unwrap();
        let want = g["settling_time_s"].as_f64().unwrap();
        assert!(
            (ts - want).abs() < tol_settle_s,
            "{name}: settling {ts} vs {want}"
        );
    };
    // Continuous: python samples at T/100 and interpolates; sim-core refines on the exact
    // response. Sampled: both interpolate between the same samples.
    check("continuous", &r.continuous, 1e-6);
    check("sampled", &r.sampled, 1e-9);
}
