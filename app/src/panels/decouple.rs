//! The decoupling panel: the printed 2×2 plant (eqs 5.5–5.8), a static decoupler of the
//! thesis's forms (eq 2.10, its two variants, the DC inverse of eq 2.11, or eq 5.13 as
//! printed), the relative gain array, and how much cross-coupling is left at each frequency.

use crate::format::sig;
use crate::plots::Canvas;
use crate::plots::{draw_coupling, CouplingCurves};
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::control::decouple::{
    relative_gain_array, residual_coupling, static_decoupler, StaticForm,
};
use sim_core::jig::JigModel;
use sim_core::lti::freq::logspace;
use sim_core::{Continuous, Lti, StateSpace};

/// Points of the coupling plot's frequency grid (0.1 to 1000 rad/s).
pub const COUPLING_POINTS: usize = 300;

/// Everything the panel shows for one decoupler.
#[derive(Debug, Clone, PartialEq)]
pub struct DecoupleView {
    /// Plant DC gains G(0) (output i, input j), mm/A.
    pub dc_gain: [[f64; 2]; 2],
    /// The decoupler D.
    pub decoupler: [[f64; 2]; 2],
    /// Relative gain array of G(0).
    pub rga: [[f64; 2]; 2],
    /// Coupling ratios without and with D, on the grid (rad/s).
    pub curves: CouplingCurves,
    /// DC coupling (into X, into Y) without and with D.
    pub dc_before: (f64, f64),
    /// DC coupling with D.
    pub dc_after: (f64, f64),
}

/// The decouplers this panel compares: the thesis's static forms computed from the plant,
/// eq 5.13 as printed, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecoupleForm {
    /// A static form of section 2.3 computed from the model's plant.
    Computed(StaticForm),
    /// Eq 5.13 as printed.
    Printed,
    /// None (the identity).
    None,
}

/// The picker's options: (form, option value, label).
pub const FORMS: [(DecoupleForm, &str, &str); 6] = [
    (
        DecoupleForm::Computed(StaticForm::Simple),
        "simple",
        "eq 2.10 (simple)",
    ),
    (
        DecoupleForm::Computed(StaticForm::VariantA),
        "variant-a",
        "variant A",
    ),
    (
        DecoupleForm::Computed(StaticForm::VariantB),
        "variant-b",
        "variant B",
    ),
    (
        DecoupleForm::Computed(StaticForm::Inverse),
        "inverse",
        "G(0)⁻¹·diag G(0) (eq 2.11 at DC)",
    ),
    (DecoupleForm::Printed, "printed", "eq 5.13 as printed"),
    (DecoupleForm::None, "none", "none"),
];

/// The decoupler of `form` for the plant `g`.
pub fn decoupler_for(
    g: &StateSpace<Continuous>,
    form: DecoupleForm,
) -> Result<[[f64; 2]; 2], String> {
    match form {
        DecoupleForm::Printed => Ok(sim_core::jig::presets::PRINTED_DECOUPLER),
        DecoupleForm::None => Ok([[1.0, 0.0], [0.0, 1.0]]),
        DecoupleForm::Computed(f) => static_decoupler(f, g).map_err(|e| e.to_string()),
    }
}

/// The analysis of the model's plant with the decoupler `form`.
pub fn analyse(model: &JigModel, form: DecoupleForm) -> Result<DecoupleView, String> {
    let lp = model
        .loop_template(sim_core::jig::DecouplerChoice::None)
        .map_err(|e| e.to_string())?;
    let g = lp.plant_ss().map_err(|e| e.to_string())?;
    let d = decoupler_for(&g, form)?;
    let g0 = g.dc_gain().map_err(|e| e.to_string())?;
    let rga = relative_gain_array(&g).map_err(|e| e.to_string())?;
    let omega = logspace(-1.0, 3.0, COUPLING_POINTS);
    let eye = [[1.0, 0.0], [0.0, 1.0]];
    let before = residual_coupling(&g, &eye, &omega).map_err(|e| e.to_string())?;
    let after = residual_coupling(&g, &d, &omega).map_err(|e| e.to_string())?;
    let dc = |dm: &[[f64; 2]; 2]| -> Result<(f64, f64), String> {
        let r = residual_coupling(&g, dm, &[0.0]).map_err(|e| e.to_string())?;
        Ok((r[0].into_x, r[0].into_y))
    };
    Ok(DecoupleView {
        dc_gain: [[g0[(0, 0)], g0[(0, 1)]], [g0[(1, 0)], g0[(1, 1)]]],
        decoupler: d,
        rga: [[rga[(0, 0)], rga[(0, 1)]], [rga[(1, 0)], rga[(1, 1)]]],
        dc_before: dc(&eye)?,
        dc_after: dc(&d)?,
        curves: CouplingCurves {
            omega_rad_s: omega,
            before_x: before.iter().map(|r| r.into_x).collect(),
            before_y: before.iter().map(|r| r.into_y).collect(),
            after_x: after.iter().map(|r| r.into_x).collect(),
            after_y: after.iter().map(|r| r.into_y).collect(),
        },
    })
}

/// Pick a decoupler and see the coupling it leaves.
#[component]
pub fn DecouplePanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let (form, set_form) = signal(DecoupleForm::Computed(StaticForm::Simple));
    let ready = crate::after_first_paint();
    let analysis = Memo::new(move |_| {
        if !ready.get() {
            return Err(crate::PENDING.to_string());
        }
        analyse(&shared.loop_model.get(), form.get())
    });
    let canvas = NodeRef::<html::Canvas>::new();
    let (draws, set_draws) = signal(0u32);
    let (plot_error, set_plot_error) = signal(None::<String>);
    let readout = crate::pointer::Readout::new();
    let pointer = readout.pointer();
    Effect::new(move |_| {
        let a = analysis.get();
        let unit = shared.freq_unit.get();
        let Some(c) = canvas.get() else { return };
        if let Ok(v) = a {
            let r = Canvas::new(c)
                .ok_or_else(|| "the browser gave no 2D context".to_string())
                .and_then(|b| pointer.keep(draw_coupling(&b.into_drawing_area(), &v.curves, unit)));
            set_plot_error.set(r.err());
            set_draws.update(|n| *n += 1);
        }
    });
    let view_ok = move || analysis.get().ok();
    let err = move || {
        analysis
            .get()
            .err()
            .filter(|e| e != crate::PENDING)
            .or(plot_error.get())
    };
    let pct = |v: f64| format!("{} %", sig(100.0 * v, 3));
    view! {
        <section class="panel" data-steps="decouple" aria-labelledby="dec-title">
            <h2 id="dec-title">"Decoupling"</h2>
            <p class="explain">
                "The printed plant is coupled: a current on one axis moves the tip on the other "
                "(eqs 5.5–5.8). A static decoupler D (eq 2.10 and its variants, or the DC value of "
                "the ideal decoupler G⁻¹·diag G of eq 2.11) mixes the two controllers' outputs so "
                "that G·D is nearly diagonal at DC. The relative gain array λᵢⱼ of G(0) (Bristol) "
                "says how sound the X→X, Y→Y pairing is (λ₁₁ near 1: sound). The plot shows the "
                "coupling left, |(GD)ₓᵧ|/|(GD)ₓₓ| and |(GD)ᵧₓ|/|(GD)ᵧᵧ|, without D (grey) and with it "
                "(colour): a static D cancels coupling at DC only. The first-principles preset has "
                "uncoupled axes, so there is nothing to decouple there."
            </p>
            <div class="eq" tabindex="0" inner_html=crate::math::DECOUPLER></div>
            <div class="controls">
                <label for="dec-form">"Decoupler"</label>
                {crate::html::picker(
                    "dec-form",
                    FORMS.iter().map(|(_, id, label)| (id.to_string(), label.to_string())).collect(),
                    Signal::derive(move || {
                        let f = form.get();
                        FORMS.iter().find(|(g, _, _)| *g == f).map(|(_, id, _)| id.to_string()).unwrap_or_default()
                    }),
                    Callback::new(move |v: String| {
                        if let Some((f, _, _)) = FORMS.iter().find(|(_, id, _)| *id == v) {
                            set_form.set(*f);
                        }
                    }),
                )}
            </div>
            <div inner_html=move || {
                use crate::html::{esc, matrix};
                let mut h = err().map(|e| format!("<p class=\"error\" role=\"alert\" data-testid=\"dec-error\">{}</p>", esc(&e))).unwrap_or_default();
                let v = view_ok();
                h += "<div class=\"matrices\">";
                h += &matrix("dec-g0", "G(0), mm/A", v.as_ref().map(|v| &v.dc_gain));
                h += &matrix("dec-d", "D", v.as_ref().map(|v| &v.decoupler));
                h += &matrix("dec-rga", "RGA of G(0)", v.as_ref().map(|v| &v.rga));
                h += "</div><dl class=\"readouts\">";
                for (id, axis, before, after) in [
                    ("dec-dc-x", "X", v.as_ref().map(|v| v.dc_before.0), v.as_ref().map(|v| v.dc_after.0)),
                    ("dec-dc-y", "Y", v.as_ref().map(|v| v.dc_before.1), v.as_ref().map(|v| v.dc_after.1)),
                ] {
                    h += &format!(
                        "<dt>DC coupling into {axis}, before → after</dt><dd data-testid=\"{id}\" data-value=\"{}\">{}</dd>",
                        after.map(|a| a.to_string()).unwrap_or_default(),
                        match (before, after) { (Some(b), Some(a)) => format!("{} → {}", pct(b), pct(a)), _ => "—".into() }
                    );
                }
                h + "</dl>"
            }></div>
            <div class="plots">
                {pointer.canvas(canvas, "dec-plot", (640, 360), "Coupling left before and after decoupling, against frequency", draws)}
            </div>
            {readout.view("dec-pointer")}
        </section>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_static_form_cancels_the_dc_coupling_it_targets() {
        let none = analyse(&JigModel::thesis(), DecoupleForm::None).unwrap();
        assert!(
            none.dc_before.0 > 0.01 || none.dc_before.1 > 0.01,
            "the printed plant is coupled"
        );
        assert_eq!(none.dc_before, none.dc_after);
        for form in [
            DecoupleForm::Computed(StaticForm::Simple),
            DecoupleForm::Computed(StaticForm::Inverse),
        ] {
            let v = analyse(&JigModel::thesis(), form).unwrap();
            assert!(
                v.dc_after.0 < 1e-9 && v.dc_after.1 < 1e-9,
                "{form:?}: {:?}",
                v.dc_after
            );
            // Away from DC a static decoupler leaves coupling.
            assert!(v.curves.after_x.iter().any(|r| *r > 1e-6));
        }
        // RGA rows sum to one.
        let r = none.rga;
        assert!((r[0][0] + r[0][1] - 1.0).abs() < 1e-12);
        assert!((r[0][0] + r[1][0] - 1.0).abs() < 1e-12);
        assert_eq!(none.curves.before_x.len(), COUPLING_POINTS);
    }
}
