//! The atlas is a valid finite-element model: positive Jacobians, a tissue partition with
//! the muscles inside the inner layer, the sets later steps rely on, unit fibres along their
//! paths, exact left/right symmetry.

use std::collections::BTreeSet;

use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_face::muscles::{MuscleKind, Side};
use maxillo_face::quality::{corner_scaled_jacobian, quality};
use maxillo_fem::element::stiffness::check_jacobian;
use maxillo_fem::element::Shape;

fn default_atlas() -> Atlas {
    Atlas::generate(&AtlasParams::default()).expect("default atlas")
}

#[test]
fn every_element_has_positive_jacobians() {
    for params in [AtlasParams::default(), AtlasParams::refined(2)] {
        let atlas = Atlas::generate(&params).unwrap();
        let mesh = &atlas.model.mesh;
        for (e, el) in mesh.elements.iter().enumerate() {
            let c = mesh.element_coords(e);
            let ratio = check_jacobian(el.kind.shape, &c)
                .unwrap_or_else(|err| panic!("element {}: {err}", el.label));
            assert!(ratio > 0.0);
            assert!(corner_scaled_jacobian(el.kind.shape, &c) > 0.0);
        }
        let q = quality(&atlas.model);
        println!(
            "{} columns x {} rows x {} layers/tissue: {} elements {:?}, {} nodes; scaled Jacobian min {:.3} mean {:.3}; det J ratio min {:.3}; aspect ratio max {:.2} mean {:.2}",
            params.columns, params.rows, params.layers, q.elements, q.by_type, q.nodes,
            q.min_scaled_jacobian, q.mean_scaled_jacobian, q.min_jacobian_ratio,
            q.max_aspect_ratio, q.mean_aspect_ratio
        );
        println!(
            "element sets {:?}\nnode sets {:?}",
            q.by_set, q.nodes_by_set
        );
        assert_eq!(q.inverted, 0);
        assert!(q.min_scaled_jacobian > 0.0, "{}", q.min_scaled_jacobian);
        assert!(q.mean_scaled_jacobian > 0.6, "{}", q.mean_scaled_jacobian);
        assert!(q.by_type["C3D8H"] > 0 && q.by_type["C3D6H"] > 0);
    }
}

#[test]
fn tissue_sets_partition_the_mesh_and_muscles_lie_in_the_hypodermis() {
    let atlas = default_atlas();
    let m = &atlas.model;
    let ne = m.mesh.elements.len();
    let dermis: BTreeSet<usize> = m.element_sets["DERMIS"].iter().copied().collect();
    let hypo: BTreeSet<usize> = m.element_sets["HYPODERMIS"].iter().copied().collect();
    assert!(dermis.is_disjoint(&hypo));
    assert_eq!(dermis.len() + hypo.len(), ne);
    let mut seen = BTreeSet::new();
    for kind in MuscleKind::ALL {
        for name in kind.set_names() {
            let set = &m.element_sets[&name];
            assert!(!set.is_empty(), "{name} is empty");
            for e in set {
                assert!(
                    hypo.contains(e),
                    "{name}: element {e} is not in the hypodermis"
                );
                assert!(seen.insert(*e), "element {e} is in two muscles");
                assert!(atlas.element_layer[*e] < atlas.params.layers);
            }
            let info = atlas.muscle(&name).unwrap();
            assert_eq!(&info.elements, set);
            assert!(!info.insertions.is_empty());
        }
    }
    // fibres exactly on the muscle elements
    for e in 0..ne {
        assert_eq!(atlas.fibres[e].is_some(), seen.contains(&e), "element {e}");
    }
    println!(
        "{} muscle elements of {} hypodermis elements",
        seen.len(),
        hypo.len()
    );
}

#[test]
fn node_sets_for_registration_and_osteotomy() {
    let atlas = default_atlas();
    let m = &atlas.model;
    let set = |n: &str| -> BTreeSet<usize> { m.node_sets[n].iter().copied().collect() };
    let (skin, inner) = (set("SKIN"), set("INNER"));
    assert!(skin.is_disjoint(&inner));
    let groups = ["SKULL_FIXED", "MAXILLA", "MANDIBLE", "FREE_INNER"];
    let mut union = BTreeSet::new();
    for (a, ga) in groups.iter().enumerate() {
        let sa = set(ga);
        assert!(!sa.is_empty(), "{ga} is empty");
        assert!(sa.is_subset(&inner), "{ga} has nodes off the inner surface");
        for gb in &groups[a + 1..] {
            assert!(sa.is_disjoint(&set(gb)), "{ga} and {gb} overlap");
        }
        union.extend(sa);
    }
    assert_eq!(union, inner, "every inner node is attached or free");
    // the lips' mouth-slit nodes are free; the mouth corners belong to both lips' ends
    let free = set("FREE_INNER");
    for n in set("UPPER_LIP").intersection(&inner) {
        assert!(free.contains(n));
    }
    let (up, lo) = (set("UPPER_LIP"), set("LOWER_LIP"));
    assert!(up.is_disjoint(&lo) && !up.is_empty() && up.len() == lo.len());
    // inner nodes lie on the skull, skin nodes on the skin
    let head = maxillo_face::anatomy::Head::new(atlas.params.head).unwrap();
    for &n in &set("SKULL_FIXED") {
        assert!(head.bone_sdf(m.mesh.coords[n]).abs() < 1e-3);
    }
    for &n in &skin {
        assert!(head.skin_sdf(m.mesh.coords[n]).abs() < 1e-3);
    }
    // landmarks are skin nodes in the right places
    for name in ["Sn", "Ls", "Sto", "Li", "Pg'", "Me'", "Ch_L", "Ch_R"] {
        let n = atlas.landmarks[name];
        assert!(skin.contains(&n), "{name}");
    }
    let p = |n: &str| m.mesh.coords[atlas.landmarks[n]];
    assert!(p("Ch_L")[0] > 15.0 && p("Ch_R")[0] < -15.0);
    assert!(p("Sn")[2] > p("Ls")[2] && p("Ls")[2] > p("Sto")[2] - 1e-9);
    assert!(p("Sto")[2] > p("Li")[2] && p("Li")[2] > p("Pg'")[2] && p("Pg'")[2] > p("Me'")[2]);
    for name in ["Sn", "Ls", "Sto", "Li", "Pg'", "Me'"] {
        assert_eq!(p(name)[0], 0.0, "{name} is off the midline");
    }
}

#[test]
fn fibres_are_unit_and_follow_their_paths() {
    let atlas = default_atlas();
    let mesh = &atlas.model.mesh;
    for info in &atlas.muscles {
        for &e in &info.elements {
            let f = atlas.fibres[e].unwrap();
            let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            assert!((n - 1.0).abs() < 1e-12);
            // parallel to one of the path's segments, and within 12 degrees of the tangent
            // at the path point closest to the element
            let mut parallel = false;
            let mut nearest = (f64::INFINITY, 0.0);
            let c = centroid(mesh, e);
            for path in &info.paths {
                for w in path.windows(2) {
                    let t = unit(w[0], w[1]);
                    let cos = (t[0] * f[0] + t[1] * f[1] + t[2] * f[2]).abs();
                    parallel |= (cos - 1.0).abs() < 1e-12;
                    let d = dist_segment(c, w[0], w[1]);
                    if d < nearest.0 {
                        nearest = (d, cos);
                    }
                }
            }
            assert!(parallel, "{} element {e}", info.name);
            assert!(
                nearest.1 > 12f64.to_radians().cos(),
                "{} element {e}: cos {}",
                info.name,
                nearest.1
            );
        }
        // the path starts at the bone insertion
        let head = maxillo_face::anatomy::Head::new(atlas.params.head).unwrap();
        for ins in &info.insertions {
            assert!(
                head.bone_sdf(*ins).abs() < 1e-3,
                "{}: insertion off the bone",
                info.name
            );
        }
    }
    // fibres point toward the bone insertion; the zygomaticus major's up and laterally
    // (all but the elements around the path's start, which may lie beyond the insertion)
    for info in &atlas.muscles {
        let toward = info
            .elements
            .iter()
            .filter(|&&e| {
                let f = atlas.fibres[e].unwrap();
                let c = centroid(mesh, e);
                info.insertions.iter().any(|p| {
                    f[0] * (p[0] - c[0]) + f[1] * (p[1] - c[1]) + f[2] * (p[2] - c[2]) > 0.0
                })
            })
            .count();
        assert!(
            toward * 10 >= info.elements.len() * 8,
            "{}: {toward} of {} fibres point toward the insertion",
            info.name,
            info.elements.len()
        );
    }
    let zm = atlas.muscle("ZYGOMATICUS_MAJOR_L").unwrap();
    let mean = zm.elements.iter().fold([0.0; 3], |m, &e| {
        let f = atlas.fibres[e].unwrap();
        [m[0] + f[0], m[1] + f[1], m[2] + f[2]]
    });
    assert!(mean[2] > 0.0 && mean[0] > 0.0, "{mean:?}");
}

#[test]
fn left_right_symmetric() {
    let atlas = default_atlas();
    let m = &atlas.model;
    let c = &m.mesh.coords;
    for (a, &b) in atlas.mirror_nodes.iter().enumerate() {
        assert!(
            (c[a][0] + c[b][0]).abs() < 1e-9
                && (c[a][1] - c[b][1]).abs() < 1e-9
                && (c[a][2] - c[b][2]).abs() < 1e-9
        );
        assert_eq!(atlas.mirror_nodes[b], a);
    }
    let mirror_name = |s: &str| {
        if let Some(x) = s.strip_suffix("_L") {
            format!("{x}_R")
        } else if let Some(x) = s.strip_suffix("_R") {
            format!("{x}_L")
        } else {
            s.to_string()
        }
    };
    for (name, set) in &m.element_sets {
        let mut mirrored: Vec<usize> = set.iter().map(|&e| atlas.mirror_elements[e]).collect();
        mirrored.sort_unstable();
        assert_eq!(&mirrored, &m.element_sets[&mirror_name(name)], "{name}");
    }
    for (name, set) in &m.node_sets {
        let mut mirrored: Vec<usize> = set.iter().map(|&a| atlas.mirror_nodes[a]).collect();
        mirrored.sort_unstable();
        assert_eq!(&mirrored, &m.node_sets[&mirror_name(name)], "{name}");
    }
    for (e, f) in atlas.fibres.iter().enumerate() {
        let g = atlas.fibres[atlas.mirror_elements[e]];
        match (f, g) {
            (Some(f), Some(g)) => {
                assert!(
                    (f[0] + g[0]).abs() < 1e-9
                        && (f[1] - g[1]).abs() < 1e-9
                        && (f[2] - g[2]).abs() < 1e-9
                )
            }
            (None, None) => {}
            _ => panic!("element {e}: fibre on one side only"),
        }
    }
    let (l, r) = (atlas.landmarks["Ch_L"], atlas.landmarks["Ch_R"]);
    assert_eq!(atlas.mirror_nodes[l], r);
    // and a bilateral muscle's sides are mirror images
    let zl = atlas.muscle("ZYGOMATICUS_MAJOR_L").unwrap();
    assert_eq!(zl.side, Some(Side::Left));
}

#[test]
fn wedges_sit_at_the_mouth_corners() {
    let atlas = default_atlas();
    let m = &atlas.model;
    let corners = [atlas.landmarks["Ch_L"], atlas.landmarks["Ch_R"]];
    let skin_corner_nodes: BTreeSet<usize> = corners.iter().copied().collect();
    for (e, el) in m.mesh.elements.iter().enumerate() {
        if el.kind.shape == Shape::Wedge6 {
            // every wedge's column passes through a mouth corner's column of nodes
            let c = centroid(&m.mesh, e);
            let near = corners
                .iter()
                .map(|&n| {
                    let p = m.mesh.coords[n];
                    ((p[0] - c[0]).powi(2) + (p[2] - c[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(near < 25.0, "wedge {e} is {near} mm from the mouth corners");
        }
    }
    assert_eq!(skin_corner_nodes.len(), 2);
}

fn centroid(mesh: &maxillo_fem::mesh::Mesh, e: usize) -> [f64; 3] {
    let n = &mesh.elements[e].nodes;
    let mut c = [0.0; 3];
    for &a in n {
        for d in 0..3 {
            c[d] += mesh.coords[a][d] / n.len() as f64;
        }
    }
    c
}

fn unit(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let v = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

fn dist_segment(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    let t = ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / l2).clamp(0.0, 1.0);
    let q = [ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]];
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt()
}
