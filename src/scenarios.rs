//! The paper's engine-torque events (Figure 9, MODEL.md §7): tip-in −20 → 80 N·m
//! and tip-out 80 → −20 N·m at about 2500 rpm in 3rd gear, in three shapes.

/// Time constant and rise time of shapes B and C [s].
pub const SHAPE_TIME: f64 = 0.050;
/// Closed-throttle and 40° throttle mean torques at 2500 rpm [N·m].
pub const COAST_TORQUE: f64 = -20.0;
pub const DRIVE_TORQUE: f64 = 80.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A: step.
    Step,
    /// B: linear ramp over 50 ms.
    Ramp,
    /// C: exponential approach, 50 ms time constant.
    Exponential,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    TipIn,
    TipOut,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueEvent {
    pub event: Event,
    pub shape: Shape,
    /// When the torque starts to change [s].
    pub start: f64,
}

impl Shape {
    pub fn letter(self) -> char {
        match self {
            Shape::Step => 'A',
            Shape::Ramp => 'B',
            Shape::Exponential => 'C',
        }
    }
    pub fn from_letter(c: char) -> Option<Shape> {
        match c.to_ascii_uppercase() {
            'A' => Some(Shape::Step),
            'B' => Some(Shape::Ramp),
            'C' => Some(Shape::Exponential),
            _ => None,
        }
    }
    /// Progress from 0 to 1 at time `s` after the start, and its rate [1/s].
    pub fn progress(self, s: f64) -> (f64, f64) {
        if s < 0.0 {
            return (0.0, 0.0);
        }
        match self {
            Shape::Step => (1.0, 0.0),
            Shape::Ramp => {
                if s < SHAPE_TIME {
                    (s / SHAPE_TIME, 1.0 / SHAPE_TIME)
                } else {
                    (1.0, 0.0)
                }
            }
            Shape::Exponential => {
                let e = (-s / SHAPE_TIME).exp();
                (1.0 - e, e / SHAPE_TIME)
            }
        }
    }
}

impl TorqueEvent {
    pub fn new(event: Event, shape: Shape, start: f64) -> Self {
        TorqueEvent { event, shape, start }
    }

    pub fn initial_torque(&self) -> f64 {
        match self.event {
            Event::TipIn => COAST_TORQUE,
            Event::TipOut => DRIVE_TORQUE,
        }
    }

    pub fn final_torque(&self) -> f64 {
        match self.event {
            Event::TipIn => DRIVE_TORQUE,
            Event::TipOut => COAST_TORQUE,
        }
    }

    /// Mean engine torque [N·m] and its time derivative [N·m/s] at `t`.
    pub fn torque(&self, t: f64) -> (f64, f64) {
        let (p, dp) = self.shape.progress(t - self.start);
        let span = self.final_torque() - self.initial_torque();
        (self.initial_torque() + span * p, span * dp)
    }

    /// A short name such as `tipin_B`.
    pub fn name(&self) -> String {
        let e = match self.event {
            Event::TipIn => "tipin",
            Event::TipOut => "tipout",
        };
        format!("{e}_{}", self.shape.letter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_start_and_end_where_the_paper_says() {
        for shape in [Shape::Step, Shape::Ramp, Shape::Exponential] {
            let ev = TorqueEvent::new(Event::TipIn, shape, 0.1);
            assert_eq!(ev.torque(0.0).0, -20.0);
            // shape C is 100·e^(−18) ≈ 1.5e-6 N·m short of 80 after 18 time constants
            assert!((ev.torque(1.0).0 - 80.0).abs() < 1e-5);
        }
        let b = TorqueEvent::new(Event::TipOut, Shape::Ramp, 0.0);
        assert!((b.torque(0.025).0 - 30.0).abs() < 1e-12);
        assert!((b.torque(0.025).1 + 2000.0).abs() < 1e-9);
        let c = TorqueEvent::new(Event::TipIn, Shape::Exponential, 0.0);
        // one time constant: 1 - 1/e of the way
        assert!((c.torque(0.05).0 - (-20.0 + 100.0 * (1.0 - (-1.0f64).exp()))).abs() < 1e-12);
    }
}
