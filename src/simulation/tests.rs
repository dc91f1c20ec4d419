//! Whole-run checks of the simulation: a fingerprint of the paper's tip-in B
//! and tip-out B under several model settings, so a restructuring of the model
//! that should not change its arithmetic can be shown not to.

use super::*;
use crate::model::driveline::{DRIVE_SHAFT, FINAL_DRIVE, GEAR3, INPUT_SPLINE};
use crate::model::layout::LASH_ELEMENTS;
use crate::model::params::REAL_TIME_STEP;
use crate::scenarios::{Event, Shape, TorqueEvent, engine_inputs};
use clunk_fmi2::fnv;

/// The xtask scenarios' timing: the event at 0.1 s, 0.5 s after it, 1 ms
/// communication steps, the clunk window from the event on.
const EVENT_START: f64 = 0.1;
const STOP: f64 = 0.6;
const STEP: f64 = 1e-3;

/// Runs `event` as the FMU's co-simulation master does: the torque and its rate
/// set at the start of each communication step, then one step.
fn run(params: &Params, event: &TorqueEvent, mut each_step: impl FnMut(&Simulation)) -> Simulation {
    let p = Params { clunk_window_start: event.start, ..params.clone() };
    let mut sim = event.simulation(&p);
    each_step(&sim);
    event.drive(&mut sim, STEP, (STOP / STEP).round() as usize, each_step).expect("the paper's events integrate");
    sim
}

/// FNV-1a over 64-bit words (little-endian bytes).
struct Fingerprint(u64);

impl Fingerprint {
    fn new() -> Self {
        Fingerprint(fnv::OFFSET_BASIS)
    }
    fn word(&mut self, w: u64) {
        self.0 = fnv::fnv1a(self.0, &w.to_le_bytes());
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
        Friction::Slip { direction, .. } => (2 + i64::from(direction)) as u64,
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
        ("exact stepping", Params { solver_method: Method::Exact, ..base.clone() }),
        (
            "exact stepping no hysteresis",
            Params { solver_method: Method::Exact, clutch_h1: 0.0, clutch_h2: 0.0, ..base.clone() },
        ),
        ("exact zero lashes", Params { input_spline_lash: 0.0, final_drive_backlash: 0.0, ..base.clone() }),
        (
            "smoothed zero lashes",
            Params {
                contact_model: ContactModel::Smoothed,
                gear3_backlash: 0.0,
                drive_shaft_lash: 0.0,
                ..base.clone()
            },
        ),
        ("exact no hysteresis", Params { clutch_h1: 0.0, clutch_h2: 0.0, ..base.clone() }),
        ("exact element dampers", Params { damping_model: DampingModel::ElementContact, ..base.clone() }),
        (
            "smoothed element dampers",
            Params { damping_model: DampingModel::ElementContact, contact_model: ContactModel::Smoothed, ..base },
        ),
    ]
}

/// Fingerprints (motion, bookkeeping) of tip-in B and tip-out B per setting.
/// Last changed when a slip started from sticking came to carry its starting
/// speed and to end 1e-10 rad/s past it (the exact runs with hysteresis moved
/// by round-off).
const RECORDED: &[(&str, [(u64, u64); 2])] = &[
    ("exact", [(0xdca2eaeb37e331ef, 0xfcf3ab57190dd0af), (0x3630672477b63396, 0xa6fd68b4f0e161d9)]),
    ("smoothed", [(0x6be748078bb92bb1, 0x4de624c42c06989f), (0x81f42f4c40fc22d6, 0xb448c39c1664ff39)]),
    ("exact dopri5", [(0x29a5dc5f517a64eb, 0xcbf6919c74c04e56), (0x51c562512719a03c, 0x5751f698ba38db5c)]),
    ("exact stepping", [(0x60ff80b78c1265ad, 0xbc5d16d7c9bc6508), (0xffac20e8f235a8fb, 0x952f66341938c078)]),
    (
        "exact stepping no hysteresis",
        [(0xa6f53434bdf54a0b, 0x2be1c8ca595cfcee), (0x251919b645463955, 0x633fd761e96072ad)],
    ),
    ("exact zero lashes", [(0x9b34443d6ff10802, 0x5db9138448caf829), (0xfbc6acc8f1815853, 0x981950600401eae4)]),
    ("smoothed zero lashes", [(0xe85d127a9bb17a8a, 0x2ecef1c70a6f205b), (0x984b09b84722de97, 0xc735648ede6d7f93)]),
    ("exact no hysteresis", [(0x6e691d681033861a, 0x6e8e4c6a170f2095), (0x09a5dd1b5f6bd610, 0xd1adb9edbbb57fcb)]),
    ("exact element dampers", [(0x63314cc4c103bdb0, 0x26acc46055061d46), (0xfbe2bf2d5ca2ac1e, 0x5dbd3d681f69a92d)]),
    ("smoothed element dampers", [(0x92fdf2cc3699de8f, 0x073e87aba636fad6), (0x599d74d0c6a440e1, 0x660173b1c4afa809)]),
];

#[test]
fn the_paper_events_run_as_recorded() {
    let mut wrong = Vec::new();
    for (label, p) in settings() {
        let runs = [fingerprint(&p, Event::TipIn), fingerprint(&p, Event::TipOut)];
        println!(
            "    ({label:?}, [({:#018x}, {:#018x}), ({:#018x}, {:#018x})]),",
            runs[0].0, runs[0].1, runs[1].0, runs[1].1
        );
        if let Some(&(_, recorded)) = RECORDED.iter().find(|r| r.0 == label)
            && recorded != runs
        {
            wrong.push(label);
        }
    }
    assert!(wrong.is_empty(), "runs differ from the recorded ones: {wrong:?}");
}

/// Element dampers of 20 % of critical: large enough that the damper's share of
/// a contact load stands well above the sampling errors the tests allow.
fn element_dampers(contact_model: ContactModel) -> Params {
    Params { damping_model: DampingModel::ElementContact, damping_ratio: 0.2, contact_model, ..Params::default() }
}

/// Under element dampers, over the paper's events in both contact models, no
/// lash in contact ever carries a load against its flank.
#[test]
fn a_contact_pushes_and_never_pulls() {
    let mut pulling = Vec::new();
    for contact_model in [ContactModel::Exact, ContactModel::Smoothed] {
        let p = element_dampers(contact_model);
        for event in [Event::TipIn, Event::TipOut] {
            let ev = TorqueEvent::new(event, Shape::Ramp, EVENT_START);
            let mut sim = ev.simulation(&p);
            // 5 µs samples: a damper of 20 % of critical would pull over the last
            // 2 zeta / pi = 13 % of a contact, 10 µs or more of a 0.1 ms pulse.
            let dt: f64 = 5e-6;
            let mut worst = [0.0_f64; 4];
            let mut in_contact = [0u32; 4];
            ev.drive(&mut sim, dt, (0.25 / dt).round() as usize, |sim| {
                let o = sim.observe();
                for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
                    let flank = f64::from(o.contact[l].as_i32());
                    if flank != 0.0 {
                        in_contact[l] += 1;
                        worst[l] = worst[l].min(flank * o.loads.element[e]);
                    }
                }
            })
            .expect("integrates");
            println!(
                "{contact_model:?} {event:?}: most pulling load per lash {worst:?} (samples in contact {in_contact:?})"
            );
            assert!(in_contact.iter().all(|&n| n > 0), "every lash is in contact at some point");
            if worst.iter().any(|&w| w < 0.0) {
                pulling.push(format!("{contact_model:?} {event:?}: {worst:?}"));
            }
        }
    }
    assert!(pulling.is_empty(), "contacts pull (most pulling load per lash): {pulling:?}");
}

/// With element dampers whose limit engages, the stored energy still changes
/// by the net work of the loads: the dissipated power is the limited damper's.
#[test]
fn energy_balance_with_limited_element_dampers() {
    energy_balance(Params { clutch_h1: 0.0, clutch_h2: 0.0, tolerance: 1e-9, ..element_dampers(ContactModel::Exact) });
}

/// So it does with contact dampers on the lashes on top of the modal matrix.
#[test]
fn energy_balance_with_contact_dampers_on_the_modal_matrix() {
    energy_balance(Params {
        clutch_h1: 0.0,
        clutch_h2: 0.0,
        tolerance: 1e-9,
        contact_damping_ratio: 0.2,
        ..Params::default()
    });
}

fn energy_balance(p: Params) {
    let ev = TorqueEvent::new(Event::TipIn, Shape::Ramp, 0.05);
    let mut sim = ev.simulation(&p);
    let e0 = sim.stored_energy();
    let dt = 2e-6;
    let (mut work, mut engine_work, mut dissipated) = (0.0, 0.0, 0.0);
    let power = |sim: &Simulation| {
        let o = sim.observe();
        let damping = sim.plant.driveline.damping_power(sim.state(), &sim.plant.modes);
        (sim.net_power(), o.loads.engine_torque * o.speed[0], damping)
    };
    let mut before = power(&sim);
    ev.drive(&mut sim, dt, (0.25 / dt) as usize, |sim| {
        let now = power(sim);
        work += 0.5 * (before.0 + now.0) * dt;
        engine_work += 0.5 * (before.1 + now.1) * dt;
        dissipated += 0.5 * (before.2 + now.2) * dt;
        before = now;
    })
    .expect("integrates");
    assert!(sim.observe().impacts.count[FINAL_DRIVE] > 0, "the run must cross the lashes");
    let de = sim.stored_energy() - e0;
    // Trapezoidal quadrature at 2 µs of a power with kinks at the switches, and
    // the integrator at 1e-9, put the balance within 3e-9 of the engine's work
    // here; 1e-6 leaves margin and still sees the 8e-6 by which counting the
    // dampers' power without their limit would miss it.
    assert!(dissipated > 1e-3 * engine_work.abs(), "dampers dissipate {dissipated} J of {engine_work} J");
    assert!(
        (de - work).abs() < 1e-6 * engine_work.abs(),
        "dE = {de} J, net work = {work} J, engine work = {engine_work} J"
    );
}

/// Runs `event` in 1 ms steps up to the one in which the first final-drive
/// impact happens, then from there in 1 µs steps, and returns, over
/// the first impact pulse as the outputs show it, the largest
/// `|torque.finalDrive|` sampled and `clunk.Q3` where the pulse ends.
fn first_pulse(p: &Params, event: Event) -> (f64, f64) {
    let ev = TorqueEvent::new(event, Shape::Ramp, EVENT_START);
    let p = Params { clunk_window_start: ev.start, ..p.clone() };
    let mut sim = ev.simulation(&p);
    let set = |sim: &mut Simulation, t: f64| {
        sim.set_inputs(engine_inputs(t, ev.torque(t)));
    };
    let mut t = 0.0;
    loop {
        assert!(t < STOP, "no final-drive impact in {}", ev.name());
        let before = sim.snapshot();
        set(&mut sim, t);
        sim.advance_to(t + STEP).expect("integrates");
        if sim.plant.metrics.impacts() > 0 {
            sim.rewind(&before);
            break;
        }
        t += STEP;
    }
    let fine = 1e-6;
    let (mut peak, mut last, mut falling) = (0.0_f64, 0.0_f64, false);
    for k in 0..(5.0 * STEP / fine).round() as usize {
        let tk = t + k as f64 * fine;
        set(&mut sim, tk);
        sim.advance_to(tk + fine).expect("integrates");
        let o = sim.observe();
        if o.metrics.impacts() == 0 {
            continue;
        }
        let m = (o.loads.element[LASH_ELEMENTS[FINAL_DRIVE]] * p.final_drive_radius_wheel).abs();
        if (falling && m > last) || (last > 0.0 && m == 0.0) {
            return (peak, o.metrics.q3());
        }
        falling |= m < last;
        peak = peak.max(m);
        last = m;
    }
    panic!("the first pulse of {} lasts more than 4 ms", ev.name());
}

/// Q3 is measured on the final-drive torque the outputs report, whatever the
/// damping and contact models.
#[test]
fn q3_is_the_peak_of_the_reported_final_drive_torque() {
    let mut wrong = Vec::new();
    for contact_model in [ContactModel::Exact, ContactModel::Smoothed] {
        for p in [Params { contact_model, ..Params::default() }, element_dampers(contact_model)] {
            for event in [Event::TipIn, Event::TipOut] {
                let (sampled, q3) = first_pulse(&p, event);
                println!(
                    "{contact_model:?} {:?} {event:?}: max |torque.finalDrive| {sampled:.3} N.m, Q3 {q3:.3} N.m",
                    p.damping_model
                );
                // Every communication point is a step end the metric samples, so Q3
                // is at least the sampled maximum; above it by what 1 µs samples
                // miss of the peak of a pulse of 100 µs or more (these last
                // 120-170 µs): for a half sine 1 - cos(pi/2 · 1/100) = 1.2e-4.
                if !(q3 >= sampled && q3 <= sampled * (1.0 + 1e-3)) {
                    wrong.push(format!(
                        "{contact_model:?} {:?} {event:?}: Q3 {q3} vs sampled {sampled}",
                        p.damping_model
                    ));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "Q3 is not the peak of the reported torque: {wrong:?}");
}

/// A lash without play is a permanent joint: in contact throughout, never an
/// impact, in either contact model, while the lashes with play rattle.
#[test]
fn a_lash_without_play_never_impacts() {
    for contact_model in [ContactModel::Exact, ContactModel::Smoothed] {
        let p = Params { contact_model, gear3_backlash: 0.0, drive_shaft_lash: 0.0, ..Params::default() };
        for event in [Event::TipIn, Event::TipOut] {
            let ev = TorqueEvent::new(event, Shape::Ramp, EVENT_START);
            let mut always_in_contact = true;
            let sim = run(&p, &ev, |sim| {
                let c = sim.observe().contact;
                always_in_contact &= c[GEAR3] == Contact::Drive && c[DRIVE_SHAFT] == Contact::Drive;
            });
            let impacts = sim.plant.impacts.count;
            assert!(always_in_contact, "{contact_model:?} {event:?}");
            assert_eq!((impacts[GEAR3], impacts[DRIVE_SHAFT]), (0, 0), "{contact_model:?} {event:?}: {impacts:?}");
            assert!(impacts[INPUT_SPLINE] > 0 && impacts[FINAL_DRIVE] > 0, "{contact_model:?} {event:?}: {impacts:?}");
        }
    }
}

/// A slip that leaves sticking at a demand a hair above the capacity, while the
/// hub's oscillation turns the relative speed back within a step: the
/// lash-tolerance Monte Carlo found such drivelines (0.1 % of its cases), where
/// the slip read as ended at once and the integrator gave up after 64 switching
/// events at one instant.
#[test]
fn a_slip_from_sticking_at_the_capacity_does_not_chatter() {
    let p = Params {
        input_spline_lash: 0.001891277345836651,
        gear3_backlash: 4.489678020560208e-05,
        final_drive_backlash: 4.8904253314683355e-05,
        drive_shaft_lash: 0.006187472219005041,
        clunk_window_start: EVENT_START,
        ..Params::default()
    };
    let ev = TorqueEvent::new(Event::TipIn, Shape::Ramp, EVENT_START);
    let mut sim = ev.simulation(&p);
    for k in 0..(STOP / STEP).round() as usize {
        let t = k as f64 * STEP;
        sim.set_inputs(engine_inputs(t, ev.torque(t)));
        sim.advance_to((k + 1) as f64 * STEP).unwrap_or_else(|e| panic!("step {k}: {e}"));
    }
}

/// Peak final-drive torque over the communication points after the event, in
/// the direction of the torque change, with the run's clunk metrics.
fn peak_and_metrics(p: &Params, event: Event) -> (f64, [f64; 3], Stats) {
    let ev = TorqueEvent::new(event, Shape::Ramp, EVENT_START);
    let mut peak = 0.0f64;
    let sim = run(p, &ev, |sim| {
        if sim.time() >= EVENT_START {
            let torque = sim.observe().loads.element[FINAL_DRIVE_ELEMENT] * p.final_drive_radius_wheel;
            if torque.abs() > peak.abs() {
                peak = torque;
            }
        }
    });
    let m = sim.plant.metrics;
    (peak, [m.q1(), m.q2(), m.q3()], sim.stats())
}

const FINAL_DRIVE_ELEMENT: usize = LASH_ELEMENTS[FINAL_DRIVE];

#[test]
fn exact_stepping_meets_the_tight_reference() {
    // Against DOPRI5 at 1e-10 (another method, its own error far below these
    // bounds): the peak final-drive torque at the communication points within
    // 1e-6, the accuracy asked of the default tolerance; Q1 and Q3, sampled
    // every 4 µs over an impact pulse, within 0.5 %. Q2, the acceleration's
    // range over the window, is sampled every 62.5 µs outside the pulses
    // (RK4(3) samples it at its steps, shorter near impacts): within 1 %
    // (measured 0.2 % on the tip-in, 0.7 % on the tip-out).
    let reference = Params { solver_method: Method::Dopri5, tolerance: 1e-10, ..Params::default() };
    let exact = Params { solver_method: Method::Exact, ..Params::default() };
    for event in [Event::TipIn, Event::TipOut] {
        let (peak_ref, q_ref, _) = peak_and_metrics(&reference, event);
        let (peak_rk, q_rk, stats_rk) = peak_and_metrics(&Params::default(), event);
        println!("{event:?} RK4(3): peak {peak_rk}, Q {q_rk:?}, {stats_rk:?}");
        let (peak, q, stats) = peak_and_metrics(&exact, event);
        println!("{event:?}: peak {peak} vs {peak_ref}, Q {q:?} vs {q_ref:?}, {stats:?}");
        assert!((peak - peak_ref).abs() < 1e-6 * peak_ref.abs(), "{event:?}: peak {peak} vs {peak_ref}");
        for (i, (a, b)) in q.iter().zip(&q_ref).enumerate() {
            let bound = if i == 1 { 1e-2 } else { 5e-3 };
            assert!((a - b).abs() <= bound * b.abs(), "{event:?}: Q{} {a} vs {b}", i + 1);
        }
    }
}

/// Clunk metrics of a run of `event` in `shape`, from the event on.
fn metrics_of(p: &Params, event: Event, shape: Shape) -> ([f64; 3], Stats) {
    let sim = run(p, &TorqueEvent::new(event, shape, EVENT_START), |_| {});
    let m = sim.plant.metrics;
    ([m.q1(), m.q2(), m.q3()], sim.stats())
}

/// The real-time mode at its documented step keeps the clunk of the paper's
/// six events within 2 % of the adaptive run (the bound the mode promises),
/// with every communication step split into the same number of steps.
#[test]
fn the_real_time_mode_keeps_the_clunk_of_the_six_events() {
    let fixed = Params { fixed_step: REAL_TIME_STEP, ..Params::default() };
    assert_eq!(fixed_step_problem(&fixed), None);
    let per_step = (STEP / REAL_TIME_STEP).round() as u64;
    for event in [Event::TipIn, Event::TipOut] {
        for shape in [Shape::Step, Shape::Ramp, Shape::Exponential] {
            let (q_ref, _) = metrics_of(&Params::default(), event, shape);
            let (q, stats) = metrics_of(&fixed, event, shape);
            let worst = q.iter().zip(&q_ref).map(|(a, b)| (a / b - 1.0).abs()).fold(0.0, f64::max);
            println!("{event:?} {shape:?}: Q {q:?} vs adaptive {q_ref:?}: {:.3} %, {stats:?}", 100.0 * worst);
            assert!(worst <= 0.02, "{event:?} {shape:?}: Q {q:?} vs {q_ref:?}");
            // Each step ends at a grid point or at a located event.
            let grid = per_step * (STOP / STEP).round() as u64;
            assert!(stats.accepted_steps >= grid && stats.accepted_steps <= grid + 2 * stats.events, "{stats:?}");
            assert_eq!(stats.rejected_steps, 0);
        }
    }
}

/// A fixed step past the stability limit, or with exact stepping, is refused
/// with the reason.
#[test]
fn a_fixed_step_the_method_cannot_take_is_refused() {
    let limit = stability_step_limit(&Params::default());
    let beyond = Params { fixed_step: 1.01 * limit, ..Params::default() };
    assert!(fixed_step_problem(&beyond).is_some_and(|m| m.contains("stability limit")));
    let exact = Params { fixed_step: REAL_TIME_STEP, solver_method: Method::Exact, ..Params::default() };
    assert!(fixed_step_problem(&exact).is_some_and(|m| m.contains("solver.method")));
    assert_eq!(fixed_step_problem(&Params { fixed_step: 0.99 * limit, ..Params::default() }), None);
}
