//! Progress display on a terminal (nothing when stderr is redirected).

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::time::Duration;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

/// A spinner naming the current phase of a long job.
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    pub fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new_spinner();
            bar.set_style(
                ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        });
        Progress { bar }
    }

    /// Names the phase now running.
    pub fn phase(&self, msg: &str) {
        crate::output::set_phase(msg);
        if let Some(b) = &self.bar {
            b.set_message(msg.to_string());
        }
    }

    /// Shows how far a long job is (`fraction` of 1): on a terminal as a bar with the
    /// percentage and the estimated time left; otherwise `line` is printed on stderr.
    pub fn fraction(&self, fraction: f64, line: &str) {
        crate::output::set_phase(line);
        match &self.bar {
            Some(b) => {
                if b.length().is_none() {
                    b.set_length(1000);
                    b.set_style(
                        ProgressStyle::with_template(
                            "{spinner} {elapsed:>4} [{bar:30}] {percent:>3}% ETA {eta} {msg}",
                        )
                        .unwrap_or_else(|_| ProgressStyle::default_bar()),
                    );
                }
                b.set_position((1000.0 * fraction.clamp(0.0, 1.0)) as u64);
                b.set_message(line.to_string());
            }
            None => eprintln!("{line}"),
        }
    }

    /// As [`Progress::fraction`], but nothing is printed when stderr is not a terminal
    /// (for steps too fine-grained to log line by line).
    pub fn fraction_quiet(&self, fraction: f64, line: &str) {
        if self.bar.is_some() {
            self.fraction(fraction, line);
        } else {
            crate::output::set_phase(line);
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Timings of named phases, seconds.
#[derive(Default)]
pub struct Timings(Vec<(String, f64)>);

impl Timings {
    pub fn time<T>(&mut self, name: &str, progress: &Progress, f: impl FnOnce() -> T) -> T {
        progress.phase(name);
        let t = Instant::now();
        let r = f();
        self.0.push((name.to_string(), t.elapsed().as_secs_f64()));
        r
    }
    pub fn record(&mut self, name: &str, seconds: f64) {
        self.0.push((name.to_string(), seconds));
    }
    /// The phases by name, seconds rounded to 0.1 ms.
    pub fn map(&self) -> BTreeMap<String, f64> {
        self.0
            .iter()
            .map(|(k, v)| (k.clone(), (v * 1e4).round() / 1e4))
            .collect()
    }
}
