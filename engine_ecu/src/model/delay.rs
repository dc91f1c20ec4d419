//! Combustion delay: a torque requested at a task instant reaches the
//! crankshaft `tau_d` later (induction to power stroke).
//!
//! - The delay law ([`CombustionDelay`]): `tau_d = angle / omega` (the crank
//!   angle at the engine speed seen at the task instant; `angle / (6 n)` with
//!   `n` in rpm and the angle in degrees), the speed taken as at least a
//!   minimum speed, so a stalling, stopped or reversing engine gets a bounded
//!   delay; or a fixed time.
//! - The delay line ([`DelayLine`]): the requests on their way, each with its
//!   release time, in a ring buffer allocated once. A request never overtakes
//!   an earlier one: when the engine speeds up, a later request's release is
//!   held back to the previous one's (cylinders fire in order), and at equal
//!   release times the later request wins.

use crate::params::DelayMode;

/// Most requests a delay line may hold (its buffer is 16 bytes each).
pub const MAX_DELAY_LINE_ENTRIES: usize = 65_536;

/// The delay law (fixed parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CombustionDelay {
    pub mode: DelayMode,
    /// Crank angle of the delay [rad].
    pub angle: f64,
    /// Delay in fixed mode [s].
    pub fixed: f64,
    /// Lowest speed the crank-angle delay is computed at [rad/s].
    pub min_speed: f64,
}

impl CombustionDelay {
    /// Delay of a request made at engine speed `engine_speed` [s].
    pub fn delay(&self, engine_speed: f64) -> f64 {
        match self.mode {
            DelayMode::CrankAngle => self.angle / engine_speed.max(self.min_speed),
            DelayMode::Fixed => self.fixed,
        }
    }

    /// The longest delay this law gives [s].
    pub fn max_delay(&self) -> f64 {
        self.delay(self.min_speed)
    }

    /// Entries a delay line needs for requests every `period` seconds: those
    /// made in the last `max_delay` (at most `floor(max_delay / T) + 1`), one
    /// for a task run a tolerance early, one for rounding.
    pub fn line_capacity(&self, period: f64) -> Result<usize, String> {
        let max_delay = self.max_delay();
        let needed = (max_delay / period).floor() + 3.0;
        if needed > MAX_DELAY_LINE_ENTRIES as f64 {
            return Err(format!(
                "the combustion delay reaches {max_delay} s, which at ecu.period = {period} s needs {needed} \
                 delay-line entries, more than the {MAX_DELAY_LINE_ENTRIES} allowed: raise ecu.period or \
                 engine.delayMinSpeed, or lower engine.delayAngle or engine.delayFixed"
            ));
        }
        Ok(needed as usize)
    }
}

/// A request on its way to the crankshaft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pending {
    /// Index of the task that made it.
    pub task: u64,
    /// When it reaches the crankshaft [s].
    pub release: f64,
    /// Requested torque [N·m].
    pub torque: f64,
}

/// Requests in order of release, in a buffer allocated once.
#[derive(Clone, Debug)]
pub struct DelayLine {
    buffer: Box<[Pending]>,
    head: usize,
    len: usize,
    /// Release time of the latest request put in [s].
    last_release: f64,
}

impl DelayLine {
    /// An empty line of `capacity` entries whose history released its last
    /// request at `last_release`.
    pub fn new(capacity: usize, last_release: f64) -> DelayLine {
        let empty = Pending { task: 0, release: 0.0, torque: 0.0 };
        DelayLine { buffer: vec![empty; capacity].into_boxed_slice(), head: 0, len: 0, last_release }
    }

    pub fn capacity(&self) -> usize {
        self.buffer.len()
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn last_release(&self) -> f64 {
        self.last_release
    }

    /// Puts in the request of task `task`, made at `time` with `delay`;
    /// returns its release time.
    pub fn push(&mut self, task: u64, time: f64, delay: f64, torque: f64) -> Result<f64, String> {
        if self.len == self.buffer.len() {
            return Err(format!("delay line full ({} requests on their way at t = {time} s)", self.buffer.len()));
        }
        let release = (time + delay).max(self.last_release);
        let slot = (self.head + self.len) % self.buffer.len();
        self.buffer[slot] = Pending { task, release, torque };
        self.len += 1;
        self.last_release = release;
        Ok(release)
    }

    /// The next request to be released.
    pub fn front(&self) -> Option<Pending> {
        (self.len > 0).then(|| self.buffer[self.head])
    }

    pub fn pop(&mut self) -> Option<Pending> {
        let front = self.front()?;
        self.head = (self.head + 1) % self.buffer.len();
        self.len -= 1;
        Some(front)
    }

    /// The requests on their way, first to be released first.
    pub fn iter(&self) -> impl Iterator<Item = Pending> + '_ {
        (0..self.len).map(|i| self.buffer[(self.head + i) % self.buffer.len()])
    }

    /// A line of `capacity` entries holding `pending` (in release order),
    /// the latest put in released at `last_release`.
    pub fn from_parts(capacity: usize, pending: &[Pending], last_release: f64) -> Result<DelayLine, String> {
        if pending.len() > capacity {
            return Err(format!("{} requests on their way, more than the delay line's {capacity}", pending.len()));
        }
        let mut line = DelayLine::new(capacity, last_release);
        line.buffer[..pending.len()].copy_from_slice(pending);
        line.len = pending.len();
        Ok(line)
    }
}

/// Two lines are equal when they hold the same requests in the same order
/// (wherever the ring has its head) and the same capacity.
impl PartialEq for DelayLine {
    fn eq(&self, other: &DelayLine) -> bool {
        self.capacity() == other.capacity()
            && self.last_release.to_bits() == other.last_release.to_bits()
            && self.len == other.len
            && self.iter().zip(other.iter()).all(|(a, b)| a == b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::RPM;

    fn crank_angle() -> CombustionDelay {
        CombustionDelay {
            mode: DelayMode::CrankAngle,
            angle: 180f64.to_radians(),
            fixed: 0.012,
            min_speed: 500.0 * RPM,
        }
    }

    #[test]
    fn half_a_revolution_at_2500_rpm_is_12_ms_and_low_speeds_are_bounded() {
        let d = crank_angle();
        assert!((d.delay(2500.0 * RPM) - 0.012).abs() < 1e-17);
        assert!((d.delay(5000.0 * RPM) - 0.006).abs() < 1e-17);
        assert_eq!(d.delay(0.0), d.max_delay());
        assert_eq!(d.delay(-100.0), d.max_delay());
        assert!((d.max_delay() - 0.06).abs() < 1e-16);
        let fixed = CombustionDelay { mode: DelayMode::Fixed, ..d };
        assert_eq!(fixed.delay(10.0), 0.012);
        assert_eq!(fixed.delay(1000.0), 0.012);
    }

    #[test]
    fn the_capacity_covers_the_longest_delay_and_refuses_an_absurd_one() {
        assert_eq!(crank_angle().line_capacity(0.01), Ok(9));
        assert_eq!(crank_angle().line_capacity(0.001), Ok(63));
        let err = crank_angle().line_capacity(1e-7).unwrap_err();
        assert!(err.contains("ecu.period") && err.contains("65536"), "{err}");
    }

    #[test]
    fn a_later_request_never_overtakes_an_earlier_one() {
        let mut line = DelayLine::new(4, 0.0);
        assert_eq!(line.push(0, 0.00, 0.060, 1.0), Ok(0.060));
        // Faster engine: 0.01 + 0.012 would come first; it is held back.
        assert_eq!(line.push(1, 0.01, 0.012, 2.0), Ok(0.060));
        assert_eq!(line.push(2, 0.02, 0.050, 3.0), Ok(0.070));
        let order: Vec<_> = line.iter().map(|p| p.torque).collect();
        assert_eq!(order, [1.0, 2.0, 3.0]);
    }

    #[test]
    fn the_ring_wraps_and_a_full_line_is_an_error() {
        let mut line = DelayLine::new(2, 0.0);
        for k in 0..5 {
            line.push(k, k as f64, 0.5, k as f64).unwrap();
            assert_eq!(line.pop().map(|p| p.torque), Some(k as f64));
        }
        line.push(10, 10.0, 0.5, 1.0).unwrap();
        line.push(11, 11.0, 0.5, 2.0).unwrap();
        assert!(line.push(12, 12.0, 0.5, 3.0).unwrap_err().contains("full"));
        assert_eq!(line.len(), 2);
        // Equal to the same requests put into a fresh ring.
        let rebuilt = DelayLine::from_parts(2, &line.iter().collect::<Vec<_>>(), line.last_release()).unwrap();
        assert_eq!(rebuilt, line);
    }
}
