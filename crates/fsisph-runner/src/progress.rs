//! Progress as plain log lines, for runs whose stderr is not a terminal (a `nohup` run, a
//! batch job): a progress bar would be invisible there.

use crate::run::{Progress, ProgressFn};
use std::time::Instant;

/// A progress callback that writes one line to stderr at the first call and then at most
/// every `every_seconds` of wall time: `label: t T / END (P %), step N, dt D, ETA E`. The
/// ETA extrapolates this session's simulated-time rate.
pub fn log_lines(label: impl Into<String>, every_seconds: f64) -> ProgressFn {
    let label = label.into();
    let mut last: Option<Instant> = None;
    let mut first_time: Option<f64> = None;
    Box::new(move |p: &Progress| {
        let t0 = *first_time.get_or_insert(p.time);
        if last.is_some_and(|l| l.elapsed().as_secs_f64() < every_seconds) {
            return;
        }
        last = Some(Instant::now());
        eprintln!("{}", progress_line(&label, p, t0));
    })
}

/// The text of one progress line; `t0` is the simulated time when this session started.
pub fn progress_line(label: &str, p: &Progress, t0: f64) -> String {
    let frac = if p.end_time > 0.0 {
        (p.time / p.end_time).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let done = p.time - t0;
    let eta = if done > 0.0 && p.wall_seconds > 0.0 {
        let s = (p.end_time - p.time).max(0.0) * p.wall_seconds / done;
        format!("{:.0} s", s)
    } else {
        "?".to_string()
    };
    format!(
        "{label}: t {:.4e} / {:.4e} ({:.1} %), step {}, dt {:.3e}, ETA {eta}",
        p.time,
        p.end_time,
        100.0 * frac,
        p.step,
        p.dt
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_has_fraction_step_and_eta() {
        let p = Progress {
            time: 0.5,
            end_time: 2.0,
            step: 120,
            dt: 1e-3,
            particles: 10,
            wall_seconds: 10.0,
        };
        // Half a time unit in 10 s from t0 = 0: 1.5 more take 30 s.
        let l = progress_line("sph", &p, 0.0);
        assert!(l.starts_with("sph: t 5.0000e-1 / 2.0000e0 (25.0 %)"), "{l}");
        assert!(l.contains("step 120") && l.ends_with("ETA 30 s"), "{l}");
        // No progress yet in this session: no ETA.
        assert!(progress_line("sph", &p, 0.5).ends_with("ETA ?"));
    }
}
