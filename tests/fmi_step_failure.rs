//! A step the integrator cannot complete: fmi2DoStep returns fmi2Discard, the
//! state stays at fmi2LastSuccessfulTime, and restoring an earlier FMU state
//! recovers the run.

mod common;

use common::{Fmu, real_vr};
use driveline_clunk::fmu::Instance;
use driveline_clunk::fmu::exports::*;
use driveline_clunk::fmu::types::*;
use driveline_clunk::model::driveline::SPEED;

#[test]
fn a_failed_step_is_discarded_and_an_earlier_state_recovers_the_run() {
    let fmu = Fmu::new("failing");
    fmu.initialise();
    let (c, log) = (fmu.c, &fmu.log);
    let dt = 1e-3;
    unsafe {
        for k in 0..10 {
            assert_eq!(fmi2DoStep(c, k as f64 * dt, dt, fmi2True), fmi2OK);
        }
        let mut saved: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut saved), fmi2OK);
        let speed = [real_vr("speed.engine")];
        let mut reference = [0.0];
        assert_eq!(fmi2DoStep(c, 10.0 * dt, dt, fmi2True), fmi2OK);
        assert_eq!(fmi2GetReal(c, speed.as_ptr(), 1, reference.as_mut_ptr()), fmi2OK);
        assert_eq!(fmi2SetFMUstate(c, saved), fmi2OK);

        // Poison the integrator's state from inside, as a numerical blow-up would.
        // SAFETY: `c` is a live instance made by fmi2Instantiate; nothing else uses it now.
        let instance = &mut *(c as *mut Instance);
        instance.sim.as_mut().unwrap().solver.y[SPEED] = f64::NAN;
        assert_eq!(fmi2DoStep(c, 10.0 * dt, dt, fmi2True), fmi2Discard);
        assert!(log.lock().unwrap().iter().any(|l| l.status == fmi2Discard && l.message.starts_with("fmi2DoStep")));
        let mut last = f64::NAN;
        assert_eq!(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut last), fmi2OK);
        assert!((last - 10.0 * dt).abs() < 1e-12, "{last}");
        let mut status = fmi2OK;
        assert_eq!(fmi2GetStatus(c, fmi2DoStepStatus, &mut status), fmi2OK);
        assert_eq!(status, fmi2Discard);
        // A failed step cannot be stepped on, only rewound.
        assert_eq!(fmi2DoStep(c, 10.0 * dt, dt, fmi2True), fmi2Error);

        assert_eq!(fmi2SetFMUstate(c, saved), fmi2OK);
        assert_eq!(fmi2DoStep(c, 10.0 * dt, dt, fmi2True), fmi2OK);
        let mut again = [0.0];
        assert_eq!(fmi2GetReal(c, speed.as_ptr(), 1, again.as_mut_ptr()), fmi2OK);
        assert_eq!(again[0].to_bits(), reference[0].to_bits(), "the recovered run continues as the first did");
        assert_eq!(fmi2FreeFMUstate(c, &mut saved), fmi2OK);
    }
}
