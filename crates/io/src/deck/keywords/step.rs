//! Steps and procedures: `*STEP`, `*STATIC`, `*DYNAMIC`, `*CONTROLS`, `*END STEP`.

use maxillo_fem::model::{Controls, Dynamic, Incrementation, Procedure, DEFAULT_MAX_INCREMENTS};

use super::super::build::{Builder, Renewed, StepState};
use super::super::error::DeckError;
use super::super::lines::{parse_f64, parse_label, Block};
use super::{field_count, refuse};

pub(super) fn step(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    if let Some(open) = &b.step {
        return Err(DeckError::UnterminatedStep {
            file: open.loc.path(),
            line: open.loc.line,
        });
    }
    let nlgeom = match block.value("NLGEOM") {
        None => false,
        Some(v) if v.is_empty() || v.eq_ignore_ascii_case("YES") => true,
        Some(v) if v.eq_ignore_ascii_case("NO") => false,
        Some(v) => return Err(block.bad_param("NLGEOM", v, "YES or NO")),
    };
    let max_increments = match block.value("INC") {
        None => DEFAULT_MAX_INCREMENTS,
        Some(inc) => parse_label(inc)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| block.bad_param("INC", inc, "a positive integer"))?,
    };
    let name = block
        .value("NAME")
        .filter(|n| !n.is_empty())
        .map_or_else(|| format!("Step-{}", b.steps.len() + 1), str::to_string);
    b.close()?;
    b.step = Some(StepState {
        name,
        loc: block.loc.clone(),
        procedure: None,
        nlgeom,
        loads: b.carried.clone(),
        renewed: Renewed::default(),
        controls: b.controls,
        max_increments,
    });
    Ok(())
}

pub(super) fn r#static(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(step) = &mut b.step else {
        return Err(block.misplaced("must be inside *STEP ... *END STEP"));
    };
    if step.procedure.is_some() {
        return Err(block.misplaced("a step has one procedure"));
    }
    let mut inc = Incrementation {
        direct: block.flag("DIRECT"),
        ..Incrementation::default()
    };
    if let Some(line) = block.data.first() {
        if line.field_count() > 4 {
            return Err(field_count(
                line,
                "at most 4: initial, total, minimum, maximum",
            ));
        }
        let expected = "a positive time increment";
        let fields = [
            &mut inc.initial,
            &mut inc.total,
            &mut inc.minimum,
            &mut inc.maximum,
        ];
        for (k, v) in fields.into_iter().enumerate() {
            *v = line.f64_or(k, *v, expected)?;
            if *v <= 0.0 {
                return Err(line.bad_field(k, expected));
            }
        }
    }
    step.procedure = Some(Procedure::Static(inc));
    Ok(())
}

/// `*DYNAMIC[, ALPHA=a][, DIRECT]` with `initial, total, minimum, maximum`: implicit HHT.
pub(super) fn dynamic(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(step) = &mut b.step else {
        return Err(block.misplaced("must be inside *STEP ... *END STEP"));
    };
    if step.procedure.is_some() {
        return Err(block.misplaced("a step has one procedure"));
    }
    refuse(block, &["EXPLICIT", "SUBSPACE PROJECTION", "HAFTOL"])?;
    let _ = block.value("SOLVER");
    let mut d = Dynamic {
        direct: block.flag("DIRECT"),
        ..Dynamic::default()
    };
    if let Some(text) = block.value("ALPHA") {
        d.alpha = parse_f64(text)
            .filter(|a| (-1.0 / 3.0 - 1e-12..=0.0).contains(a))
            .ok_or_else(|| block.bad_param("ALPHA", text, "a number in [-1/3, 0]"))?;
    }
    let line = block.require_data("a line: initial increment, step time, minimum, maximum")?;
    let line = &line[0];
    if line.field_count() > 4 {
        return Err(field_count(
            line,
            "at most 4: initial increment, step time, minimum, maximum",
        ));
    }
    let expected = "a positive time";
    d.initial = line.f64(0, expected)?;
    d.total = line.f64_or(1, d.initial, expected)?;
    d.minimum = line.f64_or(2, d.initial * 1e-5, expected)?;
    d.maximum = line.f64_or(3, d.total, expected)?;
    for (k, v) in [d.initial, d.total, d.minimum, d.maximum]
        .into_iter()
        .enumerate()
    {
        if v <= 0.0 {
            return Err(line.bad_field(k, expected));
        }
    }
    step.procedure = Some(Procedure::Dynamic(d));
    Ok(())
}

/// `*CONTROLS, PARAMETERS=FIELD` (R_n, C_n, q_0, q_u, R_p, epsilon, ...),
/// `PARAMETERS=TIME INCREMENTATION` (I_0, I_R, I_P, I_C, I_L, I_G, ...; then D_f, D_C, D_B,
/// D_A, D_S, D_H, D_D on a second line) or `*CONTROLS, RESET`. They stay in effect for the
/// following steps until reset.
pub(super) fn controls(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    if block.flag("RESET") {
        b.controls = Controls::default();
    }
    let mut c = b.controls;
    match block
        .value("PARAMETERS")
        .map(str::to_ascii_uppercase)
        .as_deref()
    {
        None if block.flag("RESET") => {}
        Some("FIELD") => {
            if let Some(f) = block.value("FIELD") {
                if !f.eq_ignore_ascii_case("DISPLACEMENT") {
                    return Err(block.unsupported(format!("FIELD={f}")));
                }
            }
            let line =
                block.require_data("a line: R_n, C_n, q_0, q_u, R_p, epsilon, C_epsilon, R_l")?;
            let line = &line[0];
            let expected = "a positive tolerance";
            let get = |k: usize, default: f64| -> Result<f64, DeckError> {
                let v = line.f64_or(k, default, expected)?;
                if v < 0.0 || (k < 2 && v == 0.0) {
                    return Err(line.bad_field(k, expected));
                }
                Ok(v)
            };
            c.residual = get(0, c.residual)?;
            c.correction = get(1, c.correction)?;
            c.initial_flux = get(2, c.initial_flux)?;
            c.zero_flux = get(5, c.zero_flux)?;
        }
        Some("TIME INCREMENTATION") => {
            let data = block.require_data("a line: I_0, I_R, I_P, I_C, I_L, I_G, I_S, I_A")?;
            let line = &data[0];
            let count = |k: usize, default: usize| -> Result<usize, DeckError> {
                match line.get(k) {
                    None => Ok(default),
                    Some(_) => line
                        .label(k, "a positive number of iterations")
                        .map(|v| v as usize),
                }
            };
            c.divergence_check = count(0, c.divergence_check)?;
            c.rate_check = count(1, c.rate_check)?;
            c.max_iterations = count(3, c.max_iterations)?;
            c.increase_below = count(5, c.increase_below)?;
            if let Some(second) = data.get(1) {
                let v = second.f64_or(0, c.cutback, "a factor in (0, 1)")?;
                if !(v > 0.0 && v < 1.0) {
                    return Err(second.bad_field(0, "a factor in (0, 1)"));
                }
                c.cutback = v;
                let g = second.f64_or(6, c.growth, "a factor > 1")?;
                if g <= 1.0 {
                    return Err(second.bad_field(6, "a factor > 1"));
                }
                c.growth = g;
            }
        }
        Some("LINE SEARCH") => {
            let line = block.require_data("a line: N_ls, ...")?;
            c.line_search = line[0].f64_or(0, 5.0, "a number of line-search iterations")? > 0.0;
        }
        Some(other) => return Err(block.unsupported(format!("PARAMETERS={other}"))),
        None => {
            return Err(block.bad_param(
                "PARAMETERS",
                "",
                "FIELD, TIME INCREMENTATION or LINE SEARCH",
            ))
        }
    }
    b.controls = c;
    if let Some(step) = &mut b.step {
        step.controls = c;
    }
    Ok(())
}

pub(super) fn end_step(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(state) = b.step.take() else {
        return Err(block.misplaced("must close a *STEP"));
    };
    b.end_step(state)
}
