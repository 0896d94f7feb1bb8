//! A complete analysis model: mesh, materials resolved per element, sets and steps.
//!
//! The model is what a deck describes, in engine terms: 0-based node and element indices,
//! 0-based degrees of freedom, every element's material and orientation resolved.
//! Boundary conditions and loads are stored per step in full (the Abaqus rule that they
//! carry over from one step to the next is applied by whoever builds the model).

use std::collections::BTreeMap;

use crate::material::{Material, Orientation};
use crate::mesh::Mesh;

/// A prescribed displacement: `u[node][dof] = value` (dof 0-based: 0 = x, 1 = y, 2 = z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prescribed {
    pub node: usize,
    pub dof: usize,
    pub value: f64,
}

/// A concentrated nodal force component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodalLoad {
    pub node: usize,
    pub dof: usize,
    pub value: f64,
}

/// A uniform pressure on one element face (Abaqus `Pn`, face 0-based here). Positive pressure
/// pushes against the outward normal, as in Abaqus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacePressure {
    pub element: usize,
    pub face: usize,
    pub magnitude: f64,
}

/// A body force per unit mass `g * direction` on one element (Abaqus `GRAV`); needs the
/// element's material density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gravity {
    pub element: usize,
    pub magnitude: f64,
    pub direction: [f64; 3],
}

/// Load incrementation of a static step, as on Abaqus `*STATIC`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incrementation {
    pub initial: f64,
    pub total: f64,
    pub minimum: f64,
    pub maximum: f64,
    /// `DIRECT`: fixed increments of size `initial`, no cutback.
    pub direct: bool,
}

impl Default for Incrementation {
    fn default() -> Self {
        Incrementation {
            initial: 1.0,
            total: 1.0,
            minimum: 1e-5,
            maximum: 1.0,
            direct: false,
        }
    }
}

/// What a step computes.
#[derive(Clone, Debug, PartialEq)]
pub enum Procedure {
    /// `*STATIC`.
    Static(Incrementation),
}

/// One analysis step with its complete set of boundary conditions and loads.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub name: String,
    pub procedure: Procedure,
    /// `*STEP, NLGEOM`: large deformation.
    pub nlgeom: bool,
    pub prescribed: Vec<Prescribed>,
    pub nodal_loads: Vec<NodalLoad>,
    pub pressures: Vec<FacePressure>,
    pub gravity: Vec<Gravity>,
}

impl Step {
    /// An empty static step.
    pub fn new_static(name: &str) -> Self {
        Step {
            name: name.to_string(),
            procedure: Procedure::Static(Incrementation::default()),
            nlgeom: false,
            prescribed: Vec::new(),
            nodal_loads: Vec::new(),
            pressures: Vec::new(),
            gravity: Vec::new(),
        }
    }
}

/// Per-element section data.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementSection {
    /// Index into [`Model::materials`].
    pub material: usize,
    /// Material axes; `None` means the global axes.
    pub orientation: Option<Orientation>,
    /// Out-of-plane thickness of plane elements (1 when not given); ignored for solids.
    pub thickness: f64,
}

/// The whole analysis model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Model {
    pub heading: String,
    pub mesh: Mesh,
    pub materials: Vec<Material>,
    /// One entry per element of `mesh`.
    pub sections: Vec<ElementSection>,
    /// Node sets by upper-case name (0-based node indices, sorted, unique).
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Element sets by upper-case name (0-based element indices, sorted, unique).
    pub element_sets: BTreeMap<String, Vec<usize>>,
    pub steps: Vec<Step>,
}

impl Model {
    /// Degrees of freedom per node: 2 for a plane model, 3 otherwise.
    pub fn dofs_per_node(&self) -> usize {
        self.mesh.dim()
    }

    /// The material of element `e`.
    pub fn material_of(&self, e: usize) -> &Material {
        &self.materials[self.sections[e].material]
    }
}
