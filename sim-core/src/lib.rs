//! # sim-core
//!
//! The numerics and physics of FOA Lab, a laboratory for a two-axis fibre-optic accelerometer
//! analogue (a clamped steel string with a magnet at its tip, held at the centre by four
//! electromagnets). Pure Rust, no web dependencies: it builds natively and for `wasm32`.
//!
//! Shaped like python-control: LTI types ([`TransferFunction`], [`StateSpace`]) share the
//! [`Lti`] trait; analysis returns data ([`FreqResponse`], [`SimResult`], [`StepInfo`]) and
//! never draws. Hot loops use a pre-allocated [`SimWorkspace`].
//!
//! Equation numbers in the docs refer to the thesis in `shared/thesis/foa-thesis.md`.
#![deny(missing_docs)]

// The floors, lowest first: each module imports only those above it in this list.
pub mod analysis;
pub mod control;
pub mod csv_text;
pub mod error;
pub mod fixtures;
pub mod identify;
pub mod instrument;
pub mod jig;
pub mod lti;
pub mod numerics;
pub mod physics;
pub mod report;
pub mod sim;

pub use analysis::hinf::{hinf_norm, HinfNorm};
pub use analysis::margins::{margins, Margins};
pub use analysis::{
    siso_overview, step_info, CostIntegrals, SisoOverview, StepInfo, StepInfoOptions,
};
pub use error::{Result, SimError};
pub use lti::freq::{Bode, FreqResponse};
pub use lti::interconnect::Interconnect;
pub use lti::poly::Polynomial;
pub use lti::ss::StateSpace;
pub use lti::tf::{PeakGain, TransferFunction};
pub use lti::tfm::TransferMatrix;
pub use lti::{Continuous, Discrete, Lti, TimeDomain};
pub use num_complex::Complex64;
pub use sim::{impulse_response, lsim, step_response, SimResult, SimWorkspace};

/// The thesis's identified open-loop plant G_XX(s) = 3197 / (s² + c s + 171.2) (eq 5.5), with
/// the printed damping coefficient c = 0.4902 s⁻¹ unless another is given.
pub fn thesis_gxx(damping_coeff_per_s: f64) -> Result<TransferFunction> {
    TransferFunction::second_order(3197.0, damping_coeff_per_s, 171.2)
}
