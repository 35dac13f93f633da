//! The one-line live status of `coach run`: frames a second, latency, formation, link state,
//! skipped datagrams and the referee's state, refreshed once a second on standard error.
//!
//! Latency is from the moment a vision datagram is read to the moment its commands are sent.
//!
//! ```
//! use std::time::{Duration, Instant};
//! use coach_host::run::status::StatusWindow;
//! let start = Instant::now();
//! let mut w = StatusWindow::new(start);
//! w.record(Duration::from_micros(40));
//! let s = w.take(start + Duration::from_secs(1));
//! assert_eq!((s.frames, s.p99_us), (1, 40));
//! ```

use std::time::{Duration, Instant};

/// Figures of one status window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowFigures {
    /// Frames handled in the window.
    pub frames: u64,
    /// Frames a second.
    pub fps: f64,
    /// Median latency, µs.
    pub p50_us: u64,
    /// 99th-percentile latency, µs.
    pub p99_us: u64,
    /// Worst latency, µs.
    pub max_us: u64,
}

/// Latencies gathered since the last status line.
#[derive(Clone, Debug)]
pub struct StatusWindow {
    start: Instant,
    latencies_us: Vec<u64>,
}

/// The value at quantile `q` (0..=1) of sorted values, 0 when there are none.
pub fn quantile(sorted: &[u64], q: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let i = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

impl StatusWindow {
    /// An empty window opening at `start`.
    pub fn new(start: Instant) -> StatusWindow {
        StatusWindow { start, latencies_us: Vec::with_capacity(1024) }
    }

    /// One frame handled in `latency`.
    pub fn record(&mut self, latency: Duration) {
        self.latencies_us.push(u64::try_from(latency.as_micros()).unwrap_or(u64::MAX));
    }

    /// Whether the window has been open for `every` at `now`.
    pub fn due(&self, now: Instant, every: Duration) -> bool {
        now.saturating_duration_since(self.start) >= every
    }

    /// The window's figures; a new window opens at `now`.
    pub fn take(&mut self, now: Instant) -> WindowFigures {
        let secs = now.saturating_duration_since(self.start).as_secs_f64().max(1e-9);
        self.latencies_us.sort_unstable();
        let l = &self.latencies_us;
        let figures = WindowFigures {
            frames: l.len() as u64,
            fps: l.len() as f64 / secs,
            p50_us: quantile(l, 0.5),
            p99_us: quantile(l, 0.99),
            max_us: l.last().copied().unwrap_or(0),
        };
        self.latencies_us.clear();
        self.start = now;
        figures
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_cover_the_window_and_it_starts_over() {
        let t = Instant::now();
        let mut w = StatusWindow::new(t);
        for us in 1..=100 {
            w.record(Duration::from_micros(us));
        }
        assert!(!w.due(t + Duration::from_millis(500), Duration::from_secs(1)));
        assert!(w.due(t + Duration::from_secs(2), Duration::from_secs(1)));
        let f = w.take(t + Duration::from_secs(2));
        assert_eq!((f.frames, f.p50_us, f.p99_us, f.max_us), (100, 51, 99, 100));
        assert!((f.fps - 50.0).abs() < 1e-9);
        assert_eq!(w.take(t + Duration::from_secs(3)).frames, 0);
        assert_eq!(quantile(&[], 0.99), 0);
    }
}
