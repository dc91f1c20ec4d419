//! EngineEcu's FMI 3.0 edition through its C ABI: its model description is
//! the variable table's and the task clock's, it is Co-Simulation only, a
//! tip-in run through the `fmi3*` functions gives the outputs of the same run
//! through the `fmi2*` ones, bit for bit, with event mode or without, and a
//! master with event mode sees the task at exactly k·`ecu.period` whatever its
//! communication step.

use std::ffi::{CString, c_void};
use std::ptr::{null, null_mut};

use clunk_fmi2::model_description::{causality_name, variability_name};
use clunk_fmi3::types::*;
use engine_ecu::fmu::exports::*;
use engine_ecu::fmu::exports_fmi3::*;
use engine_ecu::fmu::types::*;
use engine_ecu::fmu::variables::{Causality, TASK_CLOCK, VARIABLES, VarType};
use engine_ecu::fmu::{GUID, MODEL_IDENTIFIER, model_description_fmi3_xml};
use engine_ecu::{EngineEcu, Inputs, Params};

const STEP: f64 = 1e-3;
const STOP: f64 = 0.6;

fn vr(name: &str) -> u32 {
    VARIABLES.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
}

fn element_name(var_type: VarType) -> &'static str {
    match var_type {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

#[test]
fn the_fmi3_model_description_is_the_variable_table() {
    let xml = model_description_fmi3_xml();
    let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.attribute("fmiVersion"), Some("3.0"));
    assert_eq!(root.attribute("instantiationToken"), Some(GUID));
    let cs = root.children().find(|n| n.has_tag_name("CoSimulation")).expect("Co-Simulation");
    assert_eq!(cs.attribute("modelIdentifier"), Some(MODEL_IDENTIFIER));
    assert_eq!(cs.attribute("hasEventMode"), Some("true"), "the task clock is handled in event mode");
    assert_eq!(cs.attribute("mightReturnEarlyFromDoStep"), Some("true"), "at a tick inside a step");
    assert!(root.children().all(|n| !n.has_tag_name("ModelExchange")), "Co-Simulation only");
    let variables = root.children().find(|n| n.has_tag_name("ModelVariables")).expect("ModelVariables");
    let declared: Vec<_> = variables.children().filter(|n| n.is_element()).collect();
    assert_eq!(declared.len(), VARIABLES.len() + 1, "the table's variables and the clock");
    let clock = declared.last().unwrap();
    assert_eq!(clock.tag_name().name(), "Clock");
    assert_eq!(clock.attribute("name"), Some(TASK_CLOCK.name));
    assert_eq!(clock.attribute("valueReference").and_then(|r| r.parse().ok()), Some(TASK_CLOCK.vr));
    assert_eq!(clock.attribute("causality"), Some("input"), "a time-based clock is an input clock");
    assert_eq!(clock.attribute("intervalVariability"), Some("fixed"), "ecu.period is a fixed parameter");
    assert_eq!(clock.attribute("intervalDecimal").and_then(|x| x.parse().ok()), Some(Params::default().ecu_period));
    for (node, v) in declared.iter().zip(VARIABLES) {
        let clocks = TASK_CLOCK.clocked.contains(&v.name).then(|| TASK_CLOCK.vr.to_string());
        assert_eq!(node.attribute("clocks").map(str::to_string), clocks, "{}", v.name);
        assert_eq!(node.tag_name().name(), element_name(v.var_type()), "{}", v.name);
        assert_eq!(node.attribute("name"), Some(v.name));
        assert_eq!(node.attribute("valueReference").and_then(|r| r.parse().ok()), Some(v.vr), "{}", v.name);
        assert_eq!(node.attribute("causality"), Some(causality_name(v.causality)), "{}", v.name);
        assert_eq!(node.attribute("variability"), Some(variability_name(v.variability)), "{}", v.name);
        assert_eq!(node.attribute("start").map(str::to_string), v.start(), "{}", v.name);
        let unit = (v.var_type() == VarType::Real && !v.unit.is_empty()).then_some(v.unit);
        assert_eq!(node.attribute("unit"), unit, "{}", v.name);
        let bound = |b: Option<f64>| {
            b.map(|x| if v.var_type() == VarType::Integer { format!("{}", x as i64) } else { format!("{x:?}") })
        };
        assert_eq!(node.attribute("min").map(str::to_string), bound(v.min), "{}", v.name);
        assert_eq!(node.attribute("max").map(str::to_string), bound(v.max), "{}", v.name);
    }
    let structure = root.children().find(|n| n.has_tag_name("ModelStructure")).expect("ModelStructure");
    let outputs: Vec<_> = structure.children().filter(|n| n.has_tag_name("Output")).collect();
    let table_outputs: Vec<u32> = VARIABLES.iter().filter(|v| v.causality == Causality::Output).map(|v| v.vr).collect();
    assert_eq!(
        outputs.iter().map(|n| n.attribute("valueReference").unwrap().parse::<u32>().unwrap()).collect::<Vec<_>>(),
        table_outputs
    );
    // The clocked outputs are computed at the ticks: only engineTorque is an
    // initial unknown.
    let initial: Vec<u32> = structure
        .children()
        .filter(|n| n.has_tag_name("InitialUnknown"))
        .map(|n| n.attribute("valueReference").unwrap().parse().unwrap())
        .collect();
    assert_eq!(initial, [vr("engineTorque")]);
    // No output depends directly on an input: a master may run the ECU first.
    assert!(outputs.iter().all(|n| n.attribute("dependencies") == Some("")));
}

/// The driver's tip-in A (−20 → 80 N·m at 0.1 s) and driveline speeds with a
/// 12 Hz surge on the engine, so that damping has something to act on.
fn inputs(t: f64) -> [f64; 3] {
    let w = 2500.0 * engine_ecu::params::RPM;
    let surge = if t >= 0.1 { 8.0 * (2.0 * std::f64::consts::PI * 12.0 * (t - 0.1)).sin() } else { 0.0 };
    [if t >= 0.1 { 80.0 } else { -20.0 }, w + surge, w / 5.2]
}

const INPUTS: [&str; 3] = ["driver.torqueDemand", "speed.engine", "speed.wheels"];

/// Every output at every communication point, as bits.
#[derive(Debug, PartialEq)]
struct Record {
    reals: Vec<u64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
}

/// The records are equal; else the first difference is named.
fn assert_same(a: &Record, b: &Record, mode: i32) {
    let first = |x: &[u64], y: &[u64]| x.iter().zip(y).position(|(p, q)| p != q);
    assert_eq!(a.reals.len(), b.reals.len());
    if let Some(k) = first(&a.reals, &b.reals) {
        panic!("mode {mode}: real output {k}: {} vs {}", f64::from_bits(a.reals[k]), f64::from_bits(b.reals[k]));
    }
    assert!(a.ints == b.ints && a.bools == b.bools, "mode {mode}: integer or Boolean outputs differ");
}

fn outputs_of(var_type: VarType) -> Vec<u32> {
    VARIABLES.iter().filter(|v| v.causality == Causality::Output && v.var_type() == var_type).map(|v| v.vr).collect()
}

fn run_fmi2(mode: i32) -> Record {
    let guid = CString::new(GUID).unwrap();
    let functions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let (reals, ints, bools) = (outputs_of(VarType::Real), outputs_of(VarType::Integer), outputs_of(VarType::Boolean));
    let inputs_vr: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
    let mut record = Record { reals: vec![], ints: vec![], bools: vec![] };
    unsafe {
        let c = fmi2Instantiate(c"ecu".as_ptr(), fmi2CoSimulation, guid.as_ptr(), c"".as_ptr(), &functions, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetInteger(c, &vr("antiJerk.mode"), 1, &mode), fmi2OK);
        assert_eq!(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let steps = (STOP / STEP).round() as usize;
        for k in 0..steps {
            let t = k as f64 * STEP;
            assert_eq!(fmi2SetReal(c, inputs_vr.as_ptr(), 3, inputs(t).as_ptr()), fmi2OK);
            assert_eq!(fmi2DoStep(c, t, STEP, fmi2True), fmi2OK);
            let mut x = vec![0.0; reals.len()];
            let mut n = vec![0; ints.len()];
            let mut b = vec![0; bools.len()];
            assert_eq!(fmi2GetReal(c, reals.as_ptr(), reals.len(), x.as_mut_ptr()), fmi2OK);
            assert_eq!(fmi2GetInteger(c, ints.as_ptr(), ints.len(), n.as_mut_ptr()), fmi2OK);
            assert_eq!(fmi2GetBoolean(c, bools.as_ptr(), bools.len(), b.as_mut_ptr()), fmi2OK);
            record.reals.extend(x.iter().map(|v| v.to_bits()));
            record.ints.extend(n);
            record.bools.extend(b.iter().map(|&v| v != fmi2False));
        }
        fmi2FreeInstance(c);
    }
    record
}

/// Prints what the FMU logs, for a failing assertion's context.
unsafe extern "C" fn print_log(_: *mut c_void, status: fmi2Status, _: fmi2String, message: fmi2String) {
    let message = unsafe { std::ffi::CStr::from_ptr(message) }.to_string_lossy();
    eprintln!("FMU log, status {status}: {message}");
}

fn instantiate_fmi3(event_mode: bool) -> fmi3Instance {
    let token = CString::new(GUID).unwrap();
    unsafe {
        fmi3InstantiateCoSimulation(
            c"ecu".as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            event_mode,
            event_mode,
            null(),
            0,
            null_mut::<c_void>(),
            Some(print_log),
            None,
        )
    }
}

/// A master with event mode: at each step start it sets `inputs(t)`; where a
/// step ends at a tick (early, if `early_return`), it enters event mode, sets
/// `inputs(tick)` if `sample_at_ticks`, sets the clock and lets the task run.
/// Records the outputs at every communication point of the grid, and the
/// time and the clocked outputs at every tick.
struct EventRun {
    grid: Record,
    ticks: Vec<(f64, Vec<u64>)>,
}

fn run_fmi3_events(mode: i32, h: f64, sample_at_ticks: bool) -> EventRun {
    let (reals, ints, bools) = (outputs_of(VarType::Real), outputs_of(VarType::Integer), outputs_of(VarType::Boolean));
    let clocked: Vec<u32> = VARIABLES
        .iter()
        .filter(|v| TASK_CLOCK.clocked.contains(&v.name) && v.var_type() == VarType::Real)
        .map(|v| v.vr)
        .collect();
    let inputs_vr: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
    let mut run = EventRun { grid: Record { reals: vec![], ints: vec![], bools: vec![] }, ticks: vec![] };
    unsafe {
        let c = instantiate_fmi3(true);
        assert!(!c.is_null());
        assert_eq!(fmi3SetInt32(c, &vr("antiJerk.mode"), 1, &mode, 1), fmi3OK);
        assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
        let (mut interval, mut qualifier) = (0.0, 0);
        assert_eq!(fmi3GetIntervalDecimal(c, &TASK_CLOCK.vr, 1, &mut interval, &mut qualifier), fmi3OK);
        assert_eq!((interval, qualifier), (Params::default().ecu_period, 2), "known in initialisation mode");
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        // With event mode, initialisation ends in event mode: no tick there.
        let mut active = true;
        assert_eq!(fmi3GetClock(c, &TASK_CLOCK.vr, 1, &mut active), fmi3OK);
        assert!(!active, "task 0 ran at initialisation");
        assert_eq!(fmi3EnterStepMode(c), fmi3OK);
        let steps = (STOP / h).round() as usize;
        for k in 0..steps {
            // Steps from k h by h (as the FMI 2.0 master does), the rest of
            // the step after an early return at a tick.
            let (mut t, grid) = (k as f64 * h, (k + 1) as f64 * h);
            let mut size = h;
            loop {
                assert_eq!(fmi3SetFloat64(c, inputs_vr.as_ptr(), 3, inputs(t).as_ptr(), 3), fmi3OK);
                let (mut event, mut terminate, mut early, mut last) = (false, true, false, 0.0);
                let status = fmi3DoStep(c, t, size, false, &mut event, &mut terminate, &mut early, &mut last);
                assert_eq!(status, fmi3OK);
                assert!(!terminate);
                if event {
                    assert_eq!(fmi3EnterEventMode(c), fmi3OK);
                    if sample_at_ticks {
                        assert_eq!(fmi3SetFloat64(c, inputs_vr.as_ptr(), 3, inputs(last).as_ptr(), 3), fmi3OK);
                    }
                    let mut active = false;
                    assert_eq!(fmi3GetClock(c, &TASK_CLOCK.vr, 1, &mut active), fmi3OK);
                    assert!(active, "the clock ticks at {last}");
                    assert_eq!(fmi3SetClock(c, &TASK_CLOCK.vr, 1, &true), fmi3OK);
                    let mut flags = [true; 5];
                    let mut next = 0.0;
                    let [a, b, d, e, f] = &mut flags;
                    assert_eq!(fmi3UpdateDiscreteStates(c, a, b, d, e, f, &mut next), fmi3OK);
                    assert!(!*a && !*b && *f);
                    let mut x = vec![0.0; clocked.len()];
                    assert_eq!(fmi3GetFloat64(c, clocked.as_ptr(), clocked.len(), x.as_mut_ptr(), x.len()), fmi3OK);
                    run.ticks.push((last, x.iter().map(|v| v.to_bits()).collect()));
                    assert_eq!(next, (run.ticks.len() + 1) as f64 * interval, "the next tick, from its count");
                    assert_eq!(fmi3EnterStepMode(c), fmi3OK);
                }
                if !early {
                    break;
                }
                (t, size) = (last, grid - last);
            }
            let mut x = vec![0.0; reals.len()];
            let mut n = vec![0; ints.len()];
            let mut b = vec![false; bools.len()];
            assert_eq!(fmi3GetFloat64(c, reals.as_ptr(), reals.len(), x.as_mut_ptr(), x.len()), fmi3OK);
            assert_eq!(fmi3GetInt32(c, ints.as_ptr(), ints.len(), n.as_mut_ptr(), n.len()), fmi3OK);
            assert_eq!(fmi3GetBoolean(c, bools.as_ptr(), bools.len(), b.as_mut_ptr(), b.len()), fmi3OK);
            run.grid.reals.extend(x.iter().map(|v| v.to_bits()));
            run.grid.ints.extend(n);
            run.grid.bools.extend(b);
        }
        fmi3FreeInstance(c);
    }
    run
}

#[test]
fn with_event_mode_and_the_inputs_of_the_step_start_the_run_is_the_fmi2_run_bit_for_bit() {
    // The 1 ms grid holds every tick: the task runs in event mode instead of
    // inside the step, on the same inputs, so nothing may differ.
    for mode in 0..=3 {
        let events = run_fmi3_events(mode, STEP, false);
        assert_eq!(events.ticks.len(), 60);
        assert_same(&events.grid, &run_fmi2(mode), mode);
    }
}

/// The model itself, stopped at each task instant with that instant's inputs.
fn ticks_of_the_model(mode: i32) -> Vec<(f64, Vec<u64>)> {
    let p = Params { anti_jerk_mode: mode, ..Params::default() };
    let at = |t: f64| {
        let u = inputs(t);
        Inputs { torque_demand: u[0], engine_speed: u[1], wheel_speed: u[2] }
    };
    let mut ecu = EngineEcu::new(&p, 0.0, &at(0.0)).unwrap();
    let mut ticks = Vec::new();
    while ecu.next_task_instant() <= STOP + 1e-9 {
        let t = ecu.next_task_instant();
        ecu.advance_to_task(t).unwrap();
        ecu.set_inputs(&at(t)).unwrap();
        ecu.run_due_task().unwrap();
        let o = ecu.outputs();
        ticks.push((t, [o.torque_request, o.delta_torque, o.combustion_delay].iter().map(|v| v.to_bits()).collect()));
    }
    ticks
}

#[test]
fn a_master_stepping_3_ms_sees_every_task_at_exactly_k_periods_on_the_inputs_of_that_instant() {
    // 3 ms does not divide 10 ms: each step across a tick returns early there.
    for mode in 0..=3 {
        let run = run_fmi3_events(mode, 3e-3, true);
        assert_eq!(run.ticks.len(), 60, "a task every 10 ms up to 0.6 s");
        let model = ticks_of_the_model(mode);
        let one_ms = run_fmi3_events(mode, STEP, true).ticks;
        assert_eq!((model.len(), one_ms.len()), (60, 60));
        for (k, (t, outputs)) in run.ticks.iter().enumerate() {
            // A tick inside a step is returned at k·period itself; one at a
            // step's end at the master's own sum of its steps, which may round
            // off it (by 7e-18 s at 60 ms here): 1e-15 s bounds that rounding.
            assert!((t - (k + 1) as f64 * 0.01).abs() <= 1e-15, "tick {} at {t}", k + 1);
            // The clocked outputs are the model's own at its task instants, on
            // the inputs of those instants, and a 1 ms master sees the same.
            assert_eq!(*outputs, model[k].1, "mode {mode}, tick {}", k + 1);
            assert_eq!(*outputs, one_ms[k].1, "mode {mode}, tick {}", k + 1);
        }
    }
}

#[test]
fn without_early_return_a_step_past_a_tick_is_refused_and_the_clock_is_set_only_at_ticks() {
    let token = CString::new(GUID).unwrap();
    unsafe {
        let c = fmi3InstantiateCoSimulation(
            c"ecu".as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            true,
            false,
            null(),
            0,
            null_mut::<c_void>(),
            None,
            None,
        );
        assert!(!c.is_null());
        assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        let (mut a, mut b, mut d, mut e, mut f, mut next) = (true, true, true, true, false, 0.0);
        assert_eq!(fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut next), fmi3OK);
        assert!(!a && !b && f && next == 0.01, "the first tick");
        assert_eq!(fmi3EnterStepMode(c), fmi3OK);
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, -1.0);
        let mut step = |t: f64, h: f64| fmi3DoStep(c, t, h, false, &mut event, &mut terminate, &mut early, &mut last);
        assert_eq!(step(0.0, 0.012), fmi3Error, "passes the tick at 10 ms");
        assert_eq!(step(0.0, 0.006), fmi3OK, "the refused step changed nothing");
        assert_eq!(fmi3EnterEventMode(c), fmi3OK);
        assert_eq!(fmi3SetClock(c, &TASK_CLOCK.vr, 1, &true), fmi3Error, "no tick at 6 ms");
        assert_eq!(fmi3EnterStepMode(c), fmi3OK);
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, -1.0);
        assert_eq!(fmi3DoStep(c, 0.006, 0.004, false, &mut event, &mut terminate, &mut early, &mut last), fmi3OK);
        assert!(event && !early && last == 0.01);
        assert_eq!(fmi3EnterEventMode(c), fmi3OK);
        assert_eq!(fmi3SetClock(c, &TASK_CLOCK.vr, 1, &false), fmi3Error, "the clock ticks at 10 ms");
        // A master that leaves the tick to fmi3EnterStepMode: the task runs there.
        assert_eq!(fmi3EnterStepMode(c), fmi3OK);
        let mut tasks = 0;
        assert_eq!(fmi3GetInt32(c, &vr("ecu.tasks"), 1, &mut tasks, 1), fmi3OK);
        assert_eq!(tasks, 2);
        fmi3FreeInstance(c);
    }
}

fn run_fmi3(mode: i32) -> Record {
    let (reals, ints, bools) = (outputs_of(VarType::Real), outputs_of(VarType::Integer), outputs_of(VarType::Boolean));
    let inputs_vr: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
    let mut record = Record { reals: vec![], ints: vec![], bools: vec![] };
    unsafe {
        let c = instantiate_fmi3(false);
        assert!(!c.is_null());
        assert_eq!(fmi3SetInt32(c, &vr("antiJerk.mode"), 1, &mode, 1), fmi3OK);
        assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        let steps = (STOP / STEP).round() as usize;
        for k in 0..steps {
            let t = k as f64 * STEP;
            assert_eq!(fmi3SetFloat64(c, inputs_vr.as_ptr(), 3, inputs(t).as_ptr(), 3), fmi3OK);
            let (mut event, mut terminate, mut early, mut last) = (true, true, true, 0.0);
            let status = fmi3DoStep(c, t, STEP, false, &mut event, &mut terminate, &mut early, &mut last);
            assert_eq!(status, fmi3OK);
            assert!(!event && !terminate && !early, "no event mode, no early return");
            assert_eq!(last, t + STEP);
            let mut x = vec![0.0; reals.len()];
            let mut n = vec![0; ints.len()];
            let mut b = vec![false; bools.len()];
            assert_eq!(fmi3GetFloat64(c, reals.as_ptr(), reals.len(), x.as_mut_ptr(), x.len()), fmi3OK);
            assert_eq!(fmi3GetInt32(c, ints.as_ptr(), ints.len(), n.as_mut_ptr(), n.len()), fmi3OK);
            assert_eq!(fmi3GetBoolean(c, bools.as_ptr(), bools.len(), b.as_mut_ptr(), b.len()), fmi3OK);
            record.reals.extend(x.iter().map(|v| v.to_bits()));
            record.ints.extend(n);
            record.bools.extend(b);
        }
        fmi3FreeInstance(c);
    }
    record
}

#[test]
fn a_tip_in_through_fmi3_equals_the_fmi2_run_bit_for_bit() {
    // One model behind both C layers, driven by the same calls: any
    // difference at all, rounding included, would be a defect of a layer.
    for mode in 0..=3 {
        let (two, three) = (run_fmi2(mode), run_fmi3(mode));
        assert!(two.reals.len() > 1000);
        assert_same(&three, &two, mode);
    }
}

#[test]
fn model_exchange_is_refused() {
    let token = CString::new(GUID).unwrap();
    let c = unsafe {
        fmi3InstantiateModelExchange(c"ecu".as_ptr(), token.as_ptr(), null(), false, false, null_mut(), None)
    };
    assert!(c.is_null(), "EngineEcu is Co-Simulation only");
}
