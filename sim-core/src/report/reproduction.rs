//! The reproduction report: each checkable number printed in the thesis beside the value this
//! code computes from first principles, with the ratio and a plain verdict. Nothing here is
//! tuned to make a printed number come out; where they disagree the report says so.
//!
//! Verdicts compare relative difference: within 0.5% "agrees" (the printed digits), within 5%
//! "close", otherwise "disagrees".

use crate::analysis::margins::margins;
use crate::error::Result;
use crate::jig::presets::{printed_plants, PRINTED_DECOUPLER};
use crate::lti::poly::Polynomial;
use crate::lti::tf::TransferFunction;
use crate::lti::Lti;
use crate::physics::beam::{cantilever_modes, cantilever_roots, BeamProperties};
use crate::physics::electromagnet::{EmpiricalForceLaw, MagneticCircuit};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How a computed value compares with the printed one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    /// Within 0.5%.
    Agrees,
    /// Within 5%.
    Close,
    /// More than 5% apart.
    Disagrees,
}

/// One printed number and ours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReproductionItem {
    /// Where it is printed (table, equation or section).
    pub source: String,
    /// What it is.
    pub quantity: String,
    /// Unit of both values.
    pub unit: String,
    /// The thesis's value.
    pub printed: f64,
    /// This code's value.
    pub ours: f64,
    /// ours / printed.
    pub ratio: f64,
    /// The comparison.
    pub verdict: Verdict,
    /// How ours was computed, and what a disagreement suggests.
    pub note: String,
}

fn item(
    source: &str,
    quantity: &str,
    unit: &str,
    printed: f64,
    ours: f64,
    note: &str,
) -> ReproductionItem {
    let rel = ((ours - printed) / printed).abs();
    let verdict = if rel <= 0.005 {
        Verdict::Agrees
    } else if rel <= 0.05 {
        Verdict::Close
    } else {
        Verdict::Disagrees
    };
    ReproductionItem {
        source: source.into(),
        quantity: quantity.into(),
        unit: unit.into(),
        printed,
        ours,
        ratio: ours / printed,
        verdict,
        note: note.into(),
    }
}

/// Every check this code can make so far.
pub fn reproduction_report() -> Result<Vec<ReproductionItem>> {
    let mut out = Vec::new();
    let props = BeamProperties::thesis_table_5_1();
    let l = props.length_m;

    // Table B.1: roots β (1/m) and frequencies of the bare cantilever.
    let roots = cantilever_roots(4)?;
    let printed_beta = [15.6259, 39.1174, 65.4563, 91.6295];
    let printed_f = [2.07, 12.9725, 36.3233, 71.1791];
    for (n, &lam) in roots.iter().enumerate() {
        out.push(item(
            "Table B.1",
            &format!("β{} of 1 + cosh βL cos βL = 0, L = 120 mm", n + 1),
            "1/m",
            printed_beta[n],
            lam / l,
            "root of eq B.103 divided by L",
        ));
    }
    for (n, &lam) in roots.iter().enumerate() {
        out.push(item(
            "Table B.1",
            &format!("f{} of the bare cantilever", n + 1),
            "Hz",
            printed_f[n],
            props.frequency_hz(lam),
            "eq B.17 with Table 5.1 (E = 200 GPa, d = 0.8 mm, ρ = 7750 kg/m³). The printed \
             frequencies keep the ratios (βₙ/β₁)² but are about 19 times lower than beam theory \
             gives for these properties",
        ));
    }

    // The first mode with the 4 g tip mass against the measured resonance.
    let with_tip = cantilever_modes(&props, 1)?[0];
    out.push(item(
        "§5.4.1 (measured)",
        "first natural frequency with the 4 g tip mass",
        "Hz",
        2.06,
        with_tip.freq_hz,
        "frequency equation with tip mass (Table 5.1 properties). Beam theory predicts a much \
         stiffer string than the jig's: the clamp, the string's construction or the hanging \
         arrangement are not captured by Table 5.1",
    ));
    let two_link = crate::physics::nlink::NLinkPendulum::from_beam(&props, 2, 0.0, 9.81)?;
    let f_two = crate::physics::first_frequency_hz(&two_link.linear_ss()?)?;
    out.push(item(
        "§5.4.1 (measured)",
        "first natural frequency, two-link pendulum with gravity (Table 5.1)",
        "Hz",
        2.06,
        f_two,
        "the thesis's chosen model, its springs set to the beam's static tip stiffness; the \
         hanging string's gravity stiffening included",
    ));
    let k = props.static_tip_stiffness_n_m();
    out.push(item(
        "§5.4.1 (measured)",
        "spring–mass estimate √(3EI/L³ / M)/2π",
        "Hz",
        2.06,
        (k / props.tip_mass_kg).sqrt() / (2.0 * PI),
        "static tip stiffness of eq 3.31 with the tip mass alone",
    ));

    // The largest deflection angle the aperture allows (section 5.1.2).
    let aperture = crate::physics::sensor::PositionSensor::default().aperture_diameter_m;
    out.push(item(
        "§5.1.2",
        "largest measurable string angle, asin(aperture radius / L)",
        "deg",
        7.66,
        (0.5 * aperture / l).asin().to_degrees(),
        "with L = 120 mm of Table 5.1; the printed 7.66° follows from the 0.150 m string length \
         quoted in section 5.1.2, which contradicts Table 5.1",
    ));

    // The identified plant's resonance and margins.
    let [gxx, gyx, gxy, gyy] = printed_plants()?;
    let pk = gxx.peak_gain()?;
    out.push(item(
        "§5.4.1",
        "resonant peak of G_XX (eq 5.5)",
        "Hz",
        2.06,
        pk.omega_rad_s / (2.0 * PI),
        "exact peak of |G_XX(jω)|",
    ));
    let m = margins(&gxx)?;
    out.push(item(
        "§5.4.1",
        "open-loop phase margin of G_XX under unity feedback",
        "deg",
        0.343,
        m.phase_margin_deg,
        "exact gain crossing of eq 5.5. The printed value matches G_XY (eq 5.6) instead, whose \
         phase margin is 0.3434°",
    ));

    // Simple decoupler, eq 2.10, from the steady-state gains of eqs 5.5–5.8.
    let g0 = |g: &TransferFunction| -> Result<f64> { Ok(g.dc_gain()?[(0, 0)]) };
    let d12 = -g0(&gxy)? / g0(&gxx)?;
    let d21 = -g0(&gyx)? / g0(&gyy)?;
    out.push(item(
        "eq 5.13",
        "decoupler D₁₂ = −G_XY(0)/G_XX(0) (eq 2.10)",
        "",
        PRINTED_DECOUPLER[0][1],
        d12,
        "from the printed eqs 5.5 and 5.6",
    ));
    out.push(item(
        "eq 5.13",
        "decoupler D₂₁ = −G_YX(0)/G_YY(0) (eq 2.10)",
        "",
        PRINTED_DECOUPLER[1][0],
        d21,
        "eqs 5.7 and 5.8 are printed identical, so this is exactly −1; the printed −1.005 \
         suggests G_YX was not quite G_YY",
    ));

    // The magnetic circuit of appendix C against its own linearisation and the empirical law.
    let mc = MagneticCircuit::thesis_table_5_5();
    let (f0, df_di, _) = mc.linearise_1();
    out.push(item(
        "eq C.8",
        "constant term of the linearised force F₁(0, 0)",
        "N",
        mc.printed_c8_offset_n(),
        f0,
        "ours is eq C.5 at i = 0, x = 0, i.e. (A_cB_r)²/(μ₀A_g); the printed C.8 term −(A_cB_r)²/(2μ₀A_g) \
         has the opposite sign and half the size",
    ));
    out.push(item(
        "eq C.8",
        "current coefficient ∂F₁/∂i of the linearised force",
        "N/A",
        mc.printed_c8_slope_n_per_a(),
        df_di,
        "exact derivative of eq C.5 at (0, 0) with Table 5.5 (absolute permeabilities)",
    ));
    out.push(item(
        "eq 5.12",
        "force per ampere: magnetic circuit (eq C.5 linearised) vs the empirical slope",
        "N/A",
        EmpiricalForceLaw::thesis_eq_5_12().slope_n_per_a,
        df_di,
        "the empirical law was fitted to static equilibria; the circuit model with Table 5.5 \
         predicts a different gain",
    ));

    // Controller poles quoted for the H∞ lead-lag (§5.4.2): roots of s² + α₃s + α₄.
    let den = Polynomial::from_descending(&[1.0, 5.6299, 0.5125])?;
    let mut p = den.roots()?;
    p.sort_by(|a, b| b.re.total_cmp(&a.re));
    out.push(item(
        "§5.4.2",
        "H∞ controller pole (slow)",
        "1/s",
        -0.0929,
        p[0].re,
        "root of s² + 5.6299 s + 0.5125",
    ));
    out.push(item(
        "§5.4.2",
        "H∞ controller pole (fast)",
        "1/s",
        -5.507,
        p[1].re,
        "root of s² + 5.6299 s + 0.5125",
    ));
    out.extend(table_5_6_checks()?);
    Ok(out)
}

/// The Table 5.6 controllers in the loop of figure 5.7 under the documented loop reading
/// ([`crate::control::closed_loop`]): settling time of the X axis alone (the printed t_s is for a
/// 0.03 N step disturbance), and, in each note, what the full two-axis loop with the eq 5.13
/// decoupler does. An unstable loop never settles: its settling time is reported as ∞.
fn table_5_6_checks() -> Result<Vec<ReproductionItem>> {
    use crate::analysis::{step_info, suggest_horizon_s, StepInfoOptions};
    let mut out = Vec::new();
    for row in crate::control::thesis_table_5_6() {
        let full = crate::jig::JigModel::thesis()
            .thesis_loop(crate::jig::DecouplerChoice::Printed, row.controller)?;
        let axis = full.without_coupling()?.linear()?;
        let coupled = full.linear()?;
        let worst = |sys: &crate::lti::ss::StateSpace| -> Result<f64> {
            Ok(sys.poles()?.iter().map(|p| p.re).fold(f64::MIN, f64::max))
        };
        let mimo = if coupled.is_stable()? {
            "stable".to_string()
        } else {
            format!("unstable (a pole at Re s = {:+.3} /s)", worst(&coupled)?)
        };
        let mut plain = full.clone();
        plain.decoupler = [[1.0, 0.0], [0.0, 1.0]];
        let plain_word = if plain.linear()?.is_stable()? {
            "stable"
        } else {
            "unstable"
        };
        let name = format!("{:?}", row.cost)
            .to_uppercase()
            .replace("HINF", "H∞");
        let (ts, detail) = if axis.is_stable()? {
            let horizon = suggest_horizon_s(&axis)?.max(4.0 * row.settling_time_s);
            let si = step_info(&axis, 0, 0, horizon, 8001, StepInfoOptions::default())?;
            let peak_m = 0.03 * si.peak.abs();
            (
                si.settling_time_s.unwrap_or(f64::INFINITY),
                format!(
                    "2% settling of the X axis alone; overshoot {:.0}%, peak deflection {:.1} mm for 0.03 N",
                    si.overshoot_pct,
                    peak_m * 1e3
                ),
            )
        } else {
            (
                f64::INFINITY,
                format!(
                    "the X axis alone is unstable (a pole at Re s = {:+.3} /s)",
                    worst(&axis)?
                ),
            )
        };
        let note = format!(
            "{detail}. The two-axis loop of figure 5.7 with the eq 5.13 decoupler is {mimo}; without the decoupler it is {plain_word}. Loop reading: G in mm per A of control current, controller on metres giving a current demand through the coil lag (ARCHITECTURE.md)."
        );
        out.push(item(
            "Table 5.6",
            &format!("settling time, {name} controller"),
            "s",
            row.settling_time_s,
            ts,
            &note,
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn find<'a>(r: &'a [ReproductionItem], q: &str) -> &'a ReproductionItem {
        r.iter()
            .find(|i| i.quantity.starts_with(q))
            .expect("item present")
    }

    #[test]
    fn report_states_agreements_and_disagreements_plainly() {
        let r = reproduction_report().unwrap();
        assert!(r.len() >= 15);
        // The roots are right; the printed frequencies are not what the printed properties give.
        for n in 1..=4 {
            assert_eq!(find(&r, &format!("β{n}")).verdict, Verdict::Agrees);
            let f = find(&r, &format!("f{n} of"));
            assert_eq!(f.verdict, Verdict::Disagrees);
            assert!((f.ratio - 19.07).abs() < 0.1, "ratio {}", f.ratio);
        }
        let pm = find(&r, "open-loop phase margin");
        assert!((pm.ours - 0.5099).abs() < 1e-3);
        assert_eq!(pm.verdict, Verdict::Disagrees);
        assert_eq!(find(&r, "resonant peak").verdict, Verdict::Close);
        assert_eq!(find(&r, "decoupler D₂₁").ours, -1.0);
        assert_eq!(
            find(&r, "H∞ controller pole (slow)").verdict,
            Verdict::Agrees
        );
        for i in &r {
            // Only an unstable loop's settling time may be infinite.
            let unstable = i.ours == f64::INFINITY && i.note.contains("unstable");
            assert!(
                (i.ours.is_finite() && i.ratio.is_finite()) || unstable,
                "{i:?}"
            );
        }
        assert!(find(&r, "settling time, H∞").ours.is_infinite());
        assert!(find(&r, "settling time, ISE").ours.is_finite());
    }

    #[test]
    fn printed_phase_margin_belongs_to_gxy() {
        let [_, _, gxy, _] = printed_plants().unwrap();
        let pm = margins(&gxy).unwrap().phase_margin_deg;
        assert!((pm - 0.343).abs() < 5e-4, "{pm}");
    }
}
