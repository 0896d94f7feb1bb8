//! A breathing simulation: the coupled velum integrated over a command, with the records
//! and the headline numbers (peak flow, flow limitation, minimum area, closure).

use std::time::Instant;

use maxillo_fem::time::{self, Control, Method, SecondOrderSystem, Statistics};

use crate::coupling::{CoupledVelum, Pressures};
use crate::flow::FlowSeparation;
use crate::velum::{Geometry, Resolution, Tissue, Velum};
use crate::{AirwayError, Command};

/// Everything a simulation needs.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Setup {
    pub geometry: Geometry,
    pub tissue: Tissue,
    pub resolution: Resolution,
    pub law: FlowSeparation,
    pub command: Command,
    pub pressures: Pressures,
    pub method: Method,
    /// Relative tolerance of the integrator.
    pub rtol: f64,
    /// Number of output intervals over the command.
    pub outputs: usize,
    pub max_steps: usize,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            geometry: Geometry::default(),
            tissue: Tissue::default(),
            resolution: Resolution::default(),
            law: FlowSeparation::default(),
            command: Command::Sine {
                pmax: 800.0,
                time_scale: 1.0,
            },
            pressures: Pressures::default(),
            method: Method::Tsit45,
            rtol: 1e-5,
            outputs: 100,
            max_steps: 2_000_000,
        }
    }
}

/// One output time.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Record {
    /// s.
    pub t: f64,
    /// p1 - p2, Pa.
    pub dp: f64,
    /// Volume flow, m^3/s (positive from nasopharynx to oropharynx).
    pub flow: f64,
    /// Flow through the undeformed channel, m^3/s.
    pub flow_rigid: f64,
    /// Minimum area, m^2.
    pub min_area: f64,
    /// Position of the minimum, m.
    pub x_min: f64,
    /// Separation (or closure) point, m.
    pub x_separation: f64,
    /// Smallest gap, m (negative: penetration into the wall).
    pub min_gap: f64,
    pub contact: bool,
    /// Full displacement vector (node * 2 + d), m.
    #[serde(skip)]
    pub u: Vec<f64>,
    /// Wall pressure at each channel-side node, Pa.
    #[serde(skip)]
    pub channel_pressure: Vec<f64>,
}

/// Wall-clock time of each phase, s.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Timings {
    pub mesh: f64,
    pub assemble: f64,
    pub integrate: f64,
    pub total: f64,
}

/// The result of a simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub velum: Velum,
    pub records: Vec<Record>,
    pub stats: Statistics,
    pub timings: Timings,
    pub summary: Summary,
}

/// The headline numbers.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Largest |Phi|, m^3/s, and its time.
    pub peak_flow: f64,
    pub peak_flow_time: f64,
    /// Time of the largest |dp|, s, and the flow then (deformable and rigid), m^3/s.
    pub peak_pressure_time: f64,
    pub flow_at_peak_pressure: f64,
    pub rigid_flow_at_peak_pressure: f64,
    /// Flow-limitation index 1 - Phi / Phi_rigid at peak pressure.
    pub flow_limitation_index: f64,
    /// Smallest minimum area over the run, m^2, and its time, s.
    pub min_area: f64,
    pub min_area_time: f64,
    /// Minimum area at t = start, m^2.
    pub initial_min_area: f64,
    /// The channel closed (the velum touched the wall): apnea.
    pub closure: bool,
    pub closure_time: Option<f64>,
}

/// Runs a simulation.
///
/// # Errors
/// [`AirwayError`] for invalid input or an integrator failure.
pub fn simulate(setup: &Setup) -> Result<Simulation, AirwayError> {
    let t_all = Instant::now();
    setup.command.validate()?;
    if !(setup.rtol > 0.0 && setup.rtol < 1.0) {
        return Err(AirwayError::parameter("tolerance", setup.rtol, "in (0, 1)"));
    }
    if setup.outputs < 2 {
        return Err(AirwayError::Parameter(
            "at least two output intervals are needed".into(),
        ));
    }
    let t = Instant::now();
    let velum = Velum::new(&setup.geometry, &setup.tissue, &setup.resolution)?;
    let t_mesh = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let system = CoupledVelum::new(&velum, setup.law, setup.command.clone(), setup.pressures)?;
    let t_assemble = t.elapsed().as_secs_f64();
    let (t0, t1) = setup.command.span();
    let n = system.dofs();
    let outputs: Vec<f64> = (0..=setup.outputs)
        .map(|i| t0 + (t1 - t0) * i as f64 / setup.outputs as f64)
        .collect();
    let scale = setup.geometry.mean_thickness();
    let options = time::Options {
        method: setup.method,
        rtol: setup.rtol,
        atol_u: setup.rtol * scale * 1e-2,
        atol_v: setup.rtol * scale * 1e-1 / (t1 - t0),
        max_steps: setup.max_steps,
        min_step: (t1 - t0) * 1e-12,
        t0,
        output_times: outputs,
        h0: 0.0,
    };
    let mut records = Vec::new();
    let t = Instant::now();
    let stats = time::integrate(
        &system,
        &vec![0.0; n],
        &vec![0.0; n],
        &options,
        |tt, u, _v| {
            let full = system.structure.expand(u);
            let state = system.flow(tt, Some(&full));
            let rigid = system.rigid_flow(tt);
            let channel_pressure = velum
                .channel_nodes
                .iter()
                .map(|&nn| state.solution.pressure(velum.model.mesh.coords[nn][0]))
                .collect();
            records.push(Record {
                t: tt,
                dp: system.command.dp(tt),
                flow: state.solution.flow,
                flow_rigid: rigid.flow,
                min_area: state.solution.min_area,
                x_min: state.solution.x_min,
                x_separation: state.solution.x_separation,
                min_gap: state.min_gap,
                contact: state.contact,
                u: full,
                channel_pressure,
            });
            Control::Continue
        },
    )
    .map_err(|e| AirwayError::Integrator(e.to_string()))?;
    let t_integrate = t.elapsed().as_secs_f64();
    let summary = summarize(&records, &setup.command);
    Ok(Simulation {
        velum,
        records,
        stats,
        timings: Timings {
            mesh: t_mesh,
            assemble: t_assemble,
            integrate: t_integrate,
            total: t_all.elapsed().as_secs_f64(),
        },
        summary,
    })
}

fn summarize(records: &[Record], command: &Command) -> Summary {
    let mut peak = &records[0];
    let mut amin = &records[0];
    for r in records {
        if r.flow.abs() > peak.flow.abs() {
            peak = r;
        }
        if r.min_area < amin.min_area {
            amin = r;
        }
    }
    let tp = command.peak_time();
    let at_peak = records
        .iter()
        .min_by(|a, b| (a.t - tp).abs().total_cmp(&(b.t - tp).abs()))
        .unwrap_or(&records[0]);
    let fli = if at_peak.flow_rigid.abs() > 0.0 {
        1.0 - at_peak.flow / at_peak.flow_rigid
    } else {
        0.0
    };
    let closure = records.iter().find(|r| r.contact || r.min_area <= 0.0);
    Summary {
        peak_flow: peak.flow.abs(),
        peak_flow_time: peak.t,
        peak_pressure_time: at_peak.t,
        flow_at_peak_pressure: at_peak.flow,
        rigid_flow_at_peak_pressure: at_peak.flow_rigid,
        flow_limitation_index: fli,
        min_area: amin.min_area,
        min_area_time: amin.t,
        initial_min_area: records[0].min_area,
        closure: closure.is_some(),
        closure_time: closure.map(|r| r.t),
    }
}
