//! The registrations `face match` tries in turn: the given one, five times stiffer, then
//! without the finest lattices; never an empty lattice list.

use maxillo_face::patient::PatientOptions;

#[test]
fn escalation_stiffens_then_coarsens() {
    let base = PatientOptions::default();
    let tries = base.escalation();
    let spacings: Vec<usize> = tries
        .iter()
        .map(|o| o.registration.elastic.spacings.len())
        .collect();
    assert_eq!(spacings, [4, 4, 3, 2]);
    assert_eq!(tries[0], base);
    for (a, b) in base
        .registration
        .elastic
        .lambda
        .iter()
        .zip(&tries[1].registration.elastic.lambda)
    {
        assert_eq!(*b, 5.0 * a);
    }
    let mut one = base.clone();
    one.registration.elastic.spacings.truncate(1);
    one.registration.elastic.lambda.truncate(1);
    assert!(one
        .escalation()
        .iter()
        .all(|o| !o.registration.elastic.spacings.is_empty()));
}
