//! A model built in code is checked before any solver indexes it: each broken invariant is
//! a typed error naming the entity, never a panic.

use maxillo_fem::check::ModelError;
use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::Material;
use maxillo_fem::model::{ElementSection, Model, NodalLoad, Prescribed, Step};
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::SolveError;

/// A clamped 2 x 1 x 1 block of C3D8 with a tip load: valid.
fn good() -> Model {
    let kind = ElementType::from_abaqus("C3D8").unwrap();
    let mesh = generate::block(kind, [2, 1, 1], [2.0, 1.0, 1.0]);
    let ne = mesh.elements.len();
    let mut step = Step::new_static("LOAD");
    for (n, x) in mesh.coords.iter().enumerate() {
        if x[0] == 0.0 {
            for dof in 0..3 {
                step.prescribed.push(Prescribed {
                    node: n,
                    dof,
                    value: 0.0,
                });
            }
        } else if x[0] == 2.0 {
            step.nodal_loads.push(NodalLoad {
                node: n,
                dof: 2,
                value: -1.0,
            });
        }
    }
    Model {
        mesh,
        materials: vec![Material::isotropic("M", 1000.0, 0.3).unwrap()],
        sections: vec![
            ElementSection {
                material: 0,
                orientation: None,
                thickness: 1.0
            };
            ne
        ],
        steps: vec![step],
        ..Default::default()
    }
}

fn error_of(model: &Model) -> ModelError {
    let step = model.steps[0].clone();
    match solve_static(model, &step, &Options::default()) {
        Err(SolveError::Model(e)) => e,
        other => panic!("expected a model error, got {other:?}"),
    }
}

#[test]
fn the_valid_model_solves() {
    let m = good();
    assert_eq!(m.check(), Ok(()));
    let step = m.steps[0].clone();
    assert!(solve_static(&m, &step, &Options::default()).is_ok());
}

#[test]
fn a_missing_node_is_named() {
    let mut m = good();
    m.mesh.elements[1].nodes[3] = 999;
    assert!(matches!(
        error_of(&m),
        ModelError::MissingNode {
            element: 2,
            node: 999,
            ..
        }
    ));
}

#[test]
fn a_wrong_node_count_is_named() {
    let mut m = good();
    m.mesh.elements[0].nodes.pop();
    let e = error_of(&m);
    assert!(
        matches!(
            e,
            ModelError::NodeCount {
                element: 1,
                found: 7,
                expected: 8,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("C3D8"));
}

#[test]
fn a_missing_material_is_named() {
    let mut m = good();
    m.sections[1].material = 3;
    assert!(matches!(
        error_of(&m),
        ModelError::MissingMaterial {
            element: 2,
            material: 3,
            materials: 1
        }
    ));
    let mut m = good();
    m.sections.pop();
    assert!(matches!(error_of(&m), ModelError::SectionCount { .. }));
}

#[test]
fn an_empty_set_is_named() {
    let mut m = good();
    m.node_sets.insert("TIP".into(), Vec::new());
    assert_eq!(
        error_of(&m),
        ModelError::EmptySet {
            kind: "node",
            name: "TIP".into()
        }
    );
    let mut m = good();
    m.element_sets.insert("ALL".into(), vec![0, 7]);
    assert!(matches!(
        error_of(&m),
        ModelError::SetIndex { index: 7, .. }
    ));
}

#[test]
fn loads_on_missing_nodes_and_non_finite_values_are_named() {
    let mut m = good();
    m.steps[0].nodal_loads[0].node = 100;
    assert!(matches!(
        error_of(&m),
        ModelError::StepNode { node: 100, .. }
    ));
    let mut m = good();
    m.steps[0].nodal_loads[0].value = f64::INFINITY;
    assert!(matches!(error_of(&m), ModelError::NonFiniteLoad { .. }));
    let mut m = good();
    m.steps[0].prescribed[0].dof = 5;
    assert!(matches!(error_of(&m), ModelError::StepDof { dof: 5, .. }));
    assert!(Model::default().check() == Err(ModelError::NoNodes));
}
