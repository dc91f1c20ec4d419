//! Torque build-up: a first-order lag `tau_e x' = d - x` on the delayed
//! request `d`, integrated exactly.
//!
//! `d` is piecewise constant (it changes only when a request is released), so
//! on each segment `x(t) = d + (x_s - d) exp(-(t - t_s) / tau_e)` from the
//! segment's start `(t_s, x_s)`. The state is that segment; the torque at any
//! time is evaluated from it, so it does not depend on how the caller steps
//! (no ODE solver, no step-size error), and the segment starts are computed at
//! release instants only.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueBuildUp {
    /// Start of the current segment: the last release instant [s].
    pub segment_start: f64,
    /// Torque at the segment's start [N·m].
    pub start_torque: f64,
    /// Delayed request the torque tends to [N·m].
    pub target: f64,
}

impl TorqueBuildUp {
    /// Settled at `torque` at time `t`.
    pub fn settled(t: f64, torque: f64) -> TorqueBuildUp {
        TorqueBuildUp { segment_start: t, start_torque: torque, target: torque }
    }

    /// Torque at `t >= segment_start` for the time constant `tau` [N·m];
    /// `tau = 0` follows the target at once.
    pub fn torque_at(&self, t: f64, tau: f64) -> f64 {
        if tau == 0.0 {
            return self.target;
        }
        let decay = (-(t - self.segment_start) / tau).exp();
        self.target + (self.start_torque - self.target) * decay
    }

    /// A new delayed request `target` from time `t` on.
    pub fn retarget(&mut self, t: f64, target: f64, tau: f64) {
        self.start_torque = self.torque_at(t, tau);
        self.segment_start = t;
        self.target = target;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_response_is_the_exponential_and_continues_across_segments() {
        let tau = 0.005;
        let mut lag = TorqueBuildUp::settled(0.0, -20.0);
        lag.retarget(0.1, 80.0, tau);
        assert_eq!(lag.torque_at(0.1, tau), -20.0);
        let at = |t: f64| 80.0 - 100.0 * (-(t - 0.1) / tau).exp();
        for t in [0.1001, 0.105, 0.12] {
            assert!((lag.torque_at(t, tau) - at(t)).abs() < 1e-13);
        }
        // Retargeting to the same value changes nothing beyond rounding
        // (exp(a) exp(b) against exp(a + b): a few ulps of 100 N·m).
        let mut split = lag;
        split.retarget(0.103, 80.0, tau);
        assert!((split.torque_at(0.11, tau) - lag.torque_at(0.11, tau)).abs() < 1e-13);
    }

    #[test]
    fn no_lag_follows_the_target() {
        let mut lag = TorqueBuildUp::settled(0.0, 1.0);
        lag.retarget(0.5, 2.0, 0.0);
        assert_eq!(lag.torque_at(0.5, 0.0), 2.0);
    }
}
