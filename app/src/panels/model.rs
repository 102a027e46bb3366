//! The model panel: the jig every loop panel (decouple, control, analysis, jig, accelerometer)
//! uses. A preset picker (the thesis's printed plant, the same without its cross channels, or
//! the string from first principles) and every number of the model with its unit and range;
//! what the model implies beside what beam theory says of the string; the model as JSON out
//! and in.

use crate::format::sig;
use crate::share::Edit;
use leptos::prelude::*;
use sim_core::jig::model::{fields, Field, Group, JigModel, PlantKind, PresetId};
use sim_core::jig::{DecouplerChoice, ModelFile};
use wasm_bindgen::JsCast;

/// The inputs of one group of fields.
fn field_inputs(
    shared: crate::Shared,
    group: Group,
    on_error: impl Fn(Option<String>) + Copy + Send + Sync + 'static,
) -> impl IntoView {
    fields()
        .iter()
        .filter(|f| f.group == group)
        .map(|f| {
            let input_id = format!("model-{}", f.id);
            let label = format!("{} ({})", f.label, f.unit);
            let (key, scale) = (f.key, f.scale);
            let fc: Field = f.clone();
            let (lo, hi) = (f.min_si(), f.max_si());
            // A checked value (SI) becomes the model's, an edit of the user's.
            let take = move |v: f64| -> Result<(), String> {
                let mut next = shared.loop_model.get_untracked();
                if next.get(key) == v {
                    return Ok(());
                }
                next.set(key, v);
                next.provenance.mark_edited(key);
                shared.apply(Edit::LoopModel(Box::new(next)))
            };
            // The jog slider scales the value it was grabbed at by 2^s, s from −1 to 1 (½× to
            // 2×), so a drag sweeps a parameter live around where it was; released, it
            // centres again on the new value.
            let grabbed = StoredValue::new(None::<f64>);
            let jog_label = format!("drag to scale {} from ½× to 2×", f.label);
            view! {
                <label class="field">
                    <span>{label}</span>
                    <input
                        id=input_id.clone()
                        data-testid=input_id.clone()
                        type="number"
                        step="any"
                        min=f.min.to_string()
                        max=f.max.to_string()
                        prop:value=move || display(shared.loop_model.with(|m| m.get(key)) / scale)
                        on:change=move |ev| {
                            let taken = fc.parse(&event_target_value(&ev)).map_err(|e| e.to_string()).and_then(take);
                            if taken.is_err() {
                                // The box shows the kept value again; the message says why.
                                if let Some(input) = ev.target().and_then(|t| t.dyn_into::<web_sys::HtmlInputElement>().ok()) {
                                    input.set_value(&display(shared.loop_model.with_untracked(|m| m.get(key)) / scale));
                                }
                            }
                            on_error(taken.err());
                        }
                    />
                    <input type="range" class="jog" min="-1" max="1" step="0.01" value="0"
                        data-testid=format!("{input_id}-jog")
                        aria-label=jog_label
                        on:input=move |ev| {
                            let Ok(s) = event_target_value(&ev).parse::<f64>() else { return };
                            let base = grabbed.get_value().unwrap_or_else(|| {
                                let v = shared.loop_model.with_untracked(|m| m.get(key));
                                grabbed.set_value(Some(v));
                                v
                            });
                            on_error(take((base * 2f64.powf(s)).clamp(lo, hi)).err());
                        }
                        on:change=move |ev| {
                            grabbed.set_value(None);
                            if let Some(input) = ev.target().and_then(|t| t.dyn_into::<web_sys::HtmlInputElement>().ok()) {
                                input.set_value("0");
                            }
                        }
                    />
                </label>
            }
        })
        .collect_view()
}

/// A number for an input box: up to 10 significant digits, no trailing noise.
fn display(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let s = format!("{:.9e}", v);
    s.parse::<f64>().map(|x| x.to_string()).unwrap_or(s)
}

/// Pick a preset, edit every number.
#[component]
pub fn ModelPanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let model = shared.loop_model;
    let (error, set_error) = signal(None::<String>);
    let (status, set_status) = signal(String::new());
    let on_error = move |e: Option<String>| set_error.set(e);
    let summary = Memo::new(move |_| model.with(|m| m.summary()));
    let preset = Memo::new(move |_| model.with(|m| m.matching_preset()));
    let physical = move || model.with(|m| m.plant == PlantKind::Physical);
    let pick = move |id: String| match PresetId::parse(&id) {
        Ok(id) => {
            let (m, decoupler) = JigModel::preset(id);
            if let Err(e) = shared.apply(Edit::Preset(Box::new(m), decoupler)) {
                set_error.set(Some(e));
                return;
            }
            set_error.set(None);
            set_status.set(format!(
                "Preset loaded; the control panel's decoupler is now “{}”.",
                decoupler.id()
            ));
        }
        Err(e) => set_error.set(Some(e.to_string())),
    };
    let export = move |_| {
        let file = ModelFile {
            decoupler: Some(shared.decoupler.get_untracked()),
            controller: Some(shared.coeffs.get_untracked()),
            cost: Some(shared.cost.get_untracked()),
            ..ModelFile::new(model.get_untracked())
        };
        let r = file
            .to_json()
            .map_err(|e| e.to_string())
            .and_then(|j| crate::export::download_text("foa-model.json", "application/json", &j));
        set_status.set(match r {
            Ok(()) => "model exported as foa-model.json".into(),
            Err(e) => e,
        });
    };
    let import = move |ev: leptos::ev::Event| {
        let Some(file) = crate::panels::identify_common::picked_file(&ev) else {
            return;
        };
        let name = file.name();
        leptos::task::spawn_local(async move {
            let parsed = crate::panels::identify_common::read_file(file)
                .await
                .and_then(|text| parse_model_json(&text));
            match parsed.and_then(|f| shared.apply(Edit::ModelFile(Box::new(f)))) {
                Ok(()) => {
                    set_error.set(None);
                    set_status.set(format!("model loaded from {name}"));
                }
                Err(e) => set_error.set(Some(format!("{name}: {e}"))),
            }
        });
    };
    let s = move || summary.get().ok();
    let hz = |v: Option<f64>| v.map(|f| format!("{} Hz", sig(f, 4))).unwrap_or("—".into());
    let exact = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    view! {
        <section class="panel" data-steps="model" aria-labelledby="model-title">
            <h2 id="model-title">"Model"</h2>
            <p class="explain">
                "The jig every loop panel below uses. The printed plant is four second-order "
                "channels G = k/(s² + c·s + ωn²) from control current (A) to tip displacement (mm) "
                "(eqs 5.5–5.8); the physical plant is the string itself, a 3-link pendulum "
                "(appendix B.2.2) built from its length, diameter, modulus, density and tip body, "
                "with gravity. Both are driven through the coils' RL lag R/(Ls + R) (eq 3.28) by the "
                "push-pull force F = k_F·i_c (eqs 4.13, 5.12). The read-outs set the plant beside "
                "beam theory: the stiffness the plant implies, k_F/G(0), against the string's 3EI/L³ "
                "(eq 3.31), and its first mode against the cantilever's."
            </p>
            <div class="controls">
                <label for="model-preset">"Preset"</label>
                <select id="model-preset" data-testid="model-preset"
                    on:change=move |ev| pick(event_target_value(&ev))>
                    {PresetId::ALL.into_iter().map(|id| view! {
                        <option value=id.id() selected=move || preset.get() == Some(id)>{id.label()}</option>
                    }).collect_view()}
                    <option value="" disabled=true selected=move || preset.get().is_none()>"custom (edited)"</option>
                </select>
                <label for="model-plant">"Plant"</label>
                {crate::html::picker(
                    "model-plant",
                    crate::html::items(PlantKind::ALL, |k| k.id().into(), |k| k.label().into()),
                    Signal::derive(move || model.with(|m| m.plant.id().to_string())),
                    Callback::new(move |v: String| {
                        let r = PlantKind::parse(&v).map_err(|e| e.to_string()).and_then(|kind| {
                            let mut next = model.get_untracked();
                            next.plant = kind;
                            shared.apply(Edit::LoopModel(Box::new(next)))
                        });
                        set_error.set(r.err());
                    }),
                )}
                <button data-testid="model-export" on:click=export>"Model (JSON)"</button>
                <label for="model-import">"Load a model (JSON)"</label>
                <input id="model-import" data-testid="model-import" type="file" accept=".json,application/json" on:change=import />
            </div>
            <Show when=move || error.get().is_some()>
                <p class="error" role="alert" data-testid="model-error">{move || error.get().unwrap_or_default()}</p>
            </Show>
            <p role="status" data-testid="model-status">{move || status.get()}</p>
            <p class="provenance" data-testid="model-provenance">{move || model.with(|m| m.provenance.describe())}</p>
            <Show when=move || physical() && shared.decoupler.get() == DecouplerChoice::Printed>
                <p class="note" data-testid="model-decoupler-note">
                    "The control panel's decoupler is eq 5.13, made for the printed plant's cross "
                    "channels; the string from its properties has none, so eq 5.13 couples its axes. "
                    "Pick “none” or “eq 2.10 from the plant” there for the string alone."
                </p>
            </Show>
            <dl class="readouts">
                <dt>"X plant's first mode"</dt>
                <dd data-testid="model-first-mode-hz" data-value=move || exact(s().and_then(|s| s.first_mode_hz))>
                    {move || format!("{}, ζ = {}", hz(s().and_then(|s| s.first_mode_hz)),
                        s().and_then(|s| s.first_mode_damping_ratio).map(|z| sig(z, 3)).unwrap_or("—".into()))}
                </dd>
                <dt>"String's first cantilever mode (beam theory)"</dt>
                <dd data-testid="model-string-mode-hz" data-value=move || exact(s().and_then(|s| s.string_first_mode_hz))>
                    {move || hz(s().and_then(|s| s.string_first_mode_hz))}
                </dd>
                <dt>"Stiffness the plant implies, k_F/G_XX(0)"</dt>
                <dd data-testid="model-implied-stiffness" data-value=move || exact(s().map(|s| s.implied_stiffness_n_per_m))>
                    {move || s().map(|s| format!("{} N/m (G_XX(0) = {} mm/A)", sig(s.implied_stiffness_n_per_m, 4), sig(s.dc_gain_m_per_a * 1e3, 4))).unwrap_or("—".into())}
                </dd>
                <dt>"String's stiffness 3EI/L³"</dt>
                <dd data-testid="model-string-stiffness" data-value=move || exact(s().map(|s| s.string_stiffness_n_per_m))>
                    {move || s().map(|s| format!("{} N/m (ratio {})", sig(s.string_stiffness_n_per_m, 4),
                        sig(s.implied_stiffness_n_per_m / s.string_stiffness_n_per_m, 3))).unwrap_or("—".into())}
                </dd>
            </dl>
            <div class="model-groups">
                <fieldset class="model-group" disabled=physical>
                    <legend>"Printed plant (eqs 5.5–5.8)"</legend>
                    {field_inputs(shared, Group::Channels, on_error)}
                </fieldset>
                <fieldset class="model-group" disabled=move || !physical()>
                    <legend>"String (Table 5.1)"</legend>
                    {field_inputs(shared, Group::String, on_error)}
                </fieldset>
                <fieldset class="model-group">
                    <legend>"Coils (Table 3.1), drivers, force law (eq 5.12)"</legend>
                    {field_inputs(shared, Group::Actuators, on_error)}
                </fieldset>
            </div>
        </section>
    }
}

/// A model file ([`ModelFile`], as the CLI writes it too), checked as a link would be. A bare
/// model object (what the model panel exported before model files had a format tag) is read
/// as a file holding that model alone.
pub fn parse_model_json(text: &str) -> Result<ModelFile, String> {
    if text.len() > sim_core::jig::file::MAX_MODEL_FILE_BYTES {
        return Err("a model file is at most 1 MiB".into());
    }
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("not a model file: {e}"))?;
    if value.get("format").is_none() && value.get("plant").is_some() {
        let m: JigModel =
            serde_json::from_value(value).map_err(|e| format!("not an FOA Lab model ({e})"))?;
        m.validate().map_err(|e| e.to_string())?;
        return Ok(ModelFile::new(m.with_inferred_provenance()));
    }
    ModelFile::from_value(value).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_files_round_trip_and_bad_ones_are_messages() {
        let (m, _) = JigModel::preset(PresetId::FirstPrinciples);
        let file = ModelFile::new(m.clone());
        let text = file.to_json().unwrap();
        assert_eq!(parse_model_json(&text).unwrap(), file);
        // A bare model, as the model panel exported before files had a format tag.
        let bare = serde_json::to_string_pretty(&m).unwrap();
        assert_eq!(parse_model_json(&bare).unwrap().model, m);
        assert!(parse_model_json("").is_err());
        assert!(parse_model_json("{}").is_err());
        assert!(parse_model_json(&"x".repeat(2 << 20)).is_err());
        let bad = text.replacen("\"length_m\": 0.12", "\"length_m\": 12.0", 1);
        assert!(parse_model_json(&bad).unwrap_err().contains("Length"));
    }

    #[test]
    fn inputs_show_short_exact_numbers() {
        assert_eq!(display(0.12 / 1e-3), "120");
        assert_eq!(display(29.6825e-3 / 1e-3), "29.6825");
        assert_eq!(display(f64::NAN), "");
        assert_eq!(display(3197.0), "3197");
    }
}
