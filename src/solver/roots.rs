//! Bracketed root location for switching functions (Illinois variant of regula falsi).

/// Finds `t` in `[a, b]` with `g(t) = 0`, given `ga = g(a)` and `gb = g(b)` of
/// opposite signs (`gb` non-zero). Returns the right end of the final bracket,
/// a point strictly on the far side of the crossing, so the switch has happened.
pub fn illinois(a: f64, ga: f64, b: f64, gb: f64, t_tol: f64, g: impl FnMut(f64) -> f64) -> f64 {
    illinois_within(a, ga, b, gb, t_tol, 100, g)
}

/// [`illinois`] with at most `budget` evaluations of `g`: where a bounded cost
/// matters more than the last digits (the real-time mode), the bracket's far
/// end after the budget, still past the crossing.
pub fn illinois_within(
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
    t_tol: f64,
    budget: u32,
    mut g: impl FnMut(f64) -> f64,
) -> f64 {
    debug_assert!(ga * gb <= 0.0);
    let mut side = 0i8;
    for _ in 0..budget {
        if (b - a).abs() <= t_tol {
            break;
        }
        let mut t = (a * gb - b * ga) / (gb - ga);
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        let gt = g(t);
        // A zero counts as not yet crossed: when a step starts on the switching
        // surface (right after an event there), the crossing sought is the
        // next one, not the start.
        if gt != 0.0 && gt.signum() == gb.signum() {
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
    fn a_budget_bounds_the_evaluations_and_stays_past_the_root() {
        let mut calls = 0;
        let f = |t: f64| t * t * t - 0.3;
        let r = illinois_within(0.0, f(0.0), 1.0, f(1.0), 1e-14, 5, |t| {
            calls += 1;
            f(t)
        });
        assert_eq!(calls, 5);
        assert!(f(r) > 0.0 && r - 0.3f64.cbrt() < 0.05, "{r}");
    }

    #[test]
    fn a_touch_at_the_start_is_not_the_crossing() {
        // g is zero at the start, dips below and crosses upward at t = 0.5.
        let f = |t: f64| t * (t - 0.5);
        let r = illinois(0.0, -f64::MIN_POSITIVE, 1.0, f(1.0), 1e-14, f);
        assert!((r - 0.5).abs() < 1e-13 && f(r) > 0.0, "{r}");
    }
}
