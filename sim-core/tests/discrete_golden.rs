//! The discretised controllers (Tustin, pre-warped Tustin, ZOH) against
//! `scipy.signal.cont2discrete`, computed once by `tests/golden/make_discrete_golden.py`
//! and committed as `tests/golden/discrete_golden.json` (no Python needed here).

use serde::Deserialize;
use sim_core::control::digital::{DiscreteController, Discretisation};
use sim_core::control::Pid;
use sim_core::TransferFunction;

#[derive(Deserialize)]
struct Case {
    controller: String,
    num: Vec<f64>,
    den: Vec<f64>,
    dt_s: f64,
    method: String,
    prewarp_hz: Option<f64>,
    b: Vec<f64>,
    a: Vec<f64>,
}

#[derive(Deserialize)]
struct Golden {
    cases: Vec<Case>,
}

#[test]
fn discretised_controllers_match_scipy() {
    let text = include_str!("golden/discrete_golden.json");
    let golden: Golden = serde_json::from_str(text).unwrap();
    assert_eq!(golden.cases.len(), 56);
    // The PID case is sim-core's Pid written out.
    let pid = Pid {
        kp: 2.0,
        ki: 5.0,
        kd: 0.1,
        filter_s: 0.01,
    }
    .transfer_function()
    .unwrap();
    let mut worst = 0.0f64;
    for c in &golden.cases {
        let tf = if c.controller == "pid" {
            let want = TransferFunction::from_coeffs(&c.num, &c.den).unwrap();
            assert_eq!(pid.num().coeffs().len(), want.num().coeffs().len());
            for (x, y) in pid.num().coeffs().iter().zip(want.num().coeffs()) {
                assert!((x - y).abs() < 1e-12 * y.abs().max(1.0));
            }
            pid.clone()
        } else {
            TransferFunction::from_coeffs(&c.num, &c.den).unwrap()
        };
        let method = match c.method.as_str() {
            "zoh" => Discretisation::Zoh,
            _ => Discretisation::Tustin {
                prewarp_hz: c.prewarp_hz,
            },
        };
        let d = DiscreteController::new(&tf, c.dt_s, method).unwrap();
        let scale = c.b.iter().chain(&c.a).fold(1.0f64, |m, v| m.max(v.abs()));
        for (got, want) in d.b.iter().zip(&c.b).chain(d.a.iter().zip(&c.a)) {
            let err = (got - want).abs() / scale;
            worst = worst.max(err);
            assert!(
                err < 1e-9,
                "{} {} {:?} at {} s: {:?}/{:?} vs {:?}/{:?}",
                c.controller,
                c.method,
                c.prewarp_hz,
                c.dt_s,
                d.b,
                d.a,
                c.b,
                c.a
            );
        }
        assert_eq!((d.b.len(), d.a.len()), (c.b.len(), c.a.len()));
    }
    eprintln!("worst relative coefficient difference from scipy: {worst:e}");
}
