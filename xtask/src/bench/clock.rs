//! Wall and thread CPU time. The machine may be shared: thread CPU time
//! excludes the time the thread waits for a CPU, wall time does not.

use std::time::Instant;

use cpu_time::ThreadTime;

/// Wall and thread CPU time from its start.
pub struct Clock {
    wall: Instant,
    /// None where the thread CPU clock cannot be read: CPU times are then NaN.
    cpu: Option<ThreadTime>,
}

impl Clock {
    pub fn start() -> Clock {
        Clock { wall: Instant::now(), cpu: ThreadTime::try_now().ok() }
    }

    pub fn read(&self) -> Times {
        let wall = self.wall.elapsed().as_secs_f64();
        let cpu = self.cpu.as_ref().and_then(|c| c.try_elapsed().ok()).map_or(f64::NAN, |d| d.as_secs_f64());
        Times { wall, cpu }
    }
}

/// A wall and a thread CPU time [s], or per call [ns] where so marked.
#[derive(Clone, Copy, Debug, Default)]
pub struct Times {
    pub wall: f64,
    pub cpu: f64,
}
