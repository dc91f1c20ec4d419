//! Lash (dead-zone) element: hub splines and gear pairs with backlash (paper eq. 24–28).
//!
//! `b` is half the total free play. The exact law is
//! `f(d, b) = d − b` for `d > b`, `0` for `|d| ≤ b`, `d + b` for `d < −b`;
//! the load is `k f(d, b)`. The smoothed law replaces each `sign` by `xi` with the
//! argument normalised by `b`, so `sigma` is dimensionless and the same for every
//! element whatever its unit (rad or m).

use super::smoothing::xi;

/// Which flank is in contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Contact {
    /// `d < −b`: driven (coast) flank.
    Coast = -1,
    /// `|d| ≤ b`: travelling through the clearance.
    Free = 0,
    /// `d > b`: driving flank.
    Drive = 1,
}

impl Contact {
    pub fn as_i32(self) -> i32 {
        self as i32
    }
    pub fn from_i32(v: i32) -> Option<Contact> {
        match v {
            -1 => Some(Contact::Coast),
            0 => Some(Contact::Free),
            1 => Some(Contact::Drive),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lash {
    /// Contact stiffness (N·m/rad or N/m).
    pub stiffness: f64,
    /// Half the free play (rad or m), `>= 0`.
    pub half_play: f64,
}

impl Lash {
    /// Contact state of a relative displacement (a point exactly on a flank is free).
    pub fn contact_of(&self, d: f64) -> Contact {
        if d > self.half_play {
            Contact::Drive
        } else if d < -self.half_play {
            Contact::Coast
        } else {
            Contact::Free
        }
    }

    /// Exact load with the contact state given (held fixed between located
    /// switching points, so the law stays linear inside an integration step).
    #[inline]
    pub fn load_in(&self, d: f64, contact: Contact) -> f64 {
        match contact {
            Contact::Drive => self.stiffness * (d - self.half_play),
            Contact::Free => 0.0,
            Contact::Coast => self.stiffness * (d + self.half_play),
        }
    }

    /// Exact load, contact state taken from `d`.
    #[inline]
    pub fn load(&self, d: f64) -> f64 {
        self.load_in(d, self.contact_of(d))
    }

    /// The paper's smoothed load
    /// `k ½[(d − b)(1 + xi(d − b)) + (d + b)(1 − xi(d + b))]`.
    #[inline]
    pub fn load_smoothed(&self, d: f64, sigma: f64) -> f64 {
        let b = self.half_play;
        if b == 0.0 {
            return self.stiffness * d;
        }
        let s = sigma / b;
        0.5 * self.stiffness * ((d - b) * (1.0 + xi(d - b, s)) + (d + b) * (1.0 - xi(d + b, s)))
    }

    /// Relative displacement at which the exact law carries `load`
    /// (on the loaded flank; zero load sits in the middle of the clearance).
    pub fn displacement_for(&self, load: f64) -> f64 {
        if load > 0.0 {
            self.half_play + load / self.stiffness
        } else if load < 0.0 {
            -self.half_play + load / self.stiffness
        } else {
            0.0
        }
    }

    /// Elastic energy stored in contact, `½ k (|d| − b)²` beyond the clearance.
    pub fn energy(&self, d: f64) -> f64 {
        let pen = (d.abs() - self.half_play).max(0.0);
        0.5 * self.stiffness * pen * pen
    }

    /// Switching functions of the exact law: zero on each flank.
    #[inline]
    pub fn switching(&self, d: f64) -> [f64; 2] {
        [d - self.half_play, d + self.half_play]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LASH: Lash = Lash { stiffness: 1.0e4, half_play: 2.0e-3 };

    #[test]
    fn exact_law_is_the_dead_zone() {
        assert_eq!(LASH.load(0.0), 0.0);
        assert_eq!(LASH.load(1.9e-3), 0.0);
        assert_eq!(LASH.load(-2.0e-3), 0.0);
        assert!((LASH.load(3.0e-3) - 10.0).abs() < 1e-12);
        assert!((LASH.load(-3.0e-3) + 10.0).abs() < 1e-12);
    }

    #[test]
    fn exact_law_is_continuous_at_the_flanks() {
        for b in [LASH.half_play, -LASH.half_play] {
            let eps = 1e-12;
            assert!((LASH.load(b + eps) - LASH.load(b - eps)).abs() < 1e-7);
        }
    }

    #[test]
    fn smoothed_tends_to_exact_as_sigma_grows() {
        let points: Vec<f64> = (-40..=40).map(|i| i as f64 * 1e-4).collect();
        let mut last = f64::INFINITY;
        for sigma in [1e1, 1e2, 1e3, 1e4, 1e5] {
            let err = points
                .iter()
                .map(|&d| (LASH.load_smoothed(d, sigma) - LASH.load(d)).abs())
                .fold(0.0, f64::max);
            // The worst error sits at the flanks: k b (1/pi)·(1/sigma)·O(1); it must
            // shrink roughly tenfold with each decade of sigma.
            assert!(err < last / 5.0 || err < 1e-9, "sigma {sigma}: {err} vs {last}");
            last = err;
        }
        assert!(last < 1e-3 * LASH.stiffness * LASH.half_play);
    }

    #[test]
    fn energy_is_the_integral_of_the_load() {
        for d in [-5e-3, -2.5e-3, 0.0, 1e-3, 2.5e-3, 5e-3] {
            let h = 1e-7;
            let slope = (LASH.energy(d + h) - LASH.energy(d - h)) / (2.0 * h);
            // central difference of a piecewise quadratic: exact up to round-off
            assert!((slope - LASH.load(d)).abs() < 1e-6, "{d}");
        }
    }

    #[test]
    fn zero_lash_is_linear() {
        let l = Lash { stiffness: 5.0, half_play: 0.0 };
        assert_eq!(l.load(0.1), 0.5);
        assert_eq!(l.load_smoothed(-0.1, 1e5), -0.5);
    }

    #[test]
    fn displacement_inverts_the_law() {
        for load in [-50.0, -1e-3, 1e-3, 50.0] {
            assert!((LASH.load(LASH.displacement_for(load)) - load).abs() < 1e-9);
        }
    }
}
