//! The N-link pendulum model of the hanging string (thesis section 3.1, appendix B.2.2):
//! N rigid links of length ℓ = L/N hang from the clamp, each with mass m at its centre and
//! rotary inertia J about it, a tip mass M at the free end, a rotational spring K and damper B
//! at every joint (the first at the clamp), gravity, a horizontal force F at the tip, a torque τ
//! on the last link and a horizontal frame acceleration a.
//!
//! Derived here from the Lagrangian with absolute link angles qᵢ (from the downward vertical);
//! the structure is that of eq 3.1, M(q)q̈ + B(q, q̇)q̇ + K(q) = Q:
//! - T = ½ q̇ᵀM(q)q̇ with Mᵢⱼ = ℓ²cos(qᵢ − qⱼ)·aᵢⱼ, aᵢᵢ = m/4 + J/ℓ² + m(N−1−i) + M and
//!   aᵢⱼ = bₘₐₓ₍ᵢ,ⱼ₎ for i ≠ j, where bᵢ = m/2 + m(N−1−i) + M (the mass below joint i, the own
//!   link counted at its centre);
//! - Coriolis/centrifugal: cᵢ = Σⱼ ℓ²aᵢⱼ sin(qᵢ − qⱼ) q̇ⱼ²;
//! - V = −gℓ Σ bᵢ cos qᵢ + ½K Σ (qᵢ − qᵢ₋₁)² (q₋₁ = 0 at the clamp), dissipation
//!   ½B Σ (q̇ᵢ − q̇ᵢ₋₁)²;
//! - generalised forces Qᵢ = (F − a·bᵢ/1)·… : Qᵢ = ℓ cos qᵢ (F − a bᵢ) and τ on the last link.

use crate::error::{Result, SimError};
use crate::lti::ss::StateSpace;
use crate::numerics::ode::OdeSystem;
use crate::physics::beam::BeamProperties;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Parameters of the N-link pendulum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NLinkPendulum {
    /// Number of links N ≥ 1.
    pub links: usize,
    /// Length of each link ℓ, m.
    pub link_length_m: f64,
    /// Mass of each link m (at its centre), kg.
    pub link_mass_kg: f64,
    /// Rotary inertia of each link about its centre J, kg·m².
    pub link_inertia_kg_m2: f64,
    /// Tip mass M, kg.
    pub tip_mass_kg: f64,
    /// Joint stiffness K, N·m/rad.
    pub joint_stiffness_n_m_rad: f64,
    /// Joint damping B, N·m·s/rad.
    pub joint_damping_n_m_s_rad: f64,
    /// Gravity, m/s² (the string hangs: gravity restores).
    pub gravity_m_s2: f64,
}

/// External inputs: tip force, last-link torque and frame acceleration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NLinkInputs {
    /// Horizontal force at the tip, N.
    pub tip_force_n: f64,
    /// Torque on the last link, N·m.
    pub tip_torque_n_m: f64,
    /// Horizontal acceleration of the frame, m/s².
    pub frame_accel_m_s2: f64,
}

impl NLinkPendulum {
    /// A discretised beam: ℓ = L/N, m = ρAℓ, J = mℓ²/12 (a uniform rod), the beam's tip mass,
    /// the given joint damping, and the joint stiffness that gives the chain the beam's static
    /// tip stiffness 3EI/L³ (eq 3.31): a tip force F turns joint i by F(N−i)ℓ/K, so the tip
    /// moves Fℓ²/K·N(N+1)(2N+1)/6, hence K = (EI/ℓ)·(N+1)(2N+1)/(2N²). (K = EI/ℓ alone
    /// overestimates the compliance by 1 + 3/(2N) and converges only as 1/N.)
    pub fn from_beam(
        props: &BeamProperties,
        links: usize,
        damping_n_m_s_rad: f64,
        gravity_m_s2: f64,
    ) -> Result<Self> {
        props.validate()?;
        if links == 0 {
            return Err(SimError::InvalidArgument(
                "at least one link is needed".into(),
            ));
        }
        let l = props.length_m / links as f64;
        let m = props.mass_per_length_kg_m() * l;
        let p = Self {
            links,
            link_length_m: l,
            link_mass_kg: m,
            link_inertia_kg_m2: m * l * l / 12.0,
            tip_mass_kg: props.tip_mass_kg,
            joint_stiffness_n_m_rad: props.bending_stiffness_n_m2() / l
                * ((links + 1) * (2 * links + 1)) as f64
                / (2 * links * links) as f64,
            joint_damping_n_m_s_rad: damping_n_m_s_rad,
            gravity_m_s2,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        if self.links == 0 || self.links > 500 {
            return Err(SimError::InvalidArgument(format!(
                "links must be 1..=500, got {}",
                self.links
            )));
        }
        let nonneg = [
            ("link mass", self.link_mass_kg),
            ("link inertia", self.link_inertia_kg_m2),
            ("tip mass", self.tip_mass_kg),
            ("joint stiffness", self.joint_stiffness_n_m_rad),
            ("joint damping", self.joint_damping_n_m_s_rad),
        ];
        for (name, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::InvalidArgument(format!(
                    "{name} must be ≥ 0, got {v}"
                )));
            }
        }
        if !(self.link_length_m.is_finite()
            && self.link_length_m > 0.0
            && self.gravity_m_s2.is_finite())
        {
            return Err(SimError::InvalidArgument(
                "link length must be positive and gravity finite".into(),
            ));
        }
        if self.link_mass_kg + self.tip_mass_kg <= 0.0 {
            return Err(SimError::InvalidArgument("the pendulum has no mass".into()));
        }
        Ok(())
    }

    /// bᵢ: mass below joint i with link i counted at its centre, kg.
    fn b(&self, i: usize) -> f64 {
        let n = self.links;
        self.link_mass_kg * (0.5 + (n - 1 - i) as f64) + self.tip_mass_kg
    }

    /// aᵢⱼ of the mass matrix, kg.
    fn a(&self, i: usize, j: usize) -> f64 {
        if i == j {
            let n = self.links;
            let l = self.link_length_m;
            self.link_mass_kg * (0.25 + (n - 1 - i) as f64)
                + self.link_inertia_kg_m2 / (l * l)
                + self.tip_mass_kg
        } else {
            self.b(i.max(j))
        }
    }

    /// Mass matrix M(q), Mᵢⱼ = ℓ²cos(qᵢ − qⱼ)aᵢⱼ.
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let l2 = self.link_length_m * self.link_length_m;
        DMatrix::from_fn(self.links, self.links, |i, j| {
            l2 * (q[i] - q[j]).cos() * self.a(i, j)
        })
    }

    /// Linearisation about the hanging rest q = 0: (M, B, K) of eq 3.2.
    pub fn linear_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.links;
        let m = self.mass_matrix(&vec![0.0; n]);
        let chain = |c: f64| {
            DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    if i + 1 < n {
                        2.0 * c
                    } else {
                        c
                    }
                } else if i.abs_diff(j) == 1 {
                    -c
                } else {
                    0.0
                }
            })
        };
        let damping = chain(self.joint_damping_n_m_s_rad);
        let mut k = chain(self.joint_stiffness_n_m_rad);
        for i in 0..n {
            k[(i, i)] += self.gravity_m_s2 * self.link_length_m * self.b(i);
        }
        (m, damping, k)
    }

    /// Linear state space x = [q, q̇], inputs (tip force N, frame acceleration m/s²), output
    /// the tip displacement ℓΣqᵢ (m) (eqs 3.3–3.4 with the inputs of this model).
    pub fn linear_ss(&self) -> Result<StateSpace> {
        self.validate()?;
        let n = self.links;
        let (m, d, k) = self.linear_matrices();
        let l = self.link_length_m;
        let q_force = DVector::from_element(n, l);
        let q_accel = DVector::from_fn(n, |i, _| -l * self.b(i));
        super::mechanical_ss(
            &m,
            &d,
            &k,
            &[q_force, q_accel],
            &DVector::from_element(n, l),
        )
    }

    /// Tip position (x horizontal, y downward), m.
    pub fn tip_position_m(&self, q: &[f64]) -> (f64, f64) {
        let l = self.link_length_m;
        (
            l * q.iter().map(|v| v.sin()).sum::<f64>(),
            l * q.iter().map(|v| v.cos()).sum::<f64>(),
        )
    }

    /// Total energy T + V of the state x = [q, q̇], J (gravity zero at the horizontal through
    /// the clamp).
    pub fn energy_j(&self, x: &[f64]) -> f64 {
        let n = self.links;
        let (q, qd) = x.split_at(n);
        let m = self.mass_matrix(q);
        let v = DVector::from_column_slice(qd);
        let t = 0.5 * (v.transpose() * &m * &v)[(0, 0)];
        let mut pot = 0.0;
        let mut prev = 0.0;
        for (i, &qi) in q.iter().enumerate() {
            pot -= self.gravity_m_s2 * self.link_length_m * self.b(i) * qi.cos();
            pot += 0.5 * self.joint_stiffness_n_m_rad * (qi - prev) * (qi - prev);
            prev = qi;
        }
        t + pot
    }

    /// q̈ from the nonlinear equations of motion (eq 3.1 form) at state x = [q, q̇].
    pub fn accelerations(&self, x: &[f64], u: &NLinkInputs) -> Result<Vec<f64>> {
        let n = self.links;
        let (q, qd) = x.split_at(n);
        let l = self.link_length_m;
        let l2 = l * l;
        let mut rhs = DVector::zeros(n);
        for i in 0..n {
            let mut r = l * q[i].cos() * (u.tip_force_n - u.frame_accel_m_s2 * self.b(i));
            for j in 0..n {
                if j != i {
                    r -= l2 * self.a(i, j) * (q[i] - q[j]).sin() * qd[j] * qd[j];
                }
            }
            r -= self.gravity_m_s2 * l * self.b(i) * q[i].sin();
            let (qp, qdp) = if i == 0 {
                (0.0, 0.0)
            } else {
                (q[i - 1], qd[i - 1])
            };
            r -= self.joint_stiffness_n_m_rad * (q[i] - qp)
                + self.joint_damping_n_m_s_rad * (qd[i] - qdp);
            if i + 1 < n {
                r += self.joint_stiffness_n_m_rad * (q[i + 1] - q[i])
                    + self.joint_damping_n_m_s_rad * (qd[i + 1] - qd[i]);
            }
            if i + 1 == n {
                r += u.tip_torque_n_m;
            }
            rhs[i] = r;
        }
        let qdd = self
            .mass_matrix(q)
            .lu()
            .solve(&rhs)
            .ok_or_else(|| SimError::Numerical("singular mass matrix".into()))?;
        Ok(qdd.iter().copied().collect())
    }
}

/// The nonlinear N-link model with constant inputs, as an ODE for the integrators.
#[derive(Debug, Clone)]
pub struct NLinkOde {
    /// The model.
    pub model: NLinkPendulum,
    /// Inputs held constant.
    pub inputs: NLinkInputs,
    /// Set when an evaluation failed (the integrator then sees NaN and stops with an error).
    pub failed: bool,
}

impl OdeSystem for NLinkOde {
    fn dim(&self) -> usize {
        2 * self.model.links
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.model.links;
        dx[..n].copy_from_slice(&x[n..]);
        match self.model.accelerations(x, &self.inputs) {
            Ok(a) => dx[n..].copy_from_slice(&a),
            Err(_) => {
                self.failed = true;
                dx.fill(f64::NAN);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::ode::{Dopri5, Integrator};
    use crate::physics::beam::cantilever_modes;

    fn first_freq_hz(p: &NLinkPendulum) -> f64 {
        crate::physics::first_frequency_hz(&p.linear_ss().unwrap()).unwrap()
    }

    #[test]
    fn single_link_matches_its_closed_form() {
        let p = NLinkPendulum {
            links: 1,
            link_length_m: 0.12,
            link_mass_kg: 0.001,
            link_inertia_kg_m2: 1e-6,
            tip_mass_kg: 0.004,
            joint_stiffness_n_m_rad: 0.05,
            joint_damping_n_m_s_rad: 0.0,
            gravity_m_s2: 9.81,
        };
        // (m/4 + J/ℓ² + M)ℓ² q̈ + (K + gℓ(m/2 + M)) q = 0.
        let l: f64 = 0.12;
        let inertia = (0.001 / 4.0 + 1e-6 / (l * l) + 0.004) * l * l;
        let stiff = 0.05 + 9.81 * l * (0.0005 + 0.004);
        let f = (stiff / inertia).sqrt() / std::f64::consts::TAU;
        assert!((first_freq_hz(&p) - f).abs() < 1e-10 * f);
    }

    #[test]
    fn one_moving_link_is_the_thesis_two_link_pendulum() {
        // Section 3.1.4's "two-link pendulum" is one clamped link and one moving link with its
        // centre of mass at p = l/2, inertia J, tip mass m_t, spring K, damper B and a control
        // torque. Eq 3.11: θ̈ = (−Kθ − Bθ̇ + τ − m g p sin θ − m_t g l sin θ)/(J + m p² + m_t l²).
        let (m, l, jj, mt, k, b, g) = (2e-4, 0.12, 3e-7, 0.004, 0.02, 1e-5, 9.81);
        let p = NLinkPendulum {
            links: 1,
            link_length_m: l,
            link_mass_kg: m,
            link_inertia_kg_m2: jj,
            tip_mass_kg: mt,
            joint_stiffness_n_m_rad: k,
            joint_damping_n_m_s_rad: b,
            gravity_m_s2: g,
        };
        let pc = l / 2.0;
        let tau = 1e-4;
        for (th, thd) in [(0.0, 0.0), (0.3, -0.2), (-1.1, 2.0)] {
            let u = NLinkInputs {
                tip_torque_n_m: tau,
                ..Default::default()
            };
            let ours = p.accelerations(&[th, thd], &u).unwrap()[0];
            let eq_3_11 = (-k * th - b * thd + tau - m * g * pc * th.sin() - mt * g * l * th.sin())
                / (jj + m * pc * pc + mt * l * l);
            assert!(
                (ours - eq_3_11).abs() <= 1e-12 * eq_3_11.abs().max(1.0),
                "{ours} vs {eq_3_11}"
            );
        }
        // Eq 3.13, linearised: [m p² + m_t l² + J] θ̈ + B θ̇ + [K + m g p + m_t g l] θ = τ.
        let (mm, d, kk) = p.linear_matrices();
        assert!((mm[(0, 0)] - (m * pc * pc + mt * l * l + jj)).abs() < 1e-18);
        assert!((d[(0, 0)] - b).abs() < 1e-18);
        assert!((kk[(0, 0)] - (k + m * g * pc + mt * g * l)).abs() < 1e-15);
    }

    #[test]
    fn two_moving_links_are_the_thesis_three_link_pendulum() {
        // Appendix B.2.1's "three-link pendulum": a clamped link and two moving ones, centres of
        // mass at p = l/2, inertia J, tip mass m_t, equal springs K and dampers B, and a control
        // torque τ_c on the last link. The printed nonlinear eqs B.32–B.33 carry sign slips that
        // their own dissipation (B.30) and linearisation (B.34) contradict: B.32 has +Bθ̇₁ −
        // B(θ̇₂ − θ̇₁) on the right (∂E_d/∂θ̇₁ = Bθ̇₁ − B(θ̇₂ − θ̇₁) must be subtracted), and
        // B.33 ends in τ_c θ₂ where the force vector Q = [0, 1] gives τ_c. Checked here with
        // those slips corrected; the printed linear M, D, K are used as they stand.
        let (m, l, jj, mt, k, b, g) = (2e-4, 0.06, 1e-7, 0.004, 0.03, 2e-5, 9.81);
        let p = NLinkPendulum {
            links: 2,
            link_length_m: l,
            link_mass_kg: m,
            link_inertia_kg_m2: jj,
            tip_mass_kg: mt,
            joint_stiffness_n_m_rad: k,
            joint_damping_n_m_s_rad: b,
            gravity_m_s2: g,
        };
        let pc = l / 2.0;
        let c = m * l * pc + mt * l * l;
        let m11 = m * pc * pc + m * l * l + mt * l * l + jj;
        let m22 = m * pc * pc + mt * l * l + jj;
        let tau = 2e-4;
        let u = NLinkInputs {
            tip_torque_n_m: tau,
            ..Default::default()
        };
        for x in [
            [0.0, 0.0, 0.0, 0.0],
            [0.2, -0.4, 1.5, -0.7],
            [-1.0, 0.6, -2.0, 3.0],
        ] {
            let (t1, t2, w1, w2) = (x[0], x[1], x[2], x[3]);
            let ours = p.accelerations(&x, &u).unwrap();
            // B.32 and B.33 as M(θ)θ̈ = r.
            let r1 = c * w2 * w2 * (t2 - t1).sin() - k * t1 + k * (t2 - t1) - b * w1
                + b * (w2 - w1)
                - m * g * pc * t1.sin()
                - m * g * l * t1.sin()
                - mt * g * l * t1.sin();
            let r2 = -c * w1 * w1 * (t2 - t1).sin()
                - k * (t2 - t1)
                - b * (w2 - w1)
                - m * g * pc * t2.sin()
                - mt * g * l * t2.sin()
                + tau;
            let mq = nalgebra::Matrix2::new(m11, c * (t2 - t1).cos(), c * (t2 - t1).cos(), m22);
            let want = mq.lu().solve(&nalgebra::Vector2::new(r1, r2)).unwrap();
            for i in 0..2 {
                assert!(
                    (ours[i] - want[i]).abs() <= 1e-10 * want[i].abs().max(1.0),
                    "θ̈{}: {} vs {}",
                    i + 1,
                    ours[i],
                    want[i]
                );
            }
        }
        // The linearised matrices printed after B.35.
        let (mm, d, kk) = p.linear_matrices();
        let printed_m = [[m11, c], [c, m22]];
        let printed_d = [[2.0 * b, -b], [-b, b]];
        let printed_k = [
            [2.0 * k + g * l * (m + mt) + m * g * pc, -k],
            [-k, k + m * pc * g + mt * g * l],
        ];
        for i in 0..2 {
            for j in 0..2 {
                assert!((mm[(i, j)] - printed_m[i][j]).abs() <= 1e-15 * m11);
                assert!((d[(i, j)] - printed_d[i][j]).abs() <= 1e-15 * b);
                assert!((kk[(i, j)] - printed_k[i][j]).abs() <= 1e-14 * printed_k[0][0]);
            }
        }
    }

    /// The Lagrangian built independently from the positions of every mass point (link centres
    /// and the tip), for checking the closed-form equations of motion at any N.
    fn lagrangian_from_points(p: &NLinkPendulum, q: &[f64], qd: &[f64], u: &NLinkInputs) -> f64 {
        let n = p.links;
        let l = p.link_length_m;
        let (mut x_joint, mut y_joint, mut vx_joint, mut vy_joint) = (0.0, 0.0, 0.0, 0.0);
        let (mut t, mut v) = (0.0, 0.0);
        for i in 0..n {
            let (s, c) = q[i].sin_cos();
            // Centre of link i (y measured downward from the clamp).
            let (xc, yc) = (x_joint + 0.5 * l * s, y_joint + 0.5 * l * c);
            let (vxc, vyc) = (
                vx_joint + 0.5 * l * c * qd[i],
                vy_joint - 0.5 * l * s * qd[i],
            );
            t += 0.5 * p.link_mass_kg * (vxc * vxc + vyc * vyc)
                + 0.5 * p.link_inertia_kg_m2 * qd[i] * qd[i];
            // Gravity and the frame's acceleration a (a horizontal pseudo-force −m·a).
            v -= p.link_mass_kg * (p.gravity_m_s2 * yc - u.frame_accel_m_s2 * xc);
            x_joint += l * s;
            y_joint += l * c;
            vx_joint += l * c * qd[i];
            vy_joint -= l * s * qd[i];
            let prev = if i == 0 { 0.0 } else { q[i - 1] };
            v += 0.5 * p.joint_stiffness_n_m_rad * (q[i] - prev).powi(2);
            let _ = xc;
        }
        t += 0.5 * p.tip_mass_kg * (vx_joint * vx_joint + vy_joint * vy_joint);
        v -= p.tip_mass_kg * (p.gravity_m_s2 * y_joint - u.frame_accel_m_s2 * x_joint);
        // The tip force does work F·x_tip and the torque τ·q_last.
        v -= u.tip_force_n * x_joint + u.tip_torque_n_m * q[n - 1];
        t - v
    }

    #[test]
    fn equations_of_motion_follow_from_the_lagrangian() {
        // For N = 3 and 4 (B.2.1 derives no more than two moving links): the closed-form q̈
        // must satisfy d/dt ∂L/∂q̇ − ∂L/∂q + ∂E_d/∂q̇ = 0 with L from the mass points' own
        // positions and E_d = ½B Σ(q̇ᵢ − q̇ᵢ₋₁)², every derivative by central differences.
        for n in [3usize, 4] {
            let p = NLinkPendulum {
                links: n,
                link_length_m: 0.04,
                link_mass_kg: 1.5e-4,
                link_inertia_kg_m2: 2e-8,
                tip_mass_kg: 0.004,
                joint_stiffness_n_m_rad: 0.05,
                joint_damping_n_m_s_rad: 3e-5,
                gravity_m_s2: 9.81,
            };
            let u = NLinkInputs {
                tip_force_n: 0.01,
                tip_torque_n_m: 1e-4,
                frame_accel_m_s2: 0.7,
            };
            let q: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64 + 1.0).sin()).collect();
            let qd: Vec<f64> = (0..n).map(|i| 1.2 * (2.0 * i as f64 + 0.5).cos()).collect();
            let mut x = q.clone();
            x.extend_from_slice(&qd);
            let qdd = p.accelerations(&x, &u).unwrap();
            let h = 1e-3;
            let lag = |q: &[f64], qd: &[f64]| lagrangian_from_points(&p, q, qd, &u);
            // ∂L/∂q̇ᵢ as a function of (q, q̇).
            let dl_dqd = |q: &[f64], qd: &[f64], i: usize| {
                let (mut a, mut b) = (qd.to_vec(), qd.to_vec());
                a[i] += h;
                b[i] -= h;
                (lag(q, &a) - lag(q, &b)) / (2.0 * h)
            };
            for i in 0..n {
                // d/dt along the motion: Σⱼ ∂²L/∂q̇ᵢ∂qⱼ q̇ⱼ + ∂²L/∂q̇ᵢ∂q̇ⱼ q̈ⱼ.
                let mut ddt = 0.0;
                for j in 0..n {
                    let (mut qa, mut qb) = (q.clone(), q.clone());
                    qa[j] += h;
                    qb[j] -= h;
                    ddt += (dl_dqd(&qa, &qd, i) - dl_dqd(&qb, &qd, i)) / (2.0 * h) * qd[j];
                    let (mut va, mut vb) = (qd.clone(), qd.clone());
                    va[j] += h;
                    vb[j] -= h;
                    ddt += (dl_dqd(&q, &va, i) - dl_dqd(&q, &vb, i)) / (2.0 * h) * qdd[j];
                }
                let (mut qa, mut qb) = (q.clone(), q.clone());
                qa[i] += h;
                qb[i] -= h;
                let dl_dq = (lag(&qa, &qd) - lag(&qb, &qd)) / (2.0 * h);
                let b = p.joint_damping_n_m_s_rad;
                let mut diss = b * (qd[i] - if i == 0 { 0.0 } else { qd[i - 1] });
                if i + 1 < n {
                    diss -= b * (qd[i + 1] - qd[i]);
                }
                let residual = ddt - dl_dq + diss;
                let scale = dl_dq.abs().max(ddt.abs()).max(1e-6);
                assert!(
                    residual.abs() <= 1e-5 * scale,
                    "N = {n}, equation {i}: residual {residual:e} (scale {scale:e})"
                );
            }
        }
    }

    #[test]
    fn linearisation_matches_the_nonlinear_jacobian() {
        let props = BeamProperties::thesis_table_5_1();
        let p = NLinkPendulum::from_beam(&props, 3, 1e-5, 9.81).unwrap();
        let ss = p.linear_ss().unwrap();
        let n = 3;
        let h = 1e-7;
        let zero = NLinkInputs::default();
        for k in 0..2 * n {
            let mut xp = vec![0.0; 2 * n];
            let mut xm = vec![0.0; 2 * n];
            xp[k] = h;
            xm[k] = -h;
            let ap = p.accelerations(&xp, &zero).unwrap();
            let am = p.accelerations(&xm, &zero).unwrap();
            for i in 0..n {
                let fd = (ap[i] - am[i]) / (2.0 * h);
                let lin = ss.a()[(n + i, k)];
                assert!(
                    (fd - lin).abs() <= 1e-5 * lin.abs().max(1.0),
                    "∂q̈{i}/∂x{k}: {fd} vs {lin}"
                );
            }
        }
        // Input columns: a small tip force and frame acceleration.
        let u = NLinkInputs {
            tip_force_n: 1e-6,
            ..Default::default()
        };
        let a = p.accelerations(&[0.0; 6], &u).unwrap();
        for (i, ai) in a.iter().enumerate() {
            let b = ss.b()[(n + i, 0)];
            assert!((ai / 1e-6 - b).abs() <= 1e-6 * b.abs().max(1.0));
        }
    }

    #[test]
    fn undamped_model_conserves_energy() {
        // Start in the first mode's shape (inverse iteration on K⁻¹M), 5 mm at the tip, so the
        // step size follows the physics that is excited; the string's high modes are stiff.
        let props = BeamProperties::thesis_table_5_1();
        let p = NLinkPendulum::from_beam(&props, 3, 0.0, 9.81).unwrap();
        let (m, _, k) = p.linear_matrices();
        let lu = k.lu();
        let mut v = DVector::from_element(3, 1.0);
        for _ in 0..50 {
            v = lu.solve(&(&m * &v)).unwrap();
            v /= v.norm();
        }
        let tip = p.link_length_m * v.sum();
        let q0: Vec<f64> = v.iter().map(|x| x * 0.005 / tip).collect();
        let mut x = [q0.clone(), vec![0.0; 3]].concat();
        let mut ode = NLinkOde {
            model: p,
            inputs: NLinkInputs::default(),
            failed: false,
        };
        let e0 = p.energy_j(&x);
        let mut solver = Dopri5::new(1e-10, 1e-14, 6).unwrap();
        let stats = solver
            .integrate(&mut ode, 0.0, &mut x, 10.0, None, &mut |_, _| {})
            .unwrap();
        // Energy measured from the rest state, whose potential is not zero.
        let rest = p.energy_j(&[0.0; 6]);
        let drift = (p.energy_j(&x) - e0).abs() / (e0 - rest).abs();
        assert!(
            drift <= 1e-6,
            "energy drift {drift:e} after {} steps",
            stats.accepted
        );
        assert!(!ode.failed);
    }

    #[test]
    fn static_tip_stiffness_is_the_beams() {
        let props = BeamProperties::thesis_table_5_1();
        for n in [1, 3, 10] {
            let p = NLinkPendulum::from_beam(&props, n, 0.0, 0.0).unwrap();
            let (_, _, k) = p.linear_matrices();
            let q = k
                .lu()
                .solve(&DVector::from_element(n, p.link_length_m))
                .unwrap();
            let tip = p.link_length_m * q.sum();
            let want = 1.0 / props.static_tip_stiffness_n_m();
            assert!(
                (tip - want).abs() < 1e-12 * want,
                "N = {n}: {tip} vs {want}"
            );
        }
    }

    #[test]
    fn links_converge_towards_euler_bernoulli() {
        // No gravity, so the reference is the cantilever with the 4 g tip mass.
        let props = BeamProperties::thesis_table_5_1();
        let eb = cantilever_modes(&props, 1).unwrap()[0].freq_hz;
        let mut last_err = f64::INFINITY;
        for n in [1, 2, 4, 8, 16, 32] {
            let p = NLinkPendulum::from_beam(&props, n, 0.0, 0.0).unwrap();
            let err = ((first_freq_hz(&p) - eb) / eb).abs();
            assert!(
                err < last_err,
                "N = {n}: error {err} did not shrink from {last_err}"
            );
            last_err = err;
        }
        assert!(
            last_err < 0.01,
            "32 links still {last_err} from Euler–Bernoulli"
        );
    }
}
