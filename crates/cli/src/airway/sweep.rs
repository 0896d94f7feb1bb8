//! `maxillo airway sweep`: a grid of pressure drops and stiffnesses in parallel (Figures 11-12).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use maxillo_airway::simulate::{simulate, Setup, Simulation};
use maxillo_airway::Command as Breath;
use rayon::prelude::*;
use serde::Serialize;

use super::{check_model_ranges, check_pressure, check_time_scale, setup_of, ModelArgs};
use crate::output;
use crate::plot::{self, Curve};

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Peak pressure drops, Pa, comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "200,400,800",
        allow_hyphen_values = true
    )]
    pub pmax: Vec<f64>,
    /// Young's moduli, Pa, comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "5e3,10e3,20e3",
        allow_hyphen_values = true
    )]
    pub young: Vec<f64>,
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub time_scale: f64,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// What `airway sweep` writes into `summary.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct SweepSummary {
    pub command: &'static str,
    pub units: Units,
    pub inputs: Inputs,
    pub runs: Vec<Run>,
    pub threads: usize,
    pub timings_s: Total,
}

/// The units of the summary (SI).
#[derive(Debug, Clone, Serialize)]
pub struct Units {
    pub pressure: &'static str,
    pub young: &'static str,
    pub flow: &'static str,
    pub area: &'static str,
    pub time: &'static str,
}

/// The grid swept and the integrator.
#[derive(Debug, Clone, Serialize)]
pub struct Inputs {
    pub pmax: Vec<f64>,
    pub young: Vec<f64>,
    pub time_scale: f64,
    pub integrator: String,
    pub rtol: f64,
}

/// One simulated breath of the grid.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    pub pmax: f64,
    pub young: f64,
    pub results: maxillo_airway::simulate::Summary,
    pub statistics: maxillo_fem::time::Statistics,
    pub timings_s: maxillo_airway::simulate::Timings,
}

/// The sweep's wall-clock time, s.
#[derive(Debug, Clone, Serialize)]
pub struct Total {
    pub total: f64,
}

pub(super) fn sweep_command(a: &SweepArgs) -> Result<SweepSummary> {
    let t_all = Instant::now();
    if a.pmax.is_empty() || a.young.is_empty() {
        bail!("--pmax and --young need at least one value each");
    }
    check_time_scale(a.time_scale)?;
    for &p in &a.pmax {
        check_pressure("--pmax", p)?;
    }
    for &e in &a.young {
        check_model_ranges(&a.model, e)?;
    }
    let mut setups = Vec::new();
    for &e in &a.young {
        for &p in &a.pmax {
            let cmd = Breath::Sine {
                pmax: p,
                time_scale: a.time_scale,
            };
            setups.push((p, e, setup_of(&a.model, e, cmd)?));
        }
    }
    let results: Vec<Result<Simulation>> = setups
        .par_iter()
        .map(|(p, e, s)| simulate(s).with_context(|| format!("run pmax = {p} Pa, E = {e} Pa")))
        .collect();
    let mut sims = Vec::new();
    for r in results {
        sims.push(r?);
    }
    output::ensure_dir(&a.out)?;
    let mut csv = String::from(
        "pmax_Pa,young_Pa,peak_flow_m3_per_s,flow_at_peak_pressure_m3_per_s,rigid_flow_m3_per_s,fli,min_area_m2,closure\n",
    );
    let mut runs = Vec::new();
    for ((p, e, _), sim) in setups.iter().zip(&sims) {
        let s = &sim.summary;
        let _ = writeln!(
            csv,
            "{p},{e},{:e},{:e},{:e},{},{:e},{}",
            s.peak_flow,
            s.flow_at_peak_pressure,
            s.rigid_flow_at_peak_pressure,
            s.flow_limitation_index,
            s.min_area,
            u8::from(s.closure)
        );
        runs.push(Run {
            pmax: *p,
            young: *e,
            results: s.clone(),
            statistics: sim.stats,
            timings_s: sim.timings,
        });
    }
    output::write_bytes(&a.out.join("sweep.csv"), csv.as_bytes())?;
    sweep_plots(a, &setups, &sims)?;
    let summary = SweepSummary {
        command: "airway sweep",
        units: Units {
            pressure: "Pa",
            young: "Pa",
            flow: "m^3/s",
            area: "m^2",
            time: "s",
        },
        inputs: Inputs {
            pmax: a.pmax.clone(),
            young: a.young.clone(),
            time_scale: a.time_scale,
            integrator: a.model.integrator.clone(),
            rtol: a.model.rtol,
        },
        runs,
        threads: rayon::current_num_threads(),
        timings_s: Total {
            total: t_all.elapsed().as_secs_f64(),
        },
    };
    output::write_json(&a.out.join("summary.json"), &summary)?;
    for ((p, e, _), sim) in setups.iter().zip(&sims) {
        println!(
            "pmax {p:>6} Pa, E {e:>7} Pa: FLI {:.4}, peak flow {:.3} L/s{}",
            sim.summary.flow_limitation_index,
            sim.summary.peak_flow * 1e3,
            if sim.summary.closure { ", closure" } else { "" }
        );
    }
    println!(
        "airway sweep: {} runs in {:.2} s on {} threads",
        sims.len(),
        t_all.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    Ok(summary)
}

fn pick(values: &[f64], want: f64) -> f64 {
    values
        .iter()
        .copied()
        .min_by(|a, b| (a - want).abs().total_cmp(&(b - want).abs()))
        .unwrap_or(want)
}

/// Figure 11 (the pressure drops at the stiffness nearest 10 kPa) and Figure 12 (the
/// stiffnesses at the drop nearest 800 Pa).
fn sweep_plots(a: &SweepArgs, setups: &[(f64, f64, Setup)], sims: &[Simulation]) -> Result<()> {
    let e_ref = pick(&a.young, 10e3);
    let p_ref = pick(&a.pmax, 800.0);
    let curves = |keep: &dyn Fn(f64, f64) -> bool, label: &dyn Fn(f64, f64) -> String| {
        setups
            .iter()
            .zip(sims)
            .filter(|((p, e, _), _)| keep(*p, *e))
            .map(|((p, e, _), sim)| Curve {
                label: label(*p, *e),
                points: sim.records.iter().map(|r| (r.t, r.flow * 1e3)).collect(),
            })
            .collect::<Vec<_>>()
    };
    plot::lines(
        &a.out.join("figure11.png"),
        &format!(
            "Influence of the pressure drop (E = {} kPa) (Figure 11)",
            e_ref / 1e3
        ),
        "t (s)",
        "Phi (L/s)",
        &curves(&|_, e| e == e_ref, &|p, _| format!("pmax = {p} Pa")),
    )?;
    plot::lines(
        &a.out.join("figure12.png"),
        &format!("Influence of the velum stiffness (pmax = {p_ref} Pa) (Figure 12)"),
        "t (s)",
        "Phi (L/s)",
        &curves(&|p, _| p == p_ref, &|_, e| format!("E = {} kPa", e / 1e3)),
    )?;
    Ok(())
}
