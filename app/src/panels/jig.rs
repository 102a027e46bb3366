//! The jig panel: an animated top view of the tip inside the sensor's 40 mm aperture, with
//! the four electromagnets shaded by their coil currents, and a side view of the bent string.
//! The motion is the sampled-data run of the loop (sim-core `ThesisLoop::run`: 100 Hz sensor
//! with quantisation and aperture loss, ZOH controllers, drivers clipped at ±1 A) with the
//! control panel's controller and decoupler, after a step force on the tip.

use crate::format::{sig, sig_at};
use crate::plots::Canvas;
use crate::plots::{draw_jig_top, draw_mode_shape, JigFrame};
use leptos::html;
use leptos::prelude::*;
use plotters::prelude::IntoDrawingArea;
use sim_core::control::closed_loop::{LoopRun, RunOptions};
use sim_core::physics::beam::{cantilever_modes, BeamProperties};

/// Length of the animated run, s.
pub const RUN_S: f64 = 5.0;

/// The step force the panel applies to the tip, N (each pushed axis).
pub const PUSH_N: f64 = 0.03;

/// Where the panel's step force acts on the tip (the "Push" picker).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Push {
    /// On X only (the picker's default).
    #[default]
    X,
    /// On Y only.
    Y,
    /// On X and Y at once, the same force on each.
    Both,
}

impl Push {
    /// Every push, in the picker's order.
    pub const ALL: [Push; 3] = [Push::X, Push::Y, Push::Both];

    /// The picker's option value ("x", "y", "both").
    pub fn id(self) -> &'static str {
        match self {
            Push::X => "x",
            Push::Y => "y",
            Push::Both => "both",
        }
    }

    /// The picker's option text.
    pub fn label(self) -> &'static str {
        match self {
            Push::X => "0.03 N on X",
            Push::Y => "0.03 N on Y",
            Push::Both => "both",
        }
    }

    /// The push of an option value ([`Push::id`]), `None` for any other text.
    pub fn parse(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.id() == id)
    }

    /// The disturbance (on X, on Y), N, of a step of `force_n` on the pushed axes.
    pub fn disturbance_n(self, force_n: f64) -> (f64, f64) {
        match self {
            Push::X => (force_n, 0.0),
            Push::Y => (0.0, force_n),
            Push::Both => (force_n, force_n),
        }
    }
}

/// A run of the loop with what its drawing needs of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct JigRun {
    /// The sampled-data run.
    pub run: LoopRun,
    /// Bias current of every coil, A.
    pub bias_a: f64,
    /// The drivers' largest current, A.
    pub max_current_a: f64,
    /// The string (its length and first mode for the side view).
    pub beam: BeamProperties,
}

/// The run the panel animates: the model panel's loop with the controller θ and the
/// decoupler, its bias current and driver limit, a [`PUSH_N`] step on X, Y or both.
pub fn jig_run(
    model: &sim_core::jig::JigModel,
    decoupler: sim_core::jig::DecouplerChoice,
    theta: &[f64; 4],
    push: Push,
) -> Result<JigRun, String> {
    let e = |e: sim_core::SimError| e.to_string();
    let c = sim_core::control::tune::Structure::LeadLag
        .controller(theta)
        .map_err(e)?;
    let mut lp = model.loop_template(decoupler).map_err(e)?;
    lp.controllers = [c, c];
    let disturbance_n = push.disturbance_n(PUSH_N);
    let run = lp
        .run(&RunOptions {
            duration_s: RUN_S,
            disturbance_n,
            bias_a: model.bias_current_a,
            driver: sim_core::physics::electromagnet::Driver {
                max_current_a: model.driver_max_current_a,
                ..Default::default()
            },
            sensor: model.sensor,
            ..RunOptions::default()
        })
        .map_err(e)?;
    Ok(JigRun {
        run,
        bias_a: model.bias_current_a,
        max_current_a: model.driver_max_current_a,
        beam: model.beam,
    })
}

/// The frame at time `t_s` of a run (the last sample at or before it).
pub fn frame_at(jr: &JigRun, t_s: f64) -> Option<JigFrame> {
    let (run, bias, max) = (&jr.run, jr.bias_a, jr.max_current_a);
    let k = run.t_s.partition_point(|&t| t <= t_s).checked_sub(1)?;
    let (icx, icy) = run.control_current_a.get(k).copied()?;
    let from = k.saturating_sub(100);
    Some(JigFrame {
        t_s: run.t_s[k],
        x_mm: run.x_m[k] * 1e3,
        y_mm: run.y_m[k] * 1e3,
        // Push-pull pairs (eq 4.13): i_b ± i_c, clipped at the drivers' 0…1 A.
        coil_a: [
            (bias + icx).clamp(0.0, max),
            (bias - icx).clamp(0.0, max),
            (bias + icy).clamp(0.0, max),
            (bias - icy).clamp(0.0, max),
        ],
        trail_mm: (from..=k)
            .map(|i| (run.x_m[i] * 1e3, run.y_m[i] * 1e3))
            .collect(),
    })
}

/// Watch the tip held (or not) by the loop.
#[component]
pub fn JigPanel() -> impl IntoView {
    let shared = crate::Shared::from_context();
    let (push, set_push) = signal(Push::default());
    let section = NodeRef::<html::Section>::new();
    let key = crate::visible_inputs(section, move || {
        (
            shared.loop_model.get(),
            shared.decoupler.get(),
            shared.coeffs.get(),
            push.get(),
        )
    });
    let run = Memo::new(move |_| match key.get() {
        None => Err(crate::PENDING.to_string()),
        Some((m, d, c, p)) => jig_run(&m, d, &c, p),
    });
    let playhead = RwSignal::new(0.0f64);
    let playing = RwSignal::new(false);
    let speed = RwSignal::new(1.0f64);
    let frames = RwSignal::new(0u32);
    let timer = StoredValue::new_local(None::<gloo::timers::callback::Interval>);
    let top = NodeRef::<html::Canvas>::new();
    let side = NodeRef::<html::Canvas>::new();
    let frame = Memo::new(move |_| run.get().ok().and_then(|r| frame_at(&r, playhead.get())));
    let beam = Memo::new(move |_| run.get().ok().map(|r| r.beam));
    let modes = Memo::new(move |_| beam.get().and_then(|b| cantilever_modes(&b, 1).ok()));
    Effect::new(move |_| {
        let Some(f) = frame.get() else { return };
        let modes = modes.get();
        let length_m = beam.get().map(|b| b.length_m).unwrap_or_default();
        let (Some(tc), Some(sc)) = (top.get(), side.get()) else {
            return;
        };
        if let Some(b) = Canvas::new(tc) {
            let _ = draw_jig_top(&b.into_drawing_area(), &f);
        }
        if let (Some(b), Some(m)) = (Canvas::new(sc), modes.as_ref().and_then(|m| m.first())) {
            let (xi, phi) = m.normalised_shape(120);
            // Deflection relative to the aperture radius (20 mm), the first mode's shape.
            let scale = f.x_mm / 20.0;
            let bent: Vec<f64> = phi.iter().map(|p| p * scale).collect();
            let caption = format!(
                "side view (X): first-mode shape, tip {} mm / 20 mm",
                sig(f.x_mm, 3)
            );
            let _ = draw_mode_shape(&b.into_drawing_area(), &xi, &bent, length_m, &caption, true);
        }
        frames.update(|n| *n += 1);
    });
    let stop = move || {
        playing.set(false);
        timer.set_value(None);
    };
    let play = move || {
        if playhead.get_untracked() >= RUN_S - 0.011 {
            playhead.set(0.0);
        }
        playing.set(true);
        let tick_ms = 33u32;
        let t = gloo::timers::callback::Interval::new(tick_ms, move || {
            let next = playhead.get_untracked() + speed.get_untracked() * tick_ms as f64 / 1e3;
            if next >= RUN_S {
                playhead.set(RUN_S - 0.01);
                playing.set(false);
                timer.set_value(None);
            } else {
                playhead.set(next);
            }
        });
        timer.set_value(Some(t));
    };
    let err = move || run.get().err().filter(|e| e != crate::PENDING);
    let lost = move || {
        run.get().ok().map(|r| {
            (
                r.run.lost_samples,
                r.run.saturated_samples,
                r.run.first_lost_s,
            )
        })
    };
    let advice = Signal::derive(move || {
        lost().and_then(|(_, _, first)| first).map(|t| format!(
            "With this model and controller the loop does not hold the tip: it leaves the sensor's aperture at {} s and the sensor loses it.",
            sig(t, 3)
        ))
    });
    view! {
        <section class="panel" data-steps="instrument" aria-labelledby="jig-title" node_ref=section>
            <h2 id="jig-title">"Jig"</h2>
            <p class="explain">
                "The rig seen from above: the tip (with its LED) inside the position sensor's 40 mm "
                "aperture, and the four electromagnets, each shaded by its coil current — a pair per "
                "axis carries i_b ± i_c (eq 4.13), the drivers clip at 0 and their limit (1 A on the jig; the model panel sets it). The motion is the "
                "sampled-data loop with the control panel's controller after a 0.03 N push: a 100 Hz, "
                "10-bit sensor, held controller outputs, saturating drivers. The sensor sees the LED's "
                "spot a distance below the tip, W′ = W + d·tan θ (section 5.1.2), so the spot can leave "
                "the aperture before the tip drawn here does. The side view bends the first "
                "cantilever mode to the tip's deflection."
            </p>
            <div class="controls">
                <button data-testid="jig-play" on:click=move |_| if playing.get_untracked() { stop() } else { play() }>
                    {move || if playing.get() { "Pause" } else { "Play" }}
                </button>
                <label for="jig-speed">"Speed"</label>
                <select id="jig-speed" data-testid="jig-speed" on:change=move |ev| speed.set(event_target_value(&ev).parse().unwrap_or(1.0))>
                    <option value="0.25">"¼×"</option>
                    <option value="1" selected=true>"1×"</option>
                    <option value="2">"2×"</option>
                </select>
                <label for="jig-push">"Push"</label>
                {crate::html::picker(
                    "jig-push",
                    crate::html::items(Push::ALL, |p| p.id().into(), |p| p.label().into()),
                    Signal::derive(move || push.get().id().to_string()),
                    Callback::new(move |v: String| if let Some(p) = Push::parse(&v) {
                        set_push.set(p);
                        playhead.set(0.0);
                    }),
                )}
                <label for="jig-time">"Time (s)"</label>
                <input id="jig-time" data-testid="jig-time" type="range" min="0" max=RUN_S.to_string() step="0.01"
                    prop:value=move || playhead.get().to_string()
                    on:input=move |ev| { stop(); playhead.set(event_target_value(&ev).parse().unwrap_or(0.0)); } />
            </div>
            <crate::nav::Advice testid="jig-advice" why=advice />
            <Show when=move || err().is_some()>
                <p class="error" role="alert" data-testid="jig-error">{move || err().unwrap_or_default()}</p>
            </Show>
            <dl class="readouts">
                <dt>"t"</dt>
                <dd data-testid="jig-t" data-value=move || frame.get().map(|f| f.t_s.to_string()).unwrap_or_default()>
                    {move || frame.get().map(|f| format!("{} s", sig(f.t_s, 3))).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"Tip (x, y)"</dt>
                <dd data-testid="jig-tip" data-x-mm=move || frame.get().map(|f| f.x_mm.to_string()).unwrap_or_default()>
                    {move || frame.get().map(|f| format!("({}, {}) mm", sig_at(f.x_mm, 3, 1e-4), sig_at(f.y_mm, 3, 1e-4))).unwrap_or_else(|| "—".into())}
                </dd>
                <dt>"Sensor"</dt>
                <dd>{move || lost().map(|(l, s, first)| match first {
                    Some(t) => format!("the tip left the aperture at {} s ({l} samples lost); {s} saturated", sig(t, 3)),
                    None => format!("tip always seen; {s} saturated driver samples"),
                }).unwrap_or_else(|| "—".into())}</dd>
            </dl>
            <div class="plots">
                <canvas node_ref=top data-testid="jig-top" data-frames=move || frames.get().to_string()
                    width="420" height="420" aria-label="Top view of the tip and the electromagnets"></canvas>
                <canvas node_ref=side data-testid="jig-side" width="300" height="420" aria-label="Side view of the bent string"></canvas>
            </div>
        </section>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_ids_labels_and_disturbances() {
        let ids: Vec<_> = Push::ALL.iter().map(|p| p.id()).collect();
        assert_eq!(ids, ["x", "y", "both"]);
        let labels: Vec<_> = Push::ALL.iter().map(|p| p.label()).collect();
        assert_eq!(labels, ["0.03 N on X", "0.03 N on Y", "both"]);
        for p in Push::ALL {
            assert_eq!(Push::parse(p.id()), Some(p));
        }
        assert_eq!(Push::default(), Push::X);
        assert_eq!(Push::parse("X"), None);
        assert_eq!(Push::parse(""), None);
        // The labels name the force the run applies.
        assert!(Push::X.label().starts_with(&format!("{PUSH_N} N")));
        assert_eq!(Push::X.disturbance_n(0.5), (0.5, 0.0));
        assert_eq!(Push::Y.disturbance_n(0.5), (0.0, 0.5));
        assert_eq!(Push::Both.disturbance_n(0.5), (0.5, 0.5));
    }

    #[test]
    fn frames_follow_the_run() {
        let m = sim_core::jig::JigModel::thesis();
        let r = jig_run(
            &m,
            sim_core::jig::DecouplerChoice::Printed,
            &crate::lab::START,
            Push::Both,
        )
        .unwrap();
        assert!(r.run.t_s.len() > 100);
        let f = frame_at(&r, 1.0).unwrap();
        assert!(f.t_s <= 1.0 && f.t_s > 0.98, "{}", f.t_s);
        assert!(f.coil_a.iter().all(|i| (0.0..=1.0).contains(i)));
        assert!(!f.trail_mm.is_empty());
        assert!(frame_at(&r, -1.0).is_none());
        // An unstable controller is animated, not refused: the drivers saturate.
        let bad = jig_run(
            &m,
            sim_core::jig::DecouplerChoice::Printed,
            &[1.0, 1.0, -1.0, 1.0],
            Push::X,
        )
        .unwrap();
        assert!(bad.run.saturated_samples > 0 || bad.run.first_lost_s.is_some());
        assert!(jig_run(
            &m,
            sim_core::jig::DecouplerChoice::Printed,
            &[f64::NAN, 1.0, 1.0, 1.0],
            Push::X
        )
        .is_err());
        // The coils are drawn within the model's driver limit.
        let mut low = m.clone();
        low.driver_max_current_a = 0.3;
        let r = jig_run(
            &low,
            sim_core::jig::DecouplerChoice::Printed,
            &crate::lab::START,
            Push::Both,
        )
        .unwrap();
        let f = frame_at(&r, 0.05).unwrap();
        assert!(
            f.coil_a.iter().all(|i| (0.0..=0.3).contains(i)),
            "{:?}",
            f.coil_a
        );
    }
}
