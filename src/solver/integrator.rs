//! The adaptive integration loop shared by the explicit Runge–Kutta schemes:
//! FSAL first stage carried between steps, mixed absolute/relative error
//! control, PI step-size control, and event location on the scheme's dense
//! output. The step size and the last derivative survive between calls to
//! [`Integrator::advance`], so communication points cost nothing unless the
//! caller invalidates them (an input jump).

use super::approx;
use super::dopri5::Dopri5;
use super::rk43::Rk43;
use super::roots::illinois_within;
use super::{HybridSystem, MAX_EVENTS};

/// The integration method of an [`Integrator`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Classical 4th-order Runge–Kutta with an embedded 3rd-order estimate
    /// (4 right-hand sides per step): the cheaper where the stiffest mode
    /// bounds the step, as at the default tolerance.
    Rk43 = 0,
    /// Dormand–Prince 5(4) (6 right-hand sides per step): the cheaper at tight
    /// tolerances.
    Dopri5 = 1,
    /// Exact stepping of each mode's linear part (`exact`): no stability
    /// limit; the switching functions are checked at least as often as
    /// RK4(3)'s steps would check them.
    Exact = 2,
}

impl Method {
    /// Largest `r` with every `|h lambda| <= r` stable on the ray of
    /// eigenvalues `lambda = w (-zeta + i sqrt(1 - zeta^2))` of a mode with
    /// damping ratio `zeta` in [0, 1]: where the stability polynomial's
    /// modulus first exceeds 1, found on a grid of 0.02 and refined by
    /// bisection to 1e-9 (the lower, stable end is returned). A few hundred
    /// polynomial evaluations: every simulation built from parameters computes
    /// it, so does an FMU state restore under changed parameters.
    pub fn stability_radius(self, zeta: f64) -> f64 {
        let zeta = zeta.clamp(0.0, 1.0);
        let unstable = self.unstable_on_ray(zeta);
        const GRID: f64 = 0.02;
        let Some(k) = (1..=500).find(|&k| unstable(k as f64 * GRID)) else {
            return 10.0;
        };
        let (mut lo, mut hi) = ((k - 1) as f64 * GRID, k as f64 * GRID);
        while hi - lo > 1e-9 {
            let mid = 0.5 * (lo + hi);
            if unstable(mid) { hi = mid } else { lo = mid }
        }
        lo
    }

    /// Whether `|R(r e^{i phi})| > 1` on the ray of damping ratio `zeta`.
    fn unstable_on_ray(self, zeta: f64) -> impl Fn(f64) -> bool {
        let (re, im) = (-zeta, (1.0 - zeta * zeta).sqrt());
        // Taylor coefficients of the stability polynomial R(z).
        let coefficients: &'static [f64] = match self {
            // Exact stepping samples its switching functions on RK4(3)'s step bound.
            Method::Rk43 | Method::Exact => &[1.0, 1.0, 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0],
            Method::Dopri5 => &[1.0, 1.0, 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0, 1.0 / 600.0],
        };
        move |r: f64| {
            let (zr, zi) = (r * re, r * im);
            // Horner in complex arithmetic.
            let (mut pr, mut pi) = (0.0, 0.0);
            for &c in coefficients.iter().rev() {
                (pr, pi) = (pr * zr - pi * zi + c, pr * zi + pi * zr);
            }
            pr * pr + pi * pi > 1.0 + 1e-12
        }
    }
}

/// One explicit embedded Runge–Kutta pair with FSAL and a dense output.
pub trait Scheme<const N: usize> {
    /// Right-hand sides per step besides the first stage (the previous end's).
    const NEW_STAGES: u64;
    /// 1/q for an error estimate of order h^q.
    const ERROR_EXPONENT: f64;
    /// Stage derivatives a step keeps for its dense output.
    type Stages;
    type Dense: DenseOutput<N>;
    fn stages() -> Self::Stages;
    /// A trial step of size `h` from `(t, y)` with `k1 = f(t, y)` into
    /// `trial`, and with `events` the switching functions at the step end.
    fn step<S: HybridSystem<N>>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
        trial: &mut Trial<N, Self::Stages>,
        events: Option<&mut [f64; MAX_EVENTS]>,
    );
    /// Continuous extension of an accepted step.
    fn dense(trial: &Trial<N, Self::Stages>, y0: &[f64; N], k1: &[f64; N], h: f64) -> Self::Dense;
}

/// What a trial step leaves: the scheme's inner stages, the solution at the
/// step end, the derivative there (the next step's first stage) and the
/// local error estimate.
pub struct Trial<const N: usize, Stages> {
    pub stages: Stages,
    pub y1: [f64; N],
    pub k_end: [f64; N],
    pub e: [f64; N],
}

/// State at `t0 + theta h` inside an accepted step, `theta` in [0, 1].
pub trait DenseOutput<const N: usize> {
    fn at(&self, theta: f64) -> [f64; N];
}

/// Step-size controller constants (Hairer's DOPRI5; beta = 0.08, the upper end of
/// the range recommended for DOPRI5, damps the step-size oscillation at the
/// stability limit of the stiffest mesh mode: without a step limit, rejected
/// steps fall from 12 % to 3 % on a tip-in with DOPRI5, to 8 % with RK4(3);
/// beta = 0.13 would shrink the steps of RK4(3) far below its stability limit).
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.08;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// More events than this without the time advancing is a chattering (Zeno) mode.
pub(super) const MAX_EVENTS_AT_ONE_TIME: u32 = 64;
/// The real-time mode's bounds per fixed step: events located in it (each
/// costs a step to the event and one on to the step's end; past them, what
/// crosses switches at the step's end, as in fixed-step RK4), and switching
/// function evaluations per located event.
pub const FIXED_STEP_LOCATED_EVENTS: u32 = 4;
pub const FIXED_STEP_ROOT_EVALUATIONS: u32 = 12;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub accepted_steps: u64,
    pub rejected_steps: u64,
    pub rhs_evaluations: u64,
    pub events: u64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolverError {
    /// The controller asked for a step below round-off of `t`.
    StepSizeUnderflow { t: f64, h: f64 },
    /// The state or its derivative stopped being finite.
    NonFinite { t: f64 },
    /// Switching functions keep firing without time advancing.
    ChatteringEvents { t: f64 },
}

impl std::fmt::Display for SolverError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolverError::StepSizeUnderflow { t, h } => write!(f, "step size underflow at t = {t} s (h = {h:e} s)"),
            SolverError::NonFinite { t } => write!(f, "state became non-finite at t = {t} s"),
            SolverError::ChatteringEvents { t } => {
                write!(f, "more than {MAX_EVENTS_AT_ONE_TIME} switching events at t = {t} s without progress")
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Integrator<const N: usize> {
    pub method: Method,
    pub t: f64,
    pub y: [f64; N],
    /// Derivative at `(t, y)` (first stage of the next step), if still valid.
    pub(super) k1: [f64; N],
    pub(super) k1_valid: bool,
    /// Proposed size of the next step; 0 means "estimate one".
    pub(super) h: f64,
    /// Error of the last accepted step, for the PI controller.
    pub(super) err_old: f64,
    pub rtol: f64,
    /// Largest step; for exact stepping, the interval at which the switching
    /// functions are sampled.
    pub h_max: f64,
    /// The real-time mode's step [s], 0 for adaptive stepping: each call to
    /// `advance` splits its span evenly into steps of at most this, accepted
    /// without error control, with events located within fixed budgets.
    pub fixed_step: f64,
    pub stats: Stats,
    /// Exact stepping's matrices per mode met: derived from the system, not state.
    pub(super) exact: super::exact::Cache<N>,
}

impl<const N: usize> Integrator<N> {
    pub fn new(method: Method, t0: f64, y0: [f64; N], rtol: f64) -> Self {
        Integrator {
            method,
            t: t0,
            y: y0,
            k1: [0.0; N],
            k1_valid: false,
            h: 0.0,
            err_old: 1e-4,
            rtol,
            h_max: f64::INFINITY,
            fixed_step: 0.0,
            stats: Stats::default(),
            exact: Default::default(),
        }
    }

    /// The right-hand side changed at the current point (an input jumped, a mode
    /// was set from outside): recompute the first stage before the next step.
    pub fn invalidate_derivative(&mut self) {
        self.k1_valid = false;
    }

    /// Raw parts for snapshots: (t, y, h, err_old, stats, first stage if valid).
    pub fn parts(&self) -> (f64, &[f64; N], f64, f64, Stats, Option<[f64; N]>) {
        (self.t, &self.y, self.h, self.err_old, self.stats, self.k1_valid.then_some(self.k1))
    }

    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        method: Method,
        t: f64,
        y: [f64; N],
        k1: Option<[f64; N]>,
        h: f64,
        err_old: f64,
        rtol: f64,
        stats: Stats,
    ) -> Self {
        Integrator {
            method,
            t,
            y,
            k1: k1.unwrap_or([0.0; N]),
            k1_valid: k1.is_some(),
            h,
            err_old,
            rtol,
            h_max: f64::INFINITY,
            fixed_step: 0.0,
            stats,
            exact: Default::default(),
        }
    }

    /// Moves the exact-stepping matrices from `other` (same system, same parameters).
    pub fn adopt_cache(&mut self, other: &mut Self) {
        std::mem::swap(&mut self.exact, &mut other.exact);
    }

    /// Absolute and relative parts of each component's tolerance.
    pub(super) fn tolerances<S: HybridSystem<N>>(&self, sys: &S) -> ([f64; N], [f64; N]) {
        (
            std::array::from_fn(|i| self.rtol * sys.error_scale(i)),
            std::array::from_fn(|i| self.rtol * sys.relative_weight(i)),
        )
    }

    /// Mean square of the scaled error of a trial step, summed in four
    /// independent parts: the sum is on every step's path, and a single chain of
    /// additions would be as long as N. The error is multiplied by each
    /// component's weight rather than divided by its scale: the weights need
    /// only the step's end state, so their divisions run while its derivative
    /// is still being evaluated; components with an absolute tolerance use its
    /// reciprocal, computed once per call. The loops are shaped so that the four
    /// sums stay in registers: summed as `sums[i % 4]` in one rolled loop they
    /// would live in memory, and reading four scalar stores back as vectors
    /// stalls every step. `a > b` rather than `f64::max` (one instruction, not
    /// five): for a NaN end state the weight becomes NaN and the step is
    /// rejected, where `max` would skip the NaN; an infinite one gives a zero
    /// weight either way and is caught by the finiteness check after the step.
    #[inline(always)]
    pub(super) fn error_mean_square(
        y0: &[f64; N],
        y1: &[f64; N],
        e: &[f64; N],
        atol: &[f64; N],
        rtol: &[f64; N],
        inv_atol: &[f64; N],
    ) -> f64 {
        let scaled = |i: usize| {
            let (a, b) = (y0[i].abs(), y1[i].abs());
            let w = if rtol[i] == 0.0 { inv_atol[i] } else { 1.0 / (atol[i] + rtol[i] * if a > b { a } else { b }) };
            let r = e[i] * w;
            r * r
        };
        let mut sums = [0.0; 4];
        for c in 0..N / 4 {
            for (l, sum) in sums.iter_mut().enumerate() {
                *sum += scaled(4 * c + l);
            }
        }
        for (i, sum) in (N / 4 * 4..N).zip(sums.iter_mut()) {
            *sum += scaled(i);
        }
        ((sums[0] + sums[1]) + (sums[2] + sums[3])) * (1.0 / N as f64)
    }

    /// The PI controller's step-size factor `SAFETY err^(-1/q + 0.75 beta)
    /// err_old^beta` from the mean square `err2` of this step's scaled error,
    /// to within 5e-4 (relative) by the short-latency `approx` functions.
    #[inline(always)]
    fn pi_factor(error_exponent: f64, err2: f64, err_old: f64) -> f64 {
        let log2_err = 0.5 * approx::log2(err2.max(1e-20));
        SAFETY * approx::exp2((-error_exponent + 0.75 * BETA) * log2_err + BETA * approx::log2(err_old))
    }

    /// Initial step after Hairer's `hinit`, simplified: the step at which an
    /// Euler step changes the state by about its tolerance, bounded.
    fn initial_step(&self, atol: &[f64; N], rtol: &[f64; N], span: f64) -> f64 {
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for i in 0..N {
            let sc = atol[i] + rtol[i] * self.y[i].abs();
            d0 += (self.y[i] / sc).powi(2);
            d1 += (self.k1[i] / sc).powi(2);
        }
        let (d0, d1) = ((d0 / N as f64).sqrt(), (d1 / N as f64).sqrt());
        let h = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        // min/max rather than clamp: a NaN estimate (a state gone NaN) becomes
        // a step size, and the step's own check reports the NaN.
        #[allow(clippy::manual_clamp)]
        let h = h.min(span).min(self.h_max).min(1e-3).max(1e-9);
        h
    }

    /// Integrates to exactly `t_end`, locating every switching event on the way.
    pub fn advance<S: HybridSystem<N>>(&mut self, sys: &mut S, t_end: f64) -> Result<(), SolverError> {
        match self.method {
            Method::Rk43 => self.advance_with::<Rk43, S>(sys, t_end),
            Method::Dopri5 => self.advance_with::<Dopri5, S>(sys, t_end),
            Method::Exact => self.advance_exact(sys, t_end),
        }
    }

    pub(super) fn advance_with<M: Scheme<N>, S: HybridSystem<N>>(
        &mut self,
        sys: &mut S,
        t_end: f64,
    ) -> Result<(), SolverError> {
        let mut trial = Trial { stages: M::stages(), y1: [0.0; N], k_end: [0.0; N], e: [0.0; N] };
        let mut g = [0.0; MAX_EVENTS];
        let mut signs = [0.0; MAX_EVENTS];
        let n_events = sys.event_count();
        if n_events > 0 {
            sys.expected_signs(self.t, &self.y, &mut signs);
        }
        let (atol, rtol) = self.tolerances(sys);
        let inv_atol: [f64; N] = std::array::from_fn(|i| 1.0 / atol[i]);
        let mut events_here = 0u32;
        let mut last_rejected = false;
        // The real-time mode's grid: `n` equal steps from here to `t_end`; the
        // step in progress ends at grid point `k`.
        let fixed = self.fixed_step > 0.0;
        let (grid_start, grid_steps, grid_h) = if fixed {
            // A span up to 1e-6 longer than whole steps is whole steps: the
            // master's times lose digits as they grow (an ulp at 17 s is
            // 3.6e-12 of a 1 ms step), and a step 1e-6 long is no less stable.
            let span = t_end - self.t;
            let n = ((span / self.fixed_step) * (1.0 - 1e-6)).ceil().max(1.0);
            (self.t, n as u64, span / n)
        } else {
            (self.t, 0, 0.0)
        };
        let mut grid_k = 1u64;
        let mut located_in_step = 0u32;

        while self.t < t_end {
            if !self.k1_valid {
                first_stage(sys, self.t, &self.y, &mut self.k1);
                self.stats.rhs_evaluations += 1;
                if !self.k1.iter().all(|v| v.is_finite()) {
                    return Err(SolverError::NonFinite { t: self.t });
                }
                self.k1_valid = true;
            }
            let remaining = t_end - self.t;
            if remaining <= 1e-13 * t_end.abs().max(1.0) {
                // Round-off distance from the communication point: arrive there.
                self.t = t_end;
                break;
            }
            let (h, h_natural, clipped) = if fixed {
                let grid_end = if grid_k >= grid_steps { t_end } else { grid_start + grid_k as f64 * grid_h };
                if grid_end - self.t <= 1e-13 * grid_end.abs().max(1.0) {
                    // An event located at this grid point: the step to it is done.
                    self.t = grid_end;
                    grid_k += 1;
                    located_in_step = 0;
                    continue;
                }
                let h = grid_end - self.t;
                (h, h, grid_k >= grid_steps)
            } else {
                if self.h <= 0.0 {
                    self.h = self.initial_step(&atol, &rtol, remaining);
                }
                let h_natural = self.h.min(self.h_max);
                let clipped = h_natural >= remaining;
                (if clipped { remaining } else { h_natural }, h_natural, clipped)
            };
            let t = self.t;

            // The switching functions at the step end come with its derivative.
            let events_at_end = if n_events > 0 { Some(&mut g) } else { None };
            M::step(sys, t, &self.y, &self.k1, h, &mut trial, events_at_end);
            self.stats.rhs_evaluations += M::NEW_STAGES;
            let err2 = if fixed {
                0.0
            } else {
                Self::error_mean_square(&self.y, &trial.y1, &trial.e, &atol, &rtol, &inv_atol)
            };

            if err2.is_nan() || err2 > 1.0 {
                let err = err2.sqrt();
                // Reject: shrink (a non-finite trial is treated as a huge error).
                self.stats.rejected_steps += 1;
                let fac = if err.is_finite() { (SAFETY / err.powf(M::ERROR_EXPONENT)).max(FAC_MIN) } else { 0.1 };
                self.h = h * fac.min(1.0);
                last_rejected = true;
                if self.h < 1e-14 * t.abs().max(1.0) {
                    return Err(SolverError::StepSizeUnderflow { t, h: self.h });
                }
                continue;
            }

            // Accept. PI controller proposal for the next step.
            let err = err2.sqrt();
            let mut fac = Self::pi_factor(M::ERROR_EXPONENT, err2, self.err_old).clamp(FAC_MIN, FAC_MAX);
            if last_rejected {
                fac = fac.min(1.0);
            }
            let h_next = h * fac;
            self.err_old = err.max(1e-4);
            last_rejected = false;
            self.stats.accepted_steps += 1;

            // Events: any switching function on the wrong side at the step end.
            let mut event: Option<(f64, usize)> = None;
            let locate = !fixed || located_in_step < FIXED_STEP_LOCATED_EVENTS;
            let budget = if fixed { FIXED_STEP_ROOT_EVALUATIONS } else { 100 };
            if n_events > 0 && locate {
                let crossed = (0..n_events).any(|j| g[j] * signs[j] < 0.0);
                if crossed {
                    let dense = M::dense(&trial, &self.y, &self.k1, h);
                    let mut gt = [0.0; MAX_EVENTS];
                    for j in 0..n_events {
                        if g[j] * signs[j] >= 0.0 {
                            continue;
                        }
                        let theta_hi = event.map_or(1.0, |(th, _)| th);
                        let g_hi = if theta_hi == 1.0 {
                            g[j]
                        } else {
                            let yy = dense.at(theta_hi);
                            sys.events(t + theta_hi * h, &yy, &mut gt);
                            gt[j]
                        };
                        if g_hi * signs[j] >= 0.0 {
                            continue; // crosses only after the earliest event found so far
                        }
                        let mut probe = |theta: f64| {
                            let yy = dense.at(theta);
                            sys.events(t + theta * h, &yy, &mut gt);
                            gt[j]
                        };
                        // Left end taken on the expected side: the previous event may
                        // have left the value a round-off on the wrong side.
                        let g_lo = signs[j] * f64::MIN_POSITIVE;
                        let theta = illinois_within(0.0, g_lo, theta_hi, g_hi, 1e-12, budget, &mut probe);
                        event = Some((theta, j));
                    }
                }
            }

            if let Some((theta, j)) = event {
                let dense = M::dense(&trial, &self.y, &self.k1, h);
                if fixed {
                    Self::sample_inside(sys, &dense, t, h, theta);
                }
                let t_ev = t + theta * h;
                self.y = dense.at(theta);
                if t_ev - self.t > 1e-12 * t_ev.abs().max(1.0) {
                    events_here = 0;
                }
                self.t = t_ev;
                events_here += 1;
                if events_here > MAX_EVENTS_AT_ONE_TIME {
                    return Err(SolverError::ChatteringEvents { t: t_ev });
                }
                sys.on_event(self.t, &self.y, j);
                sys.expected_signs(self.t, &self.y, &mut signs);
                self.stats.events += 1;
                located_in_step += 1;
                // New mode, new law: the next step's first stage is needed now.
                first_stage(sys, self.t, &self.y, &mut self.k1);
                self.stats.rhs_evaluations += 1;
                self.k1_valid = true;
                if !fixed {
                    // The step was good up to the event: keep its size as proposal.
                    self.h = h_natural.max(h_next.min(h_natural));
                }
            } else {
                let (y_start, k1_start) = (self.y, self.k1);
                self.t = if clipped { t_end } else { t + h };
                self.y = trial.y1;
                self.k1 = trial.k_end;
                if fixed {
                    Self::sample_inside(sys, &M::dense(&trial, &y_start, &k1_start, h), t, h, 1.0);
                    grid_k += 1;
                    located_in_step = 0;
                    if !locate && n_events > 0 {
                        self.switch_at_step_end(sys, &mut signs);
                    }
                } else {
                    self.h = if clipped { h_natural.max(h_next) } else { h_next };
                }
                if !self.y.iter().all(|v| v.is_finite()) {
                    return Err(SolverError::NonFinite { t: self.t });
                }
            }
            sys.on_step_with_derivative(self.t, &self.y, &self.k1);
        }
        Ok(())
    }
}

impl<const N: usize> Integrator<N> {
    /// The real-time mode's fixed step is longer than a fast transient the
    /// system watches (an impact pulse's peak): the points it asks for inside
    /// the step, before `theta`, on the dense output. The adaptive steps are
    /// short there by themselves.
    fn sample_inside<S: HybridSystem<N>, D: DenseOutput<N>>(sys: &mut S, dense: &D, t: f64, h: f64, theta: f64) {
        let points = sys.samples_per_interval(t);
        for i in 1..points {
            let sigma = i as f64 / points as f64;
            if sigma >= theta {
                break;
            }
            let (ts, ys) = (t + sigma * h, dense.at(sigma));
            let mut dy = [0.0; N];
            sys.rhs(ts, &ys, &mut dy);
            sys.on_step_with_derivative(ts, &ys, &dy);
        }
    }

    /// Past the real-time mode's budget of located events in a step: every
    /// switching function on the wrong side at the step's end fires there,
    /// lowest index first, until the modes agree with the state (bounded by
    /// one switch per function).
    #[cold]
    fn switch_at_step_end<S: HybridSystem<N>>(&mut self, sys: &mut S, signs: &mut [f64; MAX_EVENTS]) {
        let n_events = sys.event_count();
        let mut g = [0.0; MAX_EVENTS];
        let mut switched = false;
        for _ in 0..n_events {
            sys.events(self.t, &self.y, &mut g);
            let Some(j) = (0..n_events).find(|&j| !on_expected_side(g[j], signs[j])) else { break };
            sys.on_event(self.t, &self.y, j);
            sys.expected_signs(self.t, &self.y, signs);
            self.stats.events += 1;
            switched = true;
        }
        if switched {
            first_stage(sys, self.t, &self.y, &mut self.k1);
            self.stats.rhs_evaluations += 1;
        }
    }
}

/// Whether switching-function value `g` is on the side sign `s` asks for.
fn on_expected_side(g: f64, s: f64) -> bool {
    g * s >= 0.0
}

/// The right-hand side where a step starts afresh (after an input jump or an
/// event): rare, so one out-of-line copy serves both places, while the stages
/// of a step, which a system may inline, stay on the hot path.
#[inline(never)]
pub(super) fn first_stage<const N: usize, S: HybridSystem<N>>(sys: &S, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
    sys.rhs(t, y, dy);
}

/// The derivative at a trial step's end, with the switching functions there
/// when the integrator asks for them (they share the evaluation).
#[inline(always)]
pub(super) fn end_stage<const N: usize, S: HybridSystem<N>>(
    sys: &S,
    t: f64,
    y1: &[f64; N],
    k_end: &mut [f64; N],
    events: Option<&mut [f64; MAX_EVENTS]>,
) {
    match events {
        Some(g) => sys.rhs_and_events(t, y1, k_end, g),
        None => sys.rhs(t, y1, k_end),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Undamped oscillator `x'' = −w² x`.
    struct Oscillator {
        w: f64,
    }
    impl HybridSystem<2> for Oscillator {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -self.w * self.w * y[0];
        }
        fn error_scale(&self, _i: usize) -> f64 {
            1.0
        }
    }

    const METHODS: [Method; 2] = [Method::Rk43, Method::Dopri5];

    #[test]
    fn stability_radii_are_those_of_the_stability_polynomials() {
        // Classical RK4 reaches 2 sqrt(2) on the imaginary axis and -2.785 on
        // the real one (Hairer & Wanner II, IV.2); DOPRI5 reaches -3.31 on the
        // real axis. With 5 % damping: RK4 2.91, DOPRI5 2.40.
        assert!((Method::Rk43.stability_radius(0.0) - 8f64.sqrt()).abs() < 2e-3);
        assert!((Method::Rk43.stability_radius(1.0) - 2.785).abs() < 2e-3);
        assert!((Method::Dopri5.stability_radius(1.0) - 3.307).abs() < 2e-3);
        assert!((Method::Rk43.stability_radius(0.05) - 2.909).abs() < 2e-3);
        assert!((Method::Dopri5.stability_radius(0.05) - 2.402).abs() < 2e-3);
    }

    #[test]
    fn the_coarse_search_finds_the_first_crossing_of_a_fine_scan() {
        // A scan in steps of 1e-4 finds the first unstable point; the grid of
        // 0.02 must not step over a narrower unstable window before it.
        for method in METHODS {
            for i in 0..=20 {
                let zeta = i as f64 / 20.0;
                let unstable = method.unstable_on_ray(zeta);
                let first = (1..=100_000).map(|k| k as f64 * 1e-4).find(|&r| unstable(r)).unwrap_or(10.0);
                let r = method.stability_radius(zeta);
                assert!(r < first && first - r < 1e-4 + 1e-9, "{method:?} zeta {zeta}: {r} vs {first}");
                assert!(!unstable(r) && unstable(r + 2e-9), "{method:?} zeta {zeta}");
            }
        }
    }

    #[test]
    fn error_mean_square_is_the_mean_of_the_scaled_squares() {
        // Hairer's norm, written out: scale atol + rtol max(|y0|, |y1|), or atol
        // alone. Reordered sums differ from it by round-off only.
        const N: usize = 13;
        let y0: [f64; N] = std::array::from_fn(|i| (i as f64 - 6.0) * 0.37);
        let y1: [f64; N] = std::array::from_fn(|i| (6.0 - i as f64) * 0.41 + 0.1);
        let e: [f64; N] = std::array::from_fn(|i| 1e-7 * (1.0 + i as f64).sin());
        let atol: [f64; N] = std::array::from_fn(|i| 1e-9 * (1.0 + i as f64));
        let rtol: [f64; N] = std::array::from_fn(|i| if i % 3 == 0 { 0.0 } else { 1e-6 });
        let inv_atol: [f64; N] = std::array::from_fn(|i| 1.0 / atol[i]);
        let exact =
            (0..N).map(|i| (e[i] / (atol[i] + rtol[i] * y0[i].abs().max(y1[i].abs()))).powi(2)).sum::<f64>() / N as f64;
        let err2 = Integrator::<N>::error_mean_square(&y0, &y1, &e, &atol, &rtol, &inv_atol);
        assert!((err2 / exact - 1.0).abs() < 1e-14, "{err2} vs {exact}");
    }

    #[test]
    fn pi_factor_agrees_with_the_exact_powers() {
        // Over the range of errors an accepted step has (down to the 1e-10 floor)
        // and every previous error: the factor is the exact one to 0.05 %, the
        // sum of the two approximations' errors, each scaled by its exponent.
        for q in [0.25, 0.2] {
            for i in 0..=200 {
                let err = 10f64.powf(-10.0 * i as f64 / 200.0);
                for j in 0..=40 {
                    let err_old = 10f64.powf(-4.0 * j as f64 / 40.0);
                    let exact = SAFETY * err.powf(-q + 0.75 * BETA) * err_old.powf(BETA);
                    let approx = Integrator::<2>::pi_factor(q, err * err, err_old);
                    assert!(
                        (approx / exact - 1.0).abs() < 5e-4,
                        "q {q} err {err:e} err_old {err_old:e}: {approx} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn oscillator_error_shrinks_with_tolerance() {
        for method in METHODS {
            oscillator_error_shrinks_with_tolerance_for(method);
        }
    }

    fn oscillator_error_shrinks_with_tolerance_for(method: Method) {
        let mut errs = vec![];
        for rtol in [1e-4, 1e-6, 1e-8] {
            let mut sys = Oscillator { w: 10.0 };
            let mut s = Integrator::new(method, 0.0, [1.0, 0.0], rtol);
            // Communication points, as a master would make (4 rad apart).
            for k in 1..=10 {
                s.advance(&mut sys, k as f64 * 0.4).unwrap();
            }
            assert_eq!(s.t, 4.0);
            errs.push((s.y[0] - 40f64.cos()).abs());
        }
        // Error control tracking the tolerance: each 100x tighter tolerance must
        // buy at least 10x accuracy (the global error of 10 periods is a few
        // times the local tolerance).
        assert!(errs[1] < errs[0] / 10.0 && errs[2] < errs[1] / 10.0, "{method:?}: {errs:?}");
        assert!(errs[2] < 1e-6, "{method:?}: {errs:?}");
    }

    /// A falling body passing a sensor at height 0: one switching function whose
    /// expected sign flips when it fires.
    struct Falling {
        below: bool,
        t_event: f64,
    }
    impl HybridSystem<2> for Falling {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -9.81;
        }
        fn event_count(&self) -> usize {
            1
        }
        fn events(&self, _t: f64, y: &[f64; 2], g: &mut [f64; MAX_EVENTS]) {
            g[0] = y[0];
        }
        fn expected_signs(&self, _t: f64, _y: &[f64; 2], s: &mut [f64; MAX_EVENTS]) {
            s[0] = if self.below { -1.0 } else { 1.0 };
        }
        fn on_event(&mut self, t: f64, _y: &[f64; 2], _i: usize) {
            self.below = !self.below;
            self.t_event = t;
        }
        fn error_scale(&self, _i: usize) -> f64 {
            1.0
        }
    }

    #[test]
    fn event_is_located_on_the_dense_output() {
        for method in METHODS {
            event_is_located_on_the_dense_output_for(method);
        }
    }

    fn event_is_located_on_the_dense_output_for(method: Method) {
        let mut body = Falling { below: false, t_event: f64::NAN };
        let mut s = Integrator::new(method, 0.0, [1.0, 0.0], 1e-8);
        s.h_max = 0.3;
        s.advance(&mut body, 0.5).unwrap();
        assert_eq!(s.stats.events, 1);
        // Exact crossing time sqrt(2/9.81); both dense outputs (4th-order DOPRI5,
        // cubic Hermite) reproduce a parabola, so the location is exact to round-off.
        assert!((body.t_event - (2.0 / 9.81f64).sqrt()).abs() < 1e-10, "{}", body.t_event);
        assert!((s.y[0] - (1.0 - 0.5 * 9.81 * 0.25)).abs() < 1e-9);
        assert!((s.y[1] + 9.81 * 0.5).abs() < 1e-9);
    }
}
