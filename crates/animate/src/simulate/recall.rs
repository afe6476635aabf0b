//! The kinematic recall force (thesis eq. 6.10) and its rotational analogue.
//!
//! Eq. 6.10 reads `F_r = k (x^a - x) - λ d/dt (x^a - x)`; with `λ > 0` that sign feeds energy
//! into the spring (a negative damping), while the text calls it a damped spring. We take the
//! damped spring: `F_r = k (x^a - x) + λ (v^a - v)`, and the torque
//! `τ_r = I_w (k' θ + λ' (ω^a - ω))` towards `R^a`, with `θ` the rotation vector of
//! `R^a R⁻¹` and `I_w` the cell's world inertia tensor.
//!
//! Gains per unit mass (and per unit inertia): `k = m ω₀²`, `λ = 2 ζ m ω₀` (`k' = ω₀²`,
//! `λ' = 2 ζ ω₀`), so every cell, small or large, answers as the same damped oscillator of
//! natural frequency `ω₀` and damping ratio `ζ`. Stability at the time step `dt`: the
//! engine's semi-implicit Euler keeps an undamped spring stable for `ω₀ dt < 2` and a damped
//! one for `ω₀ dt (ζ + sqrt(ζ² - 1)) < 2` (over-damped, `ζ > 1`) or about `2 ζ ω₀ dt < 2`;
//! the default `ζ = 1` (critical damping: no overshoot) and `ω₀ = 0.25 / dt` leave a margin
//! of 4 below both, and [`RecallGains::check`] refuses `ω₀ dt (ζ + sqrt(max(ζ² - 1, 0))) ≥ 1`.
//!
//! A held cell's recall also carries its weight and its acquired acceleration,
//! `F = F_r + m (a^a - g)` (feed-forwards the thesis does not print; `a^a` is the second
//! derivative of the acquired spline, [`super::acquired`]): a spring alone sags `g / ω₀²` under gravity, for the Fox (centimetres,
//! g = 981) 1.09 cm at the default `ω₀ = 30 /s` (dt = 1/120 s), half a cell of its 5000
//! (h = 2.3 cm), and the held cells would not follow their tracked poses (issue 19 asks for
//! 0.05 h); without `m a^a` it lags `a^a / ω₀²` behind a leg that accelerates.

use super::acquired::{shortest, CellTarget};
use glam::{DMat3, DQuat, DVec3};

/// The recall's natural frequency and damping ratio.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RecallGains {
    /// `ω₀` (radians per second).
    pub omega: f64,
    /// `ζ` (1: critical damping).
    pub zeta: f64,
}

impl RecallGains {
    /// The default for the time step `dt`: `ω₀ = 0.25 / dt`, `ζ = 1`.
    pub fn for_step(dt: f64) -> RecallGains {
        RecallGains {
            omega: 0.25 / dt,
            zeta: 1.0,
        }
    }

    /// Whether the gains are stable at `dt` with a margin (see the module docs): the
    /// problem, named, otherwise.
    pub fn check(&self, dt: f64) -> Result<(), String> {
        if !(self.omega.is_finite()
            && self.omega > 0.0
            && self.zeta.is_finite()
            && self.zeta >= 0.0)
        {
            return Err(format!(
                "recall gains omega {} and zeta {} must be positive numbers",
                self.omega, self.zeta
            ));
        }
        let fastest = self.omega * (self.zeta + (self.zeta * self.zeta - 1.0).max(0.0).sqrt());
        if fastest * dt >= 1.0 {
            return Err(format!(
                "recall gains omega {} zeta {} are unstable at the step {dt} s \
                 (omega dt (zeta + sqrt(zeta^2 - 1)) = {:.3} >= 1)",
                self.omega,
                self.zeta,
                fastest * dt
            ));
        }
        Ok(())
    }

    /// The recall force of eq. 6.10 (damped form) on a cell of mass `mass` at `position`
    /// moving at `velocity`.
    pub fn force(&self, mass: f64, target: &CellTarget, position: DVec3, velocity: DVec3) -> DVec3 {
        let k = mass * self.omega * self.omega;
        let lambda = 2.0 * self.zeta * mass * self.omega;
        k * (target.position - position) + lambda * (target.velocity - velocity)
    }

    /// The recall torque on a cell of world inertia `inertia` at `rotation` turning at
    /// `angular_velocity`.
    pub fn torque(
        &self,
        inertia: &DMat3,
        target: &CellTarget,
        rotation: DQuat,
        angular_velocity: DVec3,
    ) -> DVec3 {
        let (axis, angle) =
            shortest((target.rotation * rotation.conjugate()).normalize()).to_axis_angle();
        let theta = if angle.is_finite() {
            axis * angle
        } else {
            DVec3::ZERO
        };
        let spring = self.omega * self.omega * theta;
        let damper = 2.0 * self.zeta * self.omega * (target.angular_velocity - angular_velocity);
        *inertia * (spring + damper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_critically_damped_cell_settles_on_its_target_without_overshoot() {
        let dt = 1e-3;
        let g = RecallGains::for_step(dt);
        g.check(dt).unwrap();
        let target = CellTarget {
            position: DVec3::X,
            rotation: DQuat::IDENTITY,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            acceleration: DVec3::ZERO,
        };
        let (mut x, mut v, m) = (DVec3::ZERO, DVec3::ZERO, 3.0);
        let mut most: f64 = 0.0;
        for _ in 0..400 {
            v += g.force(m, &target, x, v) / m * dt;
            x += v * dt;
            most = most.max(x.x);
        }
        assert!((x - DVec3::X).length() < 1e-3, "{x:?}");
        assert!(most <= 1.0 + 1e-9, "overshoot to {most}");
        assert!(RecallGains {
            omega: 2.0 / dt,
            zeta: 1.0
        }
        .check(dt)
        .is_err());
        assert!(RecallGains {
            omega: -1.0,
            zeta: 1.0
        }
        .check(dt)
        .is_err());
    }

    #[test]
    fn the_torque_turns_towards_the_target() {
        let g = RecallGains {
            omega: 2.0,
            zeta: 0.0,
        };
        let target = CellTarget {
            position: DVec3::ZERO,
            rotation: DQuat::from_rotation_z(0.5),
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            acceleration: DVec3::ZERO,
        };
        let t = g.torque(&DMat3::IDENTITY, &target, DQuat::IDENTITY, DVec3::ZERO);
        assert!((t - DVec3::Z * 0.5 * 4.0).length() < 1e-12, "{t:?}");
    }
}
