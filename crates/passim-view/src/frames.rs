//! The frames of the page: a common clock for every run, at the display rate or at the
//! CSV's row interval when that is coarser.

use crate::{Track, ViewError};

/// When the frames are, for every run alike.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Seconds between two frames.
    pub interval: f64,
    /// The simulated time of each frame (s): `t0 + k · interval`, and the last row's time
    /// when that falls between two frames.
    pub times: Vec<f64>,
}

impl Plan {
    /// The frames for `tracks` at `fps` frames per second at most.
    pub fn new(tracks: &[Track], fps: u32) -> Result<Self, ViewError> {
        let first = tracks
            .iter()
            .filter_map(|c| c.t.first())
            .copied()
            .fold(f64::INFINITY, f64::min);
        let last = tracks
            .iter()
            .filter_map(|c| c.t.last())
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        if !first.is_finite() || !last.is_finite() {
            return Err(ViewError::NoRows);
        }
        // The CSV's row interval: the smallest positive step of any run.
        let row = tracks
            .iter()
            .flat_map(|c| c.t.windows(2).map(|w| w[1] - w[0]))
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min);
        let display = 1.0 / f64::from(fps.max(1));
        let interval = if row.is_finite() { display.max(row) } else { display };
        let span = last - first;
        let n = (span / interval + 1e-9).floor();
        if n > 1e7 {
            return Err(ViewError::TooManyFrames { span, interval });
        }
        let n = n as usize + 1;
        let mut times: Vec<f64> = (0..n).map(|k| first + interval * k as f64).collect();
        if last - times[n - 1] > 1e-9 * interval {
            times.push(last);
        }
        Ok(Self { interval, times })
    }

    /// For each frame, the row of `track` it shows: the last row at or before the frame's
    /// time (the first row before the track starts; the last once it has ended).
    pub fn rows(&self, track: &Track) -> Vec<usize> {
        let tol = 1e-9 * self.interval;
        self.times
            .iter()
            .map(|&t| track.t.partition_point(|&x| x <= t + tol).saturating_sub(1))
            .collect()
    }

    /// How many frames fall within `track` (after them it holds its last row).
    pub fn frames_within(&self, track: &Track) -> usize {
        let end = track.t.last().copied().unwrap_or(f64::NEG_INFINITY);
        let tol = 1e-9 * self.interval;
        self.times.partition_point(|&t| t <= end + tol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(n: usize, dt: f64) -> Track {
        Track {
            t: (0..n).map(|k| k as f64 * dt).collect(),
            rows: vec![Vec::new(); n],
        }
    }

    #[test]
    fn frames_follow_the_display_rate_or_the_coarser_rows() {
        // Rows every 10 ms over 1 s; 50 fps → a frame every 20 ms, every second row.
        let fine = track(101, 0.01);
        let plan = Plan::new(std::slice::from_ref(&fine), 50).unwrap();
        assert_eq!(plan.times.len(), 51);
        assert!(plan.rows(&fine).iter().enumerate().all(|(k, &r)| r == 2 * k));
        // 200 fps asks for more frames than rows: one frame per row.
        let plan = Plan::new(std::slice::from_ref(&fine), 200).unwrap();
        approx::assert_relative_eq!(plan.interval, 0.01, max_relative = 1e-12);
        assert_eq!(plan.times.len(), 101);
        // A run that stopped early holds its last row; the frames within it are counted.
        let short = track(31, 0.01);
        let plan = Plan::new(&[fine, short.clone()], 50).unwrap();
        assert_eq!(plan.frames_within(&short), 16);
        assert_eq!(*plan.rows(&short).last().unwrap(), 30);
        // 0.3 s at 1/7 s per frame: frames at 0, 1/7, 2/7 and one more at the last row.
        let plan = Plan::new(&[short], 7).unwrap();
        assert_eq!(plan.times.len(), 4);
        approx::assert_relative_eq!(plan.times[3], 0.3, max_relative = 1e-12);
    }
}
