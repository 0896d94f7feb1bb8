//! `maxillo airway ...`: the upper-airway model for sleep apnea (the paper's section IV,
//! Figures 9-12), SI units.
//!
//! Run: `maxillo airway simulate --out fig11` (pmax = 800 Pa over 0.25 s, the paper's
//! time scale). Expect `flow.csv`, `velum.pvd` with VTUs, `command.png` (Figure 9),
//! `outline.png` (Figure 10), `flow.png` and `summary.json` with the flow-limitation index.
//! `maxillo airway sweep --out DIR` runs the Figure 11 and 12 grids in parallel;
//! `maxillo airway pcrit --out DIR` gives the critical closing pressure and CPAP level.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use maxillo_airway::clinical::QuasiStatic;
use maxillo_airway::simulate::{simulate, Setup, Simulation};
use maxillo_airway::{Command as Breath, CoupledVelum, Geometry, Velum, PA_PER_CMH2O};
use maxillo_fem::time::Method;
use maxillo_io::vtu::{write_pvd, Values};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::output;
use crate::plot::{self, Curve, MeshPanel};
use crate::results::write_vtu;

mod ranges;
use ranges::{check_model_ranges, check_pressure, in_range};

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate one breath: the velum coupled with the airflow (Figures 9-10).
    Simulate(SimulateArgs),
    /// Simulate a grid of pmax and Young's moduli in parallel (Figures 11-12).
    Sweep(SweepArgs),
    /// Critical closing pressure and the CPAP level that removes flow limitation.
    Pcrit(PcritArgs),
}

/// Model options shared by every airway command.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct ModelArgs {
    /// Velum and channel geometry (TOML: length, width, thickness, gap, outlet_area, lateral_span; m).
    #[arg(long)]
    pub geometry: Option<PathBuf>,
    /// Transverse width of the channel and the velum, m (overrides the geometry).
    #[arg(long, allow_hyphen_values = true)]
    pub width: Option<f64>,
    /// Tissue density, kg/m^3.
    #[arg(long, default_value_t = 1000.0, allow_hyphen_values = true)]
    pub density: f64,
    /// Poisson's ratio.
    #[arg(long, default_value_t = 0.49, allow_hyphen_values = true)]
    pub poisson: f64,
    /// Air density, kg/m^3.
    #[arg(long, default_value_t = 1.2, allow_hyphen_values = true)]
    pub air_density: f64,
    /// Separation area over minimum area.
    #[arg(long, default_value_t = 1.2, allow_hyphen_values = true)]
    pub separation_ratio: f64,
    /// Elements along the velum (CPE8H).
    #[arg(long, default_value_t = 16)]
    pub along: usize,
    /// Elements through the velum's thickness (CPE8H).
    #[arg(long, default_value_t = 2)]
    pub through: usize,
    /// Integrator: tsit45 (explicit, the paper's choice), bdf or esdirk34 (implicit).
    #[arg(long, default_value = "tsit45")]
    pub integrator: String,
    /// Relative tolerance of the integrator.
    #[arg(long, default_value_t = 1e-5, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Most integrator steps.
    #[arg(long, default_value_t = 2_000_000)]
    pub max_steps: usize,
    /// Mask pressure (CPAP) at the nose, Pa gauge.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub cpap: f64,
}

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

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct PcritArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Young's modulus of the velum, Pa.
    #[arg(long, default_value_t = 10e3, allow_hyphen_values = true)]
    pub young: f64,
    /// Pressure drop at which the CPAP level is sought, Pa.
    #[arg(long, default_value_t = 800.0, allow_hyphen_values = true)]
    pub pmax: f64,
    /// Flow-limitation index below which flow limitation counts as gone.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub threshold: f64,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(cmd: &Command) -> Result<()> {
    match cmd {
        Command::Simulate(a) => simulate_command(a).map(|_| ()),
        Command::Sweep(a) => sweep_command(a).map(|_| ()),
        Command::Pcrit(a) => pcrit_command(a).map(|_| ()),
    }
}

/// Runs the Figure 11 and Figure 12 sweeps into `out/airway/` with their plots; returns
/// the sweep summary.
///
/// # Errors
/// Any failure of the simulations or of writing the files.
pub fn demo(out: &Path) -> Result<Value> {
    let args = SweepArgs {
        out: out.join("airway"),
        pmax: vec![200.0, 400.0, 800.0],
        young: vec![5e3, 10e3, 20e3],
        time_scale: 1.0,
        model: default_model(),
    };
    sweep_command(&args)
}

fn default_model() -> ModelArgs {
    ModelArgs {
        geometry: None,
        width: None,
        density: 1000.0,
        poisson: 0.49,
        air_density: 1.2,
        separation_ratio: 1.2,
        along: 16,
        through: 2,
        integrator: "tsit45".into(),
        rtol: 1e-5,
        max_steps: 2_000_000,
        cpap: 0.0,
    }
}

/// Validates the shared options into a setup (everything checked before any work).
fn setup_of(m: &ModelArgs, young: f64, command: Breath) -> Result<Setup> {
    check_model_ranges(m, young)?;
    let mut geometry = match &m.geometry {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read the geometry file {}", path.display()))?;
            let g: Geometry = toml::from_str(&text).map_err(|e| {
                anyhow::anyhow!(
                    "the geometry file {} is not valid ({}); expected TOML with length, width, lateral_span, outlet_area (m, m^2) and thickness, gap profiles as [[x / length, m], ...]",
                    path.display(),
                    e.to_string().trim()
                )
            })?;
            g.validate()
                .with_context(|| format!("in the geometry file {}", path.display()))?;
            g
        }
        None => Geometry::default(),
    };
    if let Some(w) = m.width {
        geometry.width = w;
    }
    let method = Method::parse(&m.integrator).ok_or_else(|| {
        anyhow::anyhow!(
            "unknown integrator `{}`: expected tsit45, bdf or esdirk34",
            m.integrator
        )
    })?;
    let mut setup = Setup {
        geometry,
        command,
        method,
        rtol: m.rtol,
        max_steps: m.max_steps,
        ..Setup::default()
    };
    setup.tissue.young = young;
    setup.tissue.poisson = m.poisson;
    setup.tissue.density = m.density;
    setup.law.density = m.air_density;
    setup.law.separation_ratio = m.separation_ratio;
    setup.resolution.along = m.along;
    setup.resolution.through = m.through;
    setup.pressures.p_nose = m.cpap;
    setup.geometry.validate()?;
    setup.tissue.validate()?;
    setup.law.validate()?;
    setup.command.validate()?;
    if !(m.cpap.is_finite()) {
        bail!("--cpap must be finite (Pa)");
    }
    if !(m.rtol > 0.0 && m.rtol < 1.0) {
        bail!(
            "--rtol = {} is invalid: expected a tolerance in (0, 1)",
            m.rtol
        );
    }
    Ok(setup)
}

fn command_of(a: &SimulateArgs) -> Result<Breath> {
    in_range(
        "--time-scale",
        a.time_scale,
        0.01,
        100.0,
        "1 is the paper's 0.25 s breath",
    )?;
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

fn simulate_command(a: &SimulateArgs) -> Result<Value> {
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
    let summary = summary_json(&setup, &sim, write_s, t_all.elapsed().as_secs_f64());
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
    Ok(summary)
}

fn summary_json(setup: &Setup, sim: &Simulation, write_s: f64, total_s: f64) -> Value {
    json!({
        "command": "airway simulate",
        "units": {"length": "m", "area": "m^2", "pressure": "Pa", "flow": "m^3/s", "time": "s",
                  "density": "kg/m^3", "young": "Pa"},
        "inputs": setup,
        "results": sim.summary,
        "statistics": sim.stats,
        "mesh": {"element": "CPE8H", "nodes": sim.velum.model.mesh.num_nodes(),
                 "elements": sim.velum.model.mesh.elements.len()},
        "timings_s": {"mesh": sim.timings.mesh, "assemble": sim.timings.assemble,
                      "integrate": sim.timings.integrate, "write": write_s, "total": total_s},
    })
}

fn write_simulation(dir: &Path, setup: &Setup, sim: &Simulation) -> Result<()> {
    output::ensure_dir(dir)?;
    let mut csv = String::from(
        "t_s,dp_Pa,flow_m3_per_s,flow_rigid_m3_per_s,min_area_m2,x_min_m,x_separation_m,min_gap_m,contact\n",
    );
    for r in &sim.records {
        let _ = writeln!(
            csv,
            "{},{},{:e},{:e},{:e},{},{},{:e},{}",
            r.t,
            r.dp,
            r.flow,
            r.flow_rigid,
            r.min_area,
            r.x_min,
            r.x_separation,
            r.min_gap,
            u8::from(r.contact)
        );
    }
    output::write_bytes(&dir.join("flow.csv"), csv.as_bytes())?;
    // VTUs of the deformed velum with the wall pressure on the channel side.
    let velum = &sim.velum;
    let mesh = &velum.model.mesh;
    let stride = (sim.records.len() / 25).max(1);
    let mut entries = Vec::new();
    for (k, r) in sim.records.iter().enumerate() {
        if k % stride != 0 && k + 1 != sim.records.len() {
            continue;
        }
        let disp: Vec<[f64; 3]> = (0..mesh.num_nodes())
            .map(|n| [r.u[2 * n], r.u[2 * n + 1], 0.0])
            .collect();
        let mut pressure = vec![setup.pressures.p_nose; mesh.num_nodes()];
        for (i, &n) in velum.channel_nodes.iter().enumerate() {
            pressure[n] = r.channel_pressure[i];
        }
        let name = format!("velum_{k:04}.vtu");
        write_vtu(
            &dir.join(&name),
            mesh,
            &[
                ("displacement", Values::Vectors(&disp)),
                ("pressure", Values::Scalars(&pressure)),
            ],
            &[],
        )?;
        entries.push((r.t, name));
    }
    let refs: Vec<(f64, &str)> = entries.iter().map(|(t, n)| (*t, n.as_str())).collect();
    write_pvd(&dir.join("velum.pvd"), &refs)?;
    // Figure 9: the command.
    let (t0, t1) = setup.command.span();
    let cmd: Vec<(f64, f64)> = (0..=200)
        .map(|i| {
            let t = t0 + (t1 - t0) * i as f64 / 200.0;
            (t, setup.command.dp(t))
        })
        .collect();
    plot::lines(
        &dir.join("command.png"),
        "Command p1 - p2 (Figure 9)",
        "t (s)",
        "p1 - p2 (Pa)",
        &[Curve {
            label: "p1 - p2".into(),
            points: cmd,
        }],
    )?;
    // Figure 10: outlines at t = 0, 0.025, ..., 0.125 (times the time scale).
    let ts = match setup.command {
        Breath::Sine { time_scale, .. } => time_scale,
        _ => (t1 - t0) / 0.25,
    };
    let reference: Vec<(f64, f64)> = closed_mm(&velum.outline(None));
    let wall = vec![(-2.0, 0.0), (velum.geometry.length * 1e3 + 4.0, 0.0)];
    let mut panels = Vec::new();
    for i in 0..6 {
        let want = t0 + 0.025 * i as f64 * ts;
        if let Some(r) = sim
            .records
            .iter()
            .min_by(|a, b| (a.t - want).abs().total_cmp(&(b.t - want).abs()))
        {
            panels.push(MeshPanel {
                title: format!("t = {:.3} s", r.t),
                reference: vec![reference.clone(), wall.clone()],
                deformed: vec![closed_mm(&velum.outline(Some(&r.u)))],
            });
        }
    }
    plot::mesh_panels(
        &dir.join("outline.png"),
        &panels,
        3,
        "Velum outline, reference (grey) and deformed (Figure 10), mm",
    )?;
    let flow: Vec<(f64, f64)> = sim.records.iter().map(|r| (r.t, r.flow * 1e3)).collect();
    let rigid: Vec<(f64, f64)> = sim
        .records
        .iter()
        .map(|r| (r.t, r.flow_rigid * 1e3))
        .collect();
    plot::lines(
        &dir.join("flow.png"),
        "Volume flow",
        "t (s)",
        "Phi (L/s)",
        &[
            Curve {
                label: "deformable velum".into(),
                points: flow,
            },
            Curve {
                label: "rigid velum".into(),
                points: rigid,
            },
        ],
    )?;
    Ok(())
}

fn closed_mm(points: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points.iter().map(|p| (p[0] * 1e3, p[1] * 1e3)).collect();
    if let Some(&first) = v.first() {
        v.push(first);
    }
    v
}

fn sweep_command(a: &SweepArgs) -> Result<Value> {
    let t_all = Instant::now();
    if a.pmax.is_empty() || a.young.is_empty() {
        bail!("--pmax and --young need at least one value each");
    }
    in_range(
        "--time-scale",
        a.time_scale,
        0.01,
        100.0,
        "1 is the paper's 0.25 s breath",
    )?;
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
        runs.push(
            json!({"pmax": p, "young": e, "results": s, "statistics": sim.stats,
                         "timings_s": sim.timings}),
        );
    }
    output::write_bytes(&a.out.join("sweep.csv"), csv.as_bytes())?;
    let e_ref = pick(&a.young, 10e3);
    let p_ref = pick(&a.pmax, 800.0);
    let curves = |keep: &dyn Fn(f64, f64) -> bool, label: &dyn Fn(f64, f64) -> String| {
        setups
            .iter()
            .zip(&sims)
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
    let summary = json!({
        "command": "airway sweep",
        "units": {"pressure": "Pa", "young": "Pa", "flow": "m^3/s", "area": "m^2", "time": "s"},
        "inputs": {"pmax": a.pmax, "young": a.young, "time_scale": a.time_scale,
                   "integrator": a.model.integrator, "rtol": a.model.rtol},
        "runs": runs,
        "threads": rayon::current_num_threads(),
        "timings_s": {"total": t_all.elapsed().as_secs_f64()},
    });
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

fn pcrit_command(a: &PcritArgs) -> Result<Value> {
    if !a.pmax.is_finite() || a.pmax <= 0.0 {
        bail!("--pmax = {} is invalid: expected > 0 Pa", a.pmax);
    }
    check_pressure("--pmax", a.pmax)?;
    let setup = setup_of(
        &a.model,
        a.young,
        Breath::Constant {
            dp: a.pmax,
            duration: 0.25,
        },
    )?;
    let velum = Velum::new(&setup.geometry, &setup.tissue, &setup.resolution)?;
    let system = CoupledVelum::new(&velum, setup.law, setup.command.clone(), setup.pressures)?;
    let qs = QuasiStatic::new(&system)?;
    let pcrit = qs.critical_pressure();
    let cpap = qs.cpap_level(a.pmax, a.threshold);
    let fli0 = qs.limitation(0.0, a.pmax);
    output::ensure_dir(&a.out)?;
    let summary = json!({
        "command": "airway pcrit",
        "definitions": {
            "pcrit": "downstream (oropharyngeal) pressure, nose and back of the velum at ambient, below which the quasi-static channel closes",
            "cpap": "smallest mask pressure, with the drop p1 - p2 = pmax and the back of the velum at ambient, for which the quasi-static flow-limitation index 1 - Phi/Phi_rigid <= threshold",
        },
        "units": {"pressure": "Pa (and cmH2O)", "young": "Pa"},
        "inputs": {"young": a.young, "pmax": a.pmax, "threshold": a.threshold, "setup": setup},
        "results": {
            "pcrit_pa": pcrit, "pcrit_cmh2o": pcrit.map(|p| p / PA_PER_CMH2O),
            "quasi_static_fli_at_pmax": fli0,
            "cpap_pa": cpap, "cpap_cmh2o": cpap.map(|p| p / PA_PER_CMH2O),
        },
        "published": {"pcrit_normal_cmh2o": -15.0, "pcrit_apnea_cmh2o": [0.0, 5.0]},
    });
    output::write_json(&a.out.join("summary.json"), &summary)?;
    match pcrit {
        Some(p) => println!(
            "Pcrit = {:.1} Pa = {:.2} cmH2O (normal subjects about -15 cmH2O; obstructive sleep apnea 0 to +5 cmH2O)",
            p,
            p / PA_PER_CMH2O
        ),
        None => println!("Pcrit: the channel stays open down to -100 kPa"),
    }
    match cpap {
        Some(p) => println!(
            "CPAP removing flow limitation at {} Pa: {:.1} Pa = {:.2} cmH2O (FLI without CPAP {:.4})",
            a.pmax,
            p,
            p / PA_PER_CMH2O,
            fli0
        ),
        None => println!("CPAP: none up to 100 kPa removes the flow limitation"),
    }
    Ok(summary)
}
