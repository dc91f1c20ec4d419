//! `cargo xtask report [paper|control]`: the control study (module `control`,
//! `docs/control/README.md`), and the paper's Tables 1, 3, 4, 5 and Figures 7, 8, 10
//! recomputed with the packaged FMU, next to the paper's values, in
//! `docs/paper/README.md`; figure data in `docs/paper/data/*.csv`, drawn by
//! `docs/paper/plot.py` into `docs/paper/*.png`.
//!
//! Every scenario runs through the FMU's C ABI with 10 µs communication
//! steps. Q1–Q4 are the FMU's own outputs; the per-impact list replays the
//! recorded trace through the library's [`ClunkMetrics`], so both use one
//! definition.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use driveline_clunk::linear::calibration::{
    BODY_LABELS, MODE_NAMES, TABLE1_FREQUENCIES_HZ_7DOF, TABLE1_FREQUENCIES_HZ_19DOF, TABLE1_SHAPES_7DOF,
    TABLE1_SHAPES_19DOF, mac,
};
use driveline_clunk::linear::dof19::{GearboxDetail, Table1, table1};
use driveline_clunk::metrics::{ClunkMetrics, ImpactNature};
use driveline_clunk::model::layout::LASH_NAMES;
use driveline_clunk::model::parameter_sets::FITTED;
use driveline_clunk::model::params::{ParameterSet, Params};
use driveline_clunk::scenarios::{DRIVE_TORQUE, Event, Shape, TorqueEvent};
use minijinja::{Value, context};

use crate::fmu::{build, project_root};

mod fitted;
use crate::importer::Fmu;
use crate::scenario::{self, LEAD_TIME, Trace};

mod control;
mod template;

/// Communication step of every run: a final-drive contact pulse (~0.12 ms)
/// spans a dozen samples.
const DT: f64 = 1e-5;
/// Samples per row of the figure CSVs (0.1 ms); fast signals keep min and max.
const BIN: usize = 10;
/// Figure time span around the event start [ms].
const FIG_SPAN_MS: (f64, f64) = (-20.0, 300.0);
/// Closings less than this apart belong to one rattle [s].
const RATTLE_GAP: f64 = 2e-3;
const GAMMA: f64 = 1800.0;

/// Paper Tables 3 and 4: Q1 [rpm], Q2 [rad/s²], Q3 [N·m], Q4 for shapes A, B, C.
const TABLE3: [(f64, f64, f64, &str); 3] =
    [(65.0, 9750.0, 194.0, "D(m)"), (60.0, 9100.0, 176.0, "D(m)"), (48.0, 7240.0, 122.0, "S(1)")];
const TABLE4: [(f64, f64, f64, &str); 3] =
    [(58.0, 8800.0, 166.0, "D(m)"), (47.0, 6920.0, 136.0, "D(m)"), (33.0, 4600.0, 91.0, "0")];
/// Paper Table 5: kC11 [N·m/rad], kC21 / gamma, Q1, Q2, Q3, Q4.
const TABLE5: [(f64, f64, f64, f64, f64, &str); 6] = [
    (5.0, 1.0, 38.0, 5200.0, 102.0, "S(m)"),
    (5.0, 0.5, 37.0, 5040.0, 101.0, "S(m)"),
    (5.0, 2.0, 39.0, 5300.0, 104.0, "S(m)"),
    (50.0, 1.0, 16.0, 2320.0, 40.0, "0"),
    (50.0, 0.5, 18.0, 2636.0, 45.0, "0"),
    (50.0, 2.0, 31.0, 3100.0, 56.0, "0"),
];
const LASHES: [&str; 4] = ["inputSpline.lash", "gear3.backlash", "finalDrive.backlash", "driveShaft.lash"];

struct Impact {
    /// Time and trace index of the first sample in contact.
    t: f64,
    k: usize,
    flank: i32,
    q1: f64,
    q3: f64,
    rattle: usize,
}

struct Rattle {
    t: f64,
    flank: i32,
    closings: usize,
    q1: f64,
    q3: f64,
}

/// A finished run: the trace and what the report reads off it.
struct Run {
    event: TorqueEvent,
    trace: Trace,
    q: [f64; 3],
    q4: &'static str,
    impacts: Vec<Impact>,
    rattles: Vec<Rattle>,
    /// First opening of any lash after the event start: time and lash.
    first_opening: Option<(f64, &'static str)>,
    /// First final-drive closing on the flank the new load sits on.
    first_impact: Option<usize>,
    /// The impact whose pulse peak is Q3.
    largest: Option<usize>,
}

impl Run {
    fn new(
        fmu: &Fmu,
        event: TorqueEvent,
        reals: &[(&str, f64)],
        ints: &[(&str, i32)],
        impact_window: f64,
    ) -> Result<Run, String> {
        let trace = scenario::run(fmu, &event, DT, reals, ints)?;
        let q = [trace.last_real("clunk.Q1"), trace.last_real("clunk.Q2"), trace.last_real("clunk.Q3")];
        let q4 = ImpactNature::label_of_code(i64::from(trace.last_int("clunk.Q4")));
        let mut impacts = replay_impacts(&trace, event.start, impact_window);
        let mut rattles: Vec<Rattle> = Vec::new();
        let mut last_t = f64::NEG_INFINITY;
        for i in &mut impacts {
            match rattles.last_mut() {
                Some(r) if i.t - last_t < RATTLE_GAP => {
                    r.closings += 1;
                    r.q1 = r.q1.max(i.q1);
                    r.q3 = r.q3.max(i.q3);
                }
                _ => rattles.push(Rattle { t: i.t, flank: i.flank, closings: 1, q1: i.q1, q3: i.q3 }),
            }
            i.rattle = rattles.len() - 1;
            last_t = i.t;
        }
        let new_flank = if event.final_torque() > event.initial_torque() { 1 } else { -1 };
        let first_impact = impacts.iter().position(|i| i.flank == new_flank);
        let largest = (0..impacts.len()).max_by(|&a, &b| impacts[a].q3.total_cmp(&impacts[b].q3));
        let first_opening = (1..trace.time.len()).filter(|&k| trace.time[k] >= event.start).find_map(|k| {
            LASH_NAMES
                .iter()
                .find(|l| {
                    let c = trace.int(&format!("lash.{l}.contact"));
                    c[k] == 0 && c[k - 1] != 0
                })
                .map(|l| (trace.time[k], *l))
        });
        Ok(Run { event, trace, q, q4, impacts, rattles, first_opening, first_impact, largest })
    }

    fn ms(&self, t: f64) -> f64 {
        (t - self.event.start) * 1e3
    }

    /// Whether the largest pulse came after the rattle of the first impact.
    fn largest_is_re_impact(&self) -> bool {
        match (self.first_impact, self.largest) {
            (Some(f), Some(l)) => self.impacts[l].rattle > self.impacts[f].rattle,
            _ => false,
        }
    }

    /// Where and what the largest pulse is, for the tables.
    fn largest_pulse(&self) -> String {
        self.largest.map_or("—".to_string(), |i| {
            let x = &self.impacts[i];
            let what = match self.first_impact {
                Some(_) if self.largest_is_re_impact() => "re-impact",
                Some(f) if x.rattle == self.impacts[f].rattle => "first impact",
                _ => "lash crossing",
            };
            format!("{:.1} ms, {} flank ({what})", self.ms(x.t), if x.flank > 0 { "drive" } else { "coast" })
        })
    }

    /// Largest pulse of the first impact's rattle [N·m].
    fn first_rattle_q3(&self) -> f64 {
        self.first_impact.map_or(0.0, |f| self.rattles[self.impacts[f].rattle].q3)
    }

    /// Largest pulse after the first impact's rattle [N·m].
    fn re_impact_q3(&self) -> f64 {
        let first = self.first_impact.map_or(usize::MAX, |f| self.impacts[f].rattle);
        self.rattles.iter().skip(first.saturating_add(1)).map(|r| r.q3).fold(0.0, f64::max)
    }

    /// Whether the drive-shaft lash was still open at the first impact.
    fn drive_shaft_open_at_first_impact(&self) -> bool {
        self.first_impact.is_some_and(|f| self.trace.int("lash.driveShaft.contact")[self.impacts[f].k] == 0)
    }

    /// Figure data over [`FIG_SPAN_MS`], 0.1 ms rows.
    fn figure_csv(&self) -> String {
        self.figure_csv_in(FIG_SPAN_MS, BIN)
    }

    /// Figure data over `span` [ms after the event start], rows of `bin`
    /// samples; acceleration and torque as min/max over the row.
    fn figure_csv_in(&self, span: (f64, f64), bin: usize) -> String {
        let tr = &self.trace;
        let n = overall_ratio();
        let g = Params::default().ratio_gear3();
        let rpm = 30.0 / std::f64::consts::PI;
        let mut s = String::from(
            "t_ms,engine_torque,drag_referred,road_referred,engine_rpm,input_shaft_rpm,output_shaft_ref_rpm,\
             differential_ref_rpm,wheels_ref_rpm,accel_df_min,accel_df_max,torque_fd_min,torque_fd_max,\
             displacement_is_df_mrad,contact_fd\n",
        );
        let col = |name: &str| tr.real(name);
        let (te, drag, road) = (col("torque.engine"), col("drag.engineReferred"), col("torque.roadLoad"));
        let (we, wis, wos, wdf, wwv) = (
            col("speed.engine"),
            col("speed.inputShaft"),
            col("speed.outputShaftA"),
            col("speed.differential"),
            col("speed.wheels"),
        );
        let (acc, tfd, disp) =
            (col("accel.differential"), col("torque.finalDrive"), col("displacement.inputShaftToDifferential"));
        let contact = tr.int("lash.finalDrive.contact");
        let mut k = 0;
        while k + bin <= tr.time.len() {
            let t = self.ms(tr.time[k + bin - 1]);
            if t >= span.0 && t <= span.1 {
                let range = k..k + bin;
                let lo_hi =
                    |v: &[f64]| v[range.clone()].iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
                let (a0, a1) = lo_hi(acc);
                let (t0, t1) = lo_hi(tfd);
                let j = k + bin - 1;
                let _ = writeln!(
                    s,
                    "{t:.2},{:.3},{:.4},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{a0:.1},{a1:.1},{t0:.2},{t1:.2},{:.5},{}",
                    te[j],
                    drag[j],
                    road[j] / n,
                    we[j] * rpm,
                    wis[j] * rpm,
                    wos[j] * g * rpm,
                    wdf[j] * n * rpm,
                    wwv[j] * n * rpm,
                    disp[j] * 1e3,
                    contact[j]
                );
            }
            k += bin;
        }
        s
    }

    /// Marked events: first opening, first impact, later rattles, the largest pulse.
    fn events_csv(&self) -> String {
        let mut s = String::from("kind,t_ms,flank,q1_rpm,q3_nm,label\n");
        if let Some((t, lash)) = self.first_opening {
            let _ = writeln!(s, "opening,{:.3},0,,,first lash opening ({lash})", self.ms(t));
        }
        if let Some(i) = self.first_impact {
            let x = &self.impacts[i];
            let _ = writeln!(
                s,
                "first_impact,{:.3},{},{:.2},{:.2},first impact (new flank)",
                self.ms(x.t),
                x.flank,
                x.q1,
                x.q3
            );
        }
        let first = self.first_impact.map_or(usize::MAX, |i| self.impacts[i].rattle);
        for r in self.rattles.iter().skip(first.saturating_add(1)) {
            let _ = writeln!(s, "re_impact,{:.3},{},{:.2},{:.2},re-impact", self.ms(r.t), r.flank, r.q1, r.q3);
        }
        if let Some(i) = self.largest {
            let x = &self.impacts[i];
            let _ = writeln!(s, "largest,{:.3},{},{:.2},{:.2},largest pulse (Q3)", self.ms(x.t), x.flank, x.q1, x.q3);
        }
        s
    }
}

/// Every run of one parameter set: Tables 3 and 4, Table 5, Figure 10.
struct SetRuns {
    set: ParameterSet,
    params: Params,
    /// Tip-in, tip-out; shapes A, B, C.
    tables: Vec<Vec<Run>>,
    table5: Vec<Run>,
    fig10: Vec<Run>,
    /// Figure 10's cases: key, label, the lashes of [`LASHES`].
    cases: [(&'static str, &'static str, [f64; 4]); 3],
}

impl SetRuns {
    fn compute(fmu: &Fmu, set: ParameterSet, impact_window: f64) -> Result<SetRuns, String> {
        // The default set is the FMU's start values; another is selected first.
        let ints: &[(&str, i32)] = if set == ParameterSet::Calibrated { &[] } else { &[("parameterSet", set as i32)] };
        let run = |ev: TorqueEvent, what: &str, reals: &[(&str, f64)]| {
            println!("report: {}, {}{what}", set.name(), ev.name());
            Run::new(fmu, ev, reals, ints, impact_window)
        };
        let mut tables = Vec::new();
        for event in [Event::TipIn, Event::TipOut] {
            let runs = [Shape::Step, Shape::Ramp, Shape::Exponential]
                .into_iter()
                .map(|shape| run(TorqueEvent::new(event, shape, LEAD_TIME), "", &[]))
                .collect::<Result<Vec<_>, _>>()?;
            tables.push(runs);
        }
        let tipout_b = TorqueEvent::new(Event::TipOut, Shape::Ramp, LEAD_TIME);
        let mut table5 = Vec::new();
        for &(k11, g, ..) in &TABLE5 {
            let k21 = g * GAMMA;
            let reals = [
                ("clutch.H1", 0.0),
                ("clutch.H2", 0.0),
                ("clutch.k11", k11),
                ("clutch.k12", k11),
                ("clutch.k21", k21),
                ("clutch.k22", k21),
            ];
            table5.push(run(tipout_b, &format!(", kC11 = {k11}, kC21 = {g} gamma, H1 = H2 = 0"), &reals)?);
        }
        let p = set.params();
        let cases = [
            ("zero", "no backlash", [0.0; 4]),
            ("one", "final drive only", [0.0, 0.0, p.final_drive_backlash, 0.0]),
            ("two", "3rd gear + final drive", [0.0, p.gear3_backlash, p.final_drive_backlash, 0.0]),
        ];
        let mut fig10 = Vec::new();
        for (_, label, lashes) in &cases {
            let reals: Vec<(&str, f64)> = LASHES.iter().copied().zip(lashes.iter().copied()).collect();
            fig10.push(run(tipout_b, &format!(", backlash: {label}"), &reals)?);
        }
        Ok(SetRuns { set, params: p, tables, table5, fig10, cases })
    }

    /// Figure 10's case with one backlash, the contact damping at the top of
    /// the fitted range.
    fn fig10_one_damped(&self, fmu: &Fmu, impact_window: f64) -> Result<Run, String> {
        let top = FITTED.iter().find(|f| f.name == "damping.contactRatio").map_or(0.2, |f| f.high);
        let mut reals: Vec<(&str, f64)> = LASHES.iter().copied().zip(self.cases[1].2).collect();
        reals.push(("damping.contactRatio", top));
        println!("report: {}, tipout_B, final drive only, damping.contactRatio = {top}", self.set.name());
        Run::new(
            fmu,
            TorqueEvent::new(Event::TipOut, Shape::Ramp, LEAD_TIME),
            &reals,
            &[("parameterSet", self.set as i32)],
            impact_window,
        )
    }
}

fn overall_ratio() -> f64 {
    let p = Params::default();
    p.ratio_gear3() * p.ratio_final_drive()
}

/// Each final-drive closing after `start`, measured by a fresh [`ClunkMetrics`]
/// fed the trace from the last sample before the closing (free flight: the
/// pre-impact speed, zero torque) up to the next closing.
fn replay_impacts(tr: &Trace, start: f64, impact_window: f64) -> Vec<Impact> {
    let count = tr.int("lash.finalDrive.impacts");
    let contact = tr.int("lash.finalDrive.contact");
    let disp = tr.real("lash.finalDrive.displacement");
    let (speed, acc, torque) =
        (tr.real("speedReferred.differential"), tr.real("accel.differential"), tr.real("torque.finalDrive"));
    let rpm = 30.0 / std::f64::consts::PI;
    let closings: Vec<usize> =
        (1..tr.time.len()).filter(|&k| count[k] > count[k - 1] && tr.time[k - 1] >= start).collect();
    closings
        .iter()
        .enumerate()
        .map(|(n, &k)| {
            let flank = if contact[k] != 0 {
                contact[k]
            } else if disp[k] > 0.0 {
                1
            } else {
                -1
            };
            let end = closings.get(n + 1).copied().unwrap_or(tr.time.len());
            let mut m = ClunkMetrics::new(tr.time[k - 1], impact_window);
            m.impact(tr.time[k - 1], flank as i8);
            for j in k - 1..end {
                m.sample(tr.time[j], speed[j] * rpm, acc[j], torque[j]);
            }
            Impact { t: tr.time[k], k, flank, q1: m.q1(), q3: m.q3(), rattle: 0 }
        })
        .collect()
}

/// Per metric: |change| from kC11 = 5 to 50 at gamma, and the largest change
/// from kC21 = 0.5 gamma to 2 gamma at either kC11 (rows in `TABLE5`'s order).
fn table5_sensitivity(table5: &[Run]) -> [(f64, f64); 3] {
    let spread = |rows: &[usize], i: usize| {
        let v: Vec<f64> = rows.iter().map(|&k| table5[k].q[i]).collect();
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    };
    std::array::from_fn(|i| ((table5[0].q[i] - table5[3].q[i]).abs(), spread(&[1, 2], i).max(spread(&[4, 5], i))))
}

fn decreasing(v: [f64; 3]) -> bool {
    v[0] > v[1] && v[1] > v[2]
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// `cargo xtask report [paper|control]`: both reports unless one is named.
pub fn run(args: &[String]) -> Result<(), String> {
    match args {
        [] => {
            paper()?;
            control::run()
        }
        [a] if a == "paper" => paper(),
        [a] if a == "control" => control::run(),
        _ => Err(format!("usage: cargo xtask report [paper|control], got `{}`", args.join(" "))),
    }
}

fn paper() -> Result<(), String> {
    let wall = Instant::now();
    let root = project_root();
    let out = root.join("docs/paper");
    let data = out.join("data");
    std::fs::create_dir_all(&data).map_err(|e| format!("creating {}: {e}", data.display()))?;

    scenario::write_input_files(&[])?;
    let path = build()?;
    let fmu = Fmu::load(&path, &root.join("target/fmu/unpacked-report"))?;
    let (fmu_modal, impact_window) = fmu_constants(&fmu)?;
    let sim_start = Instant::now();

    let default = SetRuns::compute(&fmu, ParameterSet::Calibrated, impact_window)?;
    let fitted = SetRuns::compute(&fmu, ParameterSet::PaperTransients, impact_window)?;
    let damped = fitted.fig10_one_damped(&fmu, impact_window)?;
    for (runs, fig) in default.tables.iter().zip(["fig7_tipin_B", "fig8_tipout_B"]) {
        let b = &runs[1];
        write_file(&data.join(format!("{fig}.csv")), &b.figure_csv())?;
        write_file(&data.join(format!("{fig}_events.csv")), &b.events_csv())?;
    }
    for (set, prefix) in [(&default, "fig10"), (&fitted, "fig10_fitted")] {
        // Enlarged at full resolution around the first impact with one backlash.
        let one = &set.fig10[1];
        let t1 = one.first_impact.map_or(50.0, |i| one.ms(one.impacts[i].t));
        let zoom = ((t1 - 2.0).floor(), (t1 - 2.0).floor() + 8.0);
        for (r, (key, ..)) in set.fig10.iter().zip(&set.cases) {
            write_file(&data.join(format!("{prefix}_{key}.csv")), &r.figure_csv())?;
            write_file(&data.join(format!("{prefix}_{key}_zoom.csv")), &r.figure_csv_in(zoom, 1))?;
            write_file(&data.join(format!("{prefix}_{key}_events.csv")), &r.events_csv())?;
        }
    }
    let sim_time = sim_start.elapsed();

    let plotting = plot(&root);
    let md = markdown(&fmu_modal, &default, &fitted, &damped, &plotting)?;
    write_file(&out.join("README.md"), &md)?;

    println!("\nwrote {} and {}", out.join("README.md").display(), data.display());
    match &plotting {
        Ok(msg) => println!("plots: {msg}"),
        Err(why) => println!("plots: SKIPPED — {why}"),
    }
    for set in [&default, &fitted] {
        for (runs, name) in set.tables.iter().zip(["tip-in", "tip-out"]) {
            let q: Vec<String> = runs
                .iter()
                .map(|r| format!("{} {:.1}/{:.0}/{:.1}/{}", r.event.shape.letter(), r.q[0], r.q[1], r.q[2], r.q4))
                .collect();
            println!("  {}, {name} Q1/Q2/Q3/Q4: {}", set.set.name(), q.join("  "));
        }
    }
    println!("simulations {:.1} s, total {:.1} s", sim_time.as_secs_f64(), wall.elapsed().as_secs_f64());
    Ok(())
}

/// `modal.f1..f3` and `clunk.impactWindow` as the FMU reports them.
fn fmu_constants(fmu: &Fmu) -> Result<([f64; 3], f64), String> {
    let mut inst = fmu.instantiate("report", false)?;
    inst.setup(0.0, None)?;
    inst.enter_initialization()?;
    let names = ["modal.f1", "modal.f2", "modal.f3", "clunk.impactWindow"];
    let vrs: Vec<u32> = names.iter().map(|n| fmu.vr(n)).collect::<Result<_, _>>()?;
    let mut v = [0.0; 4];
    inst.get_reals(&vrs, &mut v)?;
    inst.exit_initialization()?;
    inst.terminate()?;
    Ok(([v[0], v[1], v[2]], v[3]))
}

/// Runs `docs/paper/plot.py` with the matplotlib of the report venv.
fn plot(root: &Path) -> Result<String, String> {
    let python = report_python(root)?;
    let status = Command::new(&python).arg(root.join("docs/paper/plot.py")).arg(root.join("docs/paper")).status();
    match status {
        Ok(s) if s.success() => {
            Ok("docs/paper/fig7_tipin_B.png, fig8_tipout_B.png, fig10_backlash.png, fig10_backlash_fitted.png".into())
        }
        Ok(s) => Err(format!("docs/paper/plot.py failed ({s})")),
        Err(e) => Err(format!("could not run docs/paper/plot.py: {e}")),
    }
}

/// The Python of `target/report-venv`, with the matplotlib pinned in
/// `docs/paper/requirements.txt`; the venv is created when missing or stale.
pub(crate) fn report_python(root: &Path) -> Result<std::path::PathBuf, String> {
    let venv = root.join("target/report-venv");
    let python = venv.join("bin/python");
    let requirements = root.join("docs/paper/requirements.txt");
    let wanted =
        std::fs::read_to_string(&requirements).map_err(|e| format!("reading {}: {e}", requirements.display()))?;
    let stamp = venv.join("installed-requirements.txt");
    let run = |cmd: &mut Command, what: &str| -> Result<(), String> {
        let status = cmd.status().map_err(|e| format!("could not run {what}: {e}"))?;
        if status.success() { Ok(()) } else { Err(format!("{what} failed ({status})")) }
    };
    if !python.exists() {
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv), "python3 -m venv target/report-venv")?;
    }
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        run(
            Command::new(&python)
                .args(["-m", "pip", "install", "--disable-pip-version-check", "-q", "-r"])
                .arg(&requirements),
            "pip install -r docs/paper/requirements.txt",
        )?;
        std::fs::write(&stamp, &wanted).map_err(|e| e.to_string())?;
    }
    Ok(python)
}

/// The report's text: `xtask/templates/paper.md` filled in with the results.
fn markdown(
    fmu_modal: &[f64; 3],
    default: &SetRuns,
    fitted: &SetRuns,
    damped: &Run,
    plotting: &Result<String, String>,
) -> Result<String, String> {
    let (tables, table5, fig10, cases) = (&default.tables, &default.table5, &default.fig10, &default.cases);
    let p = Params::default();
    let t = table1(&p, &GearboxDetail::default());
    let ordered =
        |runs: &[Run]| -> [bool; 3] { std::array::from_fn(|i| decreasing([runs[0].q[i], runs[1].q[i], runs[2].q[i]])) };
    let shape_tables: Vec<Value> = tables
        .iter()
        .zip(&fitted.tables)
        .zip([&TABLE3, &TABLE4])
        .map(|((runs, fits), paper)| {
            context! { table => shape_table(runs, fits, paper), ordered => ordered(runs), ordered_fitted => ordered(fits) }
        })
        .collect();
    let table5_sensitivity: Vec<Value> = [(table5, "Ours"), (&fitted.table5, "Fitted")]
        .into_iter()
        .map(|(runs, name)| {
            let sens = table5_sensitivity(runs);
            context! {
                name,
                k11 => sens.map(|s| s.0),
                k21 => sens.map(|s| s.1),
                more_k11 => sens.iter().all(|(a, b)| a > b),
            }
        })
        .collect();
    let figures: Vec<Value> = tables
        .iter()
        .zip(["fig7_tipin_B", "fig8_tipout_B"])
        .map(|(runs, file)| {
            let b = &runs[1];
            context! {
                file,
                rattles => rattle_table(b),
                first_opening => b.first_opening.map(|(t, lash)| context! { lash, ms => b.ms(t) }),
            }
        })
        .collect();
    let f = &fitted.params;
    let ctx = context! {
        step_us => DT * 1e6,
        plotting_error => plotting.as_ref().err(),
        fmu_modal,
        table1 => table1_table(&t),
        impact_window_ms => p.clunk_impact_window * 1e3,
        shape_tables,
        gamma => GAMMA,
        table5 => table5_table(table5, &fitted.table5),
        table5_sensitivity,
        figures,
        gear3_backlash_mm => p.gear3_backlash * 1e3,
        final_drive_backlash_mm => p.final_drive_backlash * 1e3,
        fig10_table => fig10_table(fig10, cases),
        fitted_gear3_backlash_mm => f.gear3_backlash * 1e3,
        fitted_final_drive_backlash_mm => f.final_drive_backlash * 1e3,
        fig10_table_fitted => fig10_table(&fitted.fig10, &fitted.cases),
        d => discussion(tables, table5, fig10, &t),
        f => fitted::section(default, fitted, damped),
    };
    template::render("paper.md", include_str!("../templates/paper.md"), ctx)
}

/// Table 1: the 7-DOF and 19-DOF modes next to the paper's.
fn table1_table(t: &Table1) -> String {
    let mut rows = Vec::new();
    let mut header = String::from("| |");
    for name in MODE_NAMES {
        let _ = write!(header, " {name} 7-DOF | paper | 19-DOF | paper |");
    }
    rows.push(header);
    rows.push(format!("|---|{}", "---:|".repeat(12)));
    let mut f = String::from("| f [Hz] |");
    for r in 0..3 {
        let _ = write!(
            f,
            " {:.2} | {:.1} | {:.2} | {:.1} |",
            t.frequencies_hz_7dof[r],
            TABLE1_FREQUENCIES_HZ_7DOF[r],
            t.frequencies_hz_19dof[r],
            TABLE1_FREQUENCIES_HZ_19DOF[r]
        );
    }
    rows.push(f);
    for (i, label) in BODY_LABELS.iter().enumerate() {
        let mut row = format!("| {label} |");
        for r in 0..3 {
            let _ = write!(
                row,
                " {:.3} | {:.3} | {:.3} | {:.3} |",
                t.shapes_7dof[r][i], TABLE1_SHAPES_7DOF[r][i], t.shapes_19dof[r][i], TABLE1_SHAPES_19DOF[r][i]
            );
        }
        rows.push(row);
    }
    let mut mac_row = String::from("| MAC vs paper |");
    for r in 0..3 {
        let _ = write!(
            mac_row,
            " {:.4} | | {:.4} | |",
            mac(&t.shapes_7dof[r], &TABLE1_SHAPES_7DOF[r]),
            mac(&t.shapes_19dof[r], &TABLE1_SHAPES_19DOF[r])
        );
    }
    rows.push(mac_row);
    rows.join("\n")
}

/// Table 3 or 4: one event's three shapes, defaults and fitted set, next to the paper.
fn shape_table(runs: &[Run], fits: &[Run], paper: &[(f64, f64, f64, &str); 3]) -> String {
    let mut rows = vec![
        "| shape | Q1 [rpm] | fitted | paper | Q2 [rad/s²] | fitted | paper | Q3 [N·m] | fitted | paper | Q4 | fitted | paper | impacts | fitted | largest pulse at | fitted |".to_string(),
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|---:|---:|---|---|".to_string(),
    ];
    for ((r, f), pv) in runs.iter().zip(fits).zip(paper.iter()) {
        rows.push(format!(
            "| {} | {:.1} | {:.1} | {} | {:.0} | {:.0} | {} | {:.1} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.event.shape.letter(),
            r.q[0],
            f.q[0],
            pv.0,
            r.q[1],
            f.q[1],
            pv.1,
            r.q[2],
            f.q[2],
            pv.2,
            r.q4,
            f.q4,
            pv.3,
            r.trace.last_int("clunk.impacts"),
            f.trace.last_int("clunk.impacts"),
            r.largest_pulse(),
            f.largest_pulse()
        ));
    }
    rows.join("\n")
}

/// Table 5: the pre-damper and main-stage rates, defaults and fitted set, next to the paper.
fn table5_table(table5: &[Run], fits: &[Run]) -> String {
    let mut rows = vec![
        "| kC11 [N·m/rad] | kC21 | Q1 [rpm] | fitted | paper | Q2 [rad/s²] | fitted | paper | Q3 [N·m] | fitted | paper | Q4 | fitted | paper | impacts | fitted |".to_string(),
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|---:|---:|".to_string(),
    ];
    for ((r, f), pv) in table5.iter().zip(fits).zip(TABLE5.iter()) {
        let g = if pv.1 == 1.0 { "gamma".to_string() } else { format!("{} gamma", pv.1) };
        rows.push(format!(
            "| {} | {g} | {:.1} | {:.1} | {} | {:.0} | {:.0} | {} | {:.1} | {:.1} | {} | {} | {} | {} | {} | {} |",
            pv.0,
            r.q[0],
            f.q[0],
            pv.2,
            r.q[1],
            f.q[1],
            pv.3,
            r.q[2],
            f.q[2],
            pv.4,
            r.q4,
            f.q4,
            pv.5,
            r.trace.last_int("clunk.impacts"),
            f.trace.last_int("clunk.impacts")
        ));
    }
    rows.join("\n")
}

/// The final-drive rattles of a figure's run.
fn rattle_table(b: &Run) -> String {
    let mut rows = vec![
        "| t after event start [ms] | flank | closings | largest pulse [N·m] | speed change [rpm] |".to_string(),
        "|---:|---|---:|---:|---:|".to_string(),
    ];
    for r in &b.rattles {
        rows.push(format!(
            "| {:.2} | {} | {} | {:.1} | {:.1} |",
            b.ms(r.t),
            flank_name(r.flank),
            r.closings,
            r.q3,
            r.q1
        ));
    }
    rows.join("\n")
}

/// Figure 10's table of one set's three cases.
fn fig10_table(fig10: &[Run], cases: &[(&str, &str, [f64; 4]); 3]) -> String {
    let mut rows = vec![
        "| backlash | final-drive closings | rattles | Q1 [rpm] | Q2 [rad/s²] | Q3 [N·m] | Q4 | pulses of the first rattle [N·m] | later rattles: t [ms] flank, largest pulse [N·m] |".to_string(),
        "|---|---:|---:|---:|---:|---:|---|---|---|".to_string(),
    ];
    for (r, (_, label, _)) in fig10.iter().zip(cases.iter()) {
        let first: Vec<String> = r.impacts.iter().filter(|i| i.rattle == 0).map(|i| format!("{:.0}", i.q3)).collect();
        let later: Vec<String> = r
            .rattles
            .iter()
            .skip(1)
            .take(5)
            .map(|x| format!("{:.1} {} {:.0}", r.ms(x.t), flank_name(x.flank), x.q3))
            .collect();
        let more = if r.rattles.len() > 6 { "; …" } else { "" };
        let dash = |v: Vec<String>, sep: &str| if v.is_empty() { "—".to_string() } else { v.join(sep) };
        rows.push(format!(
            "| {label} | {} | {} | {:.1} | {:.0} | {:.1} | {} | {} | {}{more} |",
            r.impacts.len(),
            r.rattles.len(),
            r.q[0],
            r.q[1],
            r.q[2],
            r.q4,
            dash(first, ", "),
            dash(later, "; ")
        ));
    }
    rows.join("\n")
}

fn flank_name(f: i32) -> &'static str {
    if f > 0 { "drive" } else { "coast" }
}

/// What the discussion reads off the default set's runs.
fn discussion(tables: &[Vec<Run>], table5: &[Run], fig10: &[Run], t: &Table1) -> Value {
    let q = |e: usize, i: usize| [tables[e][0].q[i], tables[e][1].q[i], tables[e][2].q[i]];

    let frequency_error =
        (0..3).map(|r| (t.frequencies_hz_7dof[r] / TABLE1_FREQUENCIES_HZ_7DOF[r] - 1.0).abs()).fold(0.0, f64::max);
    let shape_error = (0..3)
        .flat_map(|r| (0..7).map(move |i| (r, i)))
        .map(|(r, i)| (t.shapes_7dof[r][i] - TABLE1_SHAPES_7DOF[r][i]).abs())
        .fold(0.0, f64::max);

    let all_ordered = (0..2).all(|e| (0..3).all(|i| decreasing(q(e, i))));
    // Per metric, the least and largest ratio of ours over the paper's.
    let ratio = |e: usize, i: usize, paper: &[(f64, f64, f64, &str); 3]| {
        let v = q(e, i);
        let (lo, hi) = (0..3)
            .map(|k| v[k] / [paper[k].0, paper[k].1, paper[k].2][i])
            .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
        [lo, hi]
    };
    let r3: [[f64; 2]; 3] = std::array::from_fn(|i| ratio(0, i, &TABLE3));
    let r4: [[f64; 2]; 3] = std::array::from_fn(|i| ratio(1, i, &TABLE4));
    let q1_smaller = [1.0 / r3[0][1].max(r4[0][1]), 1.0 / r3[0][0].min(r4[0][0])];

    // Where the largest pulse is, per event.
    let largest_pulses: Vec<Value> = [(0, "tip-in"), (1, "tip-out")]
        .into_iter()
        .map(|(e, event)| {
            let re: Vec<&Run> = tables[e].iter().filter(|r| r.largest_is_re_impact()).collect();
            let re_impacts: Vec<Value> = re
                .iter()
                .map(|r| {
                    let f = &r.impacts[r.first_impact.expect("a re-impact follows a first impact")];
                    let l = &r.impacts[r.largest.expect("has a largest pulse")];
                    context! {
                        shape => r.event.shape.letter(),
                        q3 => l.q3,
                        after_ms => (l.t - f.t) * 1e3,
                        first_q3 => r.first_rattle_q3(),
                        drive_shaft_open => r.drive_shaft_open_at_first_impact(),
                    }
                })
                .collect();
            let calm: Vec<Value> = tables[e]
                .iter()
                .filter(|r| !r.largest_is_re_impact())
                .map(|r| context! { shape => r.event.shape.letter(), re_impact_q3 => r.re_impact_q3() })
                .collect();
            let flank = re.first().map_or("", |r| flank_name(r.impacts[r.largest.unwrap_or(0)].flank));
            context! { event, re_impacts, calm, flank }
        })
        .collect();
    let tipin_peaks: Vec<Value> = tables[0]
        .iter()
        .map(|r| {
            let tfd = r.trace.real("torque.finalDrive");
            let peak =
                (0..tfd.len()).filter(|&k| r.trace.time[k] >= r.event.start).map(|k| tfd[k]).fold(f64::MIN, f64::max);
            context! { shape => r.event.shape.letter(), torque => peak }
        })
        .collect();
    let first_q3: Vec<f64> = tables[0].iter().map(Run::first_rattle_q3).collect();
    // Worth saying only when the first impacts alone would rank the shapes wrongly.
    let first_impact_q3 = (first_q3[0] < first_q3[2] && first_q3[1] < first_q3[2]).then_some(first_q3);
    let q4: Vec<Value> = (0..2)
        .flat_map(|e| {
            tables[e].iter().map(move |r| {
                context! { event => ["tip-in", "tip-out"][e], shape => r.event.shape.letter(), q4 => r.q4 }
            })
        })
        .collect();

    let k11_more = (0..3).all(|i| {
        let a = (table5[0].q[i] - table5[3].q[i]).abs();
        let b = [(1, 2), (4, 5)].iter().map(|&(x, y)| (table5[x].q[i] - table5[y].q[i]).abs()).fold(0.0, f64::max);
        a > b
    });
    let (zero, one, two) = (&fig10[0], &fig10[1], &fig10[2]);
    context! {
        frequency_error_pct => 100.0 * frequency_error,
        shape_error,
        all_ordered,
        tipin => r3,
        tipout => r4,
        q1_smaller,
        largest_pulses,
        tipin_peaks,
        steady_final_drive_torque => DRIVE_TORQUE * overall_ratio(),
        first_impact_q3,
        q4,
        k11_more,
        table5_q3 => [table5[0].q[2], table5[3].q[2]],
        fig10 => context! {
            zero_closings => zero.impacts.len(),
            zero_q2 => zero.q[1],
            one_q3 => one.q[2],
            two_q3 => two.q[2],
            one_first_pulses => one.impacts.iter().filter(|i| i.rattle == 0).count(),
            two_first_pulses => two.impacts.iter().filter(|i| i.rattle == 0).count(),
        },
    }
}
