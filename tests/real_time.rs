//! The real-time mode (`solver.fixedStep`) through the C ABI, as a real-time
//! master runs it: over the 60 s drive cycle of repeated clunks, no heap
//! allocation after initialisation, the same number of internal steps in
//! every communication step up to the located events.

mod common;

use common::Fmu;
use driveline_clunk::fmu::types::fmi2Error;
use driveline_clunk::model::params::REAL_TIME_STEP;
use driveline_clunk::scenarios::drive_cycle_torque;

clunk_fmi2::counting_allocator!();

const STEP: f64 = 1e-3;
const CYCLE: f64 = 60.0;

#[test]
fn the_drive_cycle_allocates_nothing_after_initialisation() {
    let fmu = Fmu::new("real time");
    fmu.ok(fmu.set_real("solver.fixedStep", REAL_TIME_STEP), "solver.fixedStep");
    fmu.enter_initialization();
    fmu.ok(fmu.set_real("engineTorque", drive_cycle_torque(0.0).0), "engineTorque");
    fmu.exit_initialization();
    let per_step = (STEP / REAL_TIME_STEP).round() as i32;
    let (mut steps, mut events) = (fmu.get_integer("solver.steps"), fmu.get_integer("solver.events"));
    let mut most_events_in_a_step = 0;
    let before = allocations_on_this_thread();
    for k in 0..(CYCLE / STEP).round() as usize {
        let t = k as f64 * STEP;
        fmu.set_ramped_input("engineTorque", drive_cycle_torque(t));
        fmu.ok(fmu.do_step(t, STEP), "fmi2DoStep");
        if k % 1000 == 999 {
            // Counters read once a second (a read is no allocation either).
            let (s, e) = (fmu.get_integer("solver.steps"), fmu.get_integer("solver.events"));
            let (new_steps, new_events) = (s - steps, e - events);
            assert!(
                new_steps >= 1000 * per_step && new_steps <= 1000 * per_step + 2 * new_events,
                "{new_steps} steps, {new_events} events in second {k}"
            );
            most_events_in_a_step = most_events_in_a_step.max(new_events);
            (steps, events) = (s, e);
        }
    }
    assert_eq!(allocations_on_this_thread() - before, 0, "heap allocations after initialisation");
    assert!(most_events_in_a_step > 0, "the cycle's clunks are events");
}

#[test]
fn a_fixed_step_beyond_the_stability_limit_is_refused_at_initialisation() {
    let fmu = Fmu::new("too long");
    fmu.ok(fmu.set_real("solver.fixedStep", 1e-4), "solver.fixedStep");
    fmu.enter_initialization();
    let status = unsafe { driveline_clunk::fmu::exports::fmi2ExitInitializationMode(fmu.c) };
    assert_eq!(status, fmi2Error);
    let log = fmu.take_log();
    let refusal = log.iter().find(|m| m.message.contains("stability limit")).unwrap_or_else(|| panic!("{log:?}"));
    println!("{}", refusal.message);
}
