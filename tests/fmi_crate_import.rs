//! The packaged `DrivelineClunk.fmu` under an independent importer: the `fmi`
//! crate unpacks the archive, parses `modelDescription.xml` with its own schema,
//! loads the binary with `dlopen` and drives it through the C ABI.

#[path = "common/packaged.rs"]
mod packaged;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::{FmiImport, FmiStatus};

const MODEL_IDENTIFIER: &str = "DrivelineClunk";
/// The default consistent initial state runs the engine at 2500 rpm.
const INITIAL_ENGINE_SPEED: f64 = 2500.0 * std::f64::consts::PI / 30.0;
/// A mild positive load: the driveline stays on its drive flanks and speeds up slowly.
const ENGINE_TORQUE: f64 = 50.0;
/// 0.2 s of simulated time in 1 ms communication steps.
const STEP_SIZE: f64 = 1e-3;
const STEP_COUNT: usize = 200;

fn project_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The archive `cargo xtask fmu` packaged from the current sources, once per test run.
fn packaged_fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| packaged::fmus(project_root(), &[MODEL_IDENTIFIER]).remove(0))
}

fn load() -> Fmi2Import {
    fmi::import::from_path::<Fmi2Import>(packaged_fmu()).expect("the fmi crate imports the FMU")
}

fn value_reference(import: &Fmi2Import, name: &str) -> u32 {
    import.model_description().model_variable_by_name(name).unwrap_or_else(|e| panic!("{name}: {e}")).value_reference
}

#[test]
fn the_model_description_parses_with_the_fmi_schema() {
    let import = load();
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, MODEL_IDENTIFIER);
    assert_eq!(md.guid, driveline_clunk::fmu::GUID, "the archive was packaged from these sources");
    let cs = md.co_simulation.as_ref().expect("a Co-Simulation interface");
    assert_eq!(cs.model_identifier, MODEL_IDENTIFIER);
    let me = md.model_exchange.as_ref().expect("a Model Exchange interface");
    assert_eq!(me.model_identifier, MODEL_IDENTIFIER, "one binary for both interfaces");
    // The 13 switching functions and the impact pulse's turning points.
    assert_eq!(md.num_event_indicators(), 14);
    for name in ["engineTorque", "roadDragTorque", "speed.engine", "torque.finalDrive", "inertia.engine"] {
        value_reference(&import, name);
    }
}

#[test]
fn a_co_simulation_run_gives_plausible_outputs() {
    let import = load();
    let engine_torque = value_reference(&import, "engineTorque");
    let engine_speed = value_reference(&import, "speed.engine");
    let final_drive_torque = value_reference(&import, "torque.finalDrive");
    let gear3_ratio = value_reference(&import, "ratio.gear3");
    let final_drive_ratio = value_reference(&import, "ratio.finalDrive");

    let mut instance = import.instantiate_cs("fmi-crate", false, false).expect("fmi2Instantiate");
    assert_eq!(instance.get_version(), "2.0");
    assert_eq!(instance.get_types_platform(), "default");

    instance.set_real(&[engine_torque], &[ENGINE_TORQUE]).expect("fmi2SetReal(engineTorque) before initialisation");
    instance.setup_experiment(None, 0.0, None).expect("fmi2SetupExperiment");
    instance.enter_initialization_mode().expect("fmi2EnterInitializationMode");
    instance.exit_initialization_mode().expect("fmi2ExitInitializationMode");

    let mut outputs = [0.0; 2];
    instance.get_real(&[engine_speed, final_drive_torque], &mut outputs).expect("fmi2GetReal at t = 0");
    let [speed_at_start, torque_at_start] = outputs;
    // The initial state is built at exactly the declared engine speed.
    assert!((speed_at_start - INITIAL_ENGINE_SPEED).abs() < 1e-9, "engine speed at t = 0: {speed_at_start} rad/s");
    assert!(torque_at_start > 0.0, "a positive engine torque loads the final drive: {torque_at_start} N.m");

    let mut t = 0.0;
    let mut speeds = Vec::with_capacity(STEP_COUNT);
    let mut torques = Vec::with_capacity(STEP_COUNT);
    for step in 0..STEP_COUNT {
        instance.do_step(t, STEP_SIZE, true).unwrap_or_else(|e| panic!("fmi2DoStep {step} at t = {t}: {e}"));
        t += STEP_SIZE;
        instance.get_real(&[engine_speed, final_drive_torque], &mut outputs).expect("fmi2GetReal");
        speeds.push(outputs[0]);
        torques.push(outputs[1]);
    }
    assert!(speeds.iter().chain(&torques).all(|x| x.is_finite()), "every output is finite");

    let speed_at_end = *speeds.last().expect("200 steps");
    // A 50 N.m surplus on a car's inertia changes the engine speed by a few
    // rad/s in 0.2 s, nowhere near 5 % of 2500 rpm.
    let speed_band = 0.05 * INITIAL_ENGINE_SPEED;
    for (i, s) in speeds.iter().enumerate() {
        assert!(
            (s - INITIAL_ENGINE_SPEED).abs() < speed_band,
            "engine speed {s} rad/s after step {i} is far from 2500 rpm"
        );
    }
    assert!(
        speed_at_end > speed_at_start,
        "the engine torque exceeds the losses: {speed_at_start} -> {speed_at_end} rad/s"
    );
    // The differential receives the engine torque times the overall ratio,
    // less what transaxle drag and the gearbox's own inertia take: a few percent.
    // Losses above 20 % (or any gain) would mean a wrong load path.
    let mut ratios = [0.0; 2];
    instance.get_real(&[gear3_ratio, final_drive_ratio], &mut ratios).expect("fmi2GetReal of calculated parameters");
    let rigid_torque = ENGINE_TORQUE * ratios[0] * ratios[1];
    for (i, q) in torques.iter().enumerate() {
        assert!(
            *q > 0.8 * rigid_torque && *q < rigid_torque,
            "final-drive torque {q} N.m after step {i}, rigid {rigid_torque} N.m"
        );
    }

    let last_time = instance.last_successful_time().expect("fmi2GetRealStatus(fmi2LastSuccessfulTime)");
    // 200 additions of 1e-3 agree with 0.2 to a few ulps of 0.2.
    assert!((last_time - STEP_COUNT as f64 * STEP_SIZE).abs() < 1e-12, "last successful time {last_time}");
    instance.terminate().expect("fmi2Terminate");
}

#[test]
fn fmu_states_round_trip_through_the_fmi_crate() {
    let import = load();
    let engine_torque = value_reference(&import, "engineTorque");
    let engine_speed = value_reference(&import, "speed.engine");

    let mut instance = import.instantiate_cs("fmi-crate-state", false, false).expect("fmi2Instantiate");
    instance.set_real(&[engine_torque], &[ENGINE_TORQUE]).expect("fmi2SetReal");
    instance.setup_experiment(None, 0.0, None).expect("fmi2SetupExperiment");
    instance.enter_initialization_mode().expect("fmi2EnterInitializationMode");
    instance.exit_initialization_mode().expect("fmi2ExitInitializationMode");
    // 10 ms of history before the snapshot, then 10 ms after it.
    let mut t = 0.0;
    for _ in 0..10 {
        instance.do_step(t, STEP_SIZE, true).expect("fmi2DoStep");
        t += STEP_SIZE;
    }
    let saved = instance.get_fmu_state().expect("fmi2GetFMUstate");
    let bytes = instance.serialize_fmu_state(&saved).expect("fmi2SerializeFMUstate");
    let continue_from = |instance: &mut fmi::fmi2::instance::InstanceCS, t0: f64| {
        let mut t = t0;
        let mut out = [0.0];
        for _ in 0..10 {
            instance.do_step(t, STEP_SIZE, true).expect("fmi2DoStep");
            t += STEP_SIZE;
        }
        instance.get_real(&[engine_speed], &mut out).expect("fmi2GetReal");
        out[0]
    };
    let first = continue_from(&mut instance, t);
    instance.set_fmu_state(&saved).ok().expect("fmi2SetFMUstate");
    let again = continue_from(&mut instance, t);
    assert_eq!(first.to_bits(), again.to_bits(), "the restored state continues bit for bit");

    let restored = instance.deserialize_fmu_state(&bytes).expect("fmi2DeSerializeFMUstate");
    instance.set_fmu_state(&restored).ok().expect("fmi2SetFMUstate of the deserialized state");
    let from_bytes = continue_from(&mut instance, t);
    assert_eq!(first.to_bits(), from_bytes.to_bits(), "the deserialized state continues bit for bit");
}

#[test]
fn a_wrong_step_start_is_rejected_through_the_fmi_crate() {
    let import = load();
    let instance = {
        let mut i = import.instantiate_cs("fmi-crate-misuse", false, false).expect("fmi2Instantiate");
        i.setup_experiment(None, 0.0, None).expect("fmi2SetupExperiment");
        i.enter_initialization_mode().expect("fmi2EnterInitializationMode");
        i.exit_initialization_mode().expect("fmi2ExitInitializationMode");
        i
    };
    // The FMU is at t = 0; a master that believes it is at t = 1 is told so.
    assert!(matches!(instance.do_step(1.0, STEP_SIZE, true), Err(fmi::fmi2::Fmi2Error::Error)));
    instance.do_step(0.0, STEP_SIZE, true).expect("the right communication point is still accepted");
}
