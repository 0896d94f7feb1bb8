//! The finite-strain twin of a patient deck, for large deformation.
//!
//! A deck from `face match` keeps the atlas's elements and materials, so its twin is the
//! atlas's ([`Atlas::finite_strain_model`]) on the deck's nodes. A user may have changed
//! the deck's constants (say a stiffer dermis): the twin then follows the deck, so the
//! linear and the nonlinear solve stay two analyses of one material.
//! - an isotropic `*ELASTIC` material (the dermis, the hypodermis) becomes neo-Hookean
//!   with the deck's `E` and `nu` (`C10 = mu / 2`, `D1 = 2 / kappa`);
//! - a muscle's transversely isotropic `*ELASTIC, TYPE=ENGINEERING CONSTANTS`
//!   (`E1` along the fibre, `E2 = E3` across) becomes the hyperelastic muscle law with a
//!   matrix of `E2` stiffened along the fibre to `E1` ([`MuscleParameters::from_moduli`]
//!   at full activation), about the element's atlas fibre.
//!
//! Anything else (another element's material than the atlas's, an anisotropic skin, an
//! orthotropic muscle) has no twin: the reason is kept and a nonlinear solve names it.

use std::collections::HashMap;

use maxillo_fem::material::hyperelastic::{HyperelasticLaw, NeoHooke};
use maxillo_fem::material::muscle::{MuscleParameters, TransverselyIsotropicMuscle};
use maxillo_fem::material::{LinearElastic, Material};
use maxillo_fem::model::Model;

use crate::atlas::Atlas;

/// The twin of `deck` (the atlas's numbering, checked by the caller), or why there is
/// none.
pub(super) fn patient_twin(atlas: &Atlas, deck: &Model) -> Result<Model, String> {
    let mut finite = atlas.finite_strain_model().map_err(|e| e.to_string())?;
    let generic = &atlas.model;
    let name_of = |m: &Model, e: usize| m.materials[m.sections[e].material].name.clone();
    // a deck read back lists its elements by type: match them by label
    let by_label: HashMap<u64, usize> = deck
        .mesh
        .elements
        .iter()
        .enumerate()
        .map(|(i, el)| (el.label, i))
        .collect();
    for (e, el) in generic.mesh.elements.iter().enumerate() {
        let Some(&d) = by_label.get(&el.label) else {
            return Err(format!(
                "element {} of the atlas is not in the deck",
                el.label
            ));
        };
        let (ours, theirs) = (name_of(deck, d), name_of(generic, e));
        if !ours.eq_ignore_ascii_case(&theirs) {
            return Err(format!(
                "element {} has material {ours} in the deck and {theirs} in the atlas, whose finite-strain laws follow the atlas's element materials",
                el.label
            ));
        }
    }
    for (m, atlas_material) in generic.materials.iter().enumerate() {
        let Some(ours) = deck
            .materials
            .iter()
            .find(|d| d.name.eq_ignore_ascii_case(&atlas_material.name))
        else {
            continue;
        };
        if ours.elastic == atlas_material.elastic {
            continue;
        }
        let elements: Vec<usize> = (0..generic.mesh.elements.len())
            .filter(|&e| generic.sections[e].material == m)
            .collect();
        match (&atlas_material.elastic, &ours.elastic) {
            (
                Some(LinearElastic::Isotropic { .. }),
                Some(LinearElastic::Isotropic { young, poisson }),
            ) => {
                let law = NeoHooke::from_young_poisson(&ours.name, *young, *poisson)
                    .map_err(|e| e.to_string())?;
                for &e in &elements {
                    let twin = &mut finite.materials[finite.sections[e].material];
                    twin.elastic = ours.elastic;
                    twin.hyperelastic = Some(HyperelasticLaw::NeoHooke(law));
                }
            }
            (Some(LinearElastic::EngineeringConstants { .. }), Some(elastic)) => {
                let parameters = muscle_parameters(ours, elastic)?;
                for &e in &elements {
                    let Some(fibre) = atlas.fibres[e] else {
                        continue;
                    };
                    let twin = &mut finite.materials[finite.sections[e].material];
                    let law =
                        TransverselyIsotropicMuscle::new(&twin.name, parameters, fibre, 1.0)
                            .map_err(|e| e.to_string())?;
                    twin.elastic = ours.elastic;
                    twin.hyperelastic = Some(HyperelasticLaw::Muscle(law));
                }
            }
            _ => {
                return Err(format!(
                    "material {} of the deck is not of the atlas's kind (isotropic skin, transversely isotropic muscle), so it has no finite-strain law",
                    ours.name
                ))
            }
        }
    }
    Ok(finite)
}

/// The hyperelastic muscle whose small-strain limit is the transversely isotropic
/// `elastic` (`E1` along the fibre, `E2 = E3`, `nu12 = nu13`).
fn muscle_parameters(
    material: &Material,
    elastic: &LinearElastic,
) -> Result<MuscleParameters, String> {
    let not = || {
        format!(
            "material {} of the deck is not transversely isotropic about its fibre (E2 = E3, nu12 = nu13, E1 >= E2), so it has no finite-strain muscle law",
            material.name
        )
    };
    let LinearElastic::EngineeringConstants { e, nu12, nu13, .. } = elastic else {
        return Err(not());
    };
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    if !(same(e[1], e[2]) && same(*nu12, *nu13) && e[0] >= e[1]) {
        return Err(not());
    }
    let p = MuscleParameters::from_moduli(e[1], e[0], *nu12);
    p.validate(&material.name).map_err(|e| e.to_string())?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atlas::AtlasParams;

    fn atlas() -> Atlas {
        Atlas::generate(&AtlasParams::default()).unwrap()
    }

    fn set_young(deck: &mut Model, name: &str, young: f64) {
        let m = deck.materials.iter_mut().find(|m| m.name == name).unwrap();
        m.elastic = Some(LinearElastic::Isotropic {
            young,
            poisson: 0.49,
        });
    }

    #[test]
    fn an_unchanged_deck_has_the_atlas_twin() {
        let a = atlas();
        let twin = patient_twin(&a, &a.model).unwrap();
        assert_eq!(twin, a.finite_strain_model().unwrap());
    }

    #[test]
    fn a_changed_skin_changes_its_neo_hookean_law() {
        let a = atlas();
        let mut deck = a.model.clone();
        set_young(&mut deck, "DERMIS", 0.035);
        let twin = patient_twin(&a, &deck).unwrap();
        let dermis = a.model.element_sets["DERMIS"]
            .iter()
            .find(|&&e| a.model.sections[e].material == 0)
            .copied()
            .unwrap();
        let law = &twin.materials[twin.sections[dermis].material];
        let expected = NeoHooke::from_young_poisson("DERMIS", 0.035, 0.49).unwrap();
        assert_eq!(law.hyperelastic, Some(HyperelasticLaw::NeoHooke(expected)));
        // the hypodermis keeps the atlas's
        let generic = a.finite_strain_model().unwrap();
        let h = generic
            .materials
            .iter()
            .find(|m| m.name == "HYPODERMIS")
            .unwrap();
        assert!(twin.materials.contains(h));
    }

    #[test]
    fn a_changed_muscle_gets_its_fibre_stiffness() {
        let a = atlas();
        let mut deck = a.model.clone();
        let info = &a.muscles[0];
        let law = crate::tissue::linear_muscle(&info.name, 0.5).unwrap();
        deck.materials[info.material].elastic = Some(law.engineering_constants());
        let twin = patient_twin(&a, &deck).unwrap();
        let e = info.elements[0];
        let Some(HyperelasticLaw::Muscle(m)) =
            &twin.materials[twin.sections[e].material].hyperelastic
        else {
            panic!("no muscle law");
        };
        // linearised along the fibre: the deck's E1
        let expected = MuscleParameters::from_moduli(
            crate::tissue::MUSCLE_E_REST,
            law.fibre_modulus(),
            crate::tissue::MUSCLE_POISSON,
        );
        let want = TransverselyIsotropicMuscle::new(
            &m_name(&twin, e),
            expected,
            a.fibres[e].unwrap(),
            1.0,
        )
        .unwrap();
        assert_eq!(m, &want);
    }

    fn m_name(twin: &Model, e: usize) -> String {
        twin.materials[twin.sections[e].material].name.clone()
    }

    #[test]
    fn other_element_materials_or_kinds_have_no_twin() {
        let a = atlas();
        let mut deck = a.model.clone();
        let e = a.model.element_sets["DERMIS"][0];
        deck.sections[e].material = 1;
        deck.mesh.elements.reverse();
        deck.sections.reverse();
        let e = deck.mesh.elements.len() - 1 - e;
        let why = patient_twin(&a, &deck).unwrap_err();
        assert!(
            why.contains(&format!("element {}", deck.mesh.elements[e].label)),
            "{why}"
        );
        let mut deck = a.model.clone();
        deck.materials[0].elastic = Some(LinearElastic::Orthotropic { d: [1.0; 9] });
        let why = patient_twin(&a, &deck).unwrap_err();
        assert!(why.contains("material DERMIS"), "{why}");
        let mut deck = a.model.clone();
        set_young(&mut deck, "DERMIS", -1.0);
        assert!(patient_twin(&a, &deck).is_err());
    }
}
