//! The outputs compared for accuracy, and how far a run is from a reference.

use driveline_clunk::scenarios::{Event, TorqueEvent};
use serde::Serialize;

use super::SPEED_WINDOW;
use crate::scenario::LEAD_TIME;

/// `torque.finalDrive` and `speed.differential` at every communication point.
#[derive(Clone, Default)]
pub struct Trace {
    t: Vec<f64>,
    torque: Vec<f64>,
    speed: Vec<f64>,
}

impl Trace {
    pub fn push(&mut self, t: f64, torque: f64, speed: f64) {
        self.t.push(t);
        self.torque.push(torque);
        self.speed.push(speed);
    }

    /// Extreme final-drive torque after the event start, in the direction of
    /// the torque change (maximum on tip-in, minimum on tip-out).
    pub fn peak(&self, ev: &TorqueEvent) -> f64 {
        let after = self.t.iter().zip(&self.torque).filter(|(t, _)| **t >= LEAD_TIME - 1e-12).map(|(_, v)| *v);
        match ev.event {
            Event::TipIn => after.fold(f64::MIN, f64::max),
            Event::TipOut => after.fold(f64::MAX, f64::min),
        }
    }

    pub fn accuracy(&self, reference: &Trace, ev: &TorqueEvent) -> Accuracy {
        let (peak, peak_ref) = (self.peak(ev), reference.peak(ev));
        let mut speed_diff = 0.0f64;
        for k in 0..self.t.len().min(reference.t.len()) {
            let t = self.t[k];
            if (LEAD_TIME - 1e-12..=LEAD_TIME + SPEED_WINDOW + 1e-12).contains(&t) {
                speed_diff = speed_diff.max((self.speed[k] - reference.speed[k]).abs());
            }
        }
        Accuracy { peak, peak_rel_error: (peak - peak_ref).abs() / peak_ref.abs(), speed_max_diff: speed_diff }
    }
}

/// A run's peak final-drive torque and its distance from a reference run.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Accuracy {
    #[serde(rename = "peak_final_drive_torque_nm")]
    pub peak: f64,
    #[serde(rename = "peak_relative_error")]
    pub peak_rel_error: f64,
    /// Largest |speed.differential − reference| within `SPEED_WINDOW` after the event [rad/s].
    #[serde(rename = "speed_differential_max_diff_rad_s")]
    pub speed_max_diff: f64,
}
