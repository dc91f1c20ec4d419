//! The paper's engine-torque events (Figure 9, docs/model.md §10): tip-in −20 → 80 N·m
//! and tip-out 80 → −20 N·m at about 2500 rpm in 3rd gear, in three shapes; and the
//! runs of the library simulation under them, as a co-simulation master drives it.

use crate::model::{Inputs, Params};
use crate::simulation::Simulation;
use crate::solver::SolverError;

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

/// The inputs a master sets at the start of a communication step at `t`: the
/// engine torque and its rate (`torque`, as [`TorqueEvent::torque`] gives
/// them), no road drag.
pub fn engine_inputs(t: f64, (torque, rate): (f64, f64)) -> Inputs {
    Inputs { engine_torque: torque, engine_torque_rate: rate, road_drag: 0.0, road_drag_rate: 0.0, reference_time: t }
}

/// A drive cycle of repeated clunks, each second a shape-B tip-in at 0.1 s and a
/// shape-B tip-out at 0.6 s (the real-time benchmark's and test's cycle): the
/// mean engine torque [N·m] and its rate [N·m/s] at `t`.
pub fn drive_cycle_torque(t: f64) -> (f64, f64) {
    let s = t - t.floor();
    if s < 0.6 {
        TorqueEvent::new(Event::TipIn, Shape::Ramp, 0.1).torque(s)
    } else {
        TorqueEvent::new(Event::TipOut, Shape::Ramp, 0.6).torque(s)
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

    /// The simulation under `params` at t = 0, at rest on the event's torque at 0.
    pub fn simulation(&self, params: &Params) -> Simulation {
        Simulation::new(params, 0.0, Inputs::constant(self.torque(0.0).0, 0.0))
    }

    /// Runs `sim` through `steps` communication steps of `dt` from t = 0 as the
    /// FMU's co-simulation master does: the event's torque and its rate set at
    /// the start of each step (at `k·dt`), then the step; `each_step` sees the
    /// simulation after every step.
    pub fn drive(
        &self,
        sim: &mut Simulation,
        dt: f64,
        steps: usize,
        mut each_step: impl FnMut(&Simulation),
    ) -> Result<(), SolverError> {
        for k in 0..steps {
            let t = k as f64 * dt;
            sim.set_inputs(engine_inputs(t, self.torque(t)));
            sim.advance_to(t + dt)?;
            each_step(sim);
        }
        Ok(())
    }

    /// The event as an FMI cross-check input file (`<name>_in.csv`): a header
    /// `"time","engineTorque","roadDragTorque"`, then breakpoints for an
    /// importer that interpolates linearly, from 0 to `stop_time` [s]. A step is
    /// two rows at the same time; the exponential is sampled every `sample` [s].
    ///
    /// Every corner of a ramp or exponential is written twice, at the same time
    /// with the same value. Importers read a repeated time as an input event
    /// and restart their integration there; without it, a Model Exchange host
    /// that evaluates its inputs only at its own step ends (as fmpy does) can
    /// hold the value from before the corner across a long quiet-phase step.
    pub fn input_csv(&self, stop_time: f64, sample: f64) -> String {
        assert!(stop_time > self.start && sample > 0.0, "the file must cover the event");
        let (start, before, after) = (self.start, self.initial_torque(), self.final_torque());
        let mut rows = vec![(0.0, before), (start, before)];
        match self.shape {
            Shape::Step => rows.push((start, after)),
            Shape::Ramp => rows.extend([(start, before), (start + SHAPE_TIME, after), (start + SHAPE_TIME, after)]),
            Shape::Exponential => {
                rows.push((start, before));
                let samples = ((stop_time - start) / sample).round() as usize;
                rows.extend((1..samples).map(|k| start + k as f64 * sample).map(|t| (t, self.torque(t).0)));
            }
        }
        rows.push((stop_time, self.torque(stop_time).0));
        let mut csv = String::from("\"time\",\"engineTorque\",\"roadDragTorque\"\n");
        for (t, torque) in rows {
            // Times to the nanosecond: 0.103, not 0.10300000000000001.
            let t = (t * 1e9).round() / 1e9;
            csv.push_str(&format!("{t},{torque},0\n"));
        }
        csv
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

    /// Linear interpolation in a parsed input file, the later row at a repeated time.
    fn interpolate(rows: &[(f64, f64)], t: f64) -> f64 {
        let i = rows.iter().rposition(|&(ti, _)| ti <= t).expect("t is inside the file");
        match rows.get(i + 1) {
            Some(&(t1, v1)) => {
                let (t0, v0) = rows[i];
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
            None => rows[i].1,
        }
    }

    #[test]
    fn input_files_reproduce_the_torque_events() {
        for event in [Event::TipIn, Event::TipOut] {
            for shape in [Shape::Step, Shape::Ramp, Shape::Exponential] {
                let ev = TorqueEvent::new(event, shape, 0.1);
                let csv = ev.input_csv(0.6, 1e-3);
                let mut lines = csv.lines();
                assert_eq!(lines.next(), Some("\"time\",\"engineTorque\",\"roadDragTorque\""));
                let rows: Vec<(f64, f64)> = lines
                    .map(|l| {
                        let f: Vec<f64> = l.split(',').map(|x| x.parse().expect("a number")).collect();
                        assert_eq!((f.len(), f[2]), (3, 0.0), "{l}");
                        (f[0], f[1])
                    })
                    .collect();
                assert!(rows.windows(2).all(|w| w[0].0 <= w[1].0), "times never go back");
                assert_eq!((rows[0].0, rows.last().unwrap().0), (0.0, 0.6));
                // Interpolated on a fine grid, off the step itself: within the linear
                // interpolation error of the exponential, h²/8·max|f''| = 1e-6/8·100/0.05² = 5e-3 N·m.
                for k in 0..6000 {
                    let t = k as f64 * 1e-4 + 0.5e-4;
                    let error = (interpolate(&rows, t) - ev.torque(t).0).abs();
                    assert!(error < 5e-3, "{} at t = {t}: off by {error}", ev.name());
                }
            }
        }
    }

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
