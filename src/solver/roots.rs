//! Bracketed root location for switching functions (Illinois variant of regula falsi).

/// Finds `t` in `[a, b]` with `g(t) = 0`, given `ga = g(a)` and `gb = g(b)` of
/// opposite signs. Returns the right end of the final bracket, i.e. a point on
/// the far side of the crossing (or on it), so that the switch has happened.
pub fn illinois(mut a: f64, mut ga: f64, mut b: f64, mut gb: f64, t_tol: f64, mut g: impl FnMut(f64) -> f64) -> f64 {
    debug_assert!(ga * gb <= 0.0);
    let mut side = 0i8;
    for _ in 0..100 {
        if (b - a).abs() <= t_tol {
            break;
        }
        let mut t = (a * gb - b * ga) / (gb - ga);
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        let gt = g(t);
        if gt == 0.0 {
            return t;
        }
        if gt.signum() == gb.signum() {
            b = t;
            gb = gt;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = t;
            ga = gt;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_cubic_root_from_the_far_side() {
        let f = |t: f64| t * t * t - 0.3;
        let r = illinois(0.0, f(0.0), 1.0, f(1.0), 1e-14, f);
        assert!((r - 0.3f64.cbrt()).abs() < 1e-13);
        assert!(f(r) >= 0.0);
    }

    #[test]
    fn handles_a_root_at_the_end() {
        let f = |t: f64| t - 1.0;
        assert_eq!(illinois(0.0, -1.0, 1.0, 0.0, 1e-14, f), 1.0);
    }
}
