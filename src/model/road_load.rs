//! Road load at the wheels (paper eq. 8): `T_D4 = r_w (F_roll + F_aero + F_grade) + T_brake`.
//!
//! Rolling resistance and the brake oppose the wheel's rotation and fade out
//! continuously below 0.1 m/s (a `tanh`), so the law has no jump at standstill;
//! the grade force does not depend on the direction of travel.

use super::drag::fade;
use super::params::GRAVITY;

/// The vehicle and road data the load depends on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Road {
    pub enabled: bool,
    pub mass: f64,
    pub tyre_radius: f64,
    pub rolling_coefficient: f64,
    pub drag_area: f64,
    pub air_density: f64,
    /// Grade angle, positive uphill [rad].
    pub grade: f64,
    pub brake_torque: f64,
}

/// The road-load law with its constant parts worked out once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadLoad {
    enabled: bool,
    tyre_radius: f64,
    rolling_force: f64,
    grade_force: f64,
    aero_coefficient: f64,
    brake_torque: f64,
}

/// Vehicle speed below which rolling resistance and brake fade out [m/s].
const STANDSTILL_SPEED: f64 = 0.1;

impl RoadLoad {
    pub fn new(r: &Road) -> Self {
        let weight = r.mass * GRAVITY;
        RoadLoad {
            enabled: r.enabled,
            tyre_radius: r.tyre_radius,
            rolling_force: r.rolling_coefficient * weight * r.grade.cos(),
            grade_force: weight * r.grade.sin(),
            aero_coefficient: 0.5 * r.air_density * r.drag_area,
            brake_torque: r.brake_torque,
        }
    }

    /// Resisting torque at the wheels for a wheel speed [rad/s].
    #[inline]
    pub fn torque(&self, wheel_speed: f64) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let v = wheel_speed * self.tyre_radius;
        let dir = fade(v / STANDSTILL_SPEED);
        let force = self.rolling_force * dir + self.aero_coefficient * v * v.abs() + self.grade_force;
        self.tyre_radius * force + self.brake_torque * dir
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car() -> Road {
        Road {
            enabled: true,
            mass: 1400.0,
            tyre_radius: 0.3,
            rolling_coefficient: 0.012,
            drag_area: 0.65,
            air_density: 1.2,
            grade: 0.0,
            brake_torque: 0.0,
        }
    }

    #[test]
    fn value_at_54_kmh_by_hand() {
        // v = 15 m/s: rolling 0.012·1400·9.80665 = 164.75 N, aero ½·1.2·0.65·225 = 87.75 N
        let t = RoadLoad::new(&car()).torque(15.0 / 0.3);
        assert!((t - 0.3 * (164.7517 + 87.75)).abs() < 1e-3, "{t}");
    }

    #[test]
    fn grade_and_brake_add_and_switch_off() {
        let mut c = car();
        let flat = RoadLoad::new(&c).torque(50.0);
        c.grade = 0.05f64.atan();
        c.brake_torque = 100.0;
        let uphill = RoadLoad::new(&c).torque(50.0);
        assert!(uphill > flat + 100.0 + 0.3 * 1400.0 * 9.8 * 0.049);
        c.enabled = false;
        assert_eq!(RoadLoad::new(&c).torque(50.0), 0.0);
    }

    #[test]
    fn opposes_motion_and_is_continuous_at_rest() {
        let c = RoadLoad::new(&car());
        assert!(c.torque(-50.0) < 0.0);
        assert!(c.torque(1e-9).abs() < 1e-3);
    }
}
