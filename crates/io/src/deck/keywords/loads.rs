//! Boundary conditions and loads: `*BOUNDARY`, `*CLOAD`, `*DLOAD`.

use super::super::build::{active_dofs, Builder, PendingBoundary, Target};
use super::super::error::DeckError;
use super::super::lines::{parse_label, Block, DataLine};
use super::{dof, field_count, op_new, refuse, target};
use maxillo_fem::element::faces::face_count;

/// One `*BOUNDARY` line: target, 1-based dofs, value.
fn boundary_line(line: &DataLine) -> Result<(Target, Vec<usize>, f64), DeckError> {
    let target = target(line, "a node or node set")?;
    if line.field_count() > 4 {
        return Err(field_count(
            line,
            "at most 4: node, first dof, last dof, value",
        ));
    }
    let named = match line.get(1).map(str::to_ascii_uppercase).as_deref() {
        Some("ENCASTRE" | "PINNED") => Some(vec![1, 2, 3]),
        Some("XSYMM") => Some(vec![1]),
        Some("YSYMM") => Some(vec![2]),
        Some("ZSYMM") => Some(vec![3]),
        Some("XASYMM") => Some(vec![2, 3]),
        Some("YASYMM") => Some(vec![1, 3]),
        Some("ZASYMM") => Some(vec![1, 2]),
        _ => None,
    };
    if let Some(dofs) = named {
        return Ok((target, dofs, 0.0));
    }
    let first = dof(line, 1)?;
    let last = match line.get(2) {
        None => first,
        Some(_) => dof(line, 2)?,
    };
    if last < first {
        return Err(line.bad_field(2, "a last degree of freedom not below the first"));
    }
    let value = line.f64_or(3, 0.0, "a displacement (a finite number)")?;
    Ok((target, (first..=last).collect(), value))
}

pub(super) fn boundary(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    refuse(
        block,
        &["AMPLITUDE", "FIXED", "USER", "SUBMODEL", "LOAD CASE"],
    )?;
    if let Some(t) = block.value("TYPE") {
        if !t.eq_ignore_ascii_case("DISPLACEMENT") {
            return Err(block.unsupported(format!("TYPE={t}")));
        }
    }
    let renew = op_new(block)?;
    let data = block.require_data("lines: node or node set, first dof, last dof, value")?;
    match (&b.closed, &mut b.step) {
        (None, _) => {
            for line in data {
                let (target, dofs, value) = boundary_line(line)?;
                b.model_boundaries.push(PendingBoundary {
                    target,
                    dofs,
                    value,
                    loc: line.loc.clone(),
                });
            }
        }
        (Some(_), None) => {
            return Err(block.misplaced(
                "between steps: give model data before the first *STEP, history data inside one",
            ));
        }
        (Some(closed), Some(step)) => {
            if renew && !step.renewed.boundary {
                step.loads.prescribed = closed.base.clone();
                step.renewed.boundary = true;
            }
            let dim = closed.mesh.dim();
            for line in data {
                let (target, dofs, value) = boundary_line(line)?;
                let dofs = active_dofs(&dofs, dim, &line.loc, &mut b.ignored);
                for n in closed.nodes(&b.node_index, &target, &line.loc)? {
                    for &d in &dofs {
                        step.loads.prescribed.insert((n, d), value);
                    }
                }
            }
        }
    }
    Ok(())
}

pub(super) fn cload(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    refuse(block, &["AMPLITUDE", "FOLLOWER", "USER", "LOAD CASE"])?;
    let renew = op_new(block)?;
    let data = block.require_data("lines: node or node set, dof, value")?;
    let (Some(closed), Some(step)) = (&b.closed, &mut b.step) else {
        return Err(block.misplaced("must be inside *STEP ... *END STEP"));
    };
    if renew && !step.renewed.cload {
        step.loads.nodal.clear();
        step.renewed.cload = true;
    }
    let dim = closed.mesh.dim();
    for line in data {
        let target = target(line, "a node or node set")?;
        if line.field_count() > 3 {
            return Err(field_count(line, "3: node, dof, value"));
        }
        let d = dof(line, 1)?;
        let value = line.f64(2, "a force (a finite number)")?;
        if d > 3 {
            return Err(block.unsupported("moments (degrees of freedom 4-6) on continuum nodes"));
        }
        if d > dim {
            b.ignored.push(format!(
                "{}: *CLOAD degree of freedom {d} ignored (not in a {dim}D continuum model)",
                line.loc
            ));
            continue;
        }
        for n in closed.nodes(&b.node_index, &target, &line.loc)? {
            step.loads.nodal.insert((n, d - 1), value);
        }
    }
    Ok(())
}

pub(super) fn dload(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    refuse(block, &["AMPLITUDE", "FOLLOWER", "USER", "LOAD CASE"])?;
    let renew = op_new(block)?;
    let data = block.require_data("lines: element or element set, Pn or GRAV, value(s)")?;
    let (Some(closed), Some(step)) = (&b.closed, &mut b.step) else {
        return Err(block.misplaced("must be inside *STEP ... *END STEP"));
    };
    if renew && !step.renewed.dload {
        step.loads.pressures.clear();
        step.loads.gravity.clear();
        step.renewed.dload = true;
    }
    for line in data {
        let kind = line.get(1).unwrap_or("").to_ascii_uppercase();
        let elements = match line.get(0) {
            None if kind == "GRAV" => (0..closed.mesh.elements.len()).collect(),
            _ => {
                let t = target(line, "an element or element set")?;
                closed.elements(&b.element_index, &t, &line.loc)?
            }
        };
        if kind == "GRAV" {
            if line.field_count() != 6 {
                return Err(field_count(line, "6: element set, GRAV, g, dx, dy, dz"));
            }
            let g = line.f64(2, "a gravity magnitude (a finite number)")?;
            let mut dir = [0.0; 3];
            for (k, dk) in dir.iter_mut().enumerate() {
                *dk = line.f64(3 + k, "a direction component (a finite number)")?;
            }
            let norm = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm == 0.0 || !norm.is_finite() {
                return Err(line.bad_field(3, "a nonzero direction"));
            }
            let dir = dir.map(|x| x / norm);
            for e in elements {
                step.loads.gravity.insert(e, (g, dir));
            }
            continue;
        }
        let Some(face) = kind
            .strip_prefix('P')
            .and_then(parse_label)
            .map(|n| n as usize)
        else {
            return Err(DeckError::Unsupported {
                file: line.loc.path(),
                line: line.loc.line,
                keyword: "*DLOAD".into(),
                note: format!("load type {:?}; maxillo supports Pn and GRAV", kind),
            });
        };
        if line.field_count() != 3 {
            return Err(field_count(line, "3: element, Pn, pressure"));
        }
        let value = line.f64(2, "a pressure (a finite number)")?;
        for e in elements {
            let el = &closed.mesh.elements[e];
            let faces = face_count(el.kind.shape);
            if face > faces {
                return Err(DeckError::Invalid {
                    file: line.loc.path(),
                    line: line.loc.line,
                    what: format!("*DLOAD P{face} on element {} ({})", el.label, el.kind),
                    expected: format!("a face number 1-{faces}"),
                });
            }
            step.loads.pressures.insert((e, face - 1), value);
        }
    }
    Ok(())
}
