//! `maxillo airway pcrit`: the critical closing pressure and the CPAP level.

use std::path::PathBuf;

use anyhow::{bail, Result};
use maxillo_airway::clinical::QuasiStatic;
use maxillo_airway::simulate::Setup;
use maxillo_airway::{Command as Breath, CoupledVelum, Velum, PA_PER_CMH2O};
use serde::Serialize;

use super::{check_pressure, setup_of, ModelArgs};
use crate::output;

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

/// What `airway pcrit` writes into `summary.json`.
#[derive(Debug, Serialize)]
pub struct PcritSummary<'a> {
    pub command: &'static str,
    pub definitions: Definitions,
    pub units: Units,
    pub inputs: Inputs<'a>,
    pub results: PcritResults,
    pub published: Published,
}

/// What Pcrit and the CPAP level mean here.
#[derive(Debug, Serialize)]
pub struct Definitions {
    pub pcrit: &'static str,
    pub cpap: &'static str,
}

/// The units of the summary.
#[derive(Debug, Serialize)]
pub struct Units {
    pub pressure: &'static str,
    pub young: &'static str,
}

/// The options and the model.
#[derive(Debug, Serialize)]
pub struct Inputs<'a> {
    pub young: f64,
    pub pmax: f64,
    pub threshold: f64,
    pub setup: &'a Setup,
}

/// The critical closing pressure and the CPAP level (none where not found).
#[derive(Debug, Serialize)]
pub struct PcritResults {
    pub pcrit_pa: Option<f64>,
    pub pcrit_cmh2o: Option<f64>,
    pub quasi_static_fli_at_pmax: f64,
    pub cpap_pa: Option<f64>,
    pub cpap_cmh2o: Option<f64>,
}

/// Published Pcrit values, cmH2O.
#[derive(Debug, Serialize)]
pub struct Published {
    pub pcrit_normal_cmh2o: f64,
    pub pcrit_apnea_cmh2o: [f64; 2],
}

pub(super) fn pcrit_command(a: &PcritArgs) -> Result<()> {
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
    let summary = PcritSummary {
        command: "airway pcrit",
        definitions: Definitions {
            pcrit: "downstream (oropharyngeal) pressure, nose and back of the velum at ambient, below which the quasi-static channel closes",
            cpap: "smallest mask pressure, with the drop p1 - p2 = pmax and the back of the velum at ambient, for which the quasi-static flow-limitation index 1 - Phi/Phi_rigid <= threshold",
        },
        units: Units {
            pressure: "Pa (and cmH2O)",
            young: "Pa",
        },
        inputs: Inputs {
            young: a.young,
            pmax: a.pmax,
            threshold: a.threshold,
            setup: &setup,
        },
        results: PcritResults {
            pcrit_pa: pcrit,
            pcrit_cmh2o: pcrit.map(|p| p / PA_PER_CMH2O),
            quasi_static_fli_at_pmax: fli0,
            cpap_pa: cpap,
            cpap_cmh2o: cpap.map(|p| p / PA_PER_CMH2O),
        },
        published: Published {
            pcrit_normal_cmh2o: -15.0,
            pcrit_apnea_cmh2o: [0.0, 5.0],
        },
    };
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
    Ok(())
}
