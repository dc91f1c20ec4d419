//! Clunk metrics Q1–Q4 (paper Table 2), on the final-drive gear pair, computed
//! online from the samples the integrator produces.
//!
//! Operational definitions (the paper gives only the names):
//! - **window**: samples at `t >= window_start` count; nothing before.
//! - **impact**: a closing of the final-drive contact (free play → contact on
//!   either flank) in the window; its *flank* is +1 (drive) or −1 (coast). The
//!   exact contact model locates the closing instant; the smoothed one sees it at
//!   the first step end past the flank.
//! - **Q1** [rpm]: the largest speed change an impact imposes on the
//!   differential referred to the engine, `alpha_G alpha_D w_DF`: for each impact,
//!   max − min of that speed over `[t_k, t_k + impact_window]`; the largest over
//!   impacts.
//! - **Q2** [rad/s²]: peak-to-peak differential acceleration over the window.
//! - **Q3** [N·m]: the largest `|R_DF F_D|` reached within `impact_window` after an
//!   impact. The force is zero at the closing instant, so this is the peak change
//!   of the interfacial torque the impact causes.
//! - **Q4**: from the flank sequence of the impacts: no impact → 0; all on one
//!   flank → `S(1)` (one impact, code 1) or `S(m)` (several, 2); impacts on both
//!   flanks → double-sided, counted as the flank reversals between consecutive
//!   impacts: one → `D(1)` (3), more → `D(m)` (4).
//!
//! Extremes are taken over the integrator's accepted steps and located events
//! (steps are a small fraction of the highest mode's period).

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImpactNature {
    None = 0,
    SingleOnce = 1,
    SingleMany = 2,
    DoubleOnce = 3,
    DoubleMany = 4,
}

impl ImpactNature {
    pub fn label(self) -> &'static str {
        match self {
            ImpactNature::None => "0",
            ImpactNature::SingleOnce => "S(1)",
            ImpactNature::SingleMany => "S(m)",
            ImpactNature::DoubleOnce => "D(1)",
            ImpactNature::DoubleMany => "D(m)",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClunkMetrics {
    pub window_start: f64,
    pub impact_window: f64,
    impacts: u32,
    reversals: u32,
    last_flank: i8,
    /// End of the current impact window, and the speed range seen in it.
    window_end: f64,
    speed_min: f64,
    speed_max: f64,
    accel_min: f64,
    accel_max: f64,
    q1: f64,
    q3: f64,
}

impl ClunkMetrics {
    pub fn new(window_start: f64, impact_window: f64) -> Self {
        ClunkMetrics {
            window_start,
            impact_window,
            impacts: 0,
            reversals: 0,
            last_flank: 0,
            window_end: f64::NEG_INFINITY,
            speed_min: f64::INFINITY,
            speed_max: f64::NEG_INFINITY,
            accel_min: f64::INFINITY,
            accel_max: f64::NEG_INFINITY,
            q1: 0.0,
            q3: 0.0,
        }
    }

    /// One sample: time, engine-referred differential speed [rpm], differential
    /// acceleration [rad/s²], final-drive torque R_DF F_D [N·m].
    pub fn sample(&mut self, t: f64, speed_rpm: f64, accel: f64, torque: f64) {
        if t < self.window_start {
            return;
        }
        self.accel_min = self.accel_min.min(accel);
        self.accel_max = self.accel_max.max(accel);
        if t <= self.window_end {
            self.speed_min = self.speed_min.min(speed_rpm);
            self.speed_max = self.speed_max.max(speed_rpm);
            self.q1 = self.q1.max(self.speed_max - self.speed_min);
            self.q3 = self.q3.max(torque.abs());
        }
    }

    /// A final-drive contact closed at `t` on `flank` (+1 drive, −1 coast).
    /// Call [`sample`](Self::sample) with the state at the impact right after.
    pub fn impact(&mut self, t: f64, flank: i8) {
        if t < self.window_start {
            return;
        }
        if self.impacts > 0 && flank != self.last_flank {
            self.reversals += 1;
        }
        self.impacts += 1;
        self.last_flank = flank;
        self.window_end = t + self.impact_window;
        self.speed_min = f64::INFINITY;
        self.speed_max = f64::NEG_INFINITY;
    }

    pub fn q1(&self) -> f64 {
        self.q1
    }
    pub fn q2(&self) -> f64 {
        if self.accel_max >= self.accel_min { self.accel_max - self.accel_min } else { 0.0 }
    }
    pub fn q3(&self) -> f64 {
        self.q3
    }
    pub fn impacts(&self) -> u32 {
        self.impacts
    }
    pub fn q4(&self) -> ImpactNature {
        match (self.impacts, self.reversals) {
            (0, _) => ImpactNature::None,
            (1, _) => ImpactNature::SingleOnce,
            (_, 0) => ImpactNature::SingleMany,
            (_, 1) => ImpactNature::DoubleOnce,
            _ => ImpactNature::DoubleMany,
        }
    }

    /// Raw fields for serialisation, in a fixed order.
    pub fn to_array(&self) -> [f64; 13] {
        [
            self.window_start,
            self.impact_window,
            f64::from(self.impacts),
            f64::from(self.reversals),
            f64::from(self.last_flank),
            self.window_end,
            self.speed_min,
            self.speed_max,
            self.accel_min,
            self.accel_max,
            self.q1,
            self.q3,
            0.0,
        ]
    }

    pub fn from_array(a: &[f64; 13]) -> Option<Self> {
        let count = |x: f64| (x >= 0.0 && x.fract() == 0.0 && x <= f64::from(u32::MAX)).then_some(x as u32);
        let flank = a[4];
        if ![-1.0, 0.0, 1.0].contains(&flank) {
            return None;
        }
        Some(ClunkMetrics {
            window_start: a[0],
            impact_window: a[1],
            impacts: count(a[2])?,
            reversals: count(a[3])?,
            last_flank: flank as i8,
            window_end: a[5],
            speed_min: a[6],
            speed_max: a[7],
            accel_min: a[8],
            accel_max: a[9],
            q1: a[10],
            q3: a[11],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples a signal triple on a 10 µs grid from `a` to `b`.
    fn feed(m: &mut ClunkMetrics, a: f64, b: f64, f: impl Fn(f64) -> (f64, f64, f64)) {
        let n = ((b - a) / 1e-5).round() as usize;
        for k in 0..=n {
            let t = a + k as f64 * 1e-5;
            let (s, acc, tq) = f(t);
            m.sample(t, s, acc, tq);
        }
    }

    #[test]
    fn no_impact_gives_zero_and_q2_is_peak_to_peak() {
        let mut m = ClunkMetrics::new(0.1, 0.005);
        // a 7.5 Hz sinusoid of amplitude 300 rad/s² from t = 0.1: Q2 = 600
        feed(&mut m, 0.0, 0.5, |t| (2500.0, 300.0 * (2.0 * std::f64::consts::PI * 7.5 * t).sin(), 100.0));
        assert_eq!(m.q4(), ImpactNature::None);
        assert_eq!(m.q1(), 0.0);
        assert_eq!(m.q3(), 0.0);
        assert!((m.q2() - 600.0).abs() < 0.1, "{}", m.q2());
    }

    #[test]
    fn one_impact_measures_speed_drop_and_torque_peak() {
        let mut m = ClunkMetrics::new(0.1, 0.005);
        // Before the window: a large disturbance that must be ignored.
        m.impact(0.05, -1);
        feed(&mut m, 0.0, 0.1 - 1e-5, |_| (0.0, 1e6, 1e6));
        // Impact at 0.2 s on the drive flank: the speed falls 40 rpm within 2 ms,
        // the torque rises to 150 N·m and decays; later changes fall outside 5 ms.
        feed(&mut m, 0.1, 0.2, |_| (2600.0, 0.0, 0.0));
        m.impact(0.2, 1);
        feed(&mut m, 0.2, 0.3, |t| {
            let s = t - 0.2;
            let speed = 2600.0 - 40.0 * (s / 0.002).min(1.0) - if s > 0.01 { 500.0 } else { 0.0 };
            let torque = 150.0 * (-(s - 0.001).powi(2) / 1e-7).exp();
            (speed, 0.0, torque)
        });
        assert_eq!(m.q4(), ImpactNature::SingleOnce);
        assert!((m.q1() - 40.0).abs() < 1e-9, "{}", m.q1());
        assert!((m.q3() - 150.0).abs() < 1e-6, "{}", m.q3());
        assert_eq!(m.q2(), 0.0);
    }

    #[test]
    fn flank_sequences_classify_single_and_double_sided() {
        let classify = |flanks: &[i8]| {
            let mut m = ClunkMetrics::new(0.0, 0.005);
            for (k, f) in flanks.iter().enumerate() {
                m.impact(0.01 * (k + 1) as f64, *f);
            }
            m.q4()
        };
        assert_eq!(classify(&[]), ImpactNature::None);
        assert_eq!(classify(&[1]), ImpactNature::SingleOnce);
        assert_eq!(classify(&[1, 1, 1]), ImpactNature::SingleMany);
        assert_eq!(classify(&[1, -1]), ImpactNature::DoubleOnce);
        assert_eq!(classify(&[1, 1, -1]), ImpactNature::DoubleOnce);
        assert_eq!(classify(&[1, -1, 1]), ImpactNature::DoubleMany);
    }

    #[test]
    fn serialises_losslessly() {
        let mut m = ClunkMetrics::new(0.1, 0.005);
        m.impact(0.2, 1);
        m.sample(0.2001, 2500.0, 3.0, 20.0);
        m.impact(0.21, -1);
        assert_eq!(ClunkMetrics::from_array(&m.to_array()), Some(m));
    }
}
