//! `maxillo airway simulate`: one breath, the velum coupled with the airflow (Figures 9-10).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use maxillo_airway::simulate::{simulate, Setup, Simulation};
use maxillo_airway::Command as Breath;
use serde::Serialize;

use super::outputs::write_simulation;
use super::{check_pressure, check_time_scale, setup_of, ModelArgs};
use crate::output;

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Peak pressure drop p1 - p2 of the sine command, Pa.
    #[arg(long, default_value_t = 800.0, allow_hyphen_values = true)]
    pub pmax: f64,
    /// Young's modulus of the velum, Pa.
    #[arg(long, default_value_t = 10e3, allow_hyphen_values = true)]
    pub young: f64,
    /// Time scale of the breath: 1 is the paper's (0.25 s), 10 the physical breath.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub time_scale: f64,
    /// A constant pressure drop, Pa, instead of the sine (over 0.25 * time scale s).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "trace")]
    pub constant: Option<f64>,
    /// A measured pressure-drop trace, CSV rows `t,dp` (s, Pa).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

fn command_of(a: &SimulateArgs) -> Result<Breath> {
    check_time_scale(a.time_scale)?;
    check_pressure("--pmax", a.pmax)?;
    if let Some(p) = a.constant {
        check_pressure("--constant", p)?;
    }
    let cmd = if let Some(p) = a.constant {
        Breath::Constant {
            dp: p,
            duration: 0.25 * a.time_scale,
        }
    } else if let Some(path) = &a.trace {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the pressure trace {}", path.display()))?;
        Breath::parse_trace(&text, &path.display().to_string())?
    } else {
        Breath::Sine {
            pmax: a.pmax,
            time_scale: a.time_scale,
        }
    };
    cmd.validate()?;
    Ok(cmd)
}

pub(super) fn simulate_command(a: &SimulateArgs) -> Result<()> {
    let t_all = Instant::now();
    let command = command_of(a)?;
    let setup = setup_of(&a.model, a.young, command)?;
    let sim = simulate(&setup)?;
    let flows: Vec<f64> = sim
        .records
        .iter()
        .flat_map(|r| [r.flow, r.min_area])
        .collect();
    output::check_finite("the simulated flows and areas", &flows)?;
    let t_write = Instant::now();
    write_simulation(&a.out, &setup, &sim)?;
    let write_s = t_write.elapsed().as_secs_f64();
    let summary = summary(&setup, &sim, write_s, t_all.elapsed().as_secs_f64());
    output::write_json(&a.out.join("summary.json"), &summary)?;
    let s = &sim.summary;
    println!(
        "airway simulate: peak flow {:.3} L/s, flow at peak pressure {:.3} L/s (rigid {:.3}), FLI {:.4}, min area {:.2} mm^2 at t = {:.4} s{}",
        s.peak_flow * 1e3,
        s.flow_at_peak_pressure * 1e3,
        s.rigid_flow_at_peak_pressure * 1e3,
        s.flow_limitation_index,
        s.min_area * 1e6,
        s.min_area_time,
        if s.closure { ", closure (apnea)" } else { "" }
    );
    println!(
        "integrator {}: {} rhs evaluations, {} steps, {} rejected, {} jacobians; mesh {:.4} s, assemble {:.4} s, integrate {:.3} s, write {:.3} s",
        setup.method.name(),
        sim.stats.rhs_evaluations,
        sim.stats.steps,
        sim.stats.rejected_steps,
        sim.stats.jacobian_evaluations,
        sim.timings.mesh,
        sim.timings.assemble,
        sim.timings.integrate,
        write_s
    );
    Ok(())
}

/// What `airway simulate` writes into `summary.json` (and returns).
#[derive(Debug, Serialize)]
pub struct SimulateSummary<'a> {
    pub command: &'static str,
    pub units: Units,
    pub inputs: &'a Setup,
    pub results: &'a maxillo_airway::simulate::Summary,
    pub statistics: &'a maxillo_fem::time::Statistics,
    pub mesh: MeshInfo,
    pub timings_s: Timings,
}

/// The units of the summary (SI).
#[derive(Debug, Serialize)]
pub struct Units {
    pub length: &'static str,
    pub area: &'static str,
    pub pressure: &'static str,
    pub flow: &'static str,
    pub time: &'static str,
    pub density: &'static str,
    pub young: &'static str,
}

/// The velum's mesh.
#[derive(Debug, Serialize)]
pub struct MeshInfo {
    pub element: &'static str,
    pub nodes: usize,
    pub elements: usize,
}

/// Wall-clock time of each phase, s.
#[derive(Debug, Serialize)]
pub struct Timings {
    pub mesh: f64,
    pub assemble: f64,
    pub integrate: f64,
    pub write: f64,
    pub total: f64,
}

fn summary<'a>(
    setup: &'a Setup,
    sim: &'a Simulation,
    write_s: f64,
    total_s: f64,
) -> SimulateSummary<'a> {
    SimulateSummary {
        command: "airway simulate",
        units: Units {
            length: "m",
            area: "m^2",
            pressure: "Pa",
            flow: "m^3/s",
            time: "s",
            density: "kg/m^3",
            young: "Pa",
        },
        inputs: setup,
        results: &sim.summary,
        statistics: &sim.stats,
        mesh: MeshInfo {
            element: "CPE8H",
            nodes: sim.velum.model.mesh.num_nodes(),
            elements: sim.velum.model.mesh.elements.len(),
        },
        timings_s: Timings {
            mesh: sim.timings.mesh,
            assemble: sim.timings.assemble,
            integrate: sim.timings.integrate,
            write: write_s,
            total: total_s,
        },
    }
}
