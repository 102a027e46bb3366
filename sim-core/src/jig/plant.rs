//! Plant builders: the two kinds of plant a [`crate::jig::model::JigModel`] describes, as the
//! LTI systems the loop and the virtual jig use. Both take plain numbers, so the loop
//! ([`crate::control::closed_loop`]) and the virtual jig ([`crate::jig::virtual_jig`]) build
//! the same plant without importing each other.

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::lti::tf::TransferFunction;
use crate::lti::Continuous;
use crate::physics::beam::BeamProperties;
use crate::physics::nlink::NLinkPendulum;
use nalgebra::DMatrix;

/// Number of links of the pendulum that stands in for the string (appendix B.2.2).
pub const PENDULUM_LINKS: usize = 3;

/// Gravity on the hanging string, m/s².
pub const GRAVITY_M_S2: f64 = 9.81;

/// One channel `G(s) = gain / (s² + c·s + ωn²)` (the form of eqs 5.5–5.8).
pub fn second_order_channel(
    gain: f64,
    damping_per_s: f64,
    stiffness_per_s2: f64,
) -> Result<TransferFunction> {
    TransferFunction::second_order(gain, damping_per_s, stiffness_per_s2)
}

/// One axis of the physical string: the 3-link pendulum of `props` (appendix B.2.2, gravity
/// stiffening the hanging string), state space from tip force (N) to tip displacement (m),
/// the joint damping set so that the first mode has the damping ratio `damping_ratio`.
///
/// Light joint damping b is proportional to the modal damping ratio, so one probe fixes the
/// scale: b = b_probe·ζ/ζ(b_probe).
pub fn pendulum_axis(props: &BeamProperties, damping_ratio: f64) -> Result<StateSpace<Continuous>> {
    props.validate()?;
    crate::error::ensure_finite("string", [damping_ratio].iter())?;
    if !(damping_ratio > 0.0 && damping_ratio < 1.0) {
        return Err(SimError::InvalidArgument(format!(
            "the damping ratio must lie strictly between 0 and 1 (got {damping_ratio})"
        )));
    }
    let probe = 1e-5;
    let zeta_of = |b: f64| -> Result<f64> {
        let ss = NLinkPendulum::from_beam(props, PENDULUM_LINKS, b, GRAVITY_M_S2)?.linear_ss()?;
        crate::lti::Lti::poles(&ss)?
            .iter()
            .filter(|p| p.im > 0.0)
            .min_by(|a, b| a.norm().total_cmp(&b.norm()))
            .map(|p| -p.re / p.norm())
            .ok_or_else(|| SimError::Numerical("no oscillatory mode".into()))
    };
    let b = probe * damping_ratio / zeta_of(probe)?;
    NLinkPendulum::from_beam(props, PENDULUM_LINKS, b, GRAVITY_M_S2)?.linear_ss()
}

/// The physical plant, 2×2 from control currents (A) to tip displacement (m): each axis
/// [`pendulum_axis`] driven by the push-pull force F = k_F·i_c (eq 4.13 with eq 5.12's
/// slope), the two axes alike and uncoupled (block diagonal).
pub fn pendulum_plant(
    props: &BeamProperties,
    damping_ratio: f64,
    force_per_control_current_n_per_a: f64,
) -> Result<StateSpace<Continuous>> {
    crate::error::ensure_finite("jig", [force_per_control_current_n_per_a].iter())?;
    let axis = pendulum_axis(props, damping_ratio)?;
    let kf = force_per_control_current_n_per_a;
    let n = axis.nstates();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut bm = DMatrix::zeros(2 * n, 2);
    let mut c = DMatrix::zeros(2, 2 * n);
    for k in 0..2 {
        a.view_mut((k * n, k * n), (n, n)).copy_from(axis.a());
        bm.view_mut((k * n, k), (n, 1))
            .copy_from(&(axis.b().columns(0, 1) * kf));
        c.view_mut((k, k * n), (1, n)).copy_from(axis.c());
    }
    StateSpace::new(a, bm, c, DMatrix::zeros(2, 2))
}

/// The transfer function of one axis of [`pendulum_plant`] (control current A → tip m).
pub fn pendulum_channel(
    props: &BeamProperties,
    damping_ratio: f64,
    force_per_control_current_n_per_a: f64,
) -> Result<TransferFunction> {
    let g = pendulum_plant(props, damping_ratio, force_per_control_current_n_per_a)?;
    let n = g.nstates() / 2;
    let axis = StateSpace::new(
        g.a().view((0, 0), (n, n)).into_owned(),
        g.b().view((0, 0), (n, 1)).into_owned(),
        g.c().view((0, 0), (1, n)).into_owned(),
        DMatrix::zeros(1, 1),
    )?;
    axis.to_tf(0, 0)
}
