//! The accelerometer panel: what the device is for. The frame accelerates (step, sine or
//! sweep), the loop with the control panel's controller holds the tip, and the control current
//! gives the estimate â = k_F·i_c/M (eqs 1.1–1.2, linear form). True against estimated
//! acceleration, and the instrument's scale factor, bandwidth and error.

use crate::format::sig;
use crate::plots::draw_two_series;
use crate::plots::Canvas;
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::instrument::accelerometer::{
    instrument, run, AccelRun, FrameMotion, Instrument, Profile,
};

/// Samples of a run (the step is the duration over this).
pub const RUN_SAMPLES: usize = 4000;

/// The frame motion the "Motion" picker offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MotionKind {
    /// A step of the amplitude at t = 0.
    Step,
    /// A sine of the amplitude at the frequency (the picker's default).
    #[default]
    Sine,
    /// A sine swept from the start to the end frequency over the run.
    Sweep,
    /// The loaded profile, interpolated linearly, for its own length.
    Profile,
}

impl MotionKind {
    /// Every motion, in the picker's order.
    pub const ALL: [MotionKind; 4] = [
        MotionKind::Step,
        MotionKind::Sine,
        MotionKind::Sweep,
        MotionKind::Profile,
    ];

    /// The picker's option value ("step", "sine", "sweep", "profile").
    pub fn id(self) -> &'static str {
        match self {
            MotionKind::Step => "step",
            MotionKind::Sine => "sine",
            MotionKind::Sweep => "sweep",
            MotionKind::Profile => "profile",
        }
    }

    /// The picker's option text.
    pub fn label(self) -> &'static str {
        match self {
            MotionKind::Step => "step",
            MotionKind::Sine => "sine",
            MotionKind::Sweep => "sweep",
            MotionKind::Profile => "loaded profile",
        }
    }

    /// The motion of an option value ([`MotionKind::id`]), `None` for any other text.
    pub fn parse(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.id() == id)
    }
}

/// The user's choice of motion, as typed.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionInput {
    /// Which motion.
    pub kind: MotionKind,
    /// Amplitude, m/s².
    pub amplitude_m_s2: f64,
    /// Sine frequency or sweep start, Hz.
    pub f0_hz: f64,
    /// Sweep end, Hz.
    pub f1_hz: f64,
    /// Run length, s (a loaded profile runs for its own length).
    pub duration_s: f64,
    /// The loaded profile, for [`MotionKind::Profile`].
    pub profile: Option<Profile>,
}

impl Default for MotionInput {
    fn default() -> Self {
        Self {
            kind: MotionKind::default(),
            amplitude_m_s2: 1.0,
            f0_hz: 0.2,
            f1_hz: 5.0,
            duration_s: 20.0,
            profile: None,
        }
    }
}

/// Runs the instrument: the model panel's loop with the decoupler and the controller θ,
/// under the motion.
pub fn simulate(
    model: &sim_core::jig::JigModel,
    decoupler: sim_core::jig::DecouplerChoice,
    theta: &[f64; 4],
    m: &MotionInput,
) -> Result<(Instrument, AccelRun), String> {
    let e = |e: sim_core::SimError| e.to_string();
    let c = sim_core::control::tune::Structure::LeadLag
        .controller(theta)
        .map_err(e)?;
    let mut lp = model.loop_template(decoupler).map_err(e)?;
    lp.controllers = [c, c];
    // A loaded profile runs for its own length, the others for the run length typed.
    let (duration_s, motion) = match m.kind {
        MotionKind::Step => (
            m.duration_s,
            FrameMotion::Step {
                amplitude_m_s2: m.amplitude_m_s2,
            },
        ),
        MotionKind::Sine => (
            m.duration_s,
            FrameMotion::Sine {
                amplitude_m_s2: m.amplitude_m_s2,
                freq_hz: m.f0_hz,
            },
        ),
        MotionKind::Sweep => (
            m.duration_s,
            FrameMotion::Sweep {
                amplitude_m_s2: m.amplitude_m_s2,
                f0_hz: m.f0_hz,
                f1_hz: m.f1_hz,
            },
        ),
        MotionKind::Profile => match &m.profile {
            Some(p) => (p.end_s(), FrameMotion::Profile(p.clone())),
            None => {
                return Err("load a profile first: a CSV of time (s), acceleration (m/s²)".into())
            }
        },
    };
    if !(duration_s.is_finite() && (0.1..=120.0).contains(&duration_s)) {
        return Err(format!(
            "the run length must lie between 0.1 and 120 s (got {duration_s} s)"
        ));
    }
    let ins = instrument(&lp).map_err(e)?;
    let r = run(
        &lp,
        model.beam.tip_mass_kg,
        motion,
        duration_s,
        duration_s / RUN_SAMPLES as f64,
    )
    .map_err(e)?;
    Ok((ins, r))
}

/// Apply a frame acceleration and read it back.
#[component]
pub fn AccelerometerPanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let motion = RwSignal::new(MotionInput::default());
    let (input_error, set_input_error) = signal(None::<String>);
    let (profile_note, set_profile_note) = signal(String::new());
    let section = NodeRef::<html::Section>::new();
    let key = crate::visible_inputs(section, move || {
        (
            shared.loop_model.get(),
            shared.decoupler.get(),
            shared.coeffs.get(),
            motion.get(),
        )
    });
    let result = Memo::new(move |_| match key.get() {
        None => Err(crate::PENDING.to_string()),
        Some((p, d, c, m)) => crate::timing::timed("accelerometer", || simulate(&p, d, &c, &m)),
    });
    let canvas = NodeRef::<html::Canvas>::new();
    let readout = crate::pointer::Readout::new();
    let pointer = readout.pointer();
    let (draws, set_draws) = signal(0u32);
    Effect::new(move |_| {
        let r = result.get();
        let Some(c) = canvas.get() else { return };
        if let Ok((_, run)) = r {
            crate::timing::timed("accelerometer plot", || {
                let _ = Canvas::new(c).map(|b| {
                    pointer.keep(draw_two_series(
                        &b.into_drawing_area(),
                        &run.t_s,
                        &run.true_m_s2,
                        &run.estimate_m_s2,
                        ("time (s)", "acceleration (m/s²)"),
                        ("true a", "estimate k_F·i_c/M"),
                    ))
                });
            });
            set_draws.update(|n| *n += 1);
        }
    });
    let set_field = move |field: &'static str, text: String| match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => {
            set_input_error.set(None);
            motion.update(|m| match field {
                "amp" => m.amplitude_m_s2 = v,
                "f0" => m.f0_hz = v,
                "f1" => m.f1_hz = v,
                _ => m.duration_s = v,
            });
        }
        _ => {
            let name = match field {
                "amp" => "the amplitude",
                "f0" => "the frequency",
                "f1" => "the sweep's end frequency",
                _ => "the run length",
            };
            set_input_error.set(Some(format!(
                "{name} must be a number (got “{}”)",
                text.trim()
            )))
        }
    };
    // Profiles are read in a worker (the CSV readers stay out of the page), started the first
    // time a file is picked.
    let reader = StoredValue::new_local(None::<crate::worker_client::WorkerClient>);
    let reading = StoredValue::new(String::new());
    let read_profile = move |name: String, text: String| {
        if reader.with_value(Option::is_none) {
            let client = crate::worker_client::WorkerClient::spawn(
                move |m| {
                    let crate::worker::FromWorker::ProfileParsed(r) = m else {
                        return;
                    };
                    let name = reading.get_value();
                    match r {
                        Ok(p) => {
                            set_input_error.set(None);
                            set_profile_note.set(format!(
                                "{name}: {} samples over {} s",
                                p.t_s().len(),
                                sig(p.end_s(), 4)
                            ));
                            motion.update(|m| {
                                m.profile = Some(*p);
                                m.kind = MotionKind::Profile;
                            });
                        }
                        Err(e) => set_input_error.set(Some(format!("{name}: {e}"))),
                    }
                },
                move |why| set_input_error.set(Some(why.message())),
            );
            reader.set_value(client);
        }
        reading.set_value(name);
        let sent = reader.with_value(|w| match w {
            Some(w) if w.usable() => {
                w.send(crate::worker::ToWorker::ParseProfile(text));
                true
            }
            _ => false,
        });
        if !sent {
            set_input_error.set(Some(
                "profiles are read in a Web Worker, which this page could not start".into(),
            ));
        }
    };
    let ok = move || result.get().ok();
    // Where the loop cannot read the acceleration, one sentence says so (the numbers stay).
    let advice = Signal::derive(move || {
        result.with(|r| match r {
            Ok((i, _)) if (i.scale_factor - 1.0).abs() > 0.05 => Some(format!(
                "With this model and controller the instrument reads {} % of the true acceleration: the loop's gain at low frequency is too small to hold the tip against the inertial force.",
                sig(100.0 * i.scale_factor, 3)
            )),
            Err(e) if e != crate::PENDING => Some(
                "With this model and controller the instrument cannot read at all (the message above says why).".into(),
            ),
            _ => None,
        })
    });
    let err = move || {
        input_error
            .get()
            .or(result.get().err().filter(|e| e != crate::PENDING))
    };
    view! {
        <section class="panel" data-steps="instrument" aria-labelledby="acc-title" node_ref=section>
            <h2 id="acc-title">"Accelerometer"</h2>
            <p class="explain">
                "What the device is for. When the frame accelerates by a, the tip mass M feels the "
                "inertial force −M·a (eq 1.1); the loop holds the tip at the centre, so the coils' "
                "force k_F·i_c balances it and the control current reads the acceleration: "
                "â = k_F·i_c/M (the linear form of eq 1.2). The scale factor is â/a at DC (1 when the "
                "controller holds the tip exactly, e.g. with integral action); the bandwidth is where "
                "|â/a| leaves the −3 dB…+3 dB band. The loop is the model panel's (pick “First principles” "
                "there for the string from its properties), the controller the control panel's lead-lag. "
                "A loaded profile (a CSV of time and acceleration, e.g. public/data/accel-bump-and-step.csv) "
                "is interpolated linearly and runs for its own length."
            </p>
            <div class="eq" tabindex="0" inner_html=crate::math::ESTIMATE></div>
            <crate::nav::Advice testid="acc-advice" why=advice />
            <div class="controls">
                <label for="acc-kind">"Motion"</label>
                {crate::html::picker(
                    "acc-kind",
                    crate::html::items(MotionKind::ALL, |k| k.id().into(), |k| k.label().into()),
                    Signal::derive(move || motion.with(|m| m.kind.id().to_string())),
                    Callback::new(move |v: String| if let Some(k) = MotionKind::parse(&v) { motion.update(|m| m.kind = k) }),
                )}
                <label for="acc-profile-file">"Profile (CSV: time_s, acceleration_m_s2)"</label>
                <input id="acc-profile-file" data-testid="acc-profile-file" type="file" accept=".csv,.txt,text/csv"
                    on:change=move |ev: leptos::ev::Event| {
                        if let Some(file) = crate::panels::identify_common::picked_file(&ev) {
                            let name = file.name();
                            leptos::task::spawn_local(async move {
                                // The last good profile and run stay: a bad file loses nothing.
                                match crate::panels::identify_common::read_file(file).await {
                                    Ok(text) => read_profile(name, text),
                                    Err(e) => set_input_error.set(Some(format!("{name}: {e}"))),
                                }
                            });
                        }
                    } />
                <span data-testid="acc-profile-note">{move || profile_note.get()}</span>
                <label for="acc-amp">"Amplitude (m/s²)"</label>
                <input id="acc-amp" data-testid="acc-amp" type="number" step="any" prop:value=move || motion.get().amplitude_m_s2.to_string()
                    on:change=move |ev| set_field("amp", event_target_value(&ev)) />
                <label for="acc-f0">"Frequency / sweep start (Hz)"</label>
                <input id="acc-f0" data-testid="acc-f0" type="number" step="any" prop:value=move || motion.get().f0_hz.to_string()
                    on:change=move |ev| set_field("f0", event_target_value(&ev)) />
                <label for="acc-f1">"Sweep end (Hz)"</label>
                <input id="acc-f1" data-testid="acc-f1" type="number" step="any" prop:value=move || motion.get().f1_hz.to_string()
                    on:change=move |ev| set_field("f1", event_target_value(&ev)) />
                <label for="acc-duration">"Run length (s)"</label>
                <input id="acc-duration" data-testid="acc-duration" type="number" step="any" prop:value=move || motion.get().duration_s.to_string()
                    on:change=move |ev| set_field("duration", event_target_value(&ev)) />
            </div>
            <Show when=move || err().is_some()>
                <p class="error" role="alert" data-testid="acc-error">{move || err().unwrap_or_default()}</p>
            </Show>
            <dl class="readouts">
                <dt>"Scale factor â/a at DC"</dt>
                <dd data-testid="acc-scale" data-value=move || ok().map(|(i, _)| i.scale_factor.to_string()).unwrap_or_default()>
                    {move || ok().map(|(i, _)| sig(i.scale_factor, 5)).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"Bandwidth (±3 dB)"</dt>
                <dd data-testid="acc-bandwidth-hz" data-value=move || ok().and_then(|(i, _)| i.bandwidth_hz).map(|v| v.to_string()).unwrap_or_default()>
                    {move || ok().map(|(i, _)| i.bandwidth_hz.map(|b| format!("{} Hz", sig(b, 4))).unwrap_or_else(|| "beyond 1 kHz".into())).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"RMS error of the run"</dt>
                <dd data-testid="acc-rms-error" data-value=move || ok().map(|(_, r)| r.rms_error_m_s2.to_string()).unwrap_or_default()>
                    {move || ok().map(|(_, r)| format!("{} m/s² ({} % of the signal)", sig(r.rms_error_m_s2, 4), sig(100.0 * r.rms_error_m_s2 / r.rms_true_m_s2.max(f64::MIN_POSITIVE), 3))).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"Peak tip deflection"</dt>
                <dd>{move || ok().map(|(_, r)| format!("{} mm", sig(1e3 * r.x_m.iter().fold(0.0f64, |a, v| a.max(v.abs())), 4))).unwrap_or_else(|| "—".into())}</dd>
            </dl>
            <div class="plots">
                {pointer.canvas(canvas, "acc-plot", (760, 360), "True and estimated frame acceleration", draws)}
            </div>
            {readout.view("acc-pointer")}
        </section>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_kinds_keep_the_picker_s_values() {
        let ids: Vec<_> = MotionKind::ALL.iter().map(|k| k.id()).collect();
        assert_eq!(ids, ["step", "sine", "sweep", "profile"]);
        let labels: Vec<_> = MotionKind::ALL.iter().map(|k| k.label()).collect();
        assert_eq!(labels, ["step", "sine", "sweep", "loaded profile"]);
        for k in MotionKind::ALL {
            assert_eq!(MotionKind::parse(k.id()), Some(k));
        }
        assert_eq!(MotionInput::default().kind, MotionKind::Sine);
        assert_eq!(MotionKind::parse("loaded profile"), None);
        assert_eq!(MotionKind::parse("Sine"), None);
    }

    #[test]
    fn every_motion_runs() {
        let (fp, none) = sim_core::jig::JigModel::preset(sim_core::jig::PresetId::FirstPrinciples);
        for kind in [MotionKind::Step, MotionKind::Sine, MotionKind::Sweep] {
            let m = MotionInput {
                kind,
                duration_s: 2.0,
                ..MotionInput::default()
            };
            let (_, r) = simulate(&fp, none, &crate::lab::START, &m).unwrap();
            assert!((r.t_s.last().unwrap() - 2.0).abs() < 1e-9, "{kind:?}");
            assert!(r.rms_true_m_s2 > 0.0, "{kind:?}");
        }
    }

    #[test]
    fn runs_and_reports_bad_input() {
        let theta = crate::lab::START;
        let (fp, none) = sim_core::jig::JigModel::preset(sim_core::jig::PresetId::FirstPrinciples);
        let (ins, r) = simulate(&fp, none, &theta, &MotionInput::default()).unwrap();
        assert!(ins.scale_factor.is_finite());
        assert_eq!(r.t_s.len(), RUN_SAMPLES + 1);
        let bad = MotionInput {
            duration_s: 1e9,
            ..MotionInput::default()
        };
        assert!(simulate(&fp, none, &theta, &bad).is_err());
        let nan = MotionInput {
            amplitude_m_s2: f64::NAN,
            ..MotionInput::default()
        };
        assert!(simulate(
            &sim_core::jig::JigModel::thesis(),
            sim_core::jig::DecouplerChoice::Printed,
            &theta,
            &nan
        )
        .is_err());
        // A loaded profile runs for its own length; none loaded is a message.
        let mut m = MotionInput {
            kind: MotionKind::Profile,
            ..MotionInput::default()
        };
        assert!(simulate(&fp, none, &theta, &m)
            .unwrap_err()
            .contains("load a profile"));
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../public/data/accel-bump-and-step.csv"
        ))
        .unwrap();
        m.profile = Some(Profile::parse_csv(&text).unwrap());
        let (_, r) = simulate(&fp, none, &theta, &m).unwrap();
        assert!((r.t_s.last().unwrap() - 12.0).abs() < 1e-9);
        let peak = r.true_m_s2.iter().fold(0.0f64, |a, v| a.max(*v));
        assert!((peak - 1.5).abs() < 0.01, "{peak}");
    }
}
