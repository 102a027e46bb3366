//! Electromagnets and their drivers: RL coils (eq 3.28), bias + control currents (eq 4.13),
//! voltage-to-current drivers that saturate, the empirical force law (eq 5.12), the magnetic
//! circuit model (eqs C.1–C.6, linearised in C.8–C.9), and the acceleration read-out from the
//! control current (eqs 1.1–1.2).

use crate::error::{Result, SimError};
use crate::lti::tf::TransferFunction;
use serde::{Deserialize, Serialize};

/// Permeability of free space μ₀, H/m (Table 5.5).
pub const MU0_H_PER_M: f64 = 4.0e-7 * std::f64::consts::PI;

/// An electromagnet winding: resistance R in series with inductance L (figure 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coil {
    /// Winding resistance R, Ω.
    pub resistance_ohm: f64,
    /// Inductance L_e, H.
    pub inductance_h: f64,
}

impl Coil {
    /// The four coils of Table 3.1 (E₁…E₄, measured at 120 Hz).
    pub fn thesis_table_3_1() -> [Coil; 4] {
        [
            Coil {
                resistance_ohm: 9.7033,
                inductance_h: 29.6825e-3,
            },
            Coil {
                resistance_ohm: 9.6263,
                inductance_h: 28.0850e-3,
            },
            Coil {
                resistance_ohm: 9.6263,
                inductance_h: 28.0850e-3,
            },
            Coil {
                resistance_ohm: 9.5437,
                inductance_h: 28.1375e-3,
            },
        ]
    }

    /// Checks the values are positive and finite.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("resistance", self.resistance_ohm),
            ("inductance", self.inductance_h),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::InvalidArgument(format!(
                    "coil {name} must be positive, got {v}"
                )));
            }
        }
        Ok(())
    }

    /// Current per volt, I(s)/V(s) = 1/(L s + R), from V = iR + L di/dt (eq 3.28).
    pub fn admittance(&self) -> Result<TransferFunction> {
        self.validate()?;
        TransferFunction::from_coeffs(&[1.0], &[self.inductance_h, self.resistance_ohm])
    }

    /// Time constant τ = L/R, s.
    pub fn time_constant_s(&self) -> f64 {
        self.inductance_h / self.resistance_ohm
    }

    /// di/dt = (V − iR)/L (eq 3.28), A/s.
    pub fn current_rate_a_s(&self, voltage_v: f64, current_a: f64) -> f64 {
        (voltage_v - current_a * self.resistance_ohm) / self.inductance_h
    }
}

/// Currents of an opposing pair with bias i_b and control i_c: i₁ = i_b + i_c, i₂ = i_b − i_c
/// (eq 4.13).
pub fn push_pull_currents(bias_a: f64, control_a: f64) -> (f64, f64) {
    (bias_a + control_a, bias_a - control_a)
}

/// A voltage-to-current converter: the controller's output (±10 V) sets a current demand,
/// the driver delivers at most ±1 A (appendix A.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Driver {
    /// Largest current the driver can source, A.
    pub max_current_a: f64,
    /// Controller output range, V.
    pub max_command_v: f64,
}

impl Default for Driver {
    fn default() -> Self {
        Self {
            max_current_a: 1.0,
            max_command_v: 10.0,
        }
    }
}

impl Driver {
    /// The command clipped to the controller's output range.
    pub fn clip_command(&self, command_v: f64) -> f64 {
        command_v.clamp(-self.max_command_v, self.max_command_v)
    }

    /// A current clipped to what the driver can deliver; `true` when it saturated.
    pub fn saturate(&self, current_a: f64) -> (f64, bool) {
        let c = current_a.clamp(-self.max_current_a, self.max_current_a);
        (c, c != current_a)
    }
}

/// The empirical force law fitted to static equilibria (eq 5.12):
/// F₁ = −0.023 i₁ + 0.0046 and F₂ = 0.023 i₂ − 0.0046 (N, with i in A).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmpiricalForceLaw {
    /// Slope, N/A (0.023 printed).
    pub slope_n_per_a: f64,
    /// Offset, N (0.0046 printed).
    pub offset_n: f64,
}

impl EmpiricalForceLaw {
    /// The printed coefficients of eq 5.12.
    pub fn thesis_eq_5_12() -> Self {
        Self {
            slope_n_per_a: 0.023,
            offset_n: 0.0046,
        }
    }

    /// (F₁, F₂) for the pair's currents (eq 5.12), N.
    pub fn forces_n(&self, i1_a: f64, i2_a: f64) -> (f64, f64) {
        (
            -self.slope_n_per_a * i1_a + self.offset_n,
            self.slope_n_per_a * i2_a - self.offset_n,
        )
    }

    /// Net force on the tip along the pair's axis, F₁ + F₂, for bias and control currents:
    /// with eq 4.13 the bias and the offsets cancel and F = −2·slope·i_c.
    pub fn net_force_n(&self, bias_a: f64, control_a: f64) -> f64 {
        let (i1, i2) = push_pull_currents(bias_a, control_a);
        let (f1, f2) = self.forces_n(i1, i2);
        f1 + f2
    }
}

/// The magnetic circuit of two opposing electromagnets and the tip magnet (appendix C.1,
/// Table 5.5). Permeabilities are absolute (μ_c = 2000 μ₀ and μ_p = 1.2181e-5 H/m in Table 5.5),
/// so each reluctance is l/(μA): eq C.1 writes μ₀μ_c and μ₀μ_p, which would count μ₀ twice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MagneticCircuit {
    /// Turns per winding N_e.
    pub turns: f64,
    /// Core area A_c, m².
    pub core_area_m2: f64,
    /// Core length l_c, m.
    pub core_length_m: f64,
    /// Core permeability μ_c (absolute), H/m.
    pub core_permeability_h_m: f64,
    /// Permanent-magnet length l_p, m.
    pub magnet_length_m: f64,
    /// Permanent-magnet area A_p, m².
    pub magnet_area_m2: f64,
    /// Permanent-magnet permeability μ_p (absolute), H/m.
    pub magnet_permeability_h_m: f64,
    /// Effective air-gap area A_g, m².
    pub gap_area_m2: f64,
    /// Residual flux density B_r, T.
    pub residual_flux_density_t: f64,
    /// Distance of each electromagnet from the aperture centre, m (30 mm, appendix C.1).
    pub nominal_gap_m: f64,
}

impl MagneticCircuit {
    /// Table 5.5 with the 30 mm spacing of appendix C.1.
    pub fn thesis_table_5_5() -> Self {
        Self {
            turns: 750.0,
            core_area_m2: 10e-6,
            core_length_m: 0.090,
            core_permeability_h_m: 2000.0 * MU0_H_PER_M,
            magnet_length_m: 0.020,
            magnet_area_m2: 5.02e-5,
            magnet_permeability_h_m: 1.2181e-5,
            gap_area_m2: 2.0779e-5,
            residual_flux_density_t: 0.45,
            nominal_gap_m: 0.030,
        }
    }

    /// Reluctance of the path of electromagnet 1 with the magnet displaced by x towards
    /// electromagnet 2 (eq C.1): R₁(x) = 2l_c/(μ_c A_c) + 2(g₀ + x)/(μ₀A_g) + l_p/(μ_p A_p), A/Wb.
    pub fn reluctance_1(&self, x_m: f64) -> f64 {
        self.fixed_reluctance()
            + 2.0 * (self.nominal_gap_m + x_m) / (MU0_H_PER_M * self.gap_area_m2)
    }

    /// Reluctance of the path of electromagnet 2 (eq C.2), with g₀ − x.
    pub fn reluctance_2(&self, x_m: f64) -> f64 {
        self.fixed_reluctance()
            + 2.0 * (self.nominal_gap_m - x_m) / (MU0_H_PER_M * self.gap_area_m2)
    }

    fn fixed_reluctance(&self) -> f64 {
        2.0 * self.core_length_m / (self.core_permeability_h_m * self.core_area_m2)
            + self.magnet_length_m / (self.magnet_permeability_h_m * self.magnet_area_m2)
    }

    /// Residual flux φ_r = B_r A_c, Wb.
    pub fn residual_flux_wb(&self) -> f64 {
        self.residual_flux_density_t * self.core_area_m2
    }

    /// Force of electromagnet 1 (eq C.5): F₁ = ½(N i₁/R₁(x) + φ_r)²·∂R₁/∂x with
    /// ∂R₁/∂x = 2/(μ₀A_g) (eq C.3), N. Nonlinear in current and displacement.
    pub fn force_1_n(&self, i1_a: f64, x_m: f64) -> f64 {
        let phi = self.turns * i1_a / self.reluctance_1(x_m) + self.residual_flux_wb();
        0.5 * phi * phi * 2.0 / (MU0_H_PER_M * self.gap_area_m2)
    }

    /// Force of electromagnet 2 (eq C.6), with ∂R₂/∂x = −2/(μ₀A_g) (eq C.4), N.
    pub fn force_2_n(&self, i2_a: f64, x_m: f64) -> f64 {
        let phi = self.turns * i2_a / self.reluctance_2(x_m) + self.residual_flux_wb();
        -0.5 * phi * phi * 2.0 / (MU0_H_PER_M * self.gap_area_m2)
    }

    /// First-order Taylor expansion of eq C.5 about (i, x) = (0, 0) (the method of eq C.7):
    /// returns (F₁(0,0), ∂F₁/∂i, ∂F₁/∂x), exactly differentiated.
    pub fn linearise_1(&self) -> (f64, f64, f64) {
        let k = 1.0 / (MU0_H_PER_M * self.gap_area_m2);
        let r0 = self.reluctance_1(0.0);
        let phr = self.residual_flux_wb();
        let f0 = phr * phr * k;
        let df_di = 2.0 * phr * self.turns / r0 * k;
        // φ depends on x only through N i/R₁(x); at i = 0 that term vanishes.
        (f0, df_di, 0.0)
    }

    /// The current coefficient of eq C.8 as printed: 2NA_cB_r / (μ₀A_g·{3/(50A_gμ₀) +
    /// 2l_c/(μ_cA_c) + l_p/(μ_pA_p)}), N/A.
    pub fn printed_c8_slope_n_per_a(&self) -> f64 {
        let bracket = 3.0 / (50.0 * self.gap_area_m2 * MU0_H_PER_M)
            + 2.0 * self.core_length_m / (self.core_permeability_h_m * self.core_area_m2)
            + self.magnet_length_m / (self.magnet_permeability_h_m * self.magnet_area_m2);
        2.0 * self.turns * self.core_area_m2 * self.residual_flux_density_t
            / (MU0_H_PER_M * self.gap_area_m2 * bracket)
    }

    /// The constant term of eq C.8 as printed, −(A_cB_r)²/(2μ₀A_g), N.
    pub fn printed_c8_offset_n(&self) -> f64 {
        -self.residual_flux_wb().powi(2) / (2.0 * MU0_H_PER_M * self.gap_area_m2)
    }
}

/// Frame acceleration from the control current with the quadratic law of eqs 1.1–1.2:
/// F_c = K_p i_c², a = K_p i_c² / M, m/s².
pub fn acceleration_quadratic_m_s2(kp_n_per_a2: f64, control_a: f64, mass_kg: f64) -> Result<f64> {
    if !(mass_kg.is_finite() && mass_kg > 0.0) {
        return Err(SimError::InvalidArgument(format!(
            "mass must be positive, got {mass_kg}"
        )));
    }
    Ok(kp_n_per_a2 * control_a * control_a / mass_kg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Lti;

    #[test]
    fn coil_time_constants_of_table_3_1() {
        let coils = Coil::thesis_table_3_1();
        let tau = coils[0].time_constant_s();
        assert!((tau - 29.6825e-3 / 9.7033).abs() < 1e-15);
        let g = coils[0].admittance().unwrap();
        assert!((g.dc_gain().unwrap()[(0, 0)] - 1.0 / 9.7033).abs() < 1e-15);
        assert!(Coil {
            resistance_ohm: 0.0,
            inductance_h: 1.0
        }
        .admittance()
        .is_err());
    }

    #[test]
    fn push_pull_cancels_bias_in_the_empirical_law() {
        let law = EmpiricalForceLaw::thesis_eq_5_12();
        for (ib, ic) in [(0.2, 0.1), (0.5, -0.3), (0.0, 0.7)] {
            let f = law.net_force_n(ib, ic);
            assert!((f - (-0.046 * ic)).abs() < 1e-15, "{f}");
        }
    }

    #[test]
    fn driver_saturates_at_one_ampere() {
        let d = Driver::default();
        assert_eq!(d.saturate(1.7), (1.0, true));
        assert_eq!(d.saturate(-0.4), (-0.4, false));
        assert_eq!(d.clip_command(-12.0), -10.0);
    }

    #[test]
    fn circuit_linearisation_matches_finite_differences() {
        let m = MagneticCircuit::thesis_table_5_5();
        let (f0, df_di, _) = m.linearise_1();
        let h = 1e-6;
        let fd = (m.force_1_n(h, 0.0) - m.force_1_n(-h, 0.0)) / (2.0 * h);
        assert!((fd - df_di).abs() < 1e-6 * df_di.abs(), "{fd} vs {df_di}");
        assert!((m.force_1_n(0.0, 0.0) - f0).abs() < 1e-15 * f0.abs().max(1.0));
        // Opposing magnets pull in opposite directions with the same magnitude at the centre.
        assert!((m.force_1_n(0.2, 0.0) + m.force_2_n(0.2, 0.0)).abs() < 1e-12);
        // The printed C.8 offset has the opposite sign and half the size of the expansion.
        assert!((m.printed_c8_offset_n() + 0.5 * f0).abs() < 1e-15 * f0.abs());
    }

    #[test]
    fn acceleration_readout() {
        assert!((acceleration_quadratic_m_s2(0.5, 0.2, 0.004).unwrap() - 5.0).abs() < 1e-12);
        assert!(acceleration_quadratic_m_s2(0.5, 0.2, 0.0).is_err());
    }
}
