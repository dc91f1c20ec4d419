//! Transaxle drag (churning and bearing losses), paper eq. 7, whose functions were
//! lost in extraction. The project's choice, smooth and documented:
//!
//! `T_Di = T_D0,i · g_Gamma(oil) · g_Omega(engine speed) · dir(body speed)`
//! - `g_Gamma = exp(−d (Gamma − Gamma_ref))`: oil viscosity falls roughly
//!   exponentially with temperature, so cold oil drags more;
//! - `g_Omega = a1 + a2 s + a3 s²`, `s = Omega_eng / Omega_ref`: a constant (bearing
//!   preload), a viscous and a churning part, normalised to 1 at the reference speed
//!   when `a1 + a2 + a3 = 1`;
//! - `dir(w) = tanh(w / 1 rad/s)`: drag opposes rotation and vanishes continuously
//!   at standstill instead of jumping.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransaxleDrag {
    pub reference_temperature: f64,
    pub temperature_coefficient: f64,
    pub reference_speed: f64,
    pub a1: f64,
    pub a2: f64,
    pub a3: f64,
}

/// Speed below which drag fades out [rad/s].
const STANDSTILL_SPEED: f64 = 1.0;

impl TransaxleDrag {
    pub fn temperature_factor(&self, oil_temperature: f64) -> f64 {
        (-self.temperature_coefficient * (oil_temperature - self.reference_temperature)).exp()
    }

    pub fn speed_factor(&self, engine_speed: f64) -> f64 {
        let s = engine_speed.abs() / self.reference_speed;
        self.a1 + self.a2 * s + self.a3 * s * s
    }

    /// Drag torque on a body turning at `body_speed`, opposing its rotation.
    #[inline]
    pub fn torque(reference_drag: f64, factor: f64, body_speed: f64) -> f64 {
        reference_drag * factor * fade(body_speed / STANDSTILL_SPEED)
    }
}

/// `tanh(x)`, skipping the call where it rounds to ±1 in double precision
/// (|x| > 19.1): the usual case of a turning shaft, on the hot path.
#[inline]
pub fn fade(x: f64) -> f64 {
    if x.abs() > 19.1 { x.signum() } else { x.tanh() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drag() -> TransaxleDrag {
        TransaxleDrag {
            reference_temperature: 353.15,
            temperature_coefficient: 0.02,
            reference_speed: 261.8,
            a1: 0.3,
            a2: 0.5,
            a3: 0.2,
        }
    }

    #[test]
    fn unit_factor_at_reference_conditions() {
        let d = drag();
        assert!((d.temperature_factor(353.15) * d.speed_factor(261.8) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn cold_oil_and_high_speed_drag_more() {
        let d = drag();
        // 40 K colder: exp(0.8) = 2.2255
        assert!((d.temperature_factor(313.15) - 0.8f64.exp()).abs() < 1e-12);
        // double speed: 0.3 + 1.0 + 0.8
        assert!((d.speed_factor(2.0 * 261.8) - 2.1).abs() < 1e-12);
    }

    #[test]
    fn fade_is_tanh() {
        for x in [-40.0, -19.2, -19.0, -1.0, 0.0, 0.3, 19.0, 19.2, 40.0] {
            assert_eq!(fade(x), f64::tanh(x), "{x}");
        }
    }

    #[test]
    fn drag_opposes_rotation_and_vanishes_at_rest() {
        assert!(TransaxleDrag::torque(2.0, 1.0, 100.0) > 1.999);
        assert!(TransaxleDrag::torque(2.0, 1.0, -100.0) < -1.999);
        assert_eq!(TransaxleDrag::torque(2.0, 1.0, 0.0), 0.0);
    }
}
