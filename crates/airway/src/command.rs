//! Breathing commands: the pressure drop p1 - p2 over time, Pa.

use crate::AirwayError;

/// The pressure drop across the airway, dp(t) = p1 - p2, Pa.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Command {
    /// dp = pmax sin(4 pi t / time_scale) for 0 <= t <= 0.25 time_scale (half a period;
    /// the paper's Figure 9 with time_scale = 1, i.e. the breath sped up ten times;
    /// time_scale = 10 is the physical breath).
    Sine { pmax: f64, time_scale: f64 },
    /// A constant drop over `duration` seconds.
    Constant { dp: f64, duration: f64 },
    /// A measured trace: (t, dp) pairs, t increasing, linear in between.
    Trace { t: Vec<f64>, dp: Vec<f64> },
}

impl Command {
    /// # Errors
    /// [`AirwayError::Parameter`] for a non-finite pressure, a non-positive time scale or
    /// duration, or a trace with fewer than two points or non-increasing times.
    pub fn validate(&self) -> Result<(), AirwayError> {
        match self {
            Command::Sine { pmax, time_scale } => {
                if !pmax.is_finite() {
                    return Err(AirwayError::parameter("pmax", *pmax, "finite (Pa)"));
                }
                if !(time_scale.is_finite() && *time_scale > 0.0) {
                    return Err(AirwayError::parameter("time scale", *time_scale, "> 0"));
                }
            }
            Command::Constant { dp, duration } => {
                if !dp.is_finite() {
                    return Err(AirwayError::parameter(
                        "constant pressure",
                        *dp,
                        "finite (Pa)",
                    ));
                }
                if !(duration.is_finite() && *duration > 0.0) {
                    return Err(AirwayError::parameter("duration", *duration, "> 0 s"));
                }
            }
            Command::Trace { t, dp } => {
                if t.len() < 2 || t.len() != dp.len() {
                    return Err(AirwayError::Parameter(
                        "a pressure trace needs at least two (t, dp) rows".into(),
                    ));
                }
                for w in t.windows(2) {
                    if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                        return Err(AirwayError::Parameter(format!(
                            "pressure trace times must increase (found {} after {})",
                            w[1], w[0]
                        )));
                    }
                }
                if t.iter().chain(dp).any(|v| !v.is_finite()) {
                    return Err(AirwayError::Parameter(
                        "pressure trace has a non-finite value".into(),
                    ));
                }
            }
        }
        Ok(())
    }

    /// dp(t), Pa.
    pub fn dp(&self, t: f64) -> f64 {
        match self {
            Command::Sine { pmax, time_scale } => {
                pmax * (4.0 * std::f64::consts::PI * t / time_scale).sin()
            }
            Command::Constant { dp, .. } => *dp,
            Command::Trace { t: ts, dp } => crate::flow::interpolate(ts, dp, t),
        }
    }

    /// Start and end times, s.
    pub fn span(&self) -> (f64, f64) {
        match self {
            Command::Sine { time_scale, .. } => (0.0, 0.25 * time_scale),
            Command::Constant { duration, .. } => (0.0, *duration),
            Command::Trace { t, .. } => (t[0], t[t.len() - 1]),
        }
    }

    /// The time of the largest |dp| (the first one), s.
    pub fn peak_time(&self) -> f64 {
        match self {
            Command::Sine { time_scale, .. } => 0.125 * time_scale,
            Command::Constant { .. } => self.span().1,
            Command::Trace { t, dp } => {
                let mut k = 0;
                for i in 1..dp.len() {
                    if dp[i].abs() > dp[k].abs() {
                        k = i;
                    }
                }
                t[k]
            }
        }
    }

    /// Parses a CSV trace: rows `t,dp` (s, Pa); a first row that is not numeric is a
    /// header; blank lines and lines starting with `#` are skipped.
    ///
    /// # Errors
    /// [`AirwayError::Trace`] naming the line that is not two numbers.
    pub fn parse_trace(text: &str, source: &str) -> Result<Command, AirwayError> {
        let (mut t, mut dp) = (Vec::new(), Vec::new());
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let cols: Vec<&str> = line.split([',', ';', '\t']).map(str::trim).collect();
            let nums: Option<Vec<f64>> = cols.iter().map(|c| c.parse::<f64>().ok()).collect();
            match nums {
                Some(v) if v.len() >= 2 => {
                    t.push(v[0]);
                    dp.push(v[1]);
                }
                _ if t.is_empty() && i == 0 => continue,
                _ => {
                    return Err(AirwayError::Trace(format!(
                        "{source}, line {}: expected two numbers `t,dp` (s, Pa), found `{line}`",
                        i + 1
                    )))
                }
            }
        }
        let cmd = Command::Trace { t, dp };
        cmd.validate()
            .map_err(|e| AirwayError::Trace(format!("{source}: {e}")))?;
        Ok(cmd)
    }
}
