//! Summaries of repeated measurements.

use serde::Serialize;

use super::clock::Times;

/// Median and range of repeated measurements.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Summary {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Summary {
    /// The same measurements in another unit.
    pub fn scaled(&self, factor: f64) -> Summary {
        Summary { median: self.median * factor, min: self.min * factor, max: self.max * factor }
    }

    /// Half the min–max range relative to the median.
    pub fn spread(&self) -> f64 {
        0.5 * (self.max - self.min) / self.median
    }
}

/// Median, minimum and maximum of a non-empty sample.
pub fn summary(mut xs: Vec<f64>) -> Summary {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    let median = if n % 2 == 1 { xs[n / 2] } else { 0.5 * (xs[n / 2 - 1] + xs[n / 2]) };
    Summary { median, min: xs[0], max: xs[n - 1] }
}

/// Cost of one call [ns], wall and thread CPU time.
#[derive(Clone, Copy, Serialize)]
pub struct Cost {
    #[serde(rename = "wall_ns")]
    pub wall: Summary,
    #[serde(rename = "cpu_ns")]
    pub cpu: Summary,
}

pub fn cost(xs: &[Times]) -> Cost {
    Cost { wall: summary(xs.iter().map(|t| t.wall).collect()), cpu: summary(xs.iter().map(|t| t.cpu).collect()) }
}
