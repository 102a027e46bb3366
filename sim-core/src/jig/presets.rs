//! The thesis's printed numbers the presets of [`crate::jig::model::JigModel`] are made of:
//! the identified channels of eqs 5.5–5.8 and the decoupler of eq 5.13, exactly as printed,
//! whether or not they agree with each other or with beam theory (the reproduction report says
//! where they do not), and the one number the "first principles" string borrows from them.

use crate::error::Result;
use crate::lti::tf::TransferFunction;

/// The thesis's identified plants as printed, eqs 5.5–5.8, in the order
/// (G_XX, G_YX, G_XY, G_YY), i.e. (eq 5.5, eq 5.7, eq 5.6, eq 5.8). The thesis's decoupler
/// (eq 2.10, D₁₂ = −G_XY(0)/G_XX(0), placed before the plant) only decouples G·D when G_XY is
/// the entry from input Y to output X, so the physical loop ([`crate::control::closed_loop`]) uses
/// G = [[G_XX, G_XY], [G_YX, G_YY]] (rows outputs). (G_YX is printed identical to G_YY.)
/// The one source of these numbers in sim-core.
pub fn printed_plants() -> Result<[TransferFunction; 4]> {
    let tf = |[k, c, w2]: [f64; 3]| TransferFunction::second_order(k, c, w2);
    let [a, b, c, d] = PRINTED_CHANNELS;
    Ok([tf(a)?, tf(b)?, tf(c)?, tf(d)?])
}

/// The printed channels of eqs 5.5–5.8 as (gain, c, ωn²) of `gain / (s² + c s + ωn²)`, in the
/// order of [`printed_plants`] (G_XX, G_YX, G_XY, G_YY); the numbers [`printed_plants`] is
/// built from.
pub const PRINTED_CHANNELS: [[f64; 3]; 4] = [
    [3197.0, 0.4902, 171.2],
    [3197.0, 0.4552, 382.4],
    [3197.0, 0.327, 236.8],
    [3197.0, 0.4552, 382.4],
];

/// The static decoupler of eq 5.13, rows [[D₁₁, D₁₂], [D₂₁, D₂₂]].
pub const PRINTED_DECOUPLER: [[f64; 2]; 2] = [[1.0, -0.7002], [-1.005, 1.0]];

/// The damping ratio of the first mode of the "first principles" string: that of eq 5.5,
/// ζ = 0.4902/(2√171.2), the one number borrowed from the identified plant (beam theory gives
/// none).
pub const FIRST_PRINCIPLES_DAMPING_RATIO: f64 = 0.018_732_314_088_801_08;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_borrowed_damping_ratio_is_that_of_eq_5_5() {
        let [_, c, w2] = PRINTED_CHANNELS[0];
        assert!((FIRST_PRINCIPLES_DAMPING_RATIO - c / (2.0 * w2.sqrt())).abs() < 1e-16);
        assert_eq!(printed_plants().unwrap().len(), 4);
    }
}
