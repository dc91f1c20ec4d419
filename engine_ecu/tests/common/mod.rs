//! Helpers shared by the integration tests: a stepping master, steady inputs,
//! complex numbers for characteristic equations, Fourier fits.
#![allow(dead_code)]

use engine_ecu::params::RPM;
use engine_ecu::{EngineEcu, Inputs, Params};
use std::f64::consts::PI;

/// Overall ratio of the paper's car in 3rd gear.
pub const GEAR_RATIO: f64 = 5.2;

/// Inputs of steady driving at `rpm` with the wheels matched to the engine.
pub fn steady(demand: f64, rpm: f64) -> Inputs {
    Inputs { torque_demand: demand, engine_speed: rpm * RPM, wheel_speed: rpm * RPM / GEAR_RATIO }
}

/// Parameters with a fixed combustion delay and the given anti-jerk mode.
pub fn fixed_delay(delay: f64, mode: i32) -> Params {
    Params { delay_mode: 1, delay_fixed: delay, anti_jerk_mode: mode, ..Params::default() }
}

/// What a task produced, read off the outputs right after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskRecord {
    pub task: u64,
    pub request: f64,
    pub delta: f64,
    pub delay: f64,
    pub clamped: bool,
}

/// A master stepping `ecu` by `h` (its time summed, as masters do) up to
/// `t_stop` (its last step ends there exactly), also stopping at each time of
/// `extra_stops`: at every stop it
/// first sets `inputs(t)`, then advances, then calls `observe`. Records each
/// task run (steps must not exceed the task period, so one task at most per step).
pub fn run_master(
    ecu: &mut EngineEcu,
    h: f64,
    t_stop: f64,
    extra_stops: &[f64],
    inputs: impl Fn(f64) -> Inputs,
    mut observe: impl FnMut(&EngineEcu),
) -> Vec<TaskRecord> {
    let mut tasks = Vec::new();
    let start = ecu.time();
    let (mut t, mut grid) = (start, start);
    let mut extra = extra_stops.iter().copied().filter(|&s| s > start).peekable();
    while t < t_stop {
        ecu.set_inputs(&inputs(t)).unwrap();
        let next_grid = grid + h;
        let next = match extra.peek() {
            Some(&s) if s < next_grid => {
                extra.next();
                s
            }
            Some(&s) if s == next_grid => {
                extra.next();
                next_grid
            }
            _ => next_grid,
        }
        .min(t_stop);
        if next == next_grid {
            grid = next_grid;
        }
        let before = ecu.tasks_run();
        ecu.advance_to(next).unwrap();
        t = next;
        let ran = ecu.tasks_run() - before;
        assert!(ran <= 1, "{ran} tasks in one step");
        if ran == 1 {
            let o = ecu.outputs();
            tasks.push(TaskRecord {
                task: before,
                request: o.torque_request,
                delta: o.delta_torque,
                delay: o.combustion_delay,
                clamped: o.request_clamped,
            });
        }
        observe(ecu);
    }
    tasks
}

/// Minimal complex arithmetic for characteristic equations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Complex {
    pub re: f64,
    pub im: f64,
}

impl Complex {
    pub const fn new(re: f64, im: f64) -> Complex {
        Complex { re, im }
    }
    pub fn real(re: f64) -> Complex {
        Complex { re, im: 0.0 }
    }
    pub fn exp(self) -> Complex {
        let m = self.re.exp();
        Complex { re: m * self.im.cos(), im: m * self.im.sin() }
    }
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
    pub fn arg(self) -> f64 {
        self.im.atan2(self.re)
    }
}

impl std::ops::Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
}
impl std::ops::Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
}
impl std::ops::Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)
    }
}
impl std::ops::Div for Complex {
    type Output = Complex;
    fn div(self, o: Complex) -> Complex {
        let d = o.re * o.re + o.im * o.im;
        Complex::new((self.re * o.re + self.im * o.im) / d, (self.im * o.re - self.re * o.im) / d)
    }
}
impl std::ops::Mul<Complex> for f64 {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(self * o.re, self * o.im)
    }
}

/// Fundamental at angular frequency `w` of a signal held constant on each
/// interval `[t_i, t_(i+1))` of `held` (pairs `(t_i, value)`, the last pair
/// closing the window): `(a, b)` with `signal ≈ a sin(w t) + b cos(w t)`,
/// integrated exactly.
pub fn held_fundamental(held: &[(f64, f64)], w: f64) -> (f64, f64) {
    let window = held.last().unwrap().0 - held[0].0;
    let (mut a, mut b) = (0.0, 0.0);
    for pair in held.windows(2) {
        let ((t0, v), (t1, _)) = (pair[0], pair[1]);
        a += v * ((w * t0).cos() - (w * t1).cos()) / w;
        b += v * ((w * t1).sin() - (w * t0).sin()) / w;
    }
    (2.0 * a / window, 2.0 * b / window)
}

/// The same for a sampled smooth signal, by the trapezoidal rule (pairs
/// `(t, value)` on a uniform grid over whole periods).
pub fn sampled_fundamental(samples: &[(f64, f64)], w: f64) -> (f64, f64) {
    let window = samples.last().unwrap().0 - samples[0].0;
    let (mut a, mut b) = (0.0, 0.0);
    for pair in samples.windows(2) {
        let ((t0, v0), (t1, v1)) = (pair[0], pair[1]);
        let dt = t1 - t0;
        a += 0.5 * dt * (v0 * (w * t0).sin() + v1 * (w * t1).sin());
        b += 0.5 * dt * (v0 * (w * t0).cos() + v1 * (w * t1).cos());
    }
    (2.0 * a / window, 2.0 * b / window)
}

/// Amplitude and phase of `a sin(w t) + b cos(w t) = A sin(w t + phase)`.
pub fn amplitude_phase((a, b): (f64, f64)) -> (f64, f64) {
    (a.hypot(b), b.atan2(a))
}

/// `angle` wrapped into (-pi, pi].
pub fn wrap(angle: f64) -> f64 {
    let mut x = angle % (2.0 * PI);
    if x > PI {
        x -= 2.0 * PI;
    }
    if x <= -PI {
        x += 2.0 * PI;
    }
    x
}
