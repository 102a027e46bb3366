//! `foa margins`: classic and disk margins and sensitivity peaks against sim-core natively.

use sim_core::control::loop_analysis::AxisLoopShape;
use sim_core::control::LeadLag;
use sim_core::jig::{DecouplerChoice, JigModel};
use sim_core::lti::Lti;
use std::process::Command;

fn foa(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_foa"))
        .args(args)
        .output()
        .expect("run foa");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A JSON number, or ∞ for null (JSON has no infinity).
fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::INFINITY)
}

#[test]
fn margins_match_sim_core_and_say_when_the_loop_is_unstable() {
    let c = LeadLag {
        a1: 20.0,
        a2: 100.0,
        a3: 40.0,
        a4: 400.0,
    };
    let (code, out, err) = foa(&["margins", "--controller", "20,100,40,400", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let lp = JigModel::thesis()
        .thesis_loop(DecouplerChoice::Printed, c)
        .expect("loop");
    for (k, axis) in v["axes"].as_array().expect("axes").iter().enumerate() {
        let native = AxisLoopShape::of_axis(&lp, k, &[]).expect("native").shape;
        assert_eq!(axis["axis"], ["x", "y"][k]);
        assert_eq!(num(&axis["ms"]), native.ms.norm);
        assert_eq!(num(&axis["mt"]), native.mt.norm);
        for (d, n) in axis["disk"].as_array().unwrap().iter().zip(&native.disk) {
            assert_eq!(num(&d["skew"]), n.skew);
            assert_eq!(num(&d["alpha"]), n.alpha);
            assert_eq!(num(&d["gain_margin_db"]), n.gain_margin_db);
            assert_eq!(num(&d["phase_margin_deg"]), n.phase_margin_deg);
        }
        let classic =
            sim_core::analysis::margins::margins_ss(&lp.axis_loop_gain(k).unwrap()).unwrap();
        assert_eq!(num(&axis["classic"]["gain_margin"]), classic.gain_margin);
        assert_eq!(axis["classic"]["closed_loop_stable"], true);
        // The balanced disk is inside the classic margins: its gain margin is no larger.
        assert!(
            num(&axis["disk"][1]["gain_margin_db"]) <= 20.0 * classic.gain_margin.log10() + 1e-9
        );
    }
    // The text form names each number.
    let (code, out, _) = foa(&["margins", "--controller", "20,100,40,400"]);
    assert_eq!(code, 0);
    for want in [
        "X axis",
        "Y axis",
        "Ms = ‖S‖∞",
        "disk (skew +0)",
        "closed loop stable",
    ] {
        assert!(out.contains(want), "{want}: {out}");
    }
    // The printed decoupler with the printed IAE controller: the closed loop is unstable
    // (sim-core natively), the text says so and the disk margins are 0.
    let iae = LeadLag {
        a1: -534.0980,
        a2: 952.1692,
        a3: 16.1885,
        a4: 5.2866,
    };
    let bad = JigModel::thesis()
        .thesis_loop(DecouplerChoice::Printed, iae)
        .unwrap();
    let stable = bad.linear().unwrap().is_stable().unwrap();
    assert!(
        !stable,
        "the printed decoupler destabilises the printed controllers"
    );
    let (code, out, err) = foa(&[
        "margins",
        "--controller",
        "-534.0980,952.1692,16.1885,5.2866",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("closed loop UNSTABLE"), "{out}");
    let (_, out, _) = foa(&[
        "margins",
        "--controller",
        "-534.0980,952.1692,16.1885,5.2866",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["axes"][0]["disk"][1]["alpha"], 0.0, "{out:.600}");
    // Bad input is a message.
    let (code, _, err) = foa(&["margins", "--controller", "1,2,3"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("error"), "{err}");
}
