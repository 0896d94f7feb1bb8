//! Materials: `*MATERIAL` and its options `*ELASTIC`, `*DENSITY`, `*HYPERELASTIC`,
//! `*DAMPING`.

use super::super::build::Builder;
use super::super::error::DeckError;
use super::super::lines::{parse_f64, Block};
use super::refuse;
use maxillo_fem::material::hyperelastic::{HyperelasticLaw, MooneyRivlin, NeoHooke};
use maxillo_fem::material::{LinearElastic, Material, Rayleigh};

pub(super) fn material(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require("NAME")?.to_string();
    let key = name.to_ascii_uppercase();
    if let Some(&m) = b.material_index.get(&key) {
        return Err(DeckError::Duplicate {
            file: block.loc.path(),
            line: block.loc.line,
            what: "material",
            label: name,
            first: b.material_locs[m].to_string(),
        });
    }
    b.material_index.insert(key, b.materials.len());
    b.materials.push(Material::new(&name));
    b.material_locs.push(block.loc.clone());
    b.current_material = Some(b.materials.len() - 1);
    Ok(())
}

/// The values of one record of `count` constants, optionally followed by a temperature,
/// spread over lines of at most 8 values. More records (temperature tables) are not
/// supported.
fn constants(block: &Block, count: usize, expected: &'static str) -> Result<Vec<f64>, DeckError> {
    let data = block.require_data(expected)?;
    let lines = if data[0].field_count() >= count || count < 8 {
        1
    } else {
        2
    };
    if data.len() > lines {
        return Err(block.unsupported("temperature-dependent constants (more than one record)"));
    }
    let mut values = Vec::new();
    for line in data {
        for k in 0..line.field_count() {
            values.push(line.f64(k, "a finite number")?);
        }
    }
    if values.len() < count || values.len() > count + 1 {
        let last = &data[data.len() - 1];
        return Err(DeckError::FieldCount {
            file: last.loc.path(),
            line: last.loc.line,
            found: values.len(),
            expected: format!("{count} ({expected}), optionally followed by a temperature"),
        });
    }
    values.truncate(count);
    Ok(values)
}

pub(super) fn elastic(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(m) = b.current_material else {
        return Err(block.misplaced("must follow a *MATERIAL"));
    };
    if let Some(d) = block.value("DEPENDENCIES") {
        if d.trim() != "0" {
            return Err(block.unsupported("DEPENDENCIES"));
        }
    }
    let kind = block.value("TYPE").unwrap_or("ISO").to_ascii_uppercase();
    let law = match kind.as_str() {
        "ISO" | "ISOTROPIC" => {
            let v = constants(block, 2, "E, nu")?;
            LinearElastic::Isotropic {
                young: v[0],
                poisson: v[1],
            }
        }
        "ENGINEERING CONSTANTS" => {
            let v = constants(block, 9, "E1, E2, E3, nu12, nu13, nu23, G12, G13, G23")?;
            LinearElastic::EngineeringConstants {
                e: [v[0], v[1], v[2]],
                nu12: v[3],
                nu13: v[4],
                nu23: v[5],
                g12: v[6],
                g13: v[7],
                g23: v[8],
            }
        }
        "ORTHO" | "ORTHOTROPIC" => {
            let v = constants(
                block,
                9,
                "D1111, D1122, D2222, D1133, D2233, D3333, D1212, D1313, D2323",
            )?;
            LinearElastic::Orthotropic {
                d: std::array::from_fn(|i| v[i]),
            }
        }
        "ANISO" | "ANISOTROPIC" | "LAMINA" | "TRACTION" | "SHEAR" | "COUPLED TRACTION" => {
            return Err(block.unsupported(format!("TYPE={kind}")));
        }
        _ => return Err(block.bad_param("TYPE", &kind, "ISO, ENGINEERING CONSTANTS or ORTHO")),
    };
    let material = &mut b.materials[m];
    if material.elastic.is_some() {
        return Err(DeckError::Duplicate {
            file: block.loc.path(),
            line: block.loc.line,
            what: "*ELASTIC of material",
            label: material.name.clone(),
            first: b.material_locs[m].to_string(),
        });
    }
    law.validate(&material.name)
        .map_err(|source| DeckError::Material {
            file: block.loc.path(),
            line: block.loc.line,
            source,
        })?;
    material.elastic = Some(law);
    Ok(())
}

pub(super) fn density(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(m) = b.current_material else {
        return Err(block.misplaced("must follow a *MATERIAL"));
    };
    let rho = constants(block, 1, "the mass density")?[0];
    if rho <= 0.0 {
        return Err(block.data[0].bad_field(0, "a positive mass density"));
    }
    b.materials[m].density = Some(rho);
    Ok(())
}

/// `*HYPERELASTIC, NEO HOOKE` (C10, D1) or `*HYPERELASTIC, MOONEY-RIVLIN` (C10, C01, D1),
/// Abaqus's definitions; the constants are checked (C10 > 0, D1 >= 0, ...).
pub(super) fn hyperelastic(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(m) = b.current_material else {
        return Err(block.misplaced("must follow a *MATERIAL"));
    };
    refuse(
        block,
        &[
            "POLYNOMIAL",
            "REDUCED POLYNOMIAL",
            "OGDEN",
            "ARRUDA-BOYCE",
            "YEOH",
            "VAN DER WAALS",
            "MARLOW",
            "USER",
            "TEST DATA INPUT",
        ],
    )?;
    if let Some(n) = block.value("N") {
        if n.trim() != "1" {
            return Err(block.unsupported(format!("N={n}")));
        }
    }
    let name = b.materials[m].name.clone();
    let material_error = |source| DeckError::Material {
        file: block
            .data
            .first()
            .map_or(block.loc.path(), |l| l.loc.path()),
        line: block.data.first().map_or(block.loc.line, |l| l.loc.line),
        source,
    };
    let law = if block.flag("MOONEY-RIVLIN") {
        let v = constants(block, 3, "C10, C01, D1")?;
        HyperelasticLaw::MooneyRivlin(
            MooneyRivlin::new(&name, v[0], v[1], v[2]).map_err(material_error)?,
        )
    } else if block.flag("NEO HOOKE") {
        let v = constants(block, 2, "C10, D1")?;
        HyperelasticLaw::NeoHooke(NeoHooke::new(&name, v[0], v[1]).map_err(material_error)?)
    } else {
        return Err(block.unsupported(
            "a law other than NEO HOOKE or MOONEY-RIVLIN (give one of them as a parameter)",
        ));
    };
    let material = &mut b.materials[m];
    if material.hyperelastic.is_some() {
        return Err(DeckError::Duplicate {
            file: block.loc.path(),
            line: block.loc.line,
            what: "*HYPERELASTIC of material",
            label: material.name.clone(),
            first: b.material_locs[m].to_string(),
        });
    }
    material.hyperelastic = Some(law);
    Ok(())
}

/// `*DAMPING, ALPHA=a, BETA=b`: Rayleigh damping `C = a M + b K` of the material.
pub(super) fn damping(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(m) = b.current_material else {
        return Err(block.misplaced("must follow a *MATERIAL"));
    };
    refuse(block, &["STRUCTURAL", "COMPOSITE"])?;
    let mut d = Rayleigh::default();
    for (key, v) in [("ALPHA", &mut d.alpha), ("BETA", &mut d.beta)] {
        if let Some(text) = block.value(key) {
            *v = parse_f64(text)
                .filter(|x| *x >= 0.0)
                .ok_or_else(|| block.bad_param(key, text, "a non-negative number"))?;
        }
    }
    b.materials[m].damping = Some(d);
    Ok(())
}
