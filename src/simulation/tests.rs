//! Whole-run checks of the simulation: a fingerprint of the paper's tip-in B
//! and tip-out B under several model settings, so a restructuring of the model
//! that should not change its arithmetic can be shown not to.

use super::*;
use crate::scenarios::{Event, Shape, TorqueEvent};

/// The xtask scenarios' timing: the event at 0.1 s, 0.5 s after it, 1 ms
/// communication steps, the clunk window from the event on.
const EVENT_START: f64 = 0.1;
const STOP: f64 = 0.6;
const STEP: f64 = 1e-3;

/// Runs `event` as the FMU's co-simulation master does: the torque and its rate
/// set at the start of each communication step, then one step.
fn run(params: &Params, event: &TorqueEvent, mut each_step: impl FnMut(&Simulation)) -> Simulation {
    let p = Params { clunk_window_start: event.start, ..params.clone() };
    let mut sim = Simulation::new(&p, 0.0, Inputs::constant(event.torque(0.0).0, 0.0));
    each_step(&sim);
    for k in 0..(STOP / STEP).round() as usize {
        let t = k as f64 * STEP;
        let (u, du) = event.torque(t);
        sim.set_inputs(Inputs { engine_torque: u, engine_torque_rate: du, road_drag: 0.0, road_drag_rate: 0.0, reference_time: t });
        sim.advance_to(t + STEP).expect("the paper's events integrate");
        each_step(&sim);
    }
    sim
}

/// FNV-1a over 64-bit words.
struct Fingerprint(u64);

impl Fingerprint {
    fn new() -> Self {
        Fingerprint(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn real(&mut self, x: f64) {
        self.word(x.to_bits());
    }
}

/// Hashes of the run: of its motion (the state at every communication point,
/// then the solver's counts and the discrete modes at the end), and of its
/// bookkeeping (the impacts counted and the clunk metrics at the end).
fn fingerprint(params: &Params, event: Event) -> (u64, u64) {
    let ev = TorqueEvent::new(event, Shape::Ramp, EVENT_START);
    let mut motion = Fingerprint::new();
    let sim = run(params, &ev, |sim| sim.state().iter().for_each(|&x| motion.real(x)));
    let s = sim.stats();
    for n in [s.accepted_steps, s.rejected_steps, s.rhs_evaluations, s.events] {
        motion.word(n);
    }
    let modes = sim.plant.modes;
    for c in modes.lash {
        motion.word(c.as_i32() as u64);
    }
    motion.word(modes.stage as u64);
    motion.word(match modes.friction {
        Friction::Stick => 0,
        Friction::Slip(s) => 2 + s as u64,
    });
    let mut bookkeeping = Fingerprint::new();
    for n in sim.plant.impacts.count {
        bookkeeping.word(u64::from(n));
    }
    for x in sim.plant.metrics.to_array() {
        bookkeeping.real(x);
    }
    (motion.0, bookkeeping.0)
}

/// The settings fingerprinted: label and parameters.
fn settings() -> Vec<(&'static str, Params)> {
    let base = Params::default();
    vec![
        ("exact", base.clone()),
        ("smoothed", Params { contact_model: ContactModel::Smoothed, ..base.clone() }),
        ("exact dopri5", Params { solver_method: Method::Dopri5, ..base.clone() }),
        ("exact zero lashes", Params { input_spline_lash: 0.0, final_drive_backlash: 0.0, ..base.clone() }),
        ("smoothed zero lashes", Params { contact_model: ContactModel::Smoothed, gear3_backlash: 0.0, drive_shaft_lash: 0.0, ..base.clone() }),
        ("exact no hysteresis", Params { clutch_h1: 0.0, clutch_h2: 0.0, ..base.clone() }),
        ("exact element dampers", Params { damping_model: DampingModel::ElementContact, ..base.clone() }),
        ("smoothed element dampers", Params { damping_model: DampingModel::ElementContact, contact_model: ContactModel::Smoothed, ..base }),
    ]
}

/// Fingerprints (motion, bookkeeping) of tip-in B and tip-out B per setting.
const RECORDED: &[(&str, [(u64, u64); 2])] = &[
    ("exact", [(0xfce660a2aa887441, 0x0ea5784a84cceb58), (0xc025bd28c3681208, 0x18eb08342d67ea79)]),
    ("smoothed", [(0x6be748078bb92bb1, 0x4de624c42c06989f), (0x81f42f4c40fc22d6, 0xb448c39c1664ff39)]),
    ("exact dopri5", [(0x083db3ea94da12ed, 0x3f9edead6b856405), (0xb2b2bd5ecf180ea5, 0x3d91dca8bdc00c31)]),
    ("exact zero lashes", [(0xf7a9a2d1e61b2fac, 0x328affc3c7a62d08), (0x9e1a9fdc7df2ca7b, 0xca8e886087d40e09)]),
    ("smoothed zero lashes", [(0xe85d127a9bb17a8a, 0x0296979c09949fb9), (0x984b09b84722de97, 0x4768f3bd546634f3)]),
    ("exact no hysteresis", [(0x6e691d681033861a, 0x6e8e4c6a170f2095), (0x09a5dd1b5f6bd610, 0xd1adb9edbbb57fcb)]),
    ("exact element dampers", [(0x5c154514bb2506f5, 0x19fb34791e826cd2), (0x5107e57eeff330cd, 0xc41c753010f0bd77)]),
    ("smoothed element dampers", [(0x547727387c8a2488, 0xf084915db2c7a0c4), (0xb28df5ffff82a2e8, 0x737660c2195e5c15)]),
];

#[test]
fn the_paper_events_run_as_recorded() {
    let mut wrong = Vec::new();
    for (label, p) in settings() {
        let runs = [fingerprint(&p, Event::TipIn), fingerprint(&p, Event::TipOut)];
        println!("    ({label:?}, [({:#018x}, {:#018x}), ({:#018x}, {:#018x})]),", runs[0].0, runs[0].1, runs[1].0, runs[1].1);
        if let Some(&(_, recorded)) = RECORDED.iter().find(|r| r.0 == label)
            && recorded != runs
        {
            wrong.push(label);
        }
    }
    assert!(wrong.is_empty(), "runs differ from the recorded ones: {wrong:?}");
}
