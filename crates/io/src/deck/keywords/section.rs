//! Sections and material axes: `*SOLID SECTION`, `*ORIENTATION`, `*DISTRIBUTION`,
//! `*DISTRIBUTION TABLE`.

use maxillo_fem::material::Orientation;

use super::super::build::{rotate, Builder, Distribution, OrientationDef, SectionDef, Target};
use super::super::error::DeckError;
use super::super::lines::{parse_f64, parse_label, Block, DataLine, Loc};
use super::{field_count, set_param};

pub(super) fn solid_section(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let elset = block.require_name("ELSET")?;
    let material = block.require_name("MATERIAL")?;
    let orientation = set_param(block, "ORIENTATION");
    let thickness = match block.data.first() {
        Some(line) => line.f64_or(0, 1.0, "a thickness (a finite number)")?,
        None => 1.0,
    };
    if thickness <= 0.0 {
        return Err(block.data[0].bad_field(0, "a positive thickness"));
    }
    b.sections.push(SectionDef {
        elset,
        material,
        orientation,
        thickness,
        loc: block.loc.clone(),
    });
    Ok(())
}

fn invalid_axes(loc: &Loc, what: String) -> DeckError {
    DeckError::Invalid {
        file: loc.path(),
        line: loc.line,
        what,
        expected: "directions a and b that are nonzero and not parallel".into(),
    }
}

/// `a1, a2, a3, b1, b2, b3` from fields `from..from + 6` of a line.
fn axes_from(line: &DataLine, from: usize, what: String) -> Result<Orientation, DeckError> {
    let mut v = [0.0; 6];
    for (k, vk) in v.iter_mut().enumerate() {
        *vk = line.f64(from + k, "a direction component (a finite number)")?;
    }
    Orientation::rectangular([v[0], v[1], v[2]], [v[3], v[4], v[5]])
        .ok_or_else(|| invalid_axes(&line.loc, what))
}

pub(super) fn orientation(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require_name("NAME")?;
    let system = block.value("SYSTEM").unwrap_or("RECTANGULAR");
    if !matches!(system.to_ascii_uppercase().as_str(), "RECTANGULAR" | "R") {
        return Err(block.unsupported(format!("SYSTEM={system}")));
    }
    let definition = block.value("DEFINITION").unwrap_or("COORDINATES");
    if !definition.eq_ignore_ascii_case("COORDINATES") {
        return Err(block.unsupported(format!("DEFINITION={definition}")));
    }
    let data = block.require_data("a1, a2, a3, b1, b2, b3 (or a distribution name)")?;
    let first = &data[0];
    let rotation = match data.get(1) {
        None => None,
        Some(line) => {
            let axis = match line.get(0) {
                None => 1,
                Some(f) => parse_label(f)
                    .filter(|&a| a <= 3)
                    .ok_or_else(|| line.bad_field(0, "a local axis 1, 2 or 3"))?,
            };
            let angle = line.f64_or(1, 0.0, "an angle in degrees")?;
            (angle != 0.0).then_some((axis as usize - 1, angle))
        }
    };
    let what = format!("orientation {name}");
    let def = match first.get(0) {
        Some(f) if parse_f64(f).is_none() => OrientationDef::Distribution {
            name: f.to_ascii_uppercase(),
            rotation,
            loc: first.loc.clone(),
        },
        _ => {
            let o = match first.field_count() {
                6 => axes_from(first, 0, what)?,
                9 => {
                    // Points a and b relative to the origin c.
                    let mut v = [0.0; 9];
                    for (k, vk) in v.iter_mut().enumerate() {
                        *vk = first.f64(k, "a coordinate (a finite number)")?;
                    }
                    let a = [v[0] - v[6], v[1] - v[7], v[2] - v[8]];
                    let bb = [v[3] - v[6], v[4] - v[7], v[5] - v[8]];
                    Orientation::rectangular(a, bb).ok_or_else(|| invalid_axes(&first.loc, what))?
                }
                _ => {
                    return Err(field_count(
                        first,
                        "6: a1, a2, a3, b1, b2, b3 (or 9 with an origin)",
                    ))
                }
            };
            OrientationDef::Fixed(match rotation {
                Some((axis, angle)) => rotate(&o, axis, angle),
                None => o,
            })
        }
    };
    if let Some((_, first)) = b.orientations.get(&name) {
        return Err(DeckError::Duplicate {
            file: block.loc.path(),
            line: block.loc.line,
            what: "orientation",
            label: name,
            first: first.to_string(),
        });
    }
    b.orientations.insert(name, (def, block.loc.clone()));
    Ok(())
}

pub(super) fn distribution(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require_name("NAME")?;
    let location = block.value("LOCATION").unwrap_or("ELEMENT");
    if !location.eq_ignore_ascii_case("ELEMENT") {
        return Err(block.unsupported(format!("LOCATION={location}")));
    }
    if let Some(table) = set_param(block, "TABLE") {
        if !b.distribution_tables.contains(&table) {
            return Err(DeckError::Undefined {
                file: block.loc.path(),
                line: block.loc.line,
                what: "distribution table",
                name: table,
            });
        }
    }
    let mut d = Distribution {
        default: None,
        entries: Vec::new(),
    };
    let data = block.require_data(
        "lines: element or element set (empty for the default), a1, a2, a3, b1, b2, b3",
    )?;
    for line in data {
        if line.field_count() != 7 {
            return Err(field_count(line, "7: element, a1, a2, a3, b1, b2, b3"));
        }
        let what = format!("distribution {name}");
        let o = axes_from(line, 1, what)?;
        match line.get(0) {
            None => d.default = Some((o, line.loc.clone())),
            Some(f) => d.entries.push((Target::parse(f), o, line.loc.clone())),
        }
    }
    if b.distributions.contains_key(&name) {
        return Err(DeckError::Duplicate {
            file: block.loc.path(),
            line: block.loc.line,
            what: "distribution",
            label: name,
            first: "an earlier *DISTRIBUTION".into(),
        });
    }
    b.distributions.insert(name, d);
    Ok(())
}

pub(super) fn distribution_table(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require_name("NAME")?;
    b.distribution_tables.insert(name);
    Ok(())
}
