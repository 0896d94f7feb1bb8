//! The invariants of a [`Model`] that every solver relies on, checked once before any
//! indexing: a model built in code (not read from a deck) gets a typed error, never a panic.

use crate::model::Model;

/// A broken model invariant, naming the entity.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("the model has no nodes")]
    NoNodes,
    #[error("the model has no elements")]
    NoElements,
    #[error("{labels} node labels for {nodes} nodes")]
    NodeLabels { labels: usize, nodes: usize },
    #[error("node {label} has a non-finite coordinate {coords:?}")]
    NonFiniteNode { label: u64, coords: [f64; 3] },
    #[error("element {element} ({kind}) has {found} nodes, a {kind} has {expected}")]
    NodeCount {
        element: u64,
        kind: String,
        found: usize,
        expected: usize,
    },
    #[error("element {element} names node index {node}, but the model has {nodes} nodes")]
    MissingNode {
        element: u64,
        node: usize,
        nodes: usize,
    },
    #[error("element {element} names node index {node} twice")]
    RepeatedNode { element: u64, node: usize },
    #[error("{sections} sections for {elements} elements (one per element)")]
    SectionCount { sections: usize, elements: usize },
    #[error(
        "element {element} has material index {material}, but the model has {materials} materials"
    )]
    MissingMaterial {
        element: u64,
        material: usize,
        materials: usize,
    },
    #[error("{kind} set {name} is empty")]
    EmptySet { kind: &'static str, name: String },
    #[error("{kind} set {name} names index {index}, beyond the model's {count}")]
    SetIndex {
        kind: &'static str,
        name: String,
        index: usize,
        count: usize,
    },
    #[error("step {step}: {what} names node index {node}, but the model has {nodes} nodes")]
    StepNode {
        step: String,
        what: &'static str,
        node: usize,
        nodes: usize,
    },
    #[error("step {step}: {what} names dof {dof}; nodes of this model have {dofs}")]
    StepDof {
        step: String,
        what: &'static str,
        dof: usize,
        dofs: usize,
    },
    #[error("step {step}: {what} names element index {element}, but the model has {elements}")]
    StepElement {
        step: String,
        what: &'static str,
        element: usize,
        elements: usize,
    },
    #[error("step {step}: {what} has the non-finite value {value}")]
    NonFiniteLoad {
        step: String,
        what: &'static str,
        value: f64,
    },
}

impl Model {
    /// Checks every index and count the solvers use: nodes of elements exist and match the
    /// element type, one section per element with an existing material, sets are non-empty
    /// and in range, loads and boundary conditions name existing nodes, dofs and elements
    /// with finite values.
    ///
    /// # Errors
    /// The first [`ModelError`] found.
    pub fn check(&self) -> Result<(), ModelError> {
        let mesh = &self.mesh;
        let (nn, ne) = (mesh.num_nodes(), mesh.elements.len());
        if nn == 0 {
            return Err(ModelError::NoNodes);
        }
        if ne == 0 {
            return Err(ModelError::NoElements);
        }
        if mesh.node_labels.len() != nn {
            return Err(ModelError::NodeLabels {
                labels: mesh.node_labels.len(),
                nodes: nn,
            });
        }
        for (c, &label) in mesh.coords.iter().zip(&mesh.node_labels) {
            if !c.iter().all(|x| x.is_finite()) {
                return Err(ModelError::NonFiniteNode { label, coords: *c });
            }
        }
        self.check_elements()?;
        for (kind, sets, count) in [
            ("node", &self.node_sets, nn),
            ("element", &self.element_sets, ne),
        ] {
            for (name, members) in sets {
                if members.is_empty() {
                    return Err(ModelError::EmptySet {
                        kind,
                        name: name.clone(),
                    });
                }
                if let Some(&index) = members.iter().find(|&&i| i >= count) {
                    return Err(ModelError::SetIndex {
                        kind,
                        name: name.clone(),
                        index,
                        count,
                    });
                }
            }
        }
        self.check_steps()
    }

    fn check_elements(&self) -> Result<(), ModelError> {
        let (nn, ne) = (self.mesh.num_nodes(), self.mesh.elements.len());
        if self.sections.len() != ne {
            return Err(ModelError::SectionCount {
                sections: self.sections.len(),
                elements: ne,
            });
        }
        for (el, sec) in self.mesh.elements.iter().zip(&self.sections) {
            let expected = el.kind.shape.nodes();
            if el.nodes.len() != expected {
                return Err(ModelError::NodeCount {
                    element: el.label,
                    kind: el.kind.name(),
                    found: el.nodes.len(),
                    expected,
                });
            }
            for (k, &n) in el.nodes.iter().enumerate() {
                if n >= nn {
                    return Err(ModelError::MissingNode {
                        element: el.label,
                        node: n,
                        nodes: nn,
                    });
                }
                if el.nodes[..k].contains(&n) {
                    return Err(ModelError::RepeatedNode {
                        element: el.label,
                        node: n,
                    });
                }
            }
            if sec.material >= self.materials.len() {
                return Err(ModelError::MissingMaterial {
                    element: el.label,
                    material: sec.material,
                    materials: self.materials.len(),
                });
            }
        }
        Ok(())
    }

    fn check_steps(&self) -> Result<(), ModelError> {
        let (nn, ne, dpn) = (
            self.mesh.num_nodes(),
            self.mesh.elements.len(),
            self.dofs_per_node(),
        );
        for step in &self.steps {
            let nodal = step
                .prescribed
                .iter()
                .map(|p| ("a boundary condition", p.node, p.dof, p.value))
                .chain(
                    step.nodal_loads
                        .iter()
                        .map(|l| ("a concentrated load", l.node, l.dof, l.value)),
                );
            for (what, node, dof, value) in nodal {
                let step = step.name.clone();
                if node >= nn {
                    return Err(ModelError::StepNode {
                        step,
                        what,
                        node,
                        nodes: nn,
                    });
                }
                if dof >= dpn {
                    return Err(ModelError::StepDof {
                        step,
                        what,
                        dof,
                        dofs: dpn,
                    });
                }
                if !value.is_finite() {
                    return Err(ModelError::NonFiniteLoad { step, what, value });
                }
            }
            let elemental = step
                .pressures
                .iter()
                .map(|p| ("a face pressure", p.element, p.magnitude))
                .chain(
                    step.gravity
                        .iter()
                        .map(|g| ("a gravity load", g.element, g.magnitude)),
                );
            for (what, element, value) in elemental {
                let step = step.name.clone();
                if element >= ne {
                    return Err(ModelError::StepElement {
                        step,
                        what,
                        element,
                        elements: ne,
                    });
                }
                if !value.is_finite() {
                    return Err(ModelError::NonFiniteLoad { step, what, value });
                }
            }
        }
        Ok(())
    }
}
