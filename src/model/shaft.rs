//! Torsionally elastic shaft without lash (the output shaft between its two
//! gears): a linear spring, with a damper in parallel under element damping.
//! Its coordinate is the twist `d = th_driving − th_driven` [rad].

use super::layout::Arms;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaft {
    /// Torsional stiffness [N·m/rad].
    pub stiffness: f64,
    /// Damper coefficient [N·m·s/rad]; zero without element damping.
    pub damping: f64,
}

impl Shaft {
    pub const ARMS: Arms = Arms::COAXIAL;

    pub fn new(stiffness: f64) -> Shaft {
        Shaft { stiffness, damping: 0.0 }
    }

    /// Elastic torque at twist `d`.
    #[inline]
    pub fn elastic(&self, d: f64) -> f64 {
        self.stiffness * d
    }

    /// The damper's torque at twist rate `v`.
    #[inline]
    pub fn damper(&self, v: f64) -> f64 {
        self.damping * v
    }

    /// Torque at twist `d` and twist rate `v` (the same in both contact models).
    pub fn load(&self, d: f64, v: f64) -> f64 {
        self.elastic(d) + self.damper(v)
    }

    /// Power the damper dissipates [W].
    pub fn damping_power(&self, v: f64) -> f64 {
        self.damping * v * v
    }

    /// Twist at which the shaft carries `load` at rest.
    pub fn displacement_for(&self, load: f64) -> f64 {
        load / self.stiffness
    }

    /// Elastic energy `½ k d²` [J].
    pub fn energy(&self, d: f64) -> f64 {
        0.5 * self.stiffness * d * d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shaft_is_a_spring_and_a_damper_in_parallel() {
        let s = Shaft { stiffness: 1e5, damping: 3.0 };
        assert_eq!(s.load(1e-3, 0.0), 100.0);
        assert_eq!(s.elastic(1e-3), 100.0);
        assert_eq!(s.load(1e-3, -2.0), 100.0 - 6.0);
        assert_eq!(Shaft::new(1e5).load(-1e-3, 7.0), -100.0);
        assert_eq!(s.damping_power(2.0), 12.0);
        assert!((s.load(s.displacement_for(-42.0), 0.0) + 42.0).abs() < 1e-12);
        // d/dd of the energy is the elastic torque (central difference of a quadratic)
        let h = 1e-6;
        assert!(((s.energy(2e-3 + h) - s.energy(2e-3 - h)) / (2.0 * h) - 200.0).abs() < 1e-6);
    }
}
