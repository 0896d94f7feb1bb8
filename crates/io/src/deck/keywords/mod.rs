//! One function per keyword, and the table that dispatches to them.
//!
//! To support a new keyword, write `fn keyword(b: &mut Builder, block: &Block)` in the file
//! of its kind (`model.rs`, `material.rs`, `section.rs`, `loads.rs`, `step.rs`) and add a
//! row to [`KEYWORDS`] with its [`Scope`]; material options (`*HYPERELASTIC`, `*DAMPING`)
//! use [`Scope::MaterialOption`] and find their material in `Builder::current_material`,
//! procedures (`*DYNAMIC`) use [`Scope::History`] and set `StepState::procedure`.

mod loads;
mod material;
mod model;
mod section;
mod step;

use super::build::{Builder, Target};
use super::error::{clip, DeckError};
use super::lines::{Block, DataLine};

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
    ("HEADING", Scope::Any, model::heading),
    ("NODE", Scope::Model, model::node),
    ("ELEMENT", Scope::Model, model::element),
    ("NSET", Scope::Model, model::nset),
    ("ELSET", Scope::Model, model::elset),
    ("MATERIAL", Scope::Model, material::material),
    ("ELASTIC", Scope::MaterialOption, material::elastic),
    ("DENSITY", Scope::MaterialOption, material::density),
    (
        "HYPERELASTIC",
        Scope::MaterialOption,
        material::hyperelastic,
    ),
    ("DAMPING", Scope::MaterialOption, material::damping),
    ("SOLID SECTION", Scope::Model, section::solid_section),
    ("ORIENTATION", Scope::Model, section::orientation),
    ("DISTRIBUTION", Scope::Model, section::distribution),
    (
        "DISTRIBUTION TABLE",
        Scope::Model,
        section::distribution_table,
    ),
    ("BOUNDARY", Scope::Any, loads::boundary),
    ("CLOAD", Scope::History, loads::cload),
    ("DLOAD", Scope::History, loads::dload),
    ("STEP", Scope::Any, step::step),
    ("STATIC", Scope::History, step::r#static),
    ("DYNAMIC", Scope::History, step::dynamic),
    ("CONTROLS", Scope::History, step::controls),
    ("END STEP", Scope::Any, step::end_step),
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
            "{}: {}: parameter {} ignored",
            block.loc,
            block.name(),
            clip(&p)
        ));
    }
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
        found: line.field_count(),
        expected: expected.to_string(),
    }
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
