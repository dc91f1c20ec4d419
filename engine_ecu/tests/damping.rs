//! Surge damping: the correction opposes a surge oscillation (open loop), and
//! in a closed loop with a linear surge oscillator it adds damping while the
//! loop's delay is short and removes it, then destabilises, as the delay grows
//! towards a full engine cycle — where the characteristic equation says.

mod common;

use common::{Complex, GEAR_RATIO, amplitude_phase, fixed_delay, held_fundamental, sampled_fundamental, wrap};
use engine_ecu::params::RPM;
use engine_ecu::{EngineEcu, Inputs, Params};
use std::f64::consts::PI;

const SURGE_HZ: f64 = 7.5;
const W: f64 = 2.0 * PI * SURGE_HZ;

/// Samples `(t, value)`.
type Series = Vec<(f64, f64)>;

/// Open loop: the engine speed swings by `A sin(w t)` around 2500 rpm, the
/// wheels turn steadily. The master steps by `h`; returns the correction held
/// after each task, `(t_k, dT_k)`, and the engine torque at each step.
fn open_loop(p: &Params, h: f64, t_stop: f64) -> (Series, Series) {
    let w0 = 2500.0 * RPM;
    let inputs =
        |t: f64| Inputs { torque_demand: 40.0, engine_speed: w0 + (W * t).sin(), wheel_speed: w0 / GEAR_RATIO };
    let mut ecu = EngineEcu::new(p, 0.0, &inputs(0.0)).unwrap();
    let (mut corrections, mut torque) = (Vec::new(), Vec::new());
    let steps = (t_stop / h).round() as u64;
    for n in 0..steps {
        ecu.set_inputs(&inputs(n as f64 * h)).unwrap();
        let before = ecu.tasks_run();
        ecu.advance_to((n + 1) as f64 * h).unwrap();
        if ecu.tasks_run() > before {
            corrections.push((ecu.task_instant(before), ecu.outputs().delta_torque));
        }
        torque.push((ecu.time(), ecu.outputs().engine_torque));
    }
    (corrections, torque)
}

/// The part of `samples` in `[from, from + 0.4 s]`: three surge periods and a
/// whole number of task periods, so the aliases of the hold are orthogonal to
/// the fundamental and drop out of its fit.
fn window(samples: &[(f64, f64)], from: f64) -> Series {
    let eps = 1e-9;
    samples.iter().copied().filter(|(t, _)| *t >= from - eps && *t <= from + 0.4 + eps).collect()
}

#[test]
fn the_correction_is_in_anti_phase_with_the_speed_difference_lagging_by_the_hold() {
    // Speed difference A sin(w t), sampled by the task at t_k from the input
    // set one master step h earlier, held for a period T: the fundamental of
    // dT is -K_d A sinc(w T / 2) sin(w (t - h - T / 2)): anti-phase, lagging
    // by w (h + T / 2). The engine torque adds the combustion delay and the
    // lag: a further w tau_d + atan(w tau_e), amplitude / sqrt(1 + (w tau_e)^2).
    let h = 1e-4;
    for period in [0.01, 0.001] {
        let p = Params { ecu_period: period, high_pass_frequency: 0.0, ..fixed_delay(0.012, 2) };
        let (corrections, torque) = open_loop(&p, h, 1.2);
        let hold = W * period / 2.0;
        let sinc = hold.sin() / hold;

        let (amp, phase) = amplitude_phase(held_fundamental(&window(&corrections, 0.8), W));
        let lag = -wrap(phase - PI);
        // Integrals in closed form: rounding only.
        assert!((amp - p.damping_gain * sinc).abs() < 1e-12, "T = {period}: {amp}");
        assert!((lag - W * (h + period / 2.0)).abs() < 1e-12, "T = {period}: lag {lag}");

        let (amp, phase) = amplitude_phase(sampled_fundamental(&window(&torque, 0.8), W));
        let lag = -wrap(phase - PI);
        let tau_e = p.build_up_time_constant;
        let expected_lag = W * (h + period / 2.0 + p.delay_fixed) + (W * tau_e).atan();
        let expected_amp = p.damping_gain * sinc / (1.0 + (W * tau_e).powi(2)).sqrt();
        // Trapezoidal rule at h = 0.1 ms on a torque whose slope jumps by
        // dr / tau_e at each release (on the grid): by Euler-Maclaurin the fit
        // errs by h^2 / 12 times the sum of those jumps, i.e. (w h)^2 / 12 =
        // 1.9e-6 in amplitude and h^2 w / (12 tau_e) = 7.9e-6 rad in phase
        // (both seen to two digits).
        assert!((amp - expected_amp).abs() < 4e-6 * expected_amp, "T = {period}: {amp} vs {expected_amp}");
        assert!((lag - expected_lag).abs() < 1.6e-5, "T = {period}: lag {lag} vs {expected_lag}");
        // 12 ms of delay alone is 32 degrees at 7.5 Hz.
        assert!((W * p.delay_fixed).to_degrees() - 32.4 < 0.05);
    }
}

#[test]
fn the_high_pass_leads_the_correction_by_its_phase_and_leaves_the_surge_mode_nearly_whole() {
    // Against the sampled filter's response H(z) = (1 - 1/z) / (1 - a/z),
    // z = exp(j w T), after its start transient (a^k, below 1e-10 by 4 s).
    let h = 1e-4;
    for period in [0.01, 0.001] {
        let p = Params { ecu_period: period, ..fixed_delay(0.012, 2) };
        let (corrections, _) = open_loop(&p, h, 4.5);
        let a = (-2.0 * PI * p.high_pass_frequency * period).exp();
        let z_inv = Complex::new(0.0, -W * period).exp();
        let one = Complex::real(1.0);
        let response = (one - z_inv) / (one - a * z_inv);
        let hold = W * period / 2.0;
        let (amp, phase) = amplitude_phase(held_fundamental(&window(&corrections, 4.0), W));
        let expected_amp = p.damping_gain * response.abs() * hold.sin() / hold;
        let expected_lag = W * (h + period / 2.0) - response.arg();
        assert!((amp - expected_amp).abs() < 1e-9 * expected_amp, "T = {period}: {amp} vs {expected_amp}");
        assert!((-wrap(phase - PI) - expected_lag).abs() < 1e-9, "T = {period}");
        // Near the continuous filter's gain 0.991 and lead 7.6 deg.
        assert!((response.abs() - 0.991).abs() < 0.04 && (response.arg().to_degrees() - 7.6).abs() < 0.5);
    }
}

/// A linear two-inertia surge oscillator: the engine side (engine, clutch,
/// gearbox, differential referred to the engine, 0.206 kg·m² with the
/// driveline's default inertias) against the vehicle referred to the engine
/// (4.78 kg·m²), a shaft stiffness tuned to 7.5 Hz and 5 % damping.
struct Oscillator {
    i1: f64,
    i2: f64,
    k: f64,
    c: f64,
}

const ZETA: f64 = 0.05;

impl Oscillator {
    fn surge() -> Oscillator {
        let i1 = 0.191 + 0.005661 + 0.004880 + (0.005496 + 0.001085) / 1.3f64.powi(2) + 0.02543 / 5.2f64.powi(2);
        let i2 = (3.2 + 1400.0 * 0.3 * 0.3) / 5.2f64.powi(2);
        let mu = i1 * i2 / (i1 + i2);
        Oscillator { i1, i2, k: mu * W * W, c: 2.0 * ZETA * W * mu }
    }

    /// d/dt of [angle 1, angle 2, speed 1, speed 2] under engine torque `t`.
    fn rate(&self, y: [f64; 4], torque: f64) -> [f64; 4] {
        let shaft = self.k * (y[0] - y[1]) + self.c * (y[2] - y[3]);
        [y[2], y[3], (torque - shaft) / self.i1, shaft / self.i2]
    }

    fn rk4(&self, y: [f64; 4], torque: f64, h: f64) -> [f64; 4] {
        let add = |y: [f64; 4], k: [f64; 4], s: f64| std::array::from_fn(|i| y[i] + s * k[i]);
        let k1 = self.rate(y, torque);
        let k2 = self.rate(add(y, k1, h / 2.0), torque);
        let k3 = self.rate(add(y, k2, h / 2.0), torque);
        let k4 = self.rate(add(y, k3, h), torque);
        std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }
}

/// Co-simulation of the oscillator with the ECU (master step `h`, the engine
/// torque held over a step, the speeds given at its start); the decay rate of
/// the surge oscillation, from a least-squares fit of the log of the peaks of
/// the speed difference after 0.2 s, and the fit's largest residual.
fn closed_loop_decay_rate(p: &Params, h: f64, t_stop: f64) -> (f64, f64) {
    let osc = Oscillator::surge();
    let (demand, w0) = (40.0, 2500.0 * RPM);
    let static_windup = demand * osc.i2 / ((osc.i1 + osc.i2) * osc.k);
    let mut y = [static_windup + 1e-3, 0.0, w0, w0];
    let speeds = |y: &[f64; 4]| Inputs { torque_demand: demand, engine_speed: y[2], wheel_speed: y[3] / GEAR_RATIO };
    let mut ecu = EngineEcu::new(p, 0.0, &speeds(&y)).unwrap();
    let mut difference = vec![(0.0, 0.0)];
    let steps = (t_stop / h).round() as u64;
    for n in 0..steps {
        let torque = ecu.outputs().engine_torque;
        ecu.set_inputs(&speeds(&y)).unwrap();
        ecu.advance_to((n + 1) as f64 * h).unwrap();
        y = osc.rk4(y, torque, h);
        difference.push(((n + 1) as f64 * h, y[2] - y[3]));
    }
    // Extrema of the speed difference, refined by a parabola through three samples.
    let mut peaks = Vec::new();
    for w in difference.windows(3) {
        let (a, b, c) = (w[0].1, w[1].1, w[2].1);
        if w[1].0 > 0.2 && b.abs() > a.abs() && b.abs() >= c.abs() && a.signum() == b.signum() {
            let denom = a - 2.0 * b + c;
            let shift = 0.5 * (a - c) / denom;
            peaks.push((w[1].0 + shift * h, (b - 0.25 * (a - c) * shift).abs().ln()));
        }
    }
    assert!(peaks.len() > 10, "{} peaks", peaks.len());
    let n = peaks.len() as f64;
    let (st, sl) = peaks.iter().fold((0.0, 0.0), |(st, sl), (t, l)| (st + t, sl + l));
    let (mt, ml) = (st / n, sl / n);
    let slope = peaks.iter().map(|(t, l)| (t - mt) * (l - ml)).sum::<f64>()
        / peaks.iter().map(|(t, _)| (t - mt).powi(2)).sum::<f64>();
    let residual = peaks.iter().map(|(t, l)| (l - ml - slope * (t - mt)).abs()).fold(0.0, f64::max);
    (-slope, residual)
}

/// The surge root of the loop's characteristic equation
/// `s^2 + 2 zeta w s + w^2 + (K_d / I_1) s exp(-s tau) / (1 + s tau_e) = 0`
/// (relative coordinate of the oscillator; the correction `-K_d x'` delayed by
/// `tau` and lagged, acting on the engine side only), followed by Newton's
/// method from the undamped root as the delay grows from zero.
fn surge_root(gain: f64, tau_e: f64, tau: f64) -> Complex {
    let osc = Oscillator::surge();
    let g = gain / osc.i1;
    let mut s = Complex::new(-ZETA * W, W);
    let steps = 200;
    for i in 1..=steps {
        let delay = tau * i as f64 / steps as f64;
        for _ in 0..30 {
            let e = Complex::real(-delay) * s;
            let e = e.exp();
            let lag = Complex::real(1.0) + Complex::real(tau_e) * s;
            let f = s * s + (2.0 * ZETA * W) * s + Complex::real(W * W) + g * (s * e / lag);
            // d/ds of s e^{-s d} / (1 + s tau_e).
            let d_loop =
                e * (Complex::real(1.0) - Complex::real(delay) * s) / lag - Complex::real(tau_e) * s * e / (lag * lag);
            let df = 2.0 * s + Complex::real(2.0 * ZETA * W) + g * d_loop;
            s = s - f / df;
        }
    }
    s
}

/// The delay in `[0, up_to]` at which the decay rate `decay(delay)` (falling
/// with the delay there) crosses `level`, by bisection.
fn delay_where(decay: &dyn Fn(f64) -> f64, level: f64, up_to: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, up_to);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if decay(mid) > level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn the_damping_loop_helps_for_short_delays_and_destabilises_near_a_full_engine_cycle() {
    // ECU task 1 ms, master step 0.1 ms. The loop's total delay is the
    // combustion delay plus the hold (T/2), the input sampled a step early (h)
    // and the torque held over a step (h/2); the hold's amplitude factor
    // sinc(w T / 2) differs from 1 by 1e-4.
    let h = 1e-4;
    let base = Params { ecu_period: 0.001, high_pass_frequency: 0.0, ..fixed_delay(0.0, 2) };
    let extra_delay = base.ecu_period / 2.0 + 1.5 * h;
    let predicted = |tau: f64| -surge_root(base.damping_gain, base.build_up_time_constant, tau + extra_delay).re;

    // Without damping: the oscillator's own 5 %.
    let off = Params { anti_jerk_mode: 0, ..base.clone() };
    let (sigma_off, _) = closed_loop_decay_rate(&off, h, 1.2);
    // RK4 at w h = 0.005 and the peak fit: far below 1e-4 1/s.
    assert!((sigma_off - ZETA * W).abs() < 1e-4, "{sigma_off}");

    let full_cycle = 720f64.to_radians() / (2500.0 * RPM);
    let mut measured = Vec::new();
    for tau in [0.0, 0.006, 0.012, 0.024, 0.036, full_cycle] {
        let p = Params { delay_fixed: tau, ..base.clone() };
        let (sigma, residual) = closed_loop_decay_rate(&p, h, 1.2);
        let expected = predicted(tau);
        // The sampled loop against its continuous equivalent: each hold taken
        // as a pure delay of half its length errs by O((w T)^2 / 24) = 1e-4
        // of the loop's K_d / (2 I_1) = 7.3 1/s; 1.1e-3 1/s seen.
        assert!((sigma - expected).abs() < 3e-3, "tau = {tau}: decay {sigma} 1/s, predicted {expected}");
        // One dominant root: the peaks lie on a straight line in log scale
        // (5e-5 seen; the peak parabola's error is (w h)^2 / 8 = 3e-6).
        assert!(residual < 2e-4, "tau = {tau}: residual {residual}");
        measured.push((tau, sigma));
    }
    let sigma = |i: usize| measured[i].1;
    // Short delays: more damping than the driveline alone, more the shorter.
    assert!(sigma(0) > sigma(1) && sigma(1) > sigma(2) && sigma(2) > 2.0 * sigma_off, "{measured:?}");
    // A full engine cycle (48 ms at 2500 rpm): the surge grows.
    assert!(sigma(5) < 0.0, "{measured:?}");

    // Where the loop stops helping (decay back to the driveline's own) and
    // where it destabilises (decay zero), from the characteristic equation.
    let stops_helping = delay_where(&predicted, ZETA * W, full_cycle);
    let unstable = delay_where(&predicted, 0.0, full_cycle);
    assert!(stops_helping < unstable && unstable < full_cycle, "{stops_helping} {unstable}");
    // The simulated loop agrees on both sides of each boundary.
    for (boundary, level) in [(stops_helping, sigma_off), (unstable, 0.0)] {
        for (offset, above) in [(-0.002, true), (0.002, false)] {
            let p = Params { delay_fixed: boundary + offset, ..base.clone() };
            let (s, _) = closed_loop_decay_rate(&p, h, 1.2);
            assert_eq!(s > level, above, "delay {} s: decay {s}, level {level}", boundary + offset);
        }
    }
    eprintln!(
        "decay rates {measured:?}; driveline alone {sigma_off:.3} 1/s; \
         stops helping at {stops_helping:.4} s, unstable from {unstable:.4} s of combustion delay"
    );
}

#[test]
fn with_the_default_10_ms_task_the_loop_stops_helping_below_1550_rpm() {
    // The hold of a 10 ms task adds 5 ms to the loop's delay, so the
    // boundaries fall by that much in combustion delay. With the default
    // 180 deg crank-angle delay (30 / n s at n rpm) they are engine speeds,
    // for the ECU alone (no coupling step): the loop stops helping below
    // about 1550 rpm and destabilises below about 1180 rpm.
    let base = Params { high_pass_frequency: 0.0, ..fixed_delay(0.0, 2) };
    let decay_for =
        |extra: f64| move |tau: f64| -surge_root(base.damping_gain, base.build_up_time_constant, tau + extra).re;
    let ecu_alone = decay_for(base.ecu_period / 2.0);
    let stops_helping = delay_where(&ecu_alone, ZETA * W, 0.1);
    let unstable = delay_where(&ecu_alone, 0.0, 0.1);
    assert!((30.0 / stops_helping - 1553.0).abs() < 1.0, "{} rpm", 30.0 / stops_helping);
    assert!((30.0 / unstable - 1180.0).abs() < 1.0, "{} rpm", 30.0 / unstable);

    // The co-simulated loop (0.1 ms steps) against its prediction, and on
    // the predicted side of each boundary 1.5 ms away (the decay changes by
    // about 0.5 1/s per ms there).
    let h = 1e-4;
    let predicted = decay_for(base.ecu_period / 2.0 + 1.5 * h);
    for tau in [0.0, 0.012, 0.018, 0.024, 0.048] {
        let p = Params { delay_fixed: tau, ..base.clone() };
        let (sigma, residual) = closed_loop_decay_rate(&p, h, 1.5);
        // A 10 ms hold taken as a pure 5 ms delay errs by O((w T)^2 / 24) =
        // 0.9 % of the loop's 7.3 1/s, i.e. 0.07 1/s; 0.10 1/s seen.
        assert!((sigma - predicted(tau)).abs() < 0.15, "tau = {tau}: {sigma} vs {}", predicted(tau));
        // The hold's 100 Hz ripple on the peaks: 2e-3 seen.
        assert!(residual < 5e-3, "tau = {tau}: residual {residual}");
    }
    let sigma_off = ZETA * W;
    for (level, boundary) in
        [(sigma_off, delay_where(&predicted, sigma_off, 0.1)), (0.0, delay_where(&predicted, 0.0, 0.1))]
    {
        for (offset, above) in [(-0.0015, true), (0.0015, false)] {
            let p = Params { delay_fixed: boundary + offset, ..base.clone() };
            let (sigma, _) = closed_loop_decay_rate(&p, h, 1.5);
            assert_eq!(sigma > level, above, "delay {} s: decay {sigma}, level {level}", boundary + offset);
        }
    }
}
