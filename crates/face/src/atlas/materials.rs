//! The atlas's materials: passive skin in both layers and one material per muscle part
//! (Payan et al.'s linear muscle at its activation), the sections with their fibre axes,
//! and the finite-strain laws for large deformation.

use std::collections::{BTreeMap, BTreeSet};

use maxillo_fem::material::hyperelastic::{HyperelasticLaw, NeoHooke};
use maxillo_fem::material::muscle::TransverselyIsotropicMuscle;
use maxillo_fem::material::{LinearElastic, Material, Orientation};
use maxillo_fem::mesh::Mesh;
use maxillo_fem::model::{ElementSection, Model};

use super::muscles::MuscleDef;
use super::{Atlas, AtlasError, SKIN_POISSON, SKIN_YOUNG};
use crate::muscles::MuscleInfo;

/// Materials, sections and element sets of the atlas, and each muscle part's record.
pub(super) struct Tissues {
    pub materials: Vec<Material>,
    pub sections: Vec<ElementSection>,
    pub element_sets: BTreeMap<String, Vec<usize>>,
    pub infos: Vec<MuscleInfo>,
}

/// Materials: 0 dermis, 1 hypodermis, 2.. one per muscle part.
pub(super) fn tissues(
    mesh: &Mesh,
    defs: &[MuscleDef],
    inner_layer: &[bool],
    muscle_of: &[Option<usize>],
    fibres: &[Option<[f64; 3]>],
) -> Result<Tissues, AtlasError> {
    let mut materials = vec![material_iso("DERMIS")?, material_iso("HYPODERMIS")?];
    let mut infos = Vec::new();
    for d in defs {
        let law = crate::tissue::linear_muscle(&d.name, 0.0).map_err(AtlasError::Material)?;
        let mut mat = Material::new(&format!("MUSCLE_{}", d.name));
        mat.elastic = Some(law.engineering_constants());
        infos.push(MuscleInfo {
            name: d.name.clone(),
            kind: d.kind,
            side: d.side,
            elements: Vec::new(),
            nodes: Vec::new(),
            insertions: d.insertions.clone(),
            paths: d.paths.clone(),
            material: materials.len(),
            activation: 0.0,
        });
        materials.push(mat);
    }
    let mut element_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut sections = Vec::with_capacity(mesh.elements.len());
    for e in 0..mesh.elements.len() {
        let tissue = if inner_layer[e] {
            "HYPODERMIS"
        } else {
            "DERMIS"
        };
        element_sets.entry(tissue.to_string()).or_default().push(e);
        let (material, orientation) = match (muscle_of[e], fibres[e]) {
            (Some(mi), Some(f)) => {
                infos[mi].elements.push(e);
                (infos[mi].material, Orientation::from_fibre(f))
            }
            _ => (usize::from(inner_layer[e]), None),
        };
        sections.push(ElementSection {
            material,
            orientation,
            thickness: 1.0,
        });
    }
    for info in &mut infos {
        let mut nodes: BTreeSet<usize> = BTreeSet::new();
        for &e in &info.elements {
            nodes.extend(mesh.elements[e].nodes.iter().copied());
        }
        info.nodes = nodes.into_iter().collect();
        element_sets.insert(info.name.clone(), info.elements.clone());
    }
    Ok(Tissues {
        materials,
        sections,
        element_sets,
        infos,
    })
}

impl Atlas {
    /// The model with finite-strain laws, for large deformation: passive skin (dermis,
    /// hypodermis) neo-Hookean with the model's linear `E` and `nu` (`C10 = mu / 2`,
    /// `D1 = 2 / kappa`), and every muscle element its own material, the hyperelastic
    /// [`TransverselyIsotropicMuscle`] ([`crate::tissue::muscle_parameters`]: a neo-Hookean matrix
    /// of 6.2 kPa, nu = 0.49, stiffened along the element's fibre by the muscle's
    /// activation to 110 kPa at full activation). Linearised at rest these are the linear
    /// laws (exactly at activation 0 and 1, within 8 % in between); the `*ELASTIC`
    /// constants are kept. Mesh, sets and steps are the atlas's.
    ///
    /// # Errors
    /// [`AtlasError::MuscleInput`] for a muscle activation out of range (not reachable
    /// through [`Atlas::set_activation`]).
    pub fn finite_strain_model(&self) -> Result<Model, AtlasError> {
        let mut model = self.model.clone();
        for name in ["DERMIS", "HYPODERMIS"] {
            let Some(mat) = model.materials.iter_mut().find(|m| m.name == name) else {
                continue;
            };
            let (young, poisson) = match mat.elastic {
                Some(LinearElastic::Isotropic { young, poisson }) => (young, poisson),
                _ => (SKIN_YOUNG, SKIN_POISSON),
            };
            let law =
                NeoHooke::from_young_poisson(name, young, poisson).map_err(AtlasError::Material)?;
            mat.hyperelastic = Some(HyperelasticLaw::NeoHooke(law));
        }
        for info in &self.muscles {
            let bad = |_| AtlasError::MuscleInput {
                muscle: info.name.clone(),
                what: "activation",
                value: info.activation,
                expected: "0 <= activation <= 1",
            };
            for &e in &info.elements {
                let Some(fibre) = self.fibres[e] else {
                    continue;
                };
                let name = format!("MUSCLE_{}_{}", info.name, model.mesh.elements[e].label);
                let law = TransverselyIsotropicMuscle::new(
                    &name,
                    crate::tissue::muscle_parameters(),
                    fibre,
                    info.activation,
                )
                .map_err(bad)?;
                let mut mat = self.model.materials[info.material].clone();
                mat.name = name;
                mat.hyperelastic = Some(HyperelasticLaw::Muscle(law));
                model.sections[e].material = model.materials.len();
                model.materials.push(mat);
            }
        }
        Ok(model)
    }
}

fn material_iso(name: &str) -> Result<Material, AtlasError> {
    Material::isotropic(name, SKIN_YOUNG, SKIN_POISSON).map_err(AtlasError::Material)
}
