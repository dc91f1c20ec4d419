//! Lash-zone shaping: the rate limits are met exactly at the task instants,
//! inside the band, outside it and just after it, and the shaped request is
//! what a continuous rate limiter with those rates gives.

mod common;

use common::{fixed_delay, steady};
use engine_ecu::{EngineEcu, Params};

/// The request at every task of a step of the demand from `from` to `to`
/// picked up by task 1, with the master stepping by the task period.
fn shaped_requests(p: &Params, from: f64, to: f64, duration: f64) -> Vec<f64> {
    let mut ecu = EngineEcu::new(p, 0.0, &steady(from, 2500.0)).unwrap();
    ecu.set_inputs(&steady(to, 2500.0)).unwrap();
    let mut requests = vec![ecu.outputs().torque_request];
    let tasks = (duration / p.ecu_period).round() as u64;
    for k in 1..=tasks {
        ecu.advance_to(ecu.task_instant(k)).unwrap();
        requests.push(ecu.outputs().torque_request);
    }
    requests
}

/// An independent reference: the rate limiter stepped by `dt`, its rate
/// chosen from where it is, a timer started on leaving the band.
fn reference(p: &Params, from: f64, to: f64, duration: f64, dt: f64) -> Vec<f64> {
    let (lo, hi) = (p.band_offset - p.band_half_width, p.band_offset + p.band_half_width);
    let (mut x, mut timer, mut was_inside) = (from, 0.0, (lo..=hi).contains(&from));
    let steps_per_task = (p.ecu_period / dt).round() as usize;
    let tasks = (duration / p.ecu_period).round() as usize;
    let mut out = vec![x];
    for n in 1..=tasks * steps_per_task {
        let inside = (lo..=hi).contains(&x);
        if was_inside && !inside {
            timer = p.post_band_duration;
        }
        let rate = if inside {
            p.rate_band
        } else if timer > 0.0 {
            p.rate_post_band
        } else {
            p.rate_fast
        };
        x += (to - x).clamp(-rate * dt, rate * dt);
        if !inside {
            timer -= dt;
        }
        was_inside = inside;
        if n % steps_per_task == 0 {
            out.push(x);
        }
    }
    out
}

#[test]
fn tip_in_and_tip_out_meet_each_rate_limit_exactly() {
    for period in [0.01, 0.001] {
        let p = Params { ecu_period: period, ..fixed_delay(0.012, 1) };
        let (lo, hi) = (p.band_offset - p.band_half_width, p.band_offset + p.band_half_width);
        // Swings long enough that each rate has whole periods to itself.
        for (from, to) in [(-20.0, 140.0), (140.0, -40.0)] {
            let r = shaped_requests(&p, from, to, 0.3);
            assert_eq!(*r.last().unwrap(), to, "{period} {from} -> {to} settles");
            // The last time the request was inside the band, i.e. when it left.
            let left_at = r.iter().rposition(|x| (lo..=hi).contains(x)).unwrap();
            let (mut max_in, mut max_post, mut max_out) = (0.0f64, 0.0f64, 0.0f64);
            for k in 1..r.len() {
                let rate = (r[k] - r[k - 1]).abs() / period;
                let both_inside = (lo..=hi).contains(&r[k - 1]) && (lo..=hi).contains(&r[k]);
                let post_band = k > left_at + 1 && (k as f64 - left_at as f64) * period < p.post_band_duration;
                if both_inside {
                    max_in = max_in.max(rate);
                } else if post_band {
                    max_post = max_post.max(rate);
                } else {
                    max_out = max_out.max(rate);
                }
            }
            // Exact up to rounding of a difference of torques below 100 N·m
            // divided by the period: relative 1e-12.
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
            assert!(close(max_in, p.rate_band), "{period} {from}->{to}: in band {max_in}");
            assert!(close(max_post, p.rate_post_band), "{period} {from}->{to}: post-band {max_post}");
            assert!(close(max_out, p.rate_fast), "{period} {from}->{to}: outside {max_out}");
        }
    }
}

#[test]
fn the_shaped_request_is_the_continuous_rate_limiter_sampled_at_the_tasks() {
    // The reference lags or leads the exact limiter in time by up to one step
    // at each switch (leave, end of post-band, target), and by up to
    // rate_fast / rate_band steps on entering the band (one fast step covers
    // that many band steps); at most rate_fast turns the time error into a
    // torque error: 3000 N·m/s * 1e-7 s * (10 + 3) = 3.9e-3 N·m (1.8e-3 seen).
    // One period at a wrong rate would be 0.7 N·m or more off.
    let dt = 1e-7;
    let tolerance = 3000.0 * dt * (3000.0 / 300.0 + 3.0);
    for period in [0.01, 0.001] {
        let p = Params { ecu_period: period, ..fixed_delay(0.012, 1) };
        for (from, to) in [(-20.0, 80.0), (80.0, -20.0), (-20.0, 5.0), (30.0, 20.0)] {
            let shaped = shaped_requests(&p, from, to, 0.2);
            let expected = reference(&p, from, to, 0.2, dt);
            assert_eq!(shaped.len(), expected.len());
            for (k, (x, e)) in shaped.iter().zip(&expected).enumerate() {
                assert!((x - e).abs() < tolerance, "T = {period}, {from} -> {to}, task {k}: {x} vs {e}");
            }
        }
    }
}

#[test]
fn the_band_takes_its_width_over_the_band_rate_and_is_centred_on_the_offset() {
    // -20 -> 80 at 1 ms: the request enters the band at offset - w and leaves
    // at offset + w, 2 w / rate_band later (66.7 ms), to within a period.
    for offset in [0.0, 3.0, -5.0] {
        let p = Params { ecu_period: 0.001, band_offset: offset, ..fixed_delay(0.012, 1) };
        let r = shaped_requests(&p, -20.0, 80.0, 0.3);
        let w = p.band_half_width;
        let entered = r.iter().position(|x| *x >= offset - w).unwrap();
        let left = r.iter().position(|x| *x > offset + w).unwrap();
        let crossing = (left - entered) as f64 * p.ecu_period;
        assert!((crossing - 2.0 * w / p.rate_band).abs() <= p.ecu_period, "offset {offset}: {crossing}");
    }
}

#[test]
fn shaping_off_passes_the_demand_and_the_damping_correction_is_not_shaped() {
    let p = fixed_delay(0.012, 0);
    let r = shaped_requests(&p, -20.0, 80.0, 0.05);
    assert!(r[1..].iter().all(|x| *x == 80.0));
    // Mode 3 with matched speeds: no correction, so the request is the
    // shaped demand itself.
    let p3 = fixed_delay(0.012, 3);
    let p1 = fixed_delay(0.012, 1);
    assert_eq!(shaped_requests(&p3, -20.0, 80.0, 0.3), shaped_requests(&p1, -20.0, 80.0, 0.3));
}
