//! Lash-zone torque shaping: a rate limiter on the demand whose rate depends
//! on where the shaped torque is (feed-forward, open loop).
//!
//! The band `[offset - w, offset + w]` is around the engine torque at which
//! the driveline torque changes sign (`offset`, the drag the engine overcomes
//! first); the ECU sees no shaft torque, so the band is on the torque it
//! commands itself, the shaped demand (the damping correction is left out, so
//! the surge loop does not toggle the band). Rates:
//! - inside the band: `rate_band` (slow: the lashes close gently);
//! - for `post_band_duration` after leaving it: `rate_post_band`;
//! - otherwise: `rate_fast`.
//!
//! Between task instants the shaped torque moves as a continuous-time rate
//! limiter with those rates, and the task takes its value after one period:
//! a period that crosses a band edge spends at each rate exactly the time the
//! distance needs, so no task jumps across the band at the fast rate.

/// The shaping calibration (all tunable).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapingSettings {
    /// Band centre [N·m].
    pub offset: f64,
    /// Band half-width [N·m].
    pub half_width: f64,
    /// Rates outside the band, inside it and just after it [N·m/s].
    pub rate_fast: f64,
    pub rate_band: f64,
    pub rate_post_band: f64,
    /// How long the post-band rate lasts after leaving the band [s].
    pub post_band_duration: f64,
}

impl ShapingSettings {
    fn lower_edge(&self) -> f64 {
        self.offset - self.half_width
    }
    fn upper_edge(&self) -> f64 {
        self.offset + self.half_width
    }
}

/// The shaper's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LashZoneShaper {
    /// Shaped torque [N·m].
    pub value: f64,
    /// Time left at the post-band rate [s]; zero when it does not apply.
    pub post_band_left: f64,
}

/// A period holds at most: reach the band, cross it, leave it, end of the
/// post-band time, reach the target; the bound only guards the loop.
const MAX_SEGMENTS: usize = 8;

impl LashZoneShaper {
    /// Settled at `value`.
    pub fn settled(value: f64) -> LashZoneShaper {
        LashZoneShaper { value, post_band_left: 0.0 }
    }

    /// Follows `target` directly (shaping off).
    pub fn bypass(&mut self, target: f64) {
        *self = LashZoneShaper::settled(target);
    }

    /// Moves towards `target` for `duration` seconds.
    pub fn advance(&mut self, target: f64, duration: f64, s: &ShapingSettings) {
        self.post_band_left = self.post_band_left.min(s.post_band_duration);
        let (lo, hi) = (s.lower_edge(), s.upper_edge());
        let mut left = duration;
        for _ in 0..MAX_SEGMENTS {
            if left <= 0.0 {
                break;
            }
            let x = self.value;
            if x == target {
                if !(lo..=hi).contains(&x) {
                    self.post_band_left = (self.post_band_left - left).max(0.0);
                }
                break;
            }
            let up = target > x;
            let in_band = (lo..=hi).contains(&x);
            let leaving = in_band && ((up && x == hi) || (!up && x == lo));
            if leaving {
                self.post_band_left = s.post_band_duration;
            }
            // The rate of this segment, the point where it would change (a band
            // edge ahead), and the time after which it changes (end of post-band).
            let (rate, edge, time_limit) = if in_band && !leaving {
                self.post_band_left = 0.0;
                (s.rate_band, Some(if up { hi } else { lo }), f64::INFINITY)
            } else {
                let edge_ahead = if up && x < lo {
                    Some(lo)
                } else if !up && x > hi {
                    Some(hi)
                } else {
                    None
                };
                if self.post_band_left > 0.0 {
                    (s.rate_post_band, edge_ahead, self.post_band_left)
                } else {
                    (s.rate_fast, edge_ahead, f64::INFINITY)
                }
            };
            let stop = match edge {
                Some(e) if up => e.min(target),
                Some(e) => e.max(target),
                None => target,
            };
            let needed = (stop - x).abs() / rate;
            let dt = needed.min(left).min(time_limit);
            self.value = if dt == needed {
                stop
            } else if up {
                (x + rate * dt).min(stop)
            } else {
                (x - rate * dt).max(stop)
            };
            if time_limit.is_finite() {
                self.post_band_left = if dt == time_limit { 0.0 } else { (self.post_band_left - dt).max(0.0) };
            }
            left = if dt == left { 0.0 } else { left - dt };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> ShapingSettings {
        ShapingSettings {
            offset: 3.0,
            half_width: 10.0,
            rate_fast: 3000.0,
            rate_band: 300.0,
            rate_post_band: 1000.0,
            post_band_duration: 0.05,
        }
    }

    #[test]
    fn a_period_crossing_the_band_edge_spends_the_right_time_at_each_rate() {
        // From -20: 13 N·m to the edge at 3000 N·m/s take 13/3000 s; the rest
        // of 10 ms goes at 300 N·m/s. Binary rounding: a few ulps.
        let mut sh = LashZoneShaper::settled(-20.0);
        sh.advance(80.0, 0.01, &settings());
        let expected = -7.0 + 300.0 * (0.01 - 13.0 / 3000.0);
        assert!((sh.value - expected).abs() < 1e-12, "{} vs {expected}", sh.value);
        assert_eq!(sh.post_band_left, 0.0);
    }

    #[test]
    fn leaving_the_band_starts_the_post_band_rate_in_either_direction() {
        for (start, target, edge) in [(12.0, 80.0, 13.0), (-6.0, -20.0, -7.0)] {
            let mut sh = LashZoneShaper::settled(start);
            sh.advance(target, 0.01, &settings());
            // 1 N·m in the band (1/300 s), then post-band for the rest.
            let rest = 0.01 - 1.0 / 300.0;
            let expected = edge + (target - edge).signum() * 1000.0 * rest;
            assert!((sh.value - expected).abs() < 1e-12, "{} vs {expected}", sh.value);
            assert!((sh.post_band_left - (0.05 - rest)).abs() < 1e-15);
        }
    }

    #[test]
    fn the_post_band_time_runs_out_mid_period() {
        let mut sh = LashZoneShaper { value: 40.0, post_band_left: 0.004 };
        sh.advance(100.0, 0.01, &settings());
        let expected = 40.0 + 1000.0 * 0.004 + 3000.0 * 0.006;
        assert!((sh.value - expected).abs() < 1e-12);
        assert_eq!(sh.post_band_left, 0.0);
    }

    #[test]
    fn a_zero_width_band_is_a_point_crossed_into_the_post_band_rate() {
        let s = ShapingSettings { half_width: 0.0, ..settings() };
        let mut sh = LashZoneShaper::settled(2.0);
        sh.advance(10.0, 0.002, &s);
        let expected = 3.0 + 1000.0 * (0.002 - 1.0 / 3000.0);
        assert!((sh.value - expected).abs() < 1e-12, "{}", sh.value);
    }

    #[test]
    fn reaching_the_target_stops_and_the_post_band_time_keeps_running() {
        let mut sh = LashZoneShaper { value: 20.0, post_band_left: 0.03 };
        sh.advance(21.0, 0.01, &settings());
        assert_eq!(sh.value, 21.0);
        assert!((sh.post_band_left - 0.02).abs() < 1e-15);
        let mut inside = LashZoneShaper::settled(0.0);
        inside.advance(1.0, 0.01, &settings());
        assert_eq!(inside.value, 1.0);
    }
}
