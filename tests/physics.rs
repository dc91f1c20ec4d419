//! Physics checks that no parameter tuning can make pass: energy balance, the
//! linear model against its modal solution, convergence under tolerance, a
//! quiet consistent start, smoothed laws tending to the exact ones.

use driveline_clunk::linear;
use driveline_clunk::model::driveline::SPEED;
use driveline_clunk::model::{ContactModel, Inputs, Params};
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent, engine_inputs};
use driveline_clunk::simulation::{Observation, Simulation};

const EVENT_START: f64 = 0.05;

/// Runs `event` on the library simulation with communication step `dt` until `stop`.
fn run(p: &Params, event: &TorqueEvent, dt: f64, stop: f64) -> (Simulation, Vec<Observation>) {
    let mut sim = event.simulation(p);
    let mut out = vec![sim.observe()];
    event
        .drive(&mut sim, dt, (stop / dt).round() as usize, |sim| out.push(sim.observe()))
        .expect("integration succeeds");
    (sim, out)
}

fn final_drive_torque(p: &Params, o: &Observation) -> f64 {
    o.loads.element[4] * p.final_drive_radius_wheel
}

fn tip_in_b() -> TorqueEvent {
    TorqueEvent::new(Event::TipIn, Shape::Ramp, EVENT_START)
}

#[test]
fn energy_balance_without_friction() {
    let p = Params { clutch_h1: 0.0, clutch_h2: 0.0, tolerance: 1e-9, ..Params::default() };
    let ev = tip_in_b();
    let mut sim = ev.simulation(&p);
    let e0 = sim.stored_energy();
    let dt = 2e-6;
    let mut work = 0.0;
    let mut engine_work = 0.0;
    let mut p_prev = sim.net_power();
    let mut pe_prev = sim.observe().loads.engine_torque * sim.state()[SPEED];
    ev.drive(&mut sim, dt, (0.25 / dt) as usize, |sim| {
        let p_now = sim.net_power();
        let pe_now = sim.observe().loads.engine_torque * sim.state()[SPEED];
        work += 0.5 * (p_prev + p_now) * dt;
        engine_work += 0.5 * (pe_prev + pe_now) * dt;
        p_prev = p_now;
        pe_prev = pe_now;
    })
    .unwrap();
    assert!(sim.observe().impacts.count[2] > 0, "the run must cross the lashes");
    let de = sim.stored_energy() - e0;
    // Trapezoidal quadrature at 2 µs of a power with kinks at the contact
    // switches, and the integrator at 1e-9: agreement to 1e-5 of the engine's work.
    let err = (de - work).abs();
    assert!(err < 1e-5 * engine_work.abs(), "dE = {de} J, net work = {work} J, engine work = {engine_work} J");
}

#[test]
fn linear_model_matches_the_modal_solution() {
    // All lashes closed (zero), clutch linear, no hysteresis, no drag, no road
    // load: the equations are exactly M th'' + C th' + K th = T(t).
    let mut p = Params::default();
    p.input_spline_lash = 0.0;
    p.gear3_backlash = 0.0;
    p.final_drive_backlash = 0.0;
    p.drive_shaft_lash = 0.0;
    p.clutch_k11 = p.clutch_k21;
    p.clutch_k12 = p.clutch_k21;
    p.clutch_k22 = p.clutch_k21;
    p.clutch_h1 = 0.0;
    p.clutch_h2 = 0.0;
    p.drag_input_shaft = 0.0;
    p.drag_output_shaft = 0.0;
    p.drag_differential = 0.0;
    p.road_load_enabled = false;
    p.tolerance = 1e-10;
    let zeta = p.damping_ratio;
    // Quasi-static under -20 N.m, then +100 N.m from t = 0.
    let mut sim = Simulation::new(&p, 0.0, Inputs::constant(-20.0, 0.0));
    let mut trace = vec![sim.observe()];
    sim.set_inputs(Inputs::constant(80.0, 0.0));
    for k in 1..=300 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
        trace.push(sim.observe());
    }
    // Modal step response from the quasi-static start: q_r = phi_r,EF dT / w_r² s_r(t).
    let modes = linear::modes(&p);
    let rows = linear::element_rows(&p);
    let dt_torque = 100.0;
    let f0 = final_drive_torque(&p, &trace[0]);
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for o in &trace[1..] {
        let t = o.time;
        let mut x_d = 0.0;
        for r in 1..7 {
            let w = modes.omega[r];
            let wd = w * (1.0 - zeta * zeta).sqrt();
            let s = 1.0 - (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
            let q = modes.shapes[(0, r)] * dt_torque / (w * w) * s;
            let a_dot_phi: f64 = (0..7).map(|i| rows[4].1[i] * modes.shapes[(i, r)]).sum();
            x_d += a_dot_phi * q;
        }
        let analytic = f0 + p.final_drive_radius_wheel * p.final_drive_stiffness * x_d;
        let simulated = final_drive_torque(&p, o);
        worst = worst.max((analytic - simulated).abs());
        peak = peak.max(analytic.abs());
    }
    // At rtol 1e-10 the integration error is far below 1e-6 of the peak.
    assert!(worst < 1e-6 * peak, "worst deviation {worst} N.m of peak {peak} N.m");
}

#[test]
fn tightening_the_tolerance_tenfold_changes_the_final_drive_torque_by_under_one_percent() {
    let ev = tip_in_b();
    let window = |p: &Params| -> Vec<f64> {
        let (_, trace) = run(p, &ev, 1e-4, EVENT_START + 0.05);
        trace.iter().filter(|o| o.time >= EVENT_START).map(|o| final_drive_torque(p, o)).collect()
    };
    let base = Params::default();
    let mut tight = base.clone();
    tight.tolerance = base.tolerance / 10.0;
    let (a, b) = (window(&base), window(&tight));
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(diff < 0.01 * scale, "max change {diff} N.m against a peak of {scale} N.m");
}

#[test]
fn constant_inputs_show_no_ringing() {
    for torque in [-20.0, 80.0] {
        for model in [ContactModel::Exact, ContactModel::Smoothed] {
            let p = Params { contact_model: model, ..Params::default() };
            let mut sim = Simulation::new(&p, 0.0, Inputs::constant(torque, 0.0));
            let first = sim.observe();
            let mut worst_accel: f64 = 0.0;
            for k in 0..300 {
                let t = k as f64 * 1e-3;
                sim.advance_to(t + 1e-3).unwrap();
                let o = sim.observe();
                worst_accel = worst_accel.max((o.loads.accel[5] - first.loads.accel[5]).abs());
                assert_eq!(o.contact, first.contact, "{model:?} {torque} N.m: a contact changed at {t}");
            }
            // Quasi-static drift only: drags and road load change slowly with the
            // speeds, so the differential's acceleration may move by a fraction of
            // a rad/s², while a start off equilibrium rings at hundreds of rad/s².
            assert!(worst_accel < 1.0, "{model:?} at {torque} N.m: accel.differential moved by {worst_accel} rad/s2");
            assert_eq!(sim.observe().impacts.count, [0; 4]);
        }
    }
}

#[test]
fn smoothed_model_tends_to_the_exact_one_as_sigma_grows() {
    // Without hysteresis, so only the lash and stage laws differ between models.
    let p = Params { clutch_h1: 0.0, clutch_h2: 0.0, tolerance: 1e-8, ..Params::default() };
    let ev = tip_in_b();
    let window = EVENT_START + 0.04;
    let torque = |p: &Params| -> Vec<f64> {
        let (_, trace) = run(p, &ev, 1e-4, window);
        trace.iter().map(|o| final_drive_torque(p, o)).collect()
    };
    let exact = torque(&p);
    let scale = exact.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut errors = vec![];
    for sigma in [1e2, 1e3, 1e4] {
        let mut s = p.clone();
        s.contact_model = ContactModel::Smoothed;
        s.smoothing_sigma = sigma;
        let sm = torque(&s);
        errors.push(exact.iter().zip(&sm).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale);
    }
    // Each decade of sigma narrows every transition tenfold; the trajectory
    // difference must shrink clearly with it and end small.
    assert!(errors[1] < errors[0] / 2.0 && errors[2] < errors[1] / 2.0, "{errors:?}");
    assert!(errors[2] < 0.02, "{errors:?}");
}

#[test]
fn hysteresis_does_not_collapse_the_step_size() {
    // Exact model: stick/slip is located, not integrated through.
    let p = Params::default();
    assert!(p.clutch_h1 > 0.0 && p.clutch_h2 > 0.0);
    let (sim, trace) = run(&p, &tip_in_b(), 1e-3, EVENT_START + 0.5);
    assert!(trace.iter().any(|o| o.clutch_sticking) && trace.iter().any(|o| !o.clutch_sticking));
    let stats = sim.stats();
    // 0.55 s with modes up to ~4.7 kHz: the integrator needs about ten thousand
    // steps; a friction law integrated through its stiff region would need ~10^5.
    assert!(stats.accepted_steps < 20_000, "{stats:?}");
    assert!(stats.rejected_steps < stats.accepted_steps / 4, "{stats:?}");
}

#[test]
fn the_stability_step_limit_replaces_rejected_steps() {
    // Left to itself, the error controller finds the stability limit of the
    // stiffest mode by overshooting it: one step in twelve is rejected. With
    // the step limited to 97 % of that limit, rejections are left to the
    // lash impacts and stage changes (about 1 %), and fewer right-hand sides
    // are spent, without a loss of accuracy.
    let p = Params::default();
    let stop = EVENT_START + 0.5;
    let (limited, limited_trace) = run(&p, &tip_in_b(), 1e-3, stop);
    let (mut free, _) = run(&p, &tip_in_b(), 1e-3, 0.0);
    let ev = tip_in_b();
    let mut free_trace = vec![free.observe()];
    free.solver.h_max = f64::INFINITY;
    for k in 0..(stop / 1e-3).round() as usize {
        let t = k as f64 * 1e-3;
        free.set_inputs(engine_inputs(t, ev.torque(t)));
        free.advance_to(t + 1e-3).expect("integration succeeds");
        free_trace.push(free.observe());
    }
    let (l, f) = (limited.stats(), free.stats());
    assert!(l.rejected_steps * 50 < l.accepted_steps, "limited: {l:?}");
    assert!(f.rejected_steps * 20 > f.accepted_steps, "free: {f:?}");
    assert!(l.rhs_evaluations < f.rhs_evaluations, "limited {l:?}, free {f:?}");
    // Both at the default tolerance, whose peak error against a 1e-10 run is
    // about 1e-6: sampled every millisecond the two runs were measured to agree
    // to 1.2e-6 of the ~1000 N·m peak; 1e-5 leaves a margin of eight.
    let peak = limited_trace.iter().map(|o| final_drive_torque(&p, o).abs()).fold(0.0, f64::max);
    for (a, b) in limited_trace.iter().zip(&free_trace) {
        let difference = (final_drive_torque(&p, a) - final_drive_torque(&p, b)).abs();
        assert!(difference < 1e-5 * peak, "t = {}: {difference} N·m", a.time);
    }
}
