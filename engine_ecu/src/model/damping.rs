//! Active surge damping (closed loop): a torque correction opposing the
//! driveline's surge oscillation,
//! `dT = -K_d HP(w_e - i_total w_w)`, limited to `±dT_max`,
//! from the engine speed and the wheel speed referred to the engine, sampled
//! at the task instants.
//!
//! In steady driving the difference is zero (shaft wind-up is an angle, not a
//! speed), so the loop acts on oscillations only. `HP` is a first-order
//! high-pass: a wheel-speed or ratio error would otherwise be a lasting
//! correction. It is discretised exactly for the sampled (held) difference:
//! `y_k = a y_(k-1) + (x_k - x_(k-1))`, `a = exp(-2 pi f_c T)`; `f_c = 0`
//! passes the difference unfiltered. The filter runs in every mode, so
//! switching the damping on mid-run starts from a settled filter.
//!
//! A band-pass around the surge mode was not chosen: its phase turns quickly
//! near its centre, which moves with the gear, and the speed pulse of a lash
//! traverse lies in the same band anyway; the authority limit bounds what the
//! loop does during a traverse (it takes torque off while the engine runs
//! ahead, which softens the impact).

use std::f64::consts::PI;

/// The damping calibration (all tunable).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampingSettings {
    /// K_d [N·m·s/rad].
    pub gain: f64,
    /// dT_max [N·m].
    pub limit: f64,
    /// i_total, engine over wheel speed [-].
    pub gear_ratio: f64,
    /// High-pass cut-off f_c [Hz]; 0 off.
    pub high_pass_frequency: f64,
}

impl DampingSettings {
    /// Engine speed minus the wheel speed referred to the engine [rad/s].
    pub fn speed_difference(&self, engine_speed: f64, wheel_speed: f64) -> f64 {
        engine_speed - self.gear_ratio * wheel_speed
    }

    /// The high-pass pole `a` at task period `period`; `None` when off.
    pub fn high_pass_pole(&self, period: f64) -> Option<f64> {
        (self.high_pass_frequency > 0.0).then(|| (-2.0 * PI * self.high_pass_frequency * period).exp())
    }

    /// The limited correction for a filtered speed difference [N·m].
    pub fn correction(&self, filtered_difference: f64) -> f64 {
        (-self.gain * filtered_difference).clamp(-self.limit, self.limit)
    }
}

/// The high-pass filter's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedDifferenceFilter {
    /// Speed difference at the last task [rad/s].
    pub last_input: f64,
    /// Filtered difference at the last task [rad/s].
    pub output: f64,
}

impl SpeedDifferenceFilter {
    /// Settled on a constant difference: a high-pass shows nothing of it.
    pub fn settled(difference: f64, pole: Option<f64>) -> SpeedDifferenceFilter {
        let output = if pole.is_some() { 0.0 } else { difference };
        SpeedDifferenceFilter { last_input: difference, output }
    }

    /// One task's sample.
    pub fn update(&mut self, difference: f64, pole: Option<f64>) {
        self.output = match pole {
            Some(a) => a * self.output + (difference - self.last_input),
            None => difference,
        };
        self.last_input = difference;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> DampingSettings {
        DampingSettings { gain: 3.0, limit: 30.0, gear_ratio: 5.2, high_pass_frequency: 1.0 }
    }

    #[test]
    fn matched_speeds_give_no_correction_and_the_limit_holds() {
        let s = settings();
        assert_eq!(s.speed_difference(5.2 * 50.0, 50.0), 0.0);
        assert_eq!(s.correction(2.0), -6.0);
        assert_eq!(s.correction(-2.0), 6.0);
        assert_eq!(s.correction(100.0), -30.0);
        assert_eq!(s.correction(-100.0), 30.0);
    }

    #[test]
    fn a_constant_offset_decays_with_the_cut_off_time_constant() {
        // A 1 % wheel-speed error at 2500 rpm appears at once, then decays as
        // exp(-2 pi f_c t): exactly a^k after k tasks.
        let s = settings();
        let period = 0.01;
        let a = s.high_pass_pole(period).unwrap();
        let mut f = SpeedDifferenceFilter::settled(0.0, Some(a));
        let offset = 2.618;
        for k in 0..200 {
            f.update(offset, Some(a));
            let expected = offset * a.powi(k);
            assert!((f.output - expected).abs() < 1e-13, "task {k}");
        }
        assert!((a.powi(100) - (-2.0 * PI).exp()).abs() < 1e-14);
    }

    #[test]
    fn the_surge_mode_passes_with_the_transfer_function_gain_and_lead() {
        // Steady response to a sampled 7.5 Hz sine against
        // H(z) = (1 - 1/z) / (1 - a/z) at z = exp(j w T).
        let s = settings();
        let (period, w) = (0.01, 2.0 * PI * 7.5);
        let a = s.high_pass_pole(period).unwrap();
        let (c, sn) = ((w * period).cos(), (w * period).sin());
        // Numerator 1 - e^{-jwT}, denominator 1 - a e^{-jwT}.
        let (nr, ni) = (1.0 - c, sn);
        let (dr, di) = (1.0 - a * c, a * sn);
        let gain = ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt();
        let phase = ni.atan2(nr) - di.atan2(dr);
        // Near the continuous filter's 0.991 and +7.6 deg: sampled every
        // 10 ms (w T = 0.47) and read just after each sample, it shows
        // 1.023 and +7.45 deg.
        assert!((gain - 0.991).abs() < 0.04, "{gain}");
        assert!((phase.to_degrees() - 7.6).abs() < 0.5, "{}", phase.to_degrees());
        let mut f = SpeedDifferenceFilter::settled(0.0, Some(a));
        let mut out = Vec::new();
        for k in 0..1000 {
            let t = k as f64 * period;
            f.update((w * t).sin(), Some(a));
            out.push((t, f.output));
        }
        // After 6 s the start transient is below exp(-2 pi 6) = 4e-17.
        for &(t, y) in &out[600..] {
            let expected = gain * (w * t + phase).sin();
            assert!((y - expected).abs() < 1e-12, "t = {t}: {y} vs {expected}");
        }
    }

    #[test]
    fn without_the_high_pass_the_difference_passes_unchanged() {
        let s = DampingSettings { high_pass_frequency: 0.0, ..settings() };
        assert_eq!(s.high_pass_pole(0.01), None);
        let mut f = SpeedDifferenceFilter::settled(1.5, None);
        assert_eq!(f.output, 1.5);
        f.update(-0.25, None);
        assert_eq!(f.output, -0.25);
    }
}
