//! Deck syntax and semantics: continuation lines, comments, case, GENERATE, INCLUDE, steps,
//! orientations.

use maxillo_fem::element::Shape;
use maxillo_fem::material::LinearElastic;
use maxillo_fem::model::Procedure;
use maxillo_io::deck::{parse_str, read, Deck};

/// One unit C3D8 cube (nodes 1-8) with a material and section; `extra` is appended.
fn cube(extra: &str) -> String {
    format!(
        "*NODE, NSET=NALL
1, 0, 0, 0
2, 1, 0, 0
3, 1, 1, 0
4, 0, 1, 0
5, 0, 0, 1
6, 1, 0, 1
7, 1, 1, 1
8, 0, 1, 1
*ELEMENT, TYPE=C3D8, ELSET=EALL
1, 1, 2, 3, 4, 5, 6, 7, 8
*NSET, NSET=BOTTOM
1, 2, 3, 4
*NSET, NSET=TOP
5, 6, 7, 8
*MATERIAL, NAME=M
*ELASTIC
100, 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=M
{extra}"
    )
}

fn parse(text: &str) -> Deck {
    parse_str(text, "deck.inp").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn comments_blank_lines_case_and_spaces() {
    let text = "** a comment\n\n*node , nset = all\n  1 , 0.5, 1.E3, 2d-1 \n\n** another\n2,1\n\
                *Element,Type=cpe3 , elset = ea\n1,1,2,2\n*material,name=Soft\n*elastic\n1.0,0.25\n\
                *solid section , elset=Ea, material=SOFT\n0.5\n";
    let d = parse(text);
    let m = &d.model;
    assert_eq!(m.mesh.coords[0], [0.5, 1000.0, 0.0]);
    assert_eq!(m.mesh.coords[1], [1.0, 0.0, 0.0]);
    assert_eq!(m.node_sets["ALL"], vec![0, 1]);
    assert_eq!(m.element_sets["EA"], vec![0]);
    assert_eq!(m.sections[0].thickness, 0.5);
    assert_eq!(m.materials[0].name, "Soft");
    assert!(m.steps.is_empty());
}

#[test]
fn c3d20_continuation_lines() {
    let mut text = String::from("*NODE\n");
    for i in 1..=20 {
        text += &format!("{i}, {i}, 0, 0\n");
    }
    text +=
        "*ELEMENT, TYPE=C3D20, ELSET=E\n1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,\n\
             16, 17, 18, 19, 20\n";
    // 16 entries on the first line continue even without a trailing comma.
    text += "2, 20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6\n5, 4, 3, 2, 1\n";
    text += "*MATERIAL, NAME=M\n*ELASTIC\n1, 0.3\n*SOLID SECTION, ELSET=E, MATERIAL=M\n";
    let d = parse(&text);
    let els = &d.model.mesh.elements;
    assert_eq!(els.len(), 2);
    assert_eq!(els[0].kind.shape, Shape::Hex20);
    assert_eq!(els[0].nodes, (0..20).collect::<Vec<_>>());
    assert_eq!(els[1].nodes, (0..20).rev().collect::<Vec<_>>());
    assert_eq!(d.element_lines, vec![(0, 23), (0, 25)]);
}

#[test]
fn keyword_line_continuation() {
    let d = parse(&cube("*STEP,\nNLGEOM=YES, INC=50\n*STATIC\n*END STEP\n"));
    assert!(d.model.steps[0].nlgeom);
}

#[test]
fn generate_and_set_references() {
    let d = parse(&cube(
        "*NSET, NSET=ODD, GENERATE\n1, 7, 2\n*NSET, NSET=BIG, GENERATE\n1, 1000000000000\n\
         *NSET, NSET=MIX\nodd, 2\n*NSET, NSET=MIX\n8\n*ELSET, ELSET=E2, GENERATE\n1, 5\n",
    ));
    let m = &d.model;
    assert_eq!(m.node_sets["ODD"], vec![0, 2, 4, 6]);
    assert_eq!(m.node_sets["BIG"], (0..8).collect::<Vec<_>>());
    assert_eq!(m.node_sets["MIX"], vec![0, 1, 2, 4, 6, 7]);
    assert_eq!(m.element_sets["E2"], vec![0]);
}

#[test]
fn include_relative_to_including_file() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("parts");
    std::fs::create_dir(&sub).unwrap();
    let main = cube("*INCLUDE, INPUT=parts/step.inp\n");
    std::fs::write(dir.path().join("main.inp"), main).unwrap();
    std::fs::write(
        sub.join("step.inp"),
        "*STEP\n*STATIC\n*INCLUDE, input=bc.inp\n*END STEP\n",
    )
    .unwrap();
    // Data lines of the including block may come from the included file.
    std::fs::write(sub.join("bc.inp"), "*BOUNDARY\n** fixed\nBOTTOM, 1, 3\n").unwrap();
    let d = read(&dir.path().join("main.inp")).unwrap();
    assert_eq!(d.files.len(), 3);
    assert_eq!(d.model.steps[0].prescribed.len(), 12);
}

#[test]
fn steps_propagate_and_op_new_replaces() {
    let d = parse(&cube(
        "*BOUNDARY\nBOTTOM, 3\n\
         *STEP, NAME=first\n*STATIC\n0.1, 1.0, 1e-6, 0.5\n*BOUNDARY\n1, 1, 2\n*CLOAD\nTOP, 3, -1\n\
         *DLOAD\nEALL, P2, 2.5\n*END STEP\n\
         *STEP\n*STATIC, DIRECT\n*BOUNDARY\nTOP, 3, 3, -0.1\n*CLOAD\n5, 3, -2\n*END STEP\n\
         *STEP\n*STATIC\n*BOUNDARY, OP=NEW\n2, 2\n*CLOAD, OP=NEW\n6, 1, 1\n*DLOAD, OP=NEW\n\
         EALL, GRAV, 9.81, 0, 0, -2\n*END STEP\n",
    ));
    let s = &d.model.steps;
    assert_eq!(s.len(), 3);
    assert_eq!(s[0].name, "first");
    assert_eq!(s[1].name, "Step-2");
    let Procedure::Static(inc) = s[0].procedure else {
        panic!("a static step")
    };
    assert_eq!(
        (inc.initial, inc.total, inc.minimum, inc.maximum),
        (0.1, 1.0, 1e-6, 0.5)
    );
    let Procedure::Static(inc) = s[1].procedure else {
        panic!("a static step")
    };
    assert!(inc.direct);
    // Step 1: model-data z on the bottom (4) + node 1 x, y.
    assert_eq!(s[0].prescribed.len(), 6);
    assert_eq!(s[0].nodal_loads.len(), 4);
    assert_eq!(s[0].pressures.len(), 1);
    assert_eq!(s[0].pressures[0].face, 1);
    // Step 2 adds the top z = -0.1 and changes node 5's load.
    assert_eq!(s[1].prescribed.len(), 10);
    assert_eq!(
        s[1].prescribed.iter().filter(|p| p.value == -0.1).count(),
        4
    );
    assert_eq!(s[1].nodal_loads.len(), 4);
    assert_eq!(
        s[1].nodal_loads.iter().find(|l| l.node == 4).unwrap().value,
        -2.0
    );
    assert_eq!(s[1].pressures.len(), 1);
    // Step 3: OP=NEW keeps only the model data and what the step gives.
    assert_eq!(s[2].prescribed.len(), 5);
    assert!(s[2].prescribed.iter().any(|p| p.node == 1 && p.dof == 1));
    assert_eq!(s[2].nodal_loads.len(), 1);
    assert!(s[2].pressures.is_empty());
    let g = &s[2].gravity[0];
    assert_eq!(
        (g.element, g.magnitude, g.direction),
        (0, 9.81, [0.0, 0.0, -1.0])
    );
}

#[test]
fn boundary_forms_and_inactive_dofs() {
    let d = parse(&cube(
        "*STEP\n*STATIC\n*BOUNDARY\n1, ENCASTRE\n2, XSYMM\n3, 1, 6\n4, 2, , 0.5\n*END STEP\n",
    ));
    let p = &d.model.steps[0].prescribed;
    assert_eq!(p.len(), 3 + 1 + 3 + 1);
    assert!(p
        .iter()
        .any(|b| b.node == 3 && b.dof == 1 && b.value == 0.5));
    assert!(d
        .ignored
        .iter()
        .any(|i| i.contains("deck.inp:") && i.contains("[4, 5, 6]")));
}

#[test]
fn elastic_types_and_density() {
    let d = parse(&cube(
        "*MATERIAL, NAME=EC\n*ELASTIC, TYPE=ENGINEERING CONSTANTS\n10, 20, 30, 0.1, 0.2, 0.3, 5, 6,\n7\n\
         *DENSITY\n1e-9\n*MATERIAL, NAME=OR\n*ELASTIC, TYPE=ORTHO\n10, 2, 10, 2, 2, 10, 4, 4,\n4, 20\n",
    ));
    let m = &d.model.materials;
    assert!(matches!(
        m[1].elastic,
        Some(LinearElastic::EngineeringConstants { g23, e, .. }) if g23 == 7.0 && e == [10.0, 20.0, 30.0]
    ));
    assert_eq!(m[1].density, Some(1e-9));
    assert!(matches!(m[2].elastic, Some(LinearElastic::Orthotropic { d }) if d[8] == 4.0));
}

#[test]
fn orientation_and_distribution() {
    let mut text = cube("");
    // A second element sharing the nodes, in its own set, for a per-element distribution.
    text = text.replace(
        "1, 1, 2, 3, 4, 5, 6, 7, 8\n",
        "1, 1, 2, 3, 4, 5, 6, 7, 8\n2, 1, 2, 3, 4, 5, 6, 7, 8\n",
    );
    text = text.replace(
        "*SOLID SECTION, ELSET=EALL, MATERIAL=M\n",
        "*ORIENTATION, NAME=FIXED\n0, 1, 0, -1, 0, 0\n3, 90\n\
         *DISTRIBUTION TABLE, NAME=TAB\nCOORD3D, COORD3D\n\
         *DISTRIBUTION, NAME=DIST, LOCATION=ELEMENT, TABLE=TAB\n, 1, 0, 0, 0, 1, 0\n2, 0, 0, 1, 1, 0, 0\n\
         *ORIENTATION, NAME=PER\nDIST\n*ELSET, ELSET=ONE\n1\n*ELSET, ELSET=TWO\n2\n\
         *SOLID SECTION, ELSET=ONE, MATERIAL=M, ORIENTATION=FIXED\n\
         *SOLID SECTION, ELSET=TWO, MATERIAL=M, ORIENTATION=per\n",
    );
    let d = parse(&text);
    let s = &d.model.sections;
    // (0,1,0),(-1,0,0) rotated 90 degrees about local 3 (= global z): e1 = -x, e2 = -y.
    let a = s[0].orientation.unwrap().axes;
    let expect = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
    for r in 0..3 {
        for c in 0..3 {
            assert!((a[(r, c)] - expect[r][c]).abs() < 1e-12, "{a}");
        }
    }
    let b = s[1].orientation.unwrap().axes;
    assert_eq!([b[(0, 0)], b[(0, 1)], b[(0, 2)]], [0.0, 0.0, 1.0]);
    assert_eq!([b[(1, 0)], b[(1, 1)], b[(1, 2)]], [1.0, 0.0, 0.0]);
}

#[test]
fn distribution_default_applies_to_unlisted_elements() {
    let text = cube("").replace(
        "*SOLID SECTION, ELSET=EALL, MATERIAL=M\n",
        "*DISTRIBUTION, NAME=D\n, 0, 1, 0, 0, 0, 1\n7, 1, 0, 0, 0, 1, 0\n\
         *ORIENTATION, NAME=O\nD\n*SOLID SECTION, ELSET=EALL, MATERIAL=M, ORIENTATION=O\n",
    );
    // Element 7 does not exist: an explicit entry for it is an error...
    let err = parse_str(&text, "deck.inp").unwrap_err();
    assert!(
        err.to_string().contains("element 7 is not defined"),
        "{err}"
    );
    // ...and without it the default applies.
    let d = parse(&text.replace("7, 1, 0, 0, 0, 1, 0\n", ""));
    let a = d.model.sections[0].orientation.unwrap().axes;
    assert_eq!([a[(0, 0)], a[(0, 1)], a[(0, 2)]], [0.0, 1.0, 0.0]);
}

#[test]
fn output_requests_are_ignored_and_listed() {
    let d = parse(&cube(
        "*STEP\n*STATIC\n*NODE PRINT, NSET=NALL\nU\n*EL FILE\nS, E\n*OUTPUT, FIELD\n*END STEP\n",
    ));
    assert_eq!(d.ignored.len(), 3);
    assert!(
        d.ignored[0].starts_with("deck.inp:22: *NODE PRINT"),
        "{:?}",
        d.ignored
    );
}

#[test]
fn plane_meshes_have_zero_z_and_two_dofs() {
    let d = parse(
        "*NODE\n1,0,0,5\n2,1,0,5\n3,0,1,5\n*ELEMENT,TYPE=CPS3,ELSET=E\n1,1,2,3\n*MATERIAL,NAME=M\n\
         *ELASTIC\n1,0.3\n*SOLID SECTION,ELSET=E,MATERIAL=M\n*STEP\n*STATIC\n*BOUNDARY\n1,1,3\n\
         *CLOAD\n2,3,1\n3,2,1\n*END STEP\n",
    );
    assert!(d.model.mesh.coords.iter().all(|c| c[2] == 0.0));
    assert_eq!(d.model.steps[0].prescribed.len(), 2);
    assert_eq!(d.model.steps[0].nodal_loads.len(), 1);
    assert_eq!(d.ignored.len(), 2);
}
