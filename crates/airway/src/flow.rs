//! Quasi-steady 1D flow through a constriction with flow separation (the paper's
//! equations 1-4).
//!
//! Mass conservation (Phi = v A constant) and Bernoulli (p + rho v^2 / 2 constant) hold from
//! the inlet to the separation point, where the area first reaches `ratio * A0` downstream
//! of the minimum area A0 (ratio = 1.2 after the paper). Past it the jet is free and there is
//! no pressure recovery: the pressure is the outlet pressure. Hence
//!
//! - Phi = A_s sqrt(2 (p_up - p_down) / rho), A_s = ratio * A0 (eq. 3);
//! - p(x) = p_up + rho Phi^2 (1 / A_up^2 - 1 / A(x)^2) / 2 up to separation, p_down beyond
//!   (eq. 4), A_up the inlet area.
//!
//! When the area never reaches `ratio * A0` downstream of the minimum (a converging channel)
//! the jet leaves at the outlet: A_s = A(outlet). A reversed pressure drop reverses the flow
//! (expiration): the upstream end is then the last point of the profile. A closed channel
//! (A0 = 0) carries no flow; the upstream pressure acts up to the first closed point and the
//! downstream pressure beyond it. Units: SI (m, m^2, Pa, kg/m^3, m^3/s).

use crate::AirwayError;

/// The flow-separation law: air density and separation area ratio.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowSeparation {
    /// Air density, kg/m^3, > 0 (1.2 by default).
    pub density: f64,
    /// Separation area over minimum area, >= 1 (1.2 by default, the paper's value).
    pub separation_ratio: f64,
}

impl Default for FlowSeparation {
    fn default() -> Self {
        FlowSeparation {
            density: 1.2,
            separation_ratio: 1.2,
        }
    }
}

/// Which way the air goes along the profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Direction {
    /// From the first point of the profile to the last (p1 >= p2).
    Forward,
    /// From the last point to the first (p2 > p1).
    Backward,
}

/// The flow through one channel geometry for one pair of end pressures.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowSolution {
    /// Signed volume flow, m^3/s: positive from the first profile point to the last.
    pub flow: f64,
    pub direction: Direction,
    /// Minimum area A0, m^2 (0 when closed).
    pub min_area: f64,
    /// Position of the minimum.
    pub x_min: f64,
    /// Separation point (or the closure point of a closed channel).
    pub x_separation: f64,
    /// Area at separation A_s, m^2.
    pub separation_area: f64,
    /// Inlet area (upstream end), m^2.
    pub inlet_area: f64,
    pub closed: bool,
    /// Pressure at the first and at the last profile point, Pa.
    pub p1: f64,
    pub p2: f64,
    density: f64,
    x: Vec<f64>,
    area: Vec<f64>,
}

impl FlowSeparation {
    /// A checked law.
    ///
    /// # Errors
    /// [`AirwayError::Parameter`] for a density <= 0 or a ratio < 1 (or non-finite).
    pub fn new(density: f64, separation_ratio: f64) -> Result<Self, AirwayError> {
        let law = FlowSeparation {
            density,
            separation_ratio,
        };
        law.validate()?;
        Ok(law)
    }

    /// # Errors
    /// [`AirwayError::Parameter`] as for [`FlowSeparation::new`].
    pub fn validate(&self) -> Result<(), AirwayError> {
        if !(self.density.is_finite() && self.density > 0.0) {
            return Err(AirwayError::parameter(
                "air density",
                self.density,
                "> 0 kg/m^3",
            ));
        }
        if !(self.separation_ratio.is_finite() && self.separation_ratio >= 1.0) {
            return Err(AirwayError::parameter(
                "separation ratio",
                self.separation_ratio,
                ">= 1",
            ));
        }
        Ok(())
    }

    /// The flow through the piecewise-linear area profile `area(x)` (x increasing, at least
    /// two points, areas >= 0; negative areas count as closed) with pressure `p1` at the
    /// first point and `p2` at the last.
    ///
    /// # Panics
    /// If `x` and `area` differ in length or have fewer than two points.
    pub fn solve(&self, x: &[f64], area: &[f64], p1: f64, p2: f64) -> FlowSolution {
        assert!(x.len() == area.len() && x.len() >= 2, "bad area profile");
        let n = x.len();
        let forward = p1 >= p2;
        // Walk in the flow direction: index k -> profile point order[k].
        let idx = |k: usize| if forward { k } else { n - 1 - k };
        let a = |k: usize| area[idx(k)].max(0.0);
        let (p_up, p_down) = if forward { (p1, p2) } else { (p2, p1) };
        let dp = p_up - p_down;
        let mut kmin = 0;
        for k in 1..n {
            if a(k) < a(kmin) {
                kmin = k;
            }
        }
        let a0 = a(kmin);
        let inlet_area = a(0);
        let direction = if forward {
            Direction::Forward
        } else {
            Direction::Backward
        };
        let mut sol = FlowSolution {
            flow: 0.0,
            direction,
            min_area: a0,
            x_min: x[idx(kmin)],
            x_separation: x[idx(kmin)],
            separation_area: a0,
            inlet_area,
            closed: a0 <= 0.0,
            p1,
            p2,
            density: self.density,
            x: x.to_vec(),
            area: area.to_vec(),
        };
        if sol.closed {
            return sol;
        }
        let target = self.separation_ratio * a0;
        let mut x_sep = x[idx(n - 1)];
        let mut a_sep = a(n - 1);
        for k in kmin + 1..n {
            if a(k) >= target {
                let (ka, kb) = (a(k - 1), a(k));
                let s = if kb > ka {
                    ((target - ka) / (kb - ka)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                x_sep = x[idx(k - 1)] + s * (x[idx(k)] - x[idx(k - 1)]);
                a_sep = target;
                break;
            }
        }
        sol.x_separation = x_sep;
        sol.separation_area = a_sep;
        let magnitude = a_sep * (2.0 * dp / self.density).sqrt();
        sol.flow = if forward { magnitude } else { -magnitude };
        sol
    }
}

impl FlowSolution {
    /// The upstream and downstream pressures.
    pub fn upstream_downstream(&self) -> (f64, f64) {
        match self.direction {
            Direction::Forward => (self.p1, self.p2),
            Direction::Backward => (self.p2, self.p1),
        }
    }

    /// True when `x` lies upstream of (or at) the separation (or closure) point.
    pub fn attached(&self, x: f64) -> bool {
        match self.direction {
            Direction::Forward => x <= self.x_separation,
            Direction::Backward => x >= self.x_separation,
        }
    }

    /// The channel area at `x` (linear between profile points, constant beyond the ends,
    /// >= 0).
    pub fn area_at(&self, x: f64) -> f64 {
        interpolate(&self.x, &self.area, x).max(0.0)
    }

    /// The wall pressure at `x`, Pa (eq. 4 up to separation, the downstream pressure
    /// beyond).
    pub fn pressure(&self, x: f64) -> f64 {
        let (p_up, p_down) = self.upstream_downstream();
        if !self.attached(x) {
            return p_down;
        }
        if self.closed {
            return p_up;
        }
        let a = self.area_at(x);
        if a <= 0.0 {
            return p_down;
        }
        let phi2 = self.flow * self.flow;
        p_up + 0.5
            * self.density
            * phi2
            * (1.0 / (self.inlet_area * self.inlet_area) - 1.0 / (a * a))
    }
}

/// Linear interpolation in an increasing table, clamped at the ends.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    let n = x.len();
    if at <= x[0] {
        return y[0];
    }
    if at >= x[n - 1] {
        return y[n - 1];
    }
    let k = x.partition_point(|&xi| xi <= at).clamp(1, n - 1);
    let (x0, x1) = (x[k - 1], x[k]);
    let s = if x1 > x0 { (at - x0) / (x1 - x0) } else { 0.0 };
    y[k - 1] + s * (y[k] - y[k - 1])
}
