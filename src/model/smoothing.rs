//! The paper's smooth replacement of `sign(x)`: `xi(x, sigma) = (2/pi) atan(sigma x)` (eq. 20).

use std::f64::consts::FRAC_2_PI;

/// `xi(x, sigma)`, tends to `sign(x)` as `sigma` grows.
#[inline]
pub fn xi(x: f64, sigma: f64) -> f64 {
    FRAC_2_PI * (sigma * x).atan()
}

/// Smoothed ramp `max(x, 0) ≈ x (1 + xi(x)) / 2`.
#[inline]
pub fn smooth_ramp(x: f64, sigma: f64) -> f64 {
    0.5 * x * (1.0 + xi(x, sigma))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xi_tends_to_sign() {
        for &x in &[-1.0, -1e-3, 1e-3, 1.0] {
            // |xi - sign| = (2/pi) atan(1/(sigma |x|)) <= 2/(pi sigma |x|)
            let err = (xi(x, 1e6) - f64::signum(x)).abs();
            assert!(err <= 2.0 / (std::f64::consts::PI * 1e6 * x.abs()) + 1e-15);
        }
        assert_eq!(xi(0.0, 1e5), 0.0);
    }

    #[test]
    fn ramp_is_continuous_and_tends_to_max() {
        assert_eq!(smooth_ramp(0.0, 10.0), 0.0);
        assert!((smooth_ramp(2.0, 1e6) - 2.0).abs() < 1e-6);
        assert!(smooth_ramp(-2.0, 1e6).abs() < 1e-6);
    }
}
