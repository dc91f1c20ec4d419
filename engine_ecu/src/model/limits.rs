//! Engine torque limits: motoring (closed throttle) and full load.
//!
//! Where the clamp sits: on the ECU's request, at the task instant, before the
//! combustion delay — as an ECU torque structure limits what it asks for to
//! what the engine can deliver. The driver demand is limited first (so the
//! shaping does not wind up beyond the engine's range), then the request
//! (shaped demand plus damping correction). The delay and the lag carry a
//! request within the limits to a torque within them (the lag's output is a
//! weighted mean of values inside), so the engine torque needs no clamp of its
//! own beyond one against rounding. Clamping after the lag instead would cut
//! the build-up exponential with a kink and make the rise time depend on how
//! far an unreachable request lay beyond the limit.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLimits {
    /// Motoring torque [N·m].
    pub min: f64,
    /// Full-load torque [N·m].
    pub max: f64,
}

impl TorqueLimits {
    /// `torque` within the limits, and whether it had to be moved.
    pub fn clamp(&self, torque: f64) -> (f64, bool) {
        let limited = torque.clamp(self.min, self.max);
        (limited, limited != torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_passes_outside_is_clamped_and_said_so() {
        let l = TorqueLimits { min: -40.0, max: 150.0 };
        assert_eq!(l.clamp(80.0), (80.0, false));
        assert_eq!(l.clamp(150.0), (150.0, false));
        assert_eq!(l.clamp(150.5), (150.0, true));
        assert_eq!(l.clamp(-40.0), (-40.0, false));
        assert_eq!(l.clamp(-100.0), (-40.0, true));
    }
}
