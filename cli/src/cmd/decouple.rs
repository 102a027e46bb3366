//! `foa decouple`: the static decouplers, the RGA and the coupling they leave, for the
//! printed plant or one identified from an X-step and a Y-step experiment.

use crate::common::{outln, read_experiments, CliResult, Failure};
use sim_core::control::decouple::{
    relative_gain_array, residual_coupling, static_decoupler, StaticForm,
};
use sim_core::identify::data::ImportOptions;
use sim_core::identify::fit::{identify_cross_coupling, Method};
use std::path::PathBuf;

pub(crate) fn run(
    x_step: Option<PathBuf>,
    y_step: Option<PathBuf>,
    model: Option<PathBuf>,
    json: bool,
) -> CliResult<()> {
    let (g, source) = match (x_step, y_step) {
        (None, None) if model.is_some() => {
            let plant = crate::args::PlantArgs {
                preset: crate::args::PresetArg::ThesisAsPrinted,
                model,
            };
            let (jig, _) = crate::common::jig_model(&plant)?;
            let lp = jig
                .loop_template(sim_core::jig::DecouplerChoice::None)
                .map_err(|e| Failure::Data(e.to_string()))?;
            (
                lp.plant_ss().map_err(|e| e.to_string())?,
                "the model file's",
            )
        }
        (Some(xp), Some(yp)) => {
            let opts = ImportOptions::default();
            let imported = read_experiments(&[xp, yp], &opts, false)?;
            let (ex, ey) = (&imported[0].experiment, &imported[1].experiment);
            let fits = identify_cross_coupling(ex, ey, Method::LevenbergMarquardt)
                .map_err(|e| Failure::Data(e.to_string()))?;
            let tfs: Vec<_> = fits
                .iter()
                .map(sim_core::identify::fit::second_order_tf)
                .collect::<Result<_, _>>()
                .map_err(|e| Failure::Data(e.to_string()))?;
            let mut ic = sim_core::Interconnect::new(sim_core::Continuous);
            let mut build = || -> Result<sim_core::StateSpace, sim_core::SimError> {
                ic.input("u_x")?.input("u_y")?;
                ic.block("Gxx", tfs[0].to_ss()?, &["u_x"], &["a"])?;
                ic.block("Gxy", tfs[1].to_ss()?, &["u_y"], &["b"])?;
                ic.block("Gyx", tfs[2].to_ss()?, &["u_x"], &["c"])?;
                ic.block("Gyy", tfs[3].to_ss()?, &["u_y"], &["d"])?;
                ic.sum("x", &[("a", 1.0), ("b", 1.0)])?;
                ic.sum("y", &[("c", 1.0), ("d", 1.0)])?;
                ic.build(&["x", "y"])
            };
            (
                build().map_err(|e| e.to_string())?,
                "identified from the two experiments",
            )
        }
        _ => {
            let lp = sim_core::jig::JigModel::thesis()
                .thesis_loop(
                    sim_core::jig::DecouplerChoice::Printed,
                    sim_core::control::thesis_table_5_6()[0].controller,
                )
                .map_err(|e| e.to_string())?;
            (
                lp.plant_ss().map_err(|e| e.to_string())?,
                "printed (eqs 5.5–5.8)",
            )
        }
    };
    let rga = relative_gain_array(&g).map_err(|e| e.to_string())?;
    let grid = sim_core::lti::freq::logspace(-1.0, 2.0, 300);
    let mut forms = Vec::new();
    for form in StaticForm::ALL {
        match static_decoupler(form, &g) {
            Ok(d) => {
                let dc = residual_coupling(&g, &d, &[0.0]).map_err(|e| e.to_string())?[0];
                let worst = residual_coupling(&g, &d, &grid)
                    .map_err(|e| e.to_string())?
                    .into_iter()
                    .fold((0.0f64, 0.0f64), |acc, r| {
                        (acc.0.max(r.into_x), acc.1.max(r.into_y))
                    });
                forms.push((
                    form.label(),
                    Some(d),
                    dc.into_x,
                    dc.into_y,
                    worst.0,
                    worst.1,
                    None,
                ));
            }
            Err(e) => forms.push((
                form.label(),
                None,
                f64::NAN,
                f64::NAN,
                f64::NAN,
                f64::NAN,
                Some(e.to_string()),
            )),
        }
    }
    let printed = sim_core::jig::presets::PRINTED_DECOUPLER;
    let pdc = residual_coupling(&g, &printed, &[0.0]).map_err(|e| e.to_string())?[0];
    if json {
        let doc = serde_json::json!({
            "plant": source,
            "rga": [[rga[(0, 0)], rga[(0, 1)]], [rga[(1, 0)], rga[(1, 1)]]],
            "decouplers": forms.iter().map(|f| serde_json::json!({
                "form": f.0, "d": f.1, "dc_coupling_into_x": f.2.is_finite().then_some(f.2),
                "dc_coupling_into_y": f.3.is_finite().then_some(f.3),
                "worst_coupling_into_x_0_1_to_100_rad_s": f.4.is_finite().then_some(f.4),
                "worst_coupling_into_y_0_1_to_100_rad_s": f.5.is_finite().then_some(f.5),
                "error": f.6,
            })).collect::<Vec<_>>(),
            "printed_eq_5_13": {"d": printed, "dc_coupling_into_x": pdc.into_x, "dc_coupling_into_y": pdc.into_y},
        });
        crate::common::print_json(&doc)?;
        return Ok(());
    }
    outln!("plant: {source}");
    outln!(
        "RGA at DC: [[{:.4}, {:.4}], [{:.4}, {:.4}]]",
        rga[(0, 0)],
        rga[(0, 1)],
        rga[(1, 0)],
        rga[(1, 1)]
    );
    for f in &forms {
        match (&f.1, &f.6) {
            (Some(d), _) => outln!(
                "{:<32} D = [[{:.4}, {:.4}], [{:.4}, {:.4}]]  coupling at DC {:.1e}/{:.1e}, worst over 0.1–100 rad/s {:.3}/{:.3}",
                f.0, d[0][0], d[0][1], d[1][0], d[1][1], f.2, f.3, f.4, f.5
            ),
            (None, Some(e)) => outln!("{:<32} not defined: {e}", f.0),
            _ => {}
        }
    }
    outln!(
        "printed eq 5.13: D = [[1, {}], [{}, 1]], coupling at DC {:.3}/{:.3}",
        printed[0][1],
        printed[1][0],
        pdc.into_x,
        pdc.into_y
    );
    Ok(())
}
