//! `foa margins`: one controller's classic and disk margins and sensitivity peaks, per axis.

use crate::args::{DecouplerArg, PlantArgs, StructureArg};
use crate::common::{four_numbers, loop_setup, outln, structure_of, CliResult};
use sim_core::analysis::loop_shape::{DiskMargin, GangOfFour, LoopShape};
use sim_core::analysis::margins::{margins_ss, Margins};

/// One axis's numbers.
#[derive(serde::Serialize)]
struct AxisJson {
    axis: &'static str,
    classic: Margins,
    ms: f64,
    ms_omega_rad_s: Option<f64>,
    mt: f64,
    mt_omega_rad_s: Option<f64>,
    disk: [DiskMargin; 3],
}

pub(crate) fn run(
    controller: &str,
    structure: StructureArg,
    decoupler: Option<DecouplerArg>,
    plant: &PlantArgs,
    json: bool,
) -> CliResult<()> {
    let theta = four_numbers(controller)?;
    let structure = structure_of(structure);
    let (mut lp, _) = loop_setup(plant, decoupler)?;
    let c = structure.controller(&theta).map_err(|e| e.to_string())?;
    lp.controllers = [c, c];
    let mut axes = Vec::with_capacity(2);
    for (axis, name) in [(0, "x"), (1, "y")] {
        let p = lp.axis_plant(axis).map_err(|e| e.to_string())?;
        let k = c
            .transfer_function()
            .and_then(|t| t.to_ss())
            .map_err(|e| e.to_string())?;
        let gang = GangOfFour::new(&p, &k).map_err(|e| e.to_string())?;
        let shape = LoopShape::of(&gang).map_err(|e| e.to_string())?;
        let classic = lp
            .axis_loop_gain(axis)
            .and_then(|l| margins_ss(&l))
            .map_err(|e| e.to_string())?;
        axes.push(AxisJson {
            axis: name,
            classic,
            ms: shape.ms.norm,
            ms_omega_rad_s: shape.ms.peak_omega_rad_s,
            mt: shape.mt.norm,
            mt_omega_rad_s: shape.mt.peak_omega_rad_s,
            disk: shape.disk,
        });
    }
    if json {
        // JSON has no infinity: serde_json writes an unbounded margin as null.
        let doc = serde_json::json!({ "controller": theta, "axes": axes });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    let num = |v: f64, unit: &str| {
        let sep = if unit.is_empty() { "" } else { " " };
        if v.is_finite() {
            format!("{v:.4}{sep}{unit}")
        } else {
            "∞".to_string()
        }
    };
    for a in &axes {
        outln!("{} axis (the other closed):", a.axis.to_uppercase());
        let m = &a.classic;
        outln!(
            "  classic: gain margin {}, phase margin {}, delay margin {}; closed loop {}",
            num(20.0 * m.gain_margin.log10(), "dB"),
            num(m.phase_margin_deg, "°"),
            num(m.delay_margin_s, "s"),
            if m.closed_loop_stable {
                "stable"
            } else {
                "UNSTABLE"
            },
        );
        outln!(
            "  peaks: Ms = ‖S‖∞ = {} at {}, Mt = ‖T‖∞ = {} at {}",
            num(a.ms, ""),
            a.ms_omega_rad_s.map_or("—".into(), |w| num(w, "rad/s")),
            num(a.mt, ""),
            a.mt_omega_rad_s.map_or("—".into(), |w| num(w, "rad/s")),
        );
        for d in &a.disk {
            outln!(
                "  disk (skew {:+.0}): α = {}, gain margin {}, phase margin {}",
                d.skew,
                num(d.alpha, ""),
                num(d.gain_margin_db, "dB"),
                num(d.phase_margin_deg, "°"),
            );
        }
    }
    Ok(())
}
