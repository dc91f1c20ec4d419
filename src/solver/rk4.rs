//! Classical fixed-step Runge–Kutta 4, the baseline the adaptive integrator is
//! measured against: no error control and no event location. Modes still have
//! to follow the state, so at every step end each switching function found on
//! the wrong side fires (lowest index first) through the system's own
//! `on_event`, until the modes agree with the state. A switching point inside a
//! step is thus seen up to one step late, and the stages of that step use the
//! old mode: the method drops to low order at every event.

use super::{HybridSystem, MAX_EVENTS, SolverError, Stats};

/// Bound on mode updates at one step end (each fires a different function or
/// the loop stops), so a faulty system cannot hang the integrator.
const MAX_SWITCHES_PER_STEP: u32 = 4 * MAX_EVENTS as u32;

#[derive(Clone, Debug, PartialEq)]
pub struct Rk4<const N: usize> {
    pub t: f64,
    pub y: [f64; N],
    /// Largest step [s]; each interval to a target time is split evenly.
    pub h: f64,
    pub stats: Stats,
    /// Step ends where a switching function still had the wrong sign right
    /// after firing: its mode change cannot agree with this state (a residual
    /// slip after stick/slip, which a located event would have avoided), so the
    /// mode is kept until the state moves on.
    pub unsettled: u64,
}

impl<const N: usize> Rk4<N> {
    pub fn new(t0: f64, y0: [f64; N], h: f64) -> Self {
        Rk4 { t: t0, y: y0, h, stats: Stats::default(), unsettled: 0 }
    }

    /// Integrates to exactly `t_end` in equal steps of at most `h`.
    pub fn advance<S: HybridSystem<N>>(&mut self, sys: &mut S, t_end: f64) -> Result<(), SolverError> {
        let span = t_end - self.t;
        if span <= 0.0 {
            return Ok(());
        }
        // Even split, tolerant of `span / h` landing a round-off above an integer.
        let n = ((span / self.h) * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let h = span / n as f64;
        let t0 = self.t;
        let (mut k1, mut k2, mut k3, mut k4, mut ys) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N], [0.0; N]);
        let mut g = [0.0; MAX_EVENTS];
        let mut signs = [0.0; MAX_EVENTS];
        for step in 1..=n {
            let (t, y) = (self.t, self.y);
            sys.rhs(t, &y, &mut k1);
            for i in 0..N {
                ys[i] = y[i] + 0.5 * h * k1[i];
            }
            sys.rhs(t + 0.5 * h, &ys, &mut k2);
            for i in 0..N {
                ys[i] = y[i] + 0.5 * h * k2[i];
            }
            sys.rhs(t + 0.5 * h, &ys, &mut k3);
            for i in 0..N {
                ys[i] = y[i] + h * k3[i];
            }
            sys.rhs(t + h, &ys, &mut k4);
            self.stats.rhs_evaluations += 4;
            for i in 0..N {
                self.y[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            // Time from the interval start, so the last step ends on `t_end` exactly.
            self.t = if step == n { t_end } else { t0 + step as f64 * h };
            self.stats.accepted_steps += 1;
            if !self.y.iter().all(|v| v.is_finite()) {
                return Err(SolverError::NonFinite { t: self.t });
            }
            let n_events = sys.event_count();
            if n_events > 0 {
                let mut switches = 0;
                let mut last = None;
                loop {
                    sys.expected_signs(self.t, &self.y, &mut signs);
                    sys.events(self.t, &self.y, &mut g);
                    let Some(j) = (0..n_events).find(|&j| g[j] * signs[j] < 0.0) else { break };
                    if last == Some(j) || switches == MAX_SWITCHES_PER_STEP {
                        self.unsettled += 1;
                        break;
                    }
                    sys.on_event(self.t, &self.y, j);
                    self.stats.events += 1;
                    switches += 1;
                    last = Some(j);
                }
            }
            sys.on_step(self.t, &self.y);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Oscillator;
    impl HybridSystem<2> for Oscillator {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
        fn error_scale(&self, _i: usize) -> f64 {
            1.0
        }
    }

    #[test]
    fn fourth_order_on_a_smooth_problem() {
        let err = |h: f64| {
            let mut s = Rk4::new(0.0, [1.0, 0.0], h);
            s.advance(&mut Oscillator, 2.0).unwrap();
            assert_eq!(s.t, 2.0);
            (s.y[0] - 2f64.cos()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((12.0..20.0).contains(&ratio), "{ratio}");
    }

    /// A ball bouncing off a floor whose contact is a mode: the mode must follow.
    struct Bounce {
        contact: bool,
    }
    impl HybridSystem<2> for Bounce {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = if self.contact { -1e4 * y[0] } else { -9.81 };
        }
        fn event_count(&self) -> usize {
            1
        }
        fn events(&self, _t: f64, y: &[f64; 2], g: &mut [f64; MAX_EVENTS]) {
            g[0] = y[0];
        }
        fn expected_signs(&self, _t: f64, _y: &[f64; 2], s: &mut [f64; MAX_EVENTS]) {
            s[0] = if self.contact { -1.0 } else { 1.0 };
        }
        fn on_event(&mut self, _t: f64, _y: &[f64; 2], _i: usize) {
            self.contact = !self.contact;
        }
        fn error_scale(&self, _i: usize) -> f64 {
            1.0
        }
    }

    #[test]
    fn modes_follow_the_state_at_step_ends() {
        let mut ball = Bounce { contact: false };
        let mut s = Rk4::new(0.0, [1.0, 0.0], 1e-4);
        s.advance(&mut ball, 0.7).unwrap();
        // Falls 1 m in 0.45 s, spends 31 ms on the floor, rises again.
        assert_eq!(s.stats.events, 2);
        assert!(!ball.contact && s.y[1] > 0.0);
        assert_eq!(s.stats.rhs_evaluations, 4 * s.stats.accepted_steps);
    }
}
