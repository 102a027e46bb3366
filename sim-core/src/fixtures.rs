//! Reference systems used by benchmarks, tests and examples.

use crate::error::{Result, SimError};
use crate::lti::interconnect::Interconnect;
use crate::lti::ss::StateSpace;
use crate::lti::tf::TransferFunction;
use crate::lti::{Continuous, Lti};
use nalgebra::DMatrix;

/// A 2×2 reference system from the printed plants (eqs 5.5–5.8) realised entry by entry (8
/// states, not minimal: two entries share a denominator), wired as the golden reference
/// script wires it: output X sums G_XX·u_X + G_YX·u_Y, output Y sums G_XY·u_X + G_YY·u_Y.
/// This is a numerical fixture; the physical loop in [`crate::control::closed_loop`] uses the thesis's
/// eq 2.10 convention (G_XY from input Y to output X) instead.
pub fn thesis_plant_block_form() -> Result<StateSpace<Continuous>> {
    let [gxx, gyx, gxy, gyy] = crate::jig::presets::printed_plants()?;
    let mut ic = Interconnect::new(Continuous);
    ic.input("u_x")?.input("u_y")?;
    ic.block("Gxx", gxx.to_ss()?, &["u_x"], &["xx"])?;
    ic.block("Gyx", gyx.to_ss()?, &["u_y"], &["xy_"])?;
    ic.block("Gxy", gxy.to_ss()?, &["u_x"], &["yx_"])?;
    ic.block("Gyy", gyy.to_ss()?, &["u_y"], &["yy"])?;
    ic.sum("y_x", &[("xx", 1.0), ("xy_", 1.0)])?;
    ic.sum("y_y", &[("yx_", 1.0), ("yy", 1.0)])?;
    ic.build(&["y_x", "y_y"])
}

/// A 16-state two-axis closed loop for benchmarks: per-axis lead-lag
/// C(s) = ((s+1)/(s+1000))² (a stable choice for this plant reading), the decoupler of eq 5.13,
/// a push-pull coil pair per axis (RL coils of Table 3.1, i = V/(R + L s), force ∝ i₁ − i₂ with
/// an illustrative 1 N/A), the 8-state plant, disturbances added at the plant input.
/// Inputs (d_x, d_y), outputs (y_x, y_y).
pub fn two_axis_benchmark_loop() -> Result<StateSpace<Continuous>> {
    let c = TransferFunction::from_coeffs(&[1.0, 2.0, 1.0], &[1.0, 2000.0, 1e6])?.to_ss()?;
    let coil = |r: f64, l_mh: f64| TransferFunction::from_coeffs(&[1.0], &[l_mh * 1e-3, r]);
    let coils = [
        coil(9.7033, 29.6825)?,
        coil(9.6263, 28.0850)?,
        coil(9.6263, 28.0850)?,
        coil(9.5437, 28.1375)?,
    ];
    let mut ic = Interconnect::new(Continuous);
    ic.input("d_x")?.input("d_y")?;
    ic.sum("e_x", &[("y_x", -1.0)])?;
    ic.sum("e_y", &[("y_y", -1.0)])?;
    ic.block("C_x", c.clone(), &["e_x"], &["v_x"])?;
    ic.block("C_y", c, &["e_y"], &["v_y"])?;
    let d = crate::jig::presets::PRINTED_DECOUPLER;
    let dec = DMatrix::from_fn(2, 2, |i, j| d[i][j]);
    ic.gain("Dec", dec, &["v_x", "v_y"], &["w_x", "w_y"])?;
    ic.sum("vn_x", &[("w_x", -1.0)])?;
    ic.sum("vn_y", &[("w_y", -1.0)])?;
    ic.block("E1", coils[0].to_ss()?, &["w_x"], &["i1"])?;
    ic.block("E2", coils[1].to_ss()?, &["vn_x"], &["i2"])?;
    ic.block("E3", coils[2].to_ss()?, &["w_y"], &["i3"])?;
    ic.block("E4", coils[3].to_ss()?, &["vn_y"], &["i4"])?;
    ic.sum("p_x", &[("i1", 1.0), ("i2", -1.0), ("d_x", 1.0)])?;
    ic.sum("p_y", &[("i3", 1.0), ("i4", -1.0), ("d_y", 1.0)])?;
    ic.block(
        "G",
        thesis_plant_block_form()?,
        &["p_x", "p_y"],
        &["y_x", "y_y"],
    )?;
    let cl = ic.build(&["y_x", "y_y"])?;
    if !cl.is_stable()? {
        return Err(SimError::Unstable("benchmark loop".into()));
    }
    Ok(cl)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn benchmark_loop_has_16_states_and_is_stable() {
        let cl = two_axis_benchmark_loop().unwrap();
        assert_eq!(cl.nstates(), 16);
        assert_eq!((cl.outputs(), cl.inputs()), (2, 2));
    }
}
