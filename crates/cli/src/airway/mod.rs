//! `maxillo airway ...`: the upper-airway model for sleep apnea (the paper's section IV,
//! Figures 9-12), SI units.
//!
//! Run: `maxillo airway simulate --out fig11` (pmax = 800 Pa over 0.25 s, the paper's
//! time scale). Expect `flow.csv`, `velum.pvd` with VTUs, `command.png` (Figure 9),
//! `outline.png` (Figure 10), `flow.png` and `summary.json` with the flow-limitation index.
//! `maxillo airway sweep --out DIR` runs the Figure 11 and 12 grids in parallel;
//! `maxillo airway pcrit --out DIR` gives the critical closing pressure and CPAP level.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use maxillo_airway::simulate::Setup;
use maxillo_airway::{Command as Breath, Geometry};
use maxillo_fem::time::Method;

mod outputs;
mod pcrit;
mod ranges;
mod simulate;
mod sweep;

pub use pcrit::PcritArgs;
use ranges::{check_model_ranges, check_pressure, check_time_scale};
pub use simulate::SimulateArgs;
pub use sweep::{SweepArgs, SweepSummary};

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

pub fn run(cmd: &Command) -> Result<()> {
    match cmd {
        Command::Simulate(a) => simulate::simulate_command(a).map(|_| ()),
        Command::Sweep(a) => sweep::sweep_command(a).map(|_| ()),
        Command::Pcrit(a) => pcrit::pcrit_command(a).map(|_| ()),
    }
}

/// Runs the Figure 11 and Figure 12 sweeps into `out/airway/` with their plots; returns
/// the sweep summary.
///
/// # Errors
/// Any failure of the simulations or of writing the files.
pub fn demo(out: &Path) -> Result<SweepSummary> {
    let args = SweepArgs {
        out: out.join("airway"),
        pmax: vec![200.0, 400.0, 800.0],
        young: vec![5e3, 10e3, 20e3],
        time_scale: 1.0,
        model: default_model(),
    };
    sweep::sweep_command(&args)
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
pub(super) fn setup_of(m: &ModelArgs, young: f64, command: Breath) -> Result<Setup> {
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
