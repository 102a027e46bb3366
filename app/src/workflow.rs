//! The lab's workflow without the DOM: its steps and their deep links, the guided starts a
//! first visit offers, and the "Try this" exercises with the checks that grade them. The
//! navigation ([`crate::nav`]) draws these; the tests run them natively.

use crate::format::sig;
use crate::share::SharedState;
use sim_core::control::CostKind;
use sim_core::jig::{DecouplerChoice, JigModel};

/// One step of the work, in the order a person takes them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Step {
    /// Teaching material: the eq 5.5 plant and the string's modes.
    Learn,
    /// Step-response files and identification.
    Data,
    /// The jig's model every loop uses.
    Model,
    /// The static decoupler of the 2×2 plant.
    Decouple,
    /// The lead-lag controller with the loop's live plots.
    Control,
    /// Margins, loop shaping, uncertainty and the controller on a microcontroller.
    Analysis,
    /// The accelerometer and the jig.
    Instrument,
    /// The thesis's printed numbers beside ours.
    Thesis,
}

impl Step {
    /// Every step, in the navigation's order.
    pub const ALL: [Step; 8] = [
        Step::Learn,
        Step::Data,
        Step::Model,
        Step::Decouple,
        Step::Control,
        Step::Analysis,
        Step::Instrument,
        Step::Thesis,
    ];

    /// The step's name in deep links (`#control`) and test ids (`nav-control`).
    pub fn id(self) -> &'static str {
        match self {
            Step::Learn => "learn",
            Step::Data => "data",
            Step::Model => "model",
            Step::Decouple => "decouple",
            Step::Control => "control",
            Step::Analysis => "analysis",
            Step::Instrument => "instrument",
            Step::Thesis => "thesis",
        }
    }

    /// The navigation's label.
    pub fn label(self) -> &'static str {
        match self {
            Step::Learn => "Learn",
            Step::Data => "Data",
            Step::Model => "Model",
            Step::Decouple => "Decouple",
            Step::Control => "Control",
            Step::Analysis => "Analysis",
            Step::Instrument => "Instrument",
            Step::Thesis => "Thesis check",
        }
    }

    /// The step a fragment names (`#control`, or `control`); `None` for anything else (a
    /// state link, an anchor inside a panel).
    pub fn from_fragment(fragment: &str) -> Option<Step> {
        let id = fragment.strip_prefix('#').unwrap_or(fragment);
        Step::ALL.into_iter().find(|s| s.id() == id)
    }

    /// The step `delta` places along (wrapping), as the arrow keys move in the navigation.
    pub fn moved(self, delta: isize) -> Step {
        let n = Step::ALL.len() as isize;
        let at = Step::ALL.iter().position(|&s| s == self).unwrap_or(0) as isize;
        Step::ALL[(at + delta).rem_euclid(n) as usize]
    }
}

/// The decoupler's words in the summary bar and the control panel's picker.
pub fn decoupler_label(d: DecouplerChoice) -> &'static str {
    match d {
        DecouplerChoice::Printed => "eq 5.13 as printed",
        DecouplerChoice::Simple => "eq 2.10 from the plant",
        DecouplerChoice::None => "none",
    }
}

/// The controller in the summary bar: "lead-lag α = (20, 100, 40, 400)".
pub fn controller_label(coeffs: &[f64; 4]) -> String {
    let a: Vec<String> = coeffs.iter().map(|&v| sig(v, 4)).collect();
    format!("lead-lag α = ({})", a.join(", "))
}

/// A start a first visit offers: a state that loads in one click, and what to try.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuidedStart {
    /// The printed plant, its controllers and the reproduction check.
    Thesis,
    /// The data step with the sample X/Y step pair.
    Identify,
    /// A model and a controller under which the accelerometer reads true.
    Design,
}

/// The "Design an accelerometer" controller: the Bandwidth cost's Nelder–Mead search on the
/// first-principles string (no decoupler) from [`DESIGN_SEARCH_START`], as `foa tune --cost
/// bandwidth --preset first-principles --decoupler none --start 100,10000,50,1` finds it. A
/// start state, not a result: the test `the_design_start_is_the_search_it_names` runs the search
/// again and checks these are its numbers, and the page's Optimise re-runs it.
pub const DESIGN_COEFFS: [f64; 4] = [190.309_095, 19_685.835_58, 10.470_316, 0.989_503];

/// Where the search that gave [`DESIGN_COEFFS`] starts.
pub const DESIGN_SEARCH_START: [f64; 4] = [100.0, 10_000.0, 50.0, 1.0];

impl GuidedStart {
    /// Every start, in the welcome's order.
    pub const ALL: [GuidedStart; 3] = [
        GuidedStart::Thesis,
        GuidedStart::Identify,
        GuidedStart::Design,
    ];

    /// The test id suffix (`start-thesis`).
    pub fn id(self) -> &'static str {
        match self {
            GuidedStart::Thesis => "thesis",
            GuidedStart::Identify => "identify",
            GuidedStart::Design => "design",
        }
    }

    /// The start's title.
    pub fn title(self) -> &'static str {
        match self {
            GuidedStart::Thesis => "Explore the thesis jig",
            GuidedStart::Identify => "Identify my jig",
            GuidedStart::Design => "Design an accelerometer",
        }
    }

    /// A few lines of what the start shows and what to try.
    pub fn lines(self) -> &'static str {
        match self {
            GuidedStart::Thesis => "The plant as printed (eqs 5.5–5.8), its decoupler (eq 5.13) and a stabilising lead-lag. Move the α sliders and watch the step, Bode plot and phase portrait; the Thesis check step lists where the printed numbers agree with ours and where they do not.",
            GuidedStart::Identify => "The Data step with the sample X and Y step files of the virtual jig loaded. Fit all four channels, press “Use as the plant”, and every other step decouples, tunes and simulates your model. Load your own CSVs the same way.",
            GuidedStart::Design => "The string from its properties (Table 5.1, a 3-link pendulum) with a controller tuned for the instrument's band. The Instrument step shows the reading against the true acceleration; the Control step's trade-off sweeps bandwidth against the coils' current limit and the aperture.",
        }
    }

    /// The step the start opens.
    pub fn step(self) -> Step {
        match self {
            GuidedStart::Thesis => Step::Control,
            GuidedStart::Identify => Step::Data,
            GuidedStart::Design => Step::Instrument,
        }
    }

    /// The state the start loads (units and the plant demo's damping as they are).
    pub fn state(self, now: &SharedState) -> SharedState {
        let base = SharedState {
            model: now.model.clone(),
            ..SharedState::default()
        };
        let keep_units = |s: SharedState| SharedState {
            freq_unit: now.freq_unit,
            length_unit: now.length_unit,
            ..s
        };
        keep_units(match self {
            GuidedStart::Thesis | GuidedStart::Identify => base,
            GuidedStart::Design => {
                let (loop_model, decoupler) =
                    JigModel::preset(sim_core::jig::model::PresetId::FirstPrinciples);
                SharedState {
                    cost: CostKind::Bandwidth,
                    decoupler,
                    coeffs: DESIGN_COEFFS,
                    loop_model,
                    ..base
                }
            }
        })
    }
}

/// What the lever of an exercise must do, from the value it had when the exercise was opened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// At most this multiple of where it was (0.5: halve it).
    AtMostTimes(f64),
    /// At least this multiple of where it was (10: raise it tenfold).
    AtLeastTimes(f64),
    /// At least this value.
    AtLeast(f64),
    /// At most this value.
    AtMost(f64),
    /// Becomes this text (a picker's value, a state's id).
    Becomes(&'static str),
    /// Shows a number (a fit's result appeared).
    Shown,
}

/// One "Try this" item: a task, the control (or state) that shows it was done, and the
/// read-outs whose change is the answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exercise {
    /// Test id suffix (`try-halve-damping`).
    pub id: &'static str,
    /// The step it sits on.
    pub step: Step,
    /// The task.
    pub task: &'static str,
    /// The lever: an element's test id (its `data-value`, or an input's value), what it must
    /// do, and how to name it.
    pub lever: (&'static str, Change, &'static str),
    /// Each read-out to report: test id, name, unit.
    pub watch: &'static [(&'static str, &'static str, &'static str)],
    /// All levers that must hold too (e.g. a search that must have finished).
    pub also: Option<(&'static str, Change, &'static str)>,
}

/// Every exercise, by step.
pub const EXERCISES: &[Exercise] = &[
    Exercise {
        id: "halve-damping",
        step: Step::Learn,
        task: "Halve the damping c: what happens to the settling time and the overshoot?",
        lever: ("damping-number", Change::AtMostTimes(0.5), "the damping c"),
        watch: &[("settling-time-s", "settling time", "s"), ("overshoot-pct", "overshoot", "%")],
        also: None,
    },
    Exercise {
        id: "damp-hard",
        step: Step::Learn,
        task: "Raise the damping c tenfold: does the resonant peak stay, and how fast does the step settle now?",
        lever: ("damping-number", Change::AtLeastTimes(10.0), "the damping c"),
        watch: &[("damping-ratio", "damping ratio ζ", ""), ("settling-time-s", "settling time", "s")],
        also: None,
    },
    Exercise {
        id: "fit-sample",
        step: Step::Data,
        task: "Pick the sample X step (0.2 A) and press Fit: how close is the fitted fₙ to eq 5.5's 2.08 Hz?",
        lever: ("ident-fn-hz", Change::Shown, "the fitted fₙ"),
        watch: &[("ident-fn-hz", "fitted fₙ", "Hz"), ("ident-fit-pct", "fit", "%")],
        also: None,
    },
    Exercise {
        id: "fit-pair",
        step: Step::Data,
        task: "Load the sample pair and fit all four channels: how large is the coupling G(0) from Y into X?",
        lever: ("cross-g0-01", Change::Shown, "the four fits' G(0)"),
        watch: &[("cross-g0-01", "G(0) from Y into X", "mm/A"), ("cross-rga-00", "RGA λ₁₁", "")],
        also: None,
    },
    Exercise {
        id: "first-principles",
        step: Step::Model,
        task: "Pick the “first principles” preset: how far is the string's first mode from the printed plant's?",
        lever: ("model-preset", Change::Becomes("first-principles"), "the preset"),
        watch: &[("model-first-mode-hz", "first mode", "Hz"), ("model-implied-stiffness", "implied stiffness", "N/m")],
        also: None,
    },
    Exercise {
        id: "tip-mass",
        step: Step::Model,
        task: "Double the tip mass: how far does the string's first mode fall (beam theory says by about √2)?",
        lever: ("model-tip-mass", Change::AtLeastTimes(2.0), "the tip mass"),
        watch: &[("model-string-mode-hz", "string's first mode", "Hz"), ("model-string-stiffness", "string's stiffness", "N/m")],
        also: None,
    },
    Exercise {
        id: "no-decoupler",
        step: Step::Decouple,
        task: "Set the decoupler form to none: how much DC coupling from Y into X is left?",
        lever: ("dec-form", Change::Becomes("none"), "the decoupler form"),
        watch: &[("dec-dc-x", "DC coupling into X (fraction)", ""), ("dec-dc-y", "DC coupling into Y (fraction)", "")],
        also: None,
    },
    Exercise {
        id: "inverse-decoupler",
        step: Step::Decouple,
        task: "Pick G(0)⁻¹·diag G(0) (eq 2.11 at DC): does any DC coupling remain?",
        lever: ("dec-form", Change::Becomes("inverse"), "the decoupler form"),
        watch: &[("dec-dc-x", "DC coupling into X (fraction)", ""), ("dec-dc-y", "DC coupling into Y (fraction)", "")],
        also: None,
    },
    Exercise {
        id: "itae",
        step: Step::Control,
        task: "Pick ITAE and press Optimise: is the settling time shorter than the start's?",
        lever: ("ctl-cost", Change::Becomes("itae"), "the cost"),
        watch: &[("ctl-settling-s", "settling time", "s"), ("ctl-cost-value", "cost", "")],
        also: Some(("ctl-state", Change::Becomes("done"), "the search")),
    },
    Exercise {
        id: "raise-a2",
        step: Step::Control,
        task: "Raise α₂ tenfold (slider or box): what happens to the settling time and the stability?",
        lever: ("ctl-a2", Change::AtLeastTimes(10.0), "α₂"),
        watch: &[("ctl-settling-s", "settling time", "s"), ("ctl-stable", "stable", "")],
        also: None,
    },
    Exercise {
        id: "locus-gain",
        step: Step::Analysis,
        task: "Open loop shaping and drag the root locus (or its k slider) to k ≥ 3: is the loop still stable, and how damped is its least damped pole?",
        lever: ("ana-locus-k", Change::AtLeast(3.0), "the gain multiplier k"),
        watch: &[("ana-locus-k", "k", ""), ("ana-pm", "phase margin at k = 1", "°")],
        also: None,
    },
    Exercise {
        id: "raise-a1",
        step: Step::Analysis,
        task: "Raise α₁ tenfold (Control step): how do the gain and phase margins change?",
        lever: ("ctl-a1", Change::AtLeastTimes(10.0), "α₁"),
        watch: &[("ana-gm", "gain margin", "dB"), ("ana-pm", "phase margin", "°")],
        also: None,
    },
    Exercise {
        id: "fast-sine",
        step: Step::Instrument,
        task: "Raise the sine's frequency to 5 Hz: does the reading keep up with the true acceleration?",
        lever: ("acc-f0", Change::AtLeast(5.0), "the frequency"),
        watch: &[("acc-rms-error", "RMS error", ""), ("acc-scale", "scale factor", "")],
        also: None,
    },
    Exercise {
        id: "big-push",
        step: Step::Instrument,
        task: "Raise the amplitude tenfold: do the coils saturate or the tip leave the aperture?",
        lever: ("acc-amp", Change::AtLeastTimes(10.0), "the amplitude"),
        watch: &[("acc-rms-error", "RMS error", "")],
        also: None,
    },
    Exercise {
        id: "printed-iae",
        step: Step::Thesis,
        task: "Type Table 5.6's IAE controller (α = −534.098, 952.169, 16.1885, 5.2866) into the Control step: is it stable in this loop? The report's Table 5.6 rows say what the thesis printed.",
        lever: ("ctl-a1", Change::AtMost(-500.0), "α₁"),
        watch: &[("ctl-stable", "stable", ""), ("ctl-settling-s", "settling time", "s")],
        also: None,
    },
    Exercise {
        id: "design-start",
        step: Step::Thesis,
        task: "Take the “Design an accelerometer” start: how close to 1 does the instrument's scale factor come on the first-principles string?",
        lever: ("ctl-cost", Change::Becomes("bandwidth"), "the cost"),
        watch: &[("acc-scale", "scale factor", ""), ("acc-bandwidth-hz", "bandwidth", "Hz")],
        also: None,
    },
];

/// The exercises of `step`.
pub fn exercises_of(step: Step) -> impl Iterator<Item = &'static Exercise> {
    EXERCISES.iter().filter(move |e| e.step == step)
}

/// A checked exercise.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Done: what changed.
    Done(String),
    /// Not yet: what is missing.
    NotYet(String),
}

fn holds(change: Change, before: Option<&str>, now: Option<&str>) -> bool {
    let num = |v: Option<&str>| {
        v.and_then(|t| t.parse::<f64>().ok())
            .filter(|x| x.is_finite())
    };
    match change {
        Change::Becomes(want) => now == Some(want),
        Change::Shown => num(now).is_some(),
        Change::AtLeast(x) => num(now).is_some_and(|n| n >= x),
        Change::AtMost(x) => num(now).is_some_and(|n| n <= x),
        Change::AtMostTimes(f) => match (num(before), num(now)) {
            (Some(b), Some(n)) => n <= f * b,
            _ => false,
        },
        Change::AtLeastTimes(f) => match (num(before), num(now)) {
            (Some(b), Some(n)) => n >= f * b,
            _ => false,
        },
    }
}

fn want(change: Change, name: &str, before: Option<&str>) -> String {
    let b = before
        .and_then(|t| t.parse::<f64>().ok())
        .map(short)
        .unwrap_or_else(|| "—".into());
    match change {
        Change::Becomes(v) => format!("{name} is not “{v}” yet"),
        Change::Shown => format!("{name} is not there yet"),
        Change::AtLeast(x) => format!("{name} must reach {}", short(x)),
        Change::AtMost(x) => format!("{name} must come down to {}", short(x)),
        Change::AtMostTimes(f) => format!("{name} must come down to {} × {b}", short(f)),
        Change::AtLeastTimes(f) => format!("{name} must go up to {} × {b}", short(f)),
    }
}

/// A number to 4 significant digits without trailing zeros (0.5, not 0.500).
fn short(v: f64) -> String {
    let t = sig(v, 4);
    if t.contains('.') && !t.contains('×') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// A read-out's value as a person reads it: a number to 4 significant digits with its unit,
/// "true"/"false" as yes/no, nothing as "—".
fn shown(v: Option<&str>, unit: &str) -> String {
    match v {
        None | Some("") => "—".into(),
        Some("true") => "yes".into(),
        Some("false") => "no".into(),
        Some(t) => match t.parse::<f64>() {
            Ok(x) if x.is_finite() => {
                let u = if unit.is_empty() {
                    String::new()
                } else {
                    format!(" {unit}")
                };
                format!("{}{u}", short(x))
            }
            _ => t.to_string(),
        },
    }
}

impl Exercise {
    /// Every test id whose value the check reads: the lever, the extra lever, then the
    /// watched read-outs.
    pub fn reads(&self) -> Vec<&'static str> {
        let mut ids = vec![self.lever.0];
        ids.extend(self.also.map(|a| a.0));
        ids.extend(self.watch.iter().map(|w| w.0));
        ids
    }

    /// Grades the exercise from the values of [`Exercise::reads`] when it was opened
    /// (`before`) and now.
    pub fn check(&self, before: &[Option<String>], now: &[Option<String>]) -> Verdict {
        fn at(v: &[Option<String>], k: usize) -> Option<&str> {
            v.get(k).and_then(|x| x.as_deref())
        }
        let mut levers = vec![self.lever];
        levers.extend(self.also);
        for (k, (_, change, name)) in levers.iter().enumerate() {
            if !holds(*change, at(before, k), at(now, k)) {
                return Verdict::NotYet(format!(
                    "Not yet: {} (it is {}).",
                    want(*change, name, at(before, k)),
                    shown(at(now, k), "")
                ));
            }
        }
        let first = levers.len();
        let changes: Vec<String> = self
            .watch
            .iter()
            .enumerate()
            .map(|(k, (_, name, unit))| {
                let (b, n) = (at(before, first + k), at(now, first + k));
                if b == n {
                    format!("{name} stayed at {}", shown(n, unit))
                } else {
                    format!("{name} went from {} to {}", shown(b, unit), shown(n, unit))
                }
            })
            .collect();
        Verdict::Done(if changes.is_empty() {
            "You got it.".into()
        } else {
            format!("You got it: {}.", changes.join("; "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_link_by_name_and_wrap_under_the_arrow_keys() {
        for s in Step::ALL {
            assert_eq!(Step::from_fragment(&format!("#{}", s.id())), Some(s));
            assert_eq!(s.moved(1).moved(-1), s);
        }
        assert_eq!(Step::Thesis.moved(1), Step::Learn);
        assert_eq!(Step::Learn.moved(-1), Step::Thesis);
        // A state link and an anchor inside a panel are not steps.
        assert_eq!(Step::from_fragment("#v1.abc"), None);
        assert_eq!(Step::from_fragment("#ctl-title"), None);
        // Every step has two or three exercises.
        for s in Step::ALL {
            let n = exercises_of(s).count();
            assert!((2..=3).contains(&n), "{s:?} has {n} exercises");
        }
    }

    #[test]
    fn an_exercise_is_graded_against_where_it_started() {
        let e = EXERCISES.iter().find(|e| e.id == "halve-damping").unwrap();
        let v = |xs: &[&str]| xs.iter().map(|x| Some(x.to_string())).collect::<Vec<_>>();
        let before = v(&["0.4902", "15.9", "87.1"]);
        match e.check(&before, &v(&["0.3", "20", "90"])) {
            Verdict::NotYet(m) => assert!(m.contains("0.5 × 0.4902"), "{m}"),
            d => panic!("{d:?}"),
        }
        match e.check(&before, &v(&["0.2451", "31.8", "92.4"])) {
            Verdict::Done(m) => {
                assert!(
                    m.contains("settling time went from 15.9 s to 31.8 s"),
                    "{m}"
                );
                assert!(m.contains("overshoot went from 87.1 % to 92.4 %"), "{m}");
            }
            d => panic!("{d:?}"),
        }
        // A lever that cannot be read is never "done".
        assert!(matches!(
            e.check(&before, &[None, None, None]),
            Verdict::NotYet(_)
        ));
        let itae = EXERCISES.iter().find(|e| e.id == "itae").unwrap();
        assert_eq!(itae.reads()[..2], ["ctl-cost", "ctl-state"]);
        let b = v(&["iae", "idle", "5.1", "0.3"]);
        assert!(matches!(
            itae.check(&b, &v(&["itae", "running", "5", "0.3"])),
            Verdict::NotYet(_)
        ));
        assert!(matches!(
            itae.check(&b, &v(&["itae", "done", "4", "0.2"])),
            Verdict::Done(_)
        ));
    }

    /// The exercise that quotes Table 5.6 quotes sim-core's copy of it, and its lever takes it.
    #[test]
    fn the_printed_controller_exercise_quotes_table_5_6() {
        let iae = sim_core::control::thesis_table_5_6()
            .iter()
            .find(|r| r.cost == CostKind::Iae)
            .unwrap()
            .controller;
        let e = EXERCISES.iter().find(|e| e.id == "printed-iae").unwrap();
        // Quoted to six significant digits, the page's rule for every number it shows.
        let quoted: Vec<f64> = e
            .task
            .split("α = ")
            .nth(1)
            .unwrap()
            .split(')')
            .next()
            .unwrap()
            .split(", ")
            .map(|t| t.replace('−', "-").parse().unwrap())
            .collect();
        for (q, v) in quoted.iter().zip([iae.a1, iae.a2, iae.a3, iae.a4]) {
            assert!((q - v).abs() <= 5e-6 * v.abs(), "{q} for {v} in {}", e.task);
        }
        assert_eq!(quoted.len(), 4);
        assert!(holds(e.lever.1, None, Some(&iae.a1.to_string())));
    }

    /// The preset's controller is the search it names, run again here.
    #[test]
    fn the_design_start_is_the_search_it_names() {
        let s = GuidedStart::Design.state(&SharedState::default());
        let mut t = crate::lab::tuner(&s.loop_model, s.cost, s.decoupler).unwrap();
        let r = t
            .tune(&DESIGN_SEARCH_START, 0, 1, |_| {
                sim_core::numerics::optimise::Flow::Continue
            })
            .unwrap();
        for (a, b) in r.best.theta.iter().zip(DESIGN_COEFFS) {
            assert!(
                (a - b).abs() <= 1e-5 * b.abs(),
                "{:?} vs {DESIGN_COEFFS:?}",
                r.best.theta
            );
        }
    }

    /// "Design an accelerometer" reads true: a scale factor within 5 % of 1 and a band of
    /// at least 2 Hz, with the accelerometer panel's own run.
    #[test]
    fn the_design_start_makes_an_instrument_that_reads_true() {
        let s = GuidedStart::Design.state(&SharedState::default());
        let (ins, run) = crate::panels::accelerometer::simulate(
            &s.loop_model,
            s.decoupler,
            &s.coeffs,
            &crate::panels::accelerometer::MotionInput::default(),
        )
        .unwrap();
        assert!((ins.scale_factor - 1.0).abs() <= 0.05, "{ins:?}");
        assert!(ins.bandwidth_hz.is_none_or(|b| b >= 2.0), "{ins:?}");
        assert!(run.t_s.len() > 100);
        // The thesis's start, for contrast, does not (the printed plant's tiny loop gain).
        let t = GuidedStart::Thesis.state(&SharedState::default());
        let (ins, _) = crate::panels::accelerometer::simulate(
            &t.loop_model,
            t.decoupler,
            &t.coeffs,
            &crate::panels::accelerometer::MotionInput::default(),
        )
        .unwrap();
        assert!((ins.scale_factor - 1.0).abs() > 0.05, "{ins:?}");
    }
}
