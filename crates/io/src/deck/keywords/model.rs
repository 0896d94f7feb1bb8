//! Model data: `*HEADING`, `*NODE`, `*ELEMENT`, `*NSET`, `*ELSET`.

use std::collections::{BTreeMap, HashSet};

use maxillo_fem::element::ElementType;

use super::super::build::{Builder, PendingElement, SetDef, Target};
use super::super::error::DeckError;
use super::super::lines::Block;
use super::{field_count, set_param};

pub(super) fn heading(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let text: Vec<&str> = block.data.iter().map(|l| l.text.as_str()).collect();
    b.heading = text.join("\n");
    Ok(())
}

pub(super) fn node(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
        if line.field_count() > 4 {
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

pub(super) fn element(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
            for k in start..line.field_count() {
                nodes.push(line.label(k, "a node label (a positive integer)")?);
            }
            i += 1;
            let continues = line.continued || line.field_count() >= MAX_ELEMENT_LINE_FIELDS;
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

pub(super) fn nset(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
    let name = block.require_name("NSET")?;
    if block.value("ELSET").is_some() {
        return Err(block.unsupported("ELSET= (list the nodes)"));
    }
    let mut set = b.node_sets.remove(&name).unwrap_or_default();
    let result = set_members(block, &b.node_sets, &name, &mut set, "node set");
    b.node_sets.insert(name, set);
    result
}

pub(super) fn elset(b: &mut Builder, block: &Block) -> Result<(), DeckError> {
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
            if line.field_count() > 3 {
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
        for (k, field) in line.fields().enumerate() {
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
