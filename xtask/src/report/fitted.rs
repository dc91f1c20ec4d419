//! The report's account of the paper-transients set (`parameterSet` = 1):
//! what was fitted and inside which ranges, Table 1 with it, the residuals
//! against Tables 3 and 4 next to the defaults', and the checks it was not
//! fitted to (Table 5, Figure 10).

use driveline_clunk::fmu::variables::{Access, VARIABLES};
use driveline_clunk::linear::calibration::{MODE_NAMES, TABLE1_FREQUENCIES_HZ_7DOF, report};
use driveline_clunk::model::parameter_sets::FITTED;
use minijinja::{Value, context};

use super::{Run, SetRuns, TABLE3, TABLE4, TABLE5, table5_sensitivity};
use crate::fmu::project_root;

const FIT_FILE: &str = "docs/paper/fit/paper_transients.toml";
const RESULT_FILE: &str = "docs/paper/fit/paper_transients.result.json";
/// The acceptance band of the set on Q1-Q3.
const BAND: f64 = 0.25;

/// A value in the unit engineers read it in: lashes in mm or degrees.
fn shown(x: f64, unit: &str) -> String {
    match unit {
        "m" => format!("{:.4} mm", x * 1e3),
        "rad" => format!("{:.3}°", x.to_degrees()),
        "1" => format!("{x:.4}"),
        _ => format!("{} {}", sig(x), unit.replace('.', "·")),
    }
}

fn sig(x: f64) -> String {
    if x.abs() >= 1e5 { format!("{x:.3e}") } else { format!("{}", (x * 1e4).round() / 1e4) }
}

/// Model over paper of Q1-Q3 per event (tip-in A, B, C, tip-out A, B, C).
fn ratios(set: &SetRuns) -> Vec<[f64; 3]> {
    let paper: Vec<[f64; 3]> = TABLE3.iter().chain(TABLE4.iter()).map(|p| [p.0, p.1, p.2]).collect();
    set.tables.iter().flatten().zip(paper).map(|(r, p)| [r.q[0] / p[0], r.q[1] / p[1], r.q[2] / p[2]]).collect()
}

fn q4_matches(set: &SetRuns) -> usize {
    let paper = TABLE3.iter().chain(TABLE4.iter()).map(|p| p.3);
    set.tables.iter().flatten().zip(paper).filter(|(r, p)| r.q4 == *p).count()
}

fn within(r: &[[f64; 3]]) -> usize {
    r.iter().flatten().filter(|x| (**x - 1.0).abs() <= BAND).count()
}

/// Root mean square of ln(model / paper) over Q1-Q3.
fn rms_log(r: &[[f64; 3]]) -> f64 {
    let v: Vec<f64> = r.iter().flatten().map(|x| x.max(1e-3).ln()).collect();
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Time between the first two closings of the first impact's rattle [ms].
fn gap_ms(r: &Run) -> f64 {
    let first: Vec<f64> = r.impacts.iter().filter(|i| i.rattle == 0).map(|i| i.t).collect();
    if first.len() > 1 { (first[1] - first[0]) * 1e3 } else { f64::NAN }
}

fn percent(a: f64, b: f64) -> f64 {
    100.0 * (b / a - 1.0)
}

/// A run's first impact on the new flank as the text tells it: when, its
/// rattle's largest pulse, the other lashes still open (none without one).
fn first_impact(r: &Run) -> Value {
    let Some(f) = r.first_impact else { return Value::from(()) };
    let open_lashes: Vec<&str> = super::LASH_NAMES
        .iter()
        .copied()
        .filter(|l| *l != "finalDrive" && r.trace.int(&format!("lash.{l}.contact"))[r.impacts[f].k] == 0)
        .collect();
    context! { ms => r.ms(r.impacts[f].t), q3 => r.first_rattle_q3(), open_lashes }
}

/// The paper-transients section's values and tables, for `templates/paper.md`.
/// `damped`: Figure 10's case with one backlash, the set with the contact
/// damping at the top of its range.
pub(super) fn section(default: &SetRuns, fitted: &SetRuns, damped: &Run) -> Value {
    let (p, d) = (&fitted.params, &default.params);

    // --- what was fitted ---
    let mut rows = vec![
        "| parameter | fitted | default | range searched | why that range |".to_string(),
        "|---|---:|---:|---|---|".to_string(),
    ];
    let mut at_edge = Vec::new();
    for f in FITTED {
        let Some((get, unit)) = VARIABLES.iter().find_map(|v| match v.access {
            Access::RealParam { get, .. } if v.name == f.name => Some((get, v.unit)),
            _ => None,
        }) else {
            continue;
        };
        let x = get(p);
        // Within 2 % of the range's log width from either end.
        let u = (x.ln() - f.low.ln()) / (f.high.ln() - f.low.ln());
        if !(0.02..=0.98).contains(&u) {
            at_edge.push(context! {
                name => f.name,
                value => shown(x, unit),
                low => shown(f.low, unit),
                high => shown(f.high, unit),
            });
        }
        rows.push(format!(
            "| `{}` | {} | {} | {} – {} | {} |",
            f.name,
            shown(x, unit),
            shown(get(d), unit),
            shown(f.low, unit),
            shown(f.high, unit),
            f.reason
        ));
    }

    let t = report(p);
    let modes: Vec<Value> = (0..3)
        .map(|m| {
            context! {
                name => MODE_NAMES[m],
                frequency => t.frequencies_hz[m],
                error_pct => 100.0 * t.frequency_errors()[m],
                paper => TABLE1_FREQUENCIES_HZ_7DOF[m],
                mac => t.mac[m],
            }
        })
        .collect();

    // --- the fit ---
    // The counts of cases and seconds its `render` wrote; none when the file is missing.
    let result: serde_json::Value = std::fs::read_to_string(project_root().join(RESULT_FILE))
        .ok()
        .and_then(|text| serde_json::from_str(&text).ok())
        .unwrap_or_default();
    let result_number = |key: &str| result.get(key).and_then(serde_json::Value::as_f64);

    // --- residuals ---
    let (rd, rf) = (ratios(default), ratios(fitted));
    let mut residuals = vec![
        "| event | Q1 | | Q2 | | Q3 | | Q4 | | paper Q4 |".to_string(),
        "|---|---:|---:|---:|---:|---:|---:|---|---|---|".to_string(),
    ];
    let runs: Vec<(&Run, &Run)> = default.tables.iter().flatten().zip(fitted.tables.iter().flatten()).collect();
    let paper_q4: Vec<&str> = TABLE3.iter().chain(TABLE4.iter()).map(|p| p.3).collect();
    for (k, (a, b)) in runs.iter().enumerate() {
        let cell = |x: f64| if (x - 1.0).abs() <= BAND { format!("{x:.2}") } else { format!("**{x:.2}**") };
        residuals.push(format!(
            "| {} {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            if k < 3 { "tip-in" } else { "tip-out" },
            a.event.shape.letter(),
            cell(rd[k][0]),
            cell(rf[k][0]),
            cell(rd[k][1]),
            cell(rf[k][1]),
            cell(rd[k][2]),
            cell(rf[k][2]),
            a.q4,
            b.q4,
            paper_q4[k]
        ));
    }

    // --- Table 5 ---
    let (t5, sens) = (&fitted.table5, table5_sensitivity(&fitted.table5));
    let paper_sens: Vec<(f64, f64)> = (0..3)
        .map(|i| {
            let v = |k: usize| [TABLE5[k].2, TABLE5[k].3, TABLE5[k].4][i];
            ((v(0) - v(3)).abs(), (v(1) - v(2)).abs().max((v(4) - v(5)).abs()))
        })
        .collect();
    let q4s: Vec<&str> = t5.iter().map(|r| r.q4).collect();

    // --- Figure 10 ---
    let (zero, one, two) = (&fitted.fig10[0], &fitted.fig10[1], &fitted.fig10[2]);
    let first_pulses = |r: &Run| r.impacts.iter().filter(|i| i.rattle == 0).count();
    // A Q1 far above what the largest pulse gives is a slow closing's.
    let by_q1 = (0..two.impacts.len()).max_by(|&a, &b| two.impacts[a].q1.total_cmp(&two.impacts[b].q1));
    let slow_closing = match (by_q1, two.largest) {
        (Some(i), Some(l)) => {
            let (x, big) = (&two.impacts[i], &two.impacts[l]);
            (i != l && x.q1 / x.q3 > 3.0 * big.q1 / big.q3)
                .then(|| context! { q1 => x.q1, ms => two.ms(x.t), q3 => x.q3 })
        }
        _ => None,
    };

    // --- what still differs ---
    let (a, b) = (&fitted.tables[0][0], &fitted.tables[0][1]);
    let milder_metrics: Vec<usize> = (0..3).filter(|&i| a.q[i] <= b.q[i]).collect();
    let milder = (!milder_metrics.is_empty()).then(|| {
        let tip_out = &fitted.tables[1];
        context! {
            metrics => milder_metrics.iter().map(|i| format!("Q{}", i + 1)).collect::<Vec<_>>(),
            tipout_ordered => (0..3).all(|i| super::decreasing([tip_out[0].q[i], tip_out[1].q[i], tip_out[2].q[i]])),
            a => first_impact(a),
            a_re_impact => a.largest_is_re_impact(),
            b => first_impact(b),
            against_paper => milder_metrics
                .iter()
                .map(|&i| context! { metric => format!("Q{}", i + 1), ratio => rf[0][i] })
                .collect::<Vec<_>>(),
        }
    });
    let pairs = |r: &Run| r.impacts.iter().filter(|i| i.rattle == 0).count();

    context! {
        fitted_table => rows.join("\n"),
        at_edge,
        modes,
        fit_file => FIT_FILE,
        fit_cases => result_number("cases"),
        fit_seconds => result_number("seconds"),
        result_file => RESULT_FILE.trim_start_matches("docs/paper/"),
        residuals_table => residuals.join("\n"),
        within_default => within(&rd),
        within_fitted => within(&rf),
        q4_default => q4_matches(default),
        q4_fitted => q4_matches(fitted),
        rms_default => rms_log(&rd),
        rms_fitted => rms_log(&rf),
        t5 => context! {
            q3_k5 => t5[0].q[2],
            q3_k50 => t5[3].q[2],
            more_k11 => sens.iter().all(|(a, b)| a > b),
            q3_k11 => sens[2].0,
            q3_k21 => sens[2].1,
            paper_q3_k11 => paper_sens[2].0,
            paper_q3_k21 => paper_sens[2].1,
            q3_change_pct => percent(t5[0].q[2], t5[3].q[2]),
            paper_q3_change_pct => percent(102.0, 40.0),
            q1_change_pct => percent(t5[0].q[0], t5[3].q[0]),
            paper_q1_change_pct => percent(38.0, 16.0),
            q4 => q4s,
            over_paper => [t5[0].q[0] / 38.0, t5[0].q[1] / 5200.0, t5[0].q[2] / 102.0],
            effect_of_paper_pct => 100.0 * (sens[2].0 / paper_sens[2].0) * (102.0 / t5[0].q[2]),
        },
        fig10 => context! {
            zero_closings => zero.impacts.len(),
            zero_q2 => zero.q[1],
            one_q3 => one.q[2],
            two_q3 => two.q[2],
            one_first_pulses => first_pulses(one),
            two_first_pulses => first_pulses(two),
            slow_closing,
        },
        milder,
        tipout_c_closings => fitted.tables[1][2].trace.last_int("clunk.impacts"),
        pairs => context! {
            gap_ms => gap_ms(&fitted.fig10[1]),
            mode4_hz => report(p).frequencies_hz[3],
            contact_damping_pct => 100.0 * p.contact_damping_ratio,
            damped_closings => pairs(damped),
        },
    }
}
