//! The ECU task's schedule: instants `t0 + k T`, counted by an integer.
//!
//! Convention: advancing the model from `t` to `t_end` runs every task instant
//! in `(t, t_end]`; an instant at exactly `t_end` runs in this advance, with
//! the inputs held since `t`, and its request is visible in the outputs at
//! `t_end`. An instant less than [`TASK_TIME_TOLERANCE`] periods after
//! `t_end` also counts as reached, so a master whose accumulated time falls a
//! few rounding errors short of the task grid gets the same sequence as one
//! that hits it. The instant of task `k` is computed from `k`, never
//! accumulated, and `k` only increases: no task is skipped or run twice,
//! whatever the master's steps.

/// Fraction of a period by which a task instant may lie after the end of an
/// advance and still run in it. Larger than the worst drift of a master that
/// sums its step 10⁶ times (0.1 ms for 100 s, or 1 ms for 1000 s: each sum is
/// rounded by at most 5.7e-14 s below 1024 s, 5.7e-8 s in all, against
/// 1e-7 s at a 1 ms period); small enough that a request shows at most 0.1 µs
/// early at 1 ms, 1 µs at 10 ms.
pub const TASK_TIME_TOLERANCE: f64 = 1e-4;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskClock {
    /// Instant of task 0, the start time [s].
    pub start: f64,
    /// Task period T [s].
    pub period: f64,
    /// Index of the next task to run.
    pub next: u64,
}

impl TaskClock {
    /// The schedule at its start: task 0 has run (at `start`).
    pub fn new(start: f64, period: f64) -> TaskClock {
        TaskClock { start, period, next: 1 }
    }

    /// Instant of task `k` [s].
    pub fn instant(&self, k: u64) -> f64 {
        self.start + k as f64 * self.period
    }

    pub fn next_instant(&self) -> f64 {
        self.instant(self.next)
    }

    fn tolerance(&self) -> f64 {
        TASK_TIME_TOLERANCE * self.period
    }

    /// Whether an advance to `t_end` reaches the next task instant.
    pub fn is_due(&self, t_end: f64) -> bool {
        self.next_instant() <= t_end + self.tolerance()
    }

    /// Whether the next task instant is `t` itself, to the tolerance (and not
    /// an instant passed before it).
    pub fn is_at(&self, t: f64) -> bool {
        self.is_due(t) && self.next_instant() >= t - self.tolerance()
    }

    /// The next task has run.
    pub fn tick(&mut self) {
        self.next += 1;
    }

    /// Whether a model at time `t` can have this schedule: the last task run
    /// was reached by `t`, the next one was not.
    pub fn is_consistent_with(&self, t: f64) -> bool {
        self.next >= 1 && self.instant(self.next - 1) <= t + self.tolerance() && !self.is_due(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the due tasks of a master summing `h` `n` times; counts them.
    fn tasks_run(period: f64, h: f64, n: usize) -> (u64, Vec<u64>) {
        let mut clock = TaskClock::new(0.0, period);
        let mut t = 0.0;
        let mut per_step = Vec::new();
        for _ in 0..n {
            t += h;
            let mut count = 0;
            while clock.is_due(t) {
                clock.tick();
                count += 1;
            }
            per_step.push(count);
            assert!(clock.is_consistent_with(t));
        }
        (clock.next, per_step)
    }

    #[test]
    fn an_aligned_accumulating_master_runs_one_task_per_period() {
        // 0.001 and 0.01 are not binary fractions: the summed time drifts off
        // the grid both ways, and still exactly every tenth step runs a task.
        let (next, per_step) = tasks_run(0.01, 0.001, 10_000);
        assert_eq!(next, 1001);
        for (i, c) in per_step.iter().enumerate() {
            assert_eq!(*c, u64::from((i + 1) % 10 == 0), "step {i}");
        }
        let (next, per_step) = tasks_run(0.01, 0.01, 1000);
        assert_eq!(next, 1001);
        assert!(per_step.iter().all(|c| *c == 1));
    }

    #[test]
    fn a_master_with_unaligned_steps_runs_every_task_once() {
        // 0.0037 s per step over 37 s: 3700 tasks, the last at exactly 37 s.
        let (next, per_step) = tasks_run(0.01, 0.0037, 10_000);
        assert_eq!(next, 3701);
        assert_eq!(per_step.iter().sum::<u64>(), 3700);
        // A step longer than the period runs one or two tasks.
        let (next, per_step) = tasks_run(0.01, 0.017, 1000);
        assert_eq!(next, 1701);
        assert!(per_step.iter().all(|c| *c == 1 || *c == 2));
    }

    #[test]
    fn a_task_just_after_the_step_end_counts_one_well_after_does_not() {
        let clock = TaskClock::new(1.0, 0.01);
        assert!(clock.is_due(1.01));
        assert!(clock.is_due(1.01 - 0.5 * TASK_TIME_TOLERANCE * 0.01));
        assert!(!clock.is_due(1.01 - 2.0 * TASK_TIME_TOLERANCE * 0.01));
    }
}
