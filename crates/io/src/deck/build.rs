//! The state of a deck being read, and its conversion into an engine [`Model`].
//!
//! Model data (nodes, elements, sets, materials, sections) is collected by label and
//! resolved to 0-based indices once, when the first `*STEP` starts (or at the end of the
//! deck); history data inside steps is then resolved as it is read.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::path::PathBuf;

use maxillo_fem::element::ElementType;
use maxillo_fem::material::{Material, Orientation};
use maxillo_fem::mesh::{Element, Mesh};
use maxillo_fem::model::{
    Controls, ElementSection, FacePressure, Gravity, Model, NodalLoad, Prescribed, Procedure, Step,
};

use super::error::DeckError;
use super::lines::{parse_label, Loc};
use super::Deck;

/// A node or element set as written: explicit labels and `GENERATE` ranges, each kept once
/// (a set naming another set takes the union, so nesting cannot multiply members).
#[derive(Clone, Debug, Default)]
pub(crate) struct SetDef {
    /// Explicit labels (each must exist), with where each was first named.
    pub labels: BTreeMap<u64, Loc>,
    /// `GENERATE` ranges (first, last, step): labels that do not exist are skipped, as
    /// CalculiX does.
    pub ranges: BTreeSet<(u64, u64, u64)>,
}

impl SetDef {
    /// Adds `label`, named at `loc`.
    pub fn add(&mut self, label: u64, loc: &Loc) {
        self.labels.entry(label).or_insert_with(|| loc.clone());
    }

    /// Adds every member of `other`, in time linear in the sizes of both.
    pub fn union(&mut self, other: &SetDef) {
        if self.labels.is_empty() {
            self.labels = other.labels.clone();
        } else {
            for (&l, loc) in &other.labels {
                self.labels.entry(l).or_insert_with(|| loc.clone());
            }
        }
        self.ranges.extend(other.ranges.iter().copied());
    }
}

#[derive(Debug)]
pub(crate) struct PendingElement {
    pub kind: ElementType,
    pub label: u64,
    pub nodes: Vec<u64>,
    pub loc: Loc,
}

/// A node or element, or a set of them, as written in a data line.
#[derive(Clone, Debug)]
pub(crate) enum Target {
    Label(u64),
    Set(String),
}

impl Target {
    pub fn parse(field: &str) -> Target {
        parse_label(field).map_or_else(|| Target::Set(field.to_ascii_uppercase()), Target::Label)
    }
}

/// A `*BOUNDARY` line given as model data, resolved when the model is closed.
#[derive(Debug)]
pub(crate) struct PendingBoundary {
    pub target: Target,
    /// 1-based, as in the deck.
    pub dofs: Vec<usize>,
    pub value: f64,
    pub loc: Loc,
}

/// Material axes of a `*ORIENTATION`.
#[derive(Clone, Debug)]
pub(crate) enum OrientationDef {
    Fixed(Orientation),
    /// Per element from a `*DISTRIBUTION`, then an optional extra rotation (axis 0-2, degrees).
    Distribution {
        name: String,
        rotation: Option<(usize, f64)>,
        loc: Loc,
    },
}

/// A `*DISTRIBUTION, LOCATION=ELEMENT` of local axes (a, b per element).
#[derive(Debug)]
pub(crate) struct Distribution {
    pub default: Option<(Orientation, Loc)>,
    pub entries: Vec<(Target, Orientation, Loc)>,
}

#[derive(Debug)]
pub(crate) struct SectionDef {
    pub elset: String,
    /// Upper-case material name, resolved when the model is closed.
    pub material: String,
    pub orientation: Option<String>,
    pub thickness: f64,
    pub loc: Loc,
}

/// Boundary conditions and loads in effect, keyed so that a later definition of the same
/// node/dof (or element/face) replaces an earlier one.
#[derive(Clone, Debug, Default)]
pub(crate) struct Loads {
    pub prescribed: BTreeMap<(usize, usize), f64>,
    pub nodal: BTreeMap<(usize, usize), f64>,
    pub pressures: BTreeMap<(usize, usize), f64>,
    /// Element -> (magnitude, unit direction).
    pub gravity: BTreeMap<usize, (f64, [f64; 3])>,
}

/// Which kinds of history data an `OP=NEW` has already reset in the current step.
#[derive(Debug, Default)]
pub(crate) struct Renewed {
    pub boundary: bool,
    pub cload: bool,
    pub dload: bool,
}

#[derive(Debug)]
pub(crate) struct StepState {
    pub name: String,
    pub loc: Loc,
    pub procedure: Option<Procedure>,
    pub nlgeom: bool,
    pub loads: Loads,
    pub renewed: Renewed,
    /// `*CONTROLS` in effect.
    pub controls: Controls,
    /// `*STEP, INC=` (Abaqus's default 100 when absent).
    pub max_increments: usize,
}

/// The model data once resolved to indices.
#[derive(Debug)]
pub(crate) struct Closed {
    pub mesh: Mesh,
    pub node_sets: BTreeMap<String, Vec<usize>>,
    pub element_sets: BTreeMap<String, Vec<usize>>,
    pub sections: Vec<ElementSection>,
    pub element_lines: Vec<(usize, usize)>,
    /// Model-data boundary conditions: in every step, never removed.
    pub base: BTreeMap<(usize, usize), f64>,
}

#[derive(Debug, Default)]
pub(crate) struct Builder {
    pub heading: String,
    pub ignored: Vec<String>,
    pub coords: Vec<[f64; 3]>,
    pub node_labels: Vec<u64>,
    pub node_locs: Vec<Loc>,
    pub node_index: HashMap<u64, usize>,
    pub elements: Vec<PendingElement>,
    pub element_index: HashMap<u64, usize>,
    pub node_sets: BTreeMap<String, SetDef>,
    pub element_sets: BTreeMap<String, SetDef>,
    pub materials: Vec<Material>,
    pub material_locs: Vec<Loc>,
    pub material_index: HashMap<String, usize>,
    /// The material that `*ELASTIC`, `*DENSITY`, ... lines belong to.
    pub current_material: Option<usize>,
    pub orientations: HashMap<String, (OrientationDef, Loc)>,
    pub distributions: HashMap<String, Distribution>,
    pub distribution_tables: HashSet<String>,
    pub sections: Vec<SectionDef>,
    pub model_boundaries: Vec<PendingBoundary>,
    pub closed: Option<Closed>,
    pub step: Option<StepState>,
    /// What the previous step leaves in effect for the next.
    pub carried: Loads,
    /// `*CONTROLS` in effect (carried from step to step until `RESET`).
    pub controls: Controls,
    pub steps: Vec<Step>,
}

fn undefined(loc: &Loc, what: &'static str, name: impl ToString) -> DeckError {
    DeckError::Undefined {
        file: loc.path(),
        line: loc.line,
        what,
        name: name.to_string(),
    }
}

/// Adds the indices of the existing labels of a set's `GENERATE` ranges to `out`.
///
/// Ranges with the same step and the same residue are merged into disjoint intervals first,
/// and each interval is walked either label by label or over the model's labels inside it
/// (`sorted`, by binary search), whichever is shorter: many overlapping ranges cost no more
/// than one.
fn range_members(
    ranges: &BTreeSet<(u64, u64, u64)>,
    sorted: &[(u64, usize)],
    index: &HashMap<u64, usize>,
    out: &mut Vec<usize>,
) {
    let mut classes: BTreeMap<(u64, u64), Vec<(u64, u64)>> = BTreeMap::new();
    for &(first, last, step) in ranges {
        classes
            .entry((step, first % step))
            .or_default()
            .push((first, last));
    }
    for ((step, _), mut intervals) in classes {
        intervals.sort_unstable();
        let mut merged: Vec<(u64, u64)> = Vec::with_capacity(intervals.len());
        for (first, last) in intervals {
            match merged.last_mut() {
                // Same residue: `first` lies on the grid of the previous interval.
                Some((a, b)) if first <= (*a + (*b - *a) / step * step).saturating_add(step) => {
                    *b = (*b).max(last);
                }
                _ => merged.push((first, last)),
            }
        }
        for (first, last) in merged {
            let count = (last - first) / step + 1;
            let lo = sorted.partition_point(|&(l, _)| l < first);
            let hi = sorted.partition_point(|&(l, _)| l <= last);
            if count <= (hi - lo) as u64 {
                let mut l = first;
                loop {
                    out.extend(index.get(&l));
                    match l.checked_add(step) {
                        Some(next) if next <= last => l = next,
                        _ => break,
                    }
                }
            } else {
                out.extend(
                    sorted[lo..hi]
                        .iter()
                        .filter(|&&(l, _)| (l - first).is_multiple_of(step))
                        .map(|&(_, i)| i),
                );
            }
        }
    }
}

/// Resolves every set to sorted, unique indices (so no set can hold more members than the
/// model has entities), in time linear in the sizes of the sets and their ranges.
fn resolve_sets(
    sets: &BTreeMap<String, SetDef>,
    index: &HashMap<u64, usize>,
    what: &'static str,
) -> Result<BTreeMap<String, Vec<usize>>, DeckError> {
    let mut sorted: Vec<(u64, usize)> = index.iter().map(|(&l, &i)| (l, i)).collect();
    sorted.sort_unstable();
    let mut out = BTreeMap::new();
    for (name, def) in sets {
        let mut members = Vec::with_capacity(def.labels.len());
        for (label, loc) in &def.labels {
            members.push(
                *index
                    .get(label)
                    .ok_or_else(|| undefined(loc, what, label))?,
            );
        }
        range_members(&def.ranges, &sorted, index, &mut members);
        members.sort_unstable();
        members.dedup();
        out.insert(name.clone(), members);
    }
    Ok(out)
}

impl Builder {
    /// Resolves the model data to indices; called at the first `*STEP` or at the end.
    ///
    /// # Errors
    /// Undefined nodes, sets, materials or orientations; elements without a section;
    /// plane and solid elements mixed.
    pub fn close(&mut self) -> Result<(), DeckError> {
        if self.closed.is_none() {
            self.closed = Some(self.resolve()?);
        }
        Ok(())
    }

    fn resolve(&mut self) -> Result<Closed, DeckError> {
        let mesh = self.mesh()?;
        let node_sets = resolve_sets(&self.node_sets, &self.node_index, "node")?;
        let element_sets = resolve_sets(&self.element_sets, &self.element_index, "element")?;
        let element_lines = self
            .elements
            .iter()
            .map(|e| (e.loc.file_index, e.loc.line))
            .collect();
        let mut closed = Closed {
            mesh,
            node_sets,
            element_sets,
            sections: Vec::new(),
            element_lines,
            base: BTreeMap::new(),
        };
        closed.sections = self.sections(&closed)?;
        let dim = closed.mesh.dim();
        for bc in std::mem::take(&mut self.model_boundaries) {
            let dofs = active_dofs(&bc.dofs, dim, &bc.loc, &mut self.ignored);
            for node in closed.nodes(&self.node_index, &bc.target, &bc.loc)? {
                for &dof in &dofs {
                    closed.base.insert((node, dof), bc.value);
                }
            }
        }
        self.carried.prescribed = closed.base.clone();
        Ok(closed)
    }

    fn mesh(&self) -> Result<Mesh, DeckError> {
        let mut elements = Vec::with_capacity(self.elements.len());
        for e in &self.elements {
            let nodes =
                e.nodes
                    .iter()
                    .map(|n| {
                        self.node_index.get(n).copied().ok_or_else(|| {
                            DeckError::UndefinedElementNode {
                                file: e.loc.path(),
                                line: e.loc.line,
                                element: e.label,
                                node: *n,
                            }
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
            elements.push(Element {
                kind: e.kind,
                nodes,
                label: e.label,
            });
        }
        let plane = self.elements.iter().find(|e| e.kind.shape.dim() == 2);
        let solid = self.elements.iter().find(|e| e.kind.shape.dim() == 3);
        if let (Some(p), Some(s)) = (plane, solid) {
            return Err(DeckError::Invalid {
                file: s.loc.path(),
                line: s.loc.line,
                what: format!("element {} ({})", s.label, s.kind),
                expected: format!(
                    "elements of one dimension; element {} at {} is a plane element ({})",
                    p.label, p.loc, p.kind
                ),
            });
        }
        let mut coords = self.coords.clone();
        if plane.is_some() {
            for c in &mut coords {
                c[2] = 0.0;
            }
        }
        Ok(Mesh {
            coords,
            node_labels: self.node_labels.clone(),
            elements,
        })
    }

    fn sections(&self, closed: &Closed) -> Result<Vec<ElementSection>, DeckError> {
        let mut assigned: Vec<Option<(ElementSection, &Loc)>> = vec![None; self.elements.len()];
        for s in &self.sections {
            let members = closed
                .element_sets
                .get(&s.elset)
                .ok_or_else(|| undefined(&s.loc, "element set", &s.elset))?;
            let orientation = match &s.orientation {
                None => None,
                Some(name) => Some(
                    self.orientations
                        .get(name)
                        .ok_or_else(|| undefined(&s.loc, "orientation", name))?,
                ),
            };
            let material = *self
                .material_index
                .get(&s.material)
                .ok_or_else(|| undefined(&s.loc, "material", &s.material))?;
            let resolver = match orientation {
                None => Axes::Global,
                Some((OrientationDef::Fixed(o), _)) => Axes::Fixed(*o),
                Some((
                    OrientationDef::Distribution {
                        name,
                        rotation,
                        loc,
                    },
                    _,
                )) => {
                    let (table, default) = self.distribution(closed, name, loc)?;
                    Axes::PerElement {
                        table,
                        default,
                        rotation: *rotation,
                        name,
                        loc,
                    }
                }
            };
            for &e in members {
                if let Some((_, first)) = &assigned[e] {
                    return Err(DeckError::Duplicate {
                        file: s.loc.path(),
                        line: s.loc.line,
                        what: "section of element",
                        label: self.elements[e].label.to_string(),
                        first: first.to_string(),
                    });
                }
                let axes = resolver.of(e, self.elements[e].label)?;
                let section = ElementSection {
                    material,
                    orientation: axes,
                    thickness: s.thickness,
                };
                assigned[e] = Some((section, &s.loc));
            }
        }
        assigned
            .into_iter()
            .zip(&self.elements)
            .map(|(a, e)| {
                a.map(|(s, _)| s).ok_or_else(|| DeckError::MissingSection {
                    file: e.loc.path(),
                    line: e.loc.line,
                    element: e.label,
                })
            })
            .collect()
    }

    /// A distribution's axes by element index, and its default.
    fn distribution(
        &self,
        closed: &Closed,
        name: &str,
        loc: &Loc,
    ) -> Result<(HashMap<usize, Orientation>, Option<Orientation>), DeckError> {
        let d = self
            .distributions
            .get(name)
            .ok_or_else(|| undefined(loc, "distribution", name))?;
        let mut map = HashMap::new();
        for (target, o, loc) in &d.entries {
            for e in closed.elements(&self.element_index, target, loc)? {
                map.insert(e, *o);
            }
        }
        Ok((map, d.default.as_ref().map(|(o, _)| *o)))
    }

    /// Ends the current step: its complete lists become a [`Step`].
    pub fn end_step(&mut self, state: StepState) -> Result<(), DeckError> {
        let procedure = state.procedure.ok_or_else(|| DeckError::Invalid {
            file: state.loc.path(),
            line: state.loc.line,
            what: format!("step {}", state.name),
            expected: "a procedure keyword (*STATIC or *DYNAMIC) inside the step".into(),
        })?;
        let l = &state.loads;
        self.steps.push(Step {
            name: state.name,
            procedure,
            nlgeom: state.nlgeom,
            prescribed: l
                .prescribed
                .iter()
                .map(|(&(node, dof), &value)| Prescribed { node, dof, value })
                .collect(),
            nodal_loads: l
                .nodal
                .iter()
                .map(|(&(node, dof), &value)| NodalLoad { node, dof, value })
                .collect(),
            pressures: l
                .pressures
                .iter()
                .map(|(&(element, face), &magnitude)| FacePressure {
                    element,
                    face,
                    magnitude,
                })
                .collect(),
            gravity: l
                .gravity
                .iter()
                .map(|(&element, &(magnitude, direction))| Gravity {
                    element,
                    magnitude,
                    direction,
                })
                .collect(),
            controls: state.controls,
            max_increments: Some(state.max_increments),
        });
        self.carried = state.loads;
        Ok(())
    }

    /// The finished deck.
    ///
    /// # Errors
    /// A step without `*END STEP`, or any error of [`Builder::close`].
    pub fn finish(mut self, files: Vec<PathBuf>) -> Result<Deck, DeckError> {
        if let Some(step) = &self.step {
            return Err(DeckError::UnterminatedStep {
                file: step.loc.path(),
                line: step.loc.line,
            });
        }
        let closed = match self.closed.take() {
            Some(closed) => closed,
            None => self.resolve()?,
        };
        if closed.mesh.elements.is_empty() {
            return Err(DeckError::EmptyModel {
                file: files.first().cloned().unwrap_or_default(),
                nodes: closed.mesh.coords.len(),
            });
        }
        let model = Model {
            heading: self.heading,
            mesh: closed.mesh,
            materials: self.materials,
            sections: closed.sections,
            node_sets: closed.node_sets,
            element_sets: closed.element_sets,
            steps: self.steps,
        };
        Ok(Deck {
            model,
            ignored: self.ignored,
            files,
            element_lines: closed.element_lines,
        })
    }
}

impl Closed {
    /// Node indices of a label or node set.
    pub fn nodes(
        &self,
        index: &HashMap<u64, usize>,
        target: &Target,
        loc: &Loc,
    ) -> Result<Vec<usize>, DeckError> {
        match target {
            Target::Label(l) => Ok(vec![*index
                .get(l)
                .ok_or_else(|| undefined(loc, "node", l))?]),
            Target::Set(name) => self
                .node_sets
                .get(name)
                .cloned()
                .ok_or_else(|| undefined(loc, "node set", name)),
        }
    }

    /// Element indices of a label or element set.
    pub fn elements(
        &self,
        index: &HashMap<u64, usize>,
        target: &Target,
        loc: &Loc,
    ) -> Result<Vec<usize>, DeckError> {
        match target {
            Target::Label(l) => Ok(vec![*index
                .get(l)
                .ok_or_else(|| undefined(loc, "element", l))?]),
            Target::Set(name) => self
                .element_sets
                .get(name)
                .cloned()
                .ok_or_else(|| undefined(loc, "element set", name)),
        }
    }
}

/// The 0-based degrees of freedom among the deck's 1-based `dofs` that exist in a model of
/// dimension `dim`; the others (z in 2D, rotations) are noted in `ignored`.
pub(crate) fn active_dofs(
    dofs: &[usize],
    dim: usize,
    loc: &Loc,
    ignored: &mut Vec<String>,
) -> Vec<usize> {
    let (active, inactive): (Vec<usize>, Vec<usize>) = dofs.iter().partition(|&&d| d <= dim);
    if !inactive.is_empty() {
        ignored.push(format!(
            "{loc}: *BOUNDARY degrees of freedom {inactive:?} ignored (not in a {dim}D continuum model)"
        ));
    }
    active.into_iter().map(|d| d - 1).collect()
}

/// How a section's elements get their material axes.
enum Axes<'a> {
    Global,
    Fixed(Orientation),
    PerElement {
        table: HashMap<usize, Orientation>,
        default: Option<Orientation>,
        rotation: Option<(usize, f64)>,
        name: &'a str,
        loc: &'a Loc,
    },
}

impl Axes<'_> {
    fn of(&self, e: usize, label: u64) -> Result<Option<Orientation>, DeckError> {
        match self {
            Axes::Global => Ok(None),
            Axes::Fixed(o) => Ok(Some(*o)),
            Axes::PerElement {
                table,
                default,
                rotation,
                name,
                loc,
            } => {
                let o = table
                    .get(&e)
                    .or(default.as_ref())
                    .ok_or_else(|| DeckError::Invalid {
                        file: loc.path(),
                        line: loc.line,
                        what: format!("distribution {name}"),
                        expected: format!(
                            "an entry for element {label} or a default line (empty label)"
                        ),
                    })?;
                Ok(Some(match rotation {
                    Some((axis, angle)) => rotate(o, *axis, *angle),
                    None => *o,
                }))
            }
        }
    }
}

/// Rotates material axes by `angle` degrees (right-handed) about local axis `axis` (0-2),
/// as the second data line of Abaqus `*ORIENTATION` does.
pub(crate) fn rotate(o: &Orientation, axis: usize, angle: f64) -> Orientation {
    let e = |r: usize| [o.axes[(r, 0)], o.axes[(r, 1)], o.axes[(r, 2)]];
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let (s, c) = angle.to_radians().sin_cos();
    let (ei, ej) = (e(i), e(j));
    let new_i: [f64; 3] = std::array::from_fn(|k| c * ei[k] + s * ej[k]);
    let new_j: [f64; 3] = std::array::from_fn(|k| -s * ei[k] + c * ej[k]);
    let mut axes = [e(0), e(1), e(2)];
    axes[i] = new_i;
    axes[j] = new_j;
    Orientation::rectangular(axes[0], axes[1]).unwrap_or(*o)
}
