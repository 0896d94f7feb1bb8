//! One function per keyword, and the table that dispatches to them.
//!
//! To support a new keyword, write `fn keyword(b: &mut Builder, block: &Block)` and add a
//! row to [`KEYWORDS`] with its [`Scope`]; material options (`*HYPERELASTIC`, `*DAMPING`)
//! use [`Scope::MaterialOption`] and find their material in `Builder::current_material`,
//! procedures (`*DYNAMIC`) use [`Scope::History`] and set `StepState::procedure`.

use std::collections::{BTreeMap, HashSet};

use maxillo_fem::element::faces::face_count;
use maxillo_fem::element::ElementType;
use maxillo_fem::material::hyperelastic::{HyperelasticLaw, MooneyRivlin, NeoHooke};
use maxillo_fem::material::{LinearElastic, Material, Orientation, Rayleigh};
use maxillo_fem::model::{Controls, Dynamic, Incrementation, Procedure, DEFAULT_MAX_INCREMENTS};

use super::build::{
    active_dofs, rotate, Builder, Distribution, OrientationDef, PendingBoundary, PendingElement,
    Renewed, SectionDef, SetDef, StepState, Target,
};
use super::error::DeckError;
use super::lines::{parse_f64, parse_label, Block, DataLine, Loc};

/// Where a keyword may appear.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Scope {
    /// Model data: before the first `*STEP`.
    Model,
    /// Model data that belongs to the material of the preceding `*MATERIAL`.
    MaterialOption,
    /// History data: between `*STEP` and `*END STEP`.
    History,
    /// Anywhere (the handler checks what it needs).
    Any,
}

type Handler = fn(&mut Builder, &Block) -> Result<(), DeckError>;

/// The keywords maxillo implements.
const KEYWORDS: &[(&str, Scope, Handler)] = &[
    ("HEADING", Scope::Any, heading),
    ("NODE", Scope::Model, node),
    ("ELEMENT", Scope::Model, element),
    ("NSET", Scope::Model, nset),
    ("ELSET", Scope::Model, elset),
    ("MATERIAL", Scope::Model, material),
    ("ELASTIC", Scope::MaterialOption, elastic),
    ("DENSITY", Scope::MaterialOption, density),
    ("HYPERELASTIC", Scope::MaterialOption, hyperelastic),
    ("DAMPING", Scope::MaterialOption, damping),
    ("SOLID SECTION", Scope::Model, solid_section),
    ("ORIENTATION", Scope::Model, orientation),
    ("DISTRIBUTION", Scope::Model, distribution),
    ("DISTRIBUTION TABLE", Scope::Model, distribution_table),
    ("BOUNDARY", Scope::Any, boundary),
    ("CLOAD", Scope::History, cload),
    ("DLOAD", Scope::History, dload),
    ("STEP", Scope::Any, step),
    ("STATIC", Scope::History, r#static),
    ("DYNAMIC", Scope::History, dynamic),
    ("CONTROLS", Scope::History, controls),
    ("END STEP", Scope::Any, end_step),
];

/// Keywords accepted and ignored because they do not change the answer (output requests);
/// their data lines go with them.
const IGNORED: &[&str] = &[
    "NODE PRINT",
    "NODE FILE",
    "EL PRINT",
    "EL FILE",
    "NODE OUTPUT",
    "ELEMENT OUTPUT",
    "OUTPUT",
    "PREPRINT",
];

/// Handles one keyword block.
///
/// # Errors
/// [`DeckError::Unsupported`] for a keyword maxillo does not implement,
/// [`DeckError::Misplaced`] for one in the wrong place, or the handler's error.
pub(crate) fn dispatch(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    if IGNORED.contains(&block.keyword.as_str()) {
        b.ignored.push(format!(
            "{}: {} ignored (output request)",
            block.loc,
            block.name()
        ));
        return Ok(());
    }
    let &(_, scope, handler) = KEYWORDS
        .iter()
        .find(|(name, _, _)| *name == block.keyword)
        .ok_or_else(|| block.unsupported(""))?;
    match scope {
        Scope::Model | Scope::MaterialOption if b.closed.is_some() => {
            return Err(block.misplaced("model data must come before the first *STEP"));
        }
        Scope::History if b.step.is_none() => {
            return Err(block.misplaced("must be inside *STEP ... *END STEP"));
        }
        Scope::MaterialOption if b.current_material.is_none() => {
            return Err(block.misplaced("must follow a *MATERIAL"));
        }
        Scope::MaterialOption => {}
        _ => b.current_material = None,
    }
    handler(b, block)?;
    for p in block.unused_params() {
        b.ignored.push(format!(
            "{}: {}: parameter {p} ignored",
            block.loc,
            block.name()
        ));
    }
    Ok(())
}

fn heading(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let text: Vec<&str> = block.data.iter().map(|l| l.text.as_str()).collect();
    b.heading = text.join("\n");
    Ok(())
}

/// An optional set name parameter, upper case.
fn set_param(block: &Block, key: &str) -> Option<String> {
    block
        .value(key)
        .filter(|v| !v.is_empty())
        .map(str::to_ascii_uppercase)
}

fn field_count(line: &DataLine, expected: &str) -> DeckError {
    DeckError::FieldCount {
        file: line.loc.path(),
        line: line.loc.line,
        found: line.fields.len(),
        expected: expected.to_string(),
    }
}

fn node(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    if let Some(system) = block.value("SYSTEM") {
        if !system.eq_ignore_ascii_case("R") {
            return Err(block.unsupported(format!("SYSTEM={system}")));
        }
    }
    if block.value("INPUT").is_some() {
        return Err(block.unsupported("INPUT= (use *INCLUDE)"));
    }
    let nset = set_param(block, "NSET");
    for line in block.require_data("node lines: label, x, y, z")? {
        let label = line.label(0, "a node label (a positive integer)")?;
        if line.fields.len() > 4 {
            return Err(field_count(line, "at most 4: label, x, y, z"));
        }
        let mut x = [0.0; 3];
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = line.f64_or(i + 1, 0.0, "a coordinate (a finite number)")?;
        }
        if let Some(&first) = b.node_index.get(&label) {
            return Err(DeckError::Duplicate {
                file: line.loc.path(),
                line: line.loc.line,
                what: "node",
                label: label.to_string(),
                first: b.node_locs[first].to_string(),
            });
        }
        b.node_index.insert(label, b.coords.len());
        b.coords.push(x);
        b.node_labels.push(label);
        b.node_locs.push(line.loc.clone());
        if let Some(name) = &nset {
            b.node_sets
                .entry(name.clone())
                .or_default()
                .add(label, &line.loc);
        }
    }
    Ok(())
}

/// Abaqus writes at most 16 entries on an element line before continuing on the next.
const MAX_ELEMENT_LINE_FIELDS: usize = 16;

fn element(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require("TYPE")?;
    let kind = ElementType::from_abaqus(name).ok_or_else(|| DeckError::UnknownElementType {
        file: block.loc.path(),
        line: block.loc.line,
        name: name.to_string(),
        supported: ElementType::NAMES.join(" "),
    })?;
    let elset = set_param(block, "ELSET");
    let n = kind.shape.nodes();
    let data = block.require_data("element lines: label, then the nodes")?;
    let mut i = 0;
    while i < data.len() {
        let first = &data[i];
        let label = first.label(0, "an element label (a positive integer)")?;
        let mut nodes = Vec::with_capacity(n);
        let mut line = first;
        let mut start = 1;
        loop {
            for k in start..line.fields.len() {
                nodes.push(line.label(k, "a node label (a positive integer)")?);
            }
            i += 1;
            let continues = line.continued || line.fields.len() >= MAX_ELEMENT_LINE_FIELDS;
            if nodes.len() >= n || !continues || i >= data.len() {
                break;
            }
            line = &data[i];
            start = 0;
        }
        if nodes.len() != n {
            return Err(DeckError::NodeCount {
                file: first.loc.path(),
                line: first.loc.line,
                element: label,
                kind: kind.name(),
                found: nodes.len(),
                expected: n,
            });
        }
        if let Some(&e) = b.element_index.get(&label) {
            return Err(DeckError::Duplicate {
                file: first.loc.path(),
                line: first.loc.line,
                what: "element",
                label: label.to_string(),
                first: b.elements[e].loc.to_string(),
            });
        }
        b.element_index.insert(label, b.elements.len());
        b.elements.push(PendingElement {
            kind,
            label,
            nodes,
            loc: first.loc.clone(),
        });
        if let Some(name) = &elset {
            b.element_sets
                .entry(name.clone())
                .or_default()
                .add(label, &first.loc);
        }
    }
    Ok(())
}

fn nset(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require_name("NSET")?;
    if block.value("ELSET").is_some() {
        return Err(block.unsupported("ELSET= (list the nodes)"));
    }
    let mut set = b.node_sets.remove(&name).unwrap_or_default();
    let result = set_members(block, &b.node_sets, &name, &mut set, "node set");
    b.node_sets.insert(name, set);
    result
}

fn elset(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require_name("ELSET")?;
    let mut set = b.element_sets.remove(&name).unwrap_or_default();
    let result = set_members(block, &b.element_sets, &name, &mut set, "element set");
    b.element_sets.insert(name, set);
    result
}

/// Adds the data lines of `*NSET`/`*ELSET` to `out` (the set being defined, taken out of
/// `sets`): labels and names of other sets (each named set added once per block, as a
/// union), or `GENERATE` ranges.
fn set_members(
    block: &Block,
    sets: &BTreeMap<String, SetDef>,
    this: &str,
    out: &mut SetDef,
    what: &'static str,
) -> Result<(), DeckError> {
    let generate = block.flag("GENERATE");
    let data = if generate {
        block.require_data("lines: first label, last label, increment")?
    } else {
        block.require_data("lines of labels or set names")?
    };
    let mut named: HashSet<String> = HashSet::new();
    for line in data {
        if generate {
            if line.fields.len() > 3 {
                return Err(field_count(line, "3: first, last, increment"));
            }
            let first = line.label(0, "the first label (a positive integer)")?;
            let last = line.label(1, "the last label (a positive integer)")?;
            let step = match line.get(2) {
                None => 1,
                Some(_) => line.label(2, "an increment (a positive integer)")?,
            };
            if last < first {
                return Err(line.bad_field(1, "a last label not below the first"));
            }
            out.ranges.insert((first, last, step));
            continue;
        }
        for (k, field) in line.fields.iter().enumerate() {
            if field.is_empty() {
                continue;
            }
            match Target::parse(field) {
                Target::Label(l) => out.add(l, &line.loc),
                Target::Set(_)
                    if field.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c)) =>
                {
                    return Err(line.bad_field(k, "a label (a positive integer) or a set name"));
                }
                Target::Set(name) if name == this || named.contains(&name) => {}
                Target::Set(name) => match sets.get(&name) {
                    Some(members) => {
                        out.union(members);
                        named.insert(name);
                    }
                    None => {
                        return Err(DeckError::Undefined {
                            file: line.loc.path(),
                            line: line.loc.line,
                            what,
                            name,
                        })
                    }
                },
            }
        }
    }
    Ok(())
}

fn material(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
    let lines = if data[0].fields.len() >= count || count < 8 {
        1
    } else {
        2
    };
    if data.len() > lines {
        return Err(block.unsupported("temperature-dependent constants (more than one record)"));
    }
    let mut values = Vec::new();
    for line in data {
        for k in 0..line.fields.len() {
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

fn elastic(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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

fn density(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
fn hyperelastic(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
fn damping(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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

fn solid_section(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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

fn orientation(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
            let o = match first.fields.len() {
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

fn distribution(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
        if line.fields.len() != 7 {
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

fn distribution_table(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require_name("NAME")?;
    b.distribution_tables.insert(name);
    Ok(())
}

/// Parameters that make a load or boundary condition something maxillo does not model.
fn refuse(block: &Block, keys: &[&str]) -> Result<(), DeckError> {
    for key in keys {
        if let Some(v) = block.value(key) {
            let what = if v.is_empty() {
                key.to_string()
            } else {
                format!("{key}={v}")
            };
            return Err(block.unsupported(what));
        }
    }
    Ok(())
}

/// `OP=NEW` (true) or `OP=MOD` (false, the default).
fn op_new(block: &Block) -> Result<bool, DeckError> {
    match block.value("OP") {
        None => Ok(false),
        Some(v) if v.eq_ignore_ascii_case("MOD") => Ok(false),
        Some(v) if v.eq_ignore_ascii_case("NEW") => Ok(true),
        Some(v) => Err(block.bad_param("OP", v, "NEW or MOD")),
    }
}

/// A degree of freedom field, 1-6.
fn dof(line: &DataLine, i: usize) -> Result<usize, DeckError> {
    line.get(i)
        .and_then(|f| f.parse::<usize>().ok())
        .filter(|d| (1..=6).contains(d))
        .ok_or_else(|| line.bad_field(i, "a degree of freedom 1-6"))
}

/// The target of a data line (field 0): a label or a set name.
fn target(line: &DataLine, expected: &'static str) -> Result<Target, DeckError> {
    line.get(0)
        .map(Target::parse)
        .ok_or_else(|| line.bad_field(0, expected))
}

/// One `*BOUNDARY` line: target, 1-based dofs, value.
fn boundary_line(line: &DataLine) -> Result<(Target, Vec<usize>, f64), DeckError> {
    let target = target(line, "a node or node set")?;
    if line.fields.len() > 4 {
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

fn boundary(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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

fn cload(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
        if line.fields.len() > 3 {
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

fn dload(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
            if line.fields.len() != 6 {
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
        if line.fields.len() != 3 {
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

fn step(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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

fn r#static(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
        if line.fields.len() > 4 {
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
fn dynamic(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
    if line.fields.len() > 4 {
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
fn controls(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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

fn end_step(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let Some(state) = b.step.take() else {
        return Err(block.misplaced("must close a *STEP"));
    };
    b.end_step(state)
}
