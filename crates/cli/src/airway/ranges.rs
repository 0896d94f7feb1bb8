//! The airway options' physical ranges, checked before any work so an absurd value fails
//! at once.

use super::*;

/// Checks a value against its meaningful range before any work (`what` says why).
pub(super) fn in_range(flag: &str, value: f64, lo: f64, hi: f64, what: &str) -> Result<()> {
    if !(value.is_finite() && (lo..=hi).contains(&value)) {
        bail!("{flag} = {value:?}: expected {lo:?} ..= {hi:?} ({what})");
    }
    Ok(())
}

/// The ranges of the airway options: physically meaningful bounds, so an absurd value fails
/// at once instead of after minutes of integration.
pub(super) fn check_model_ranges(m: &ModelArgs, young: f64) -> Result<()> {
    in_range(
        "--young",
        young,
        100.0,
        1e7,
        "Pa; soft tissue is 1 to 100 kPa",
    )?;
    in_range(
        "--poisson",
        m.poisson,
        0.0,
        0.4999,
        "nearly incompressible tissue is 0.45 to 0.4999",
    )?;
    in_range(
        "--density",
        m.density,
        100.0,
        1e4,
        "kg/m^3; soft tissue is about 1000",
    )?;
    in_range(
        "--air-density",
        m.air_density,
        0.1,
        10.0,
        "kg/m^3; air is about 1.2",
    )?;
    in_range(
        "--separation-ratio",
        m.separation_ratio,
        1.0,
        3.0,
        "separation area over the minimum area",
    )?;
    in_range(
        "--rtol",
        m.rtol,
        1e-10,
        0.1,
        "relative tolerance of the integrator",
    )?;
    in_range(
        "--cpap",
        m.cpap,
        -1000.0,
        5000.0,
        "Pa gauge; clinical CPAP is 400 to 2000 Pa",
    )?;
    if let Some(w) = m.width {
        in_range(
            "--width",
            w,
            1e-3,
            0.1,
            "m; the airway is a few centimetres wide",
        )?;
    }
    in_range("--along", m.along as f64, 1.0, 1000.0, "elements")?;
    in_range("--through", m.through as f64, 1.0, 100.0, "elements")?;
    in_range(
        "--max-steps",
        m.max_steps as f64,
        1.0,
        1e8,
        "integrator steps",
    )?;
    Ok(())
}

/// The pressure drop of a breath, Pa: up to a tenth of an atmosphere.
pub(super) fn check_pressure(flag: &str, p: f64) -> Result<()> {
    in_range(
        flag,
        p,
        -1e4,
        1e4,
        "Pa; breathing pressure drops are tens to thousands of Pa",
    )
}

/// The time scale of a breath: 1 is the paper's 0.25 s, 10 the physical breath.
pub(super) fn check_time_scale(time_scale: f64) -> Result<()> {
    in_range(
        "--time-scale",
        time_scale,
        0.01,
        100.0,
        "1 is the paper's 0.25 s breath",
    )
}
