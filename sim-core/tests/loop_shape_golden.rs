//! The Gang of Four, Ms, Mt and disk margins against python-control 0.10.2 (values computed
//! once by `golden/make_loop_shape_golden.py` and committed; no Python here).

use serde::Deserialize;
use sim_core::analysis::loop_shape::{GangOfFour, LoopShape};
use sim_core::lti::tf::TransferFunction;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct Poly {
    num: Vec<f64>,
    den: Vec<f64>,
}

/// A number, or "inf" for an unbounded one (JSON has no infinity).
#[derive(Deserialize)]
#[serde(untagged)]
enum Num {
    Finite(f64),
    Named(String),
}

impl Num {
    fn value(&self) -> f64 {
        match self {
            Num::Finite(v) => *v,
            Num::Named(s) if s == "inf" => f64::INFINITY,
            Num::Named(s) => panic!("not a number: {s}"),
        }
    }
}

#[derive(Deserialize)]
struct Disk {
    alpha: Num,
    gain_margin_db: Num,
    phase_margin_deg: Num,
    omega_rad_s: f64,
}

#[derive(Deserialize)]
struct Gang {
    s: Vec<f64>,
    t: Vec<f64>,
    ps: Vec<f64>,
    cs: Vec<f64>,
}

#[derive(Deserialize)]
struct Pair {
    plant: Poly,
    controller: Poly,
    ms: f64,
    ms_omega_rad_s: f64,
    mt: f64,
    mt_omega_rad_s: f64,
    disk: BTreeMap<String, Disk>,
    gang_of_four_mag: Gang,
}

#[derive(Deserialize)]
struct Golden {
    sample_omega_rad_s: Vec<f64>,
    pairs: BTreeMap<String, Pair>,
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a.is_infinite() && b.is_infinite() && a.signum() == b.signum())
        || (a - b).abs() <= rel * b.abs().max(1e-12)
}

/// A golden peak frequency at the grid's ends (1e-4 or 1e4 rad/s) is a supremum at 0 or ∞.
fn interior(w: f64) -> bool {
    w > 2e-4 && w < 5e3
}

#[test]
fn loop_shaping_numbers_match_python_control() {
    let golden: Golden =
        serde_json::from_str(include_str!("golden/loop_shape_golden.json")).expect("golden");
    assert_eq!(golden.pairs.len(), 5);
    for (name, g) in &golden.pairs {
        let ss = |p: &Poly| {
            TransferFunction::from_coeffs(&p.num, &p.den)
                .and_then(|t| t.to_ss())
                .expect("system")
        };
        let gang = GangOfFour::new(&ss(&g.plant), &ss(&g.controller)).expect("gang");
        let shape = LoopShape::of(&gang).expect("shape");
        // A supremum at 0 or ∞ is only approached on the reference's grid (1e-4 … 1e4
        // rad/s): there the exact value may differ from the grid's in the seventh digit.
        let tol = |w: f64| if interior(w) { 1e-8 } else { 1e-6 };
        let (ms, mt) = (shape.ms.norm, shape.mt.norm);
        assert!(
            close(ms, g.ms, tol(g.ms_omega_rad_s)),
            "{name}: Ms {ms} vs {}",
            g.ms
        );
        assert!(
            close(mt, g.mt, tol(g.mt_omega_rad_s)),
            "{name}: Mt {mt} vs {}",
            g.mt
        );
        for (got, want) in [
            (shape.ms.peak_omega_rad_s, g.ms_omega_rad_s),
            (shape.mt.peak_omega_rad_s, g.mt_omega_rad_s),
        ] {
            if interior(want) {
                let w = got.expect("a peak frequency");
                assert!(close(w, want, 1e-4), "{name}: peak at {w} vs {want}");
            }
        }
        for d in &shape.disk {
            let want = &g.disk[&format!("{:.1}", d.skew)];
            let what = format!("{name}, skew {}", d.skew);
            let (alpha, dgm, dpm) = (
                want.alpha.value(),
                want.gain_margin_db.value(),
                want.phase_margin_deg.value(),
            );
            let t = tol(want.omega_rad_s);
            assert!(close(d.alpha, alpha, t), "{what}: α {} vs {alpha}", d.alpha);
            assert!(
                close(d.gain_margin_db, dgm, 10.0 * t),
                "{what}: DGM {} vs {dgm}",
                d.gain_margin_db
            );
            assert!(
                close(d.phase_margin_deg, dpm, 10.0 * t),
                "{what}: DPM {} vs {dpm}",
                d.phase_margin_deg
            );
            if interior(want.omega_rad_s) {
                let w = d.omega_rad_s.expect("a peak frequency");
                assert!(
                    close(w, want.omega_rad_s, 1e-4),
                    "{what}: at {w} vs {}",
                    want.omega_rad_s
                );
            }
        }
        let bode = gang.bode(&golden.sample_omega_rad_s).expect("bode");
        for (b, want) in bode.iter().zip([
            &g.gang_of_four_mag.s,
            &g.gang_of_four_mag.t,
            &g.gang_of_four_mag.ps,
            &g.gang_of_four_mag.cs,
        ]) {
            for (m, w) in b.mag.iter().zip(want) {
                assert!(close(*m, *w, 1e-10), "{name}: |G| {m} vs {w}");
            }
        }
    }
}
