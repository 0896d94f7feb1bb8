//! Every kind of bad input gives its error, pointing at the right line.

use maxillo_io::deck::{parse_str, read, DeckError};

const CUBE: &str = "*NODE, NSET=NALL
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
*MATERIAL, NAME=M
*ELASTIC
100, 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=M
*STEP
*STATIC
*BOUNDARY
BOTTOM, 1, 3
*CLOAD
7, 3, -1
*END STEP
";

/// The 1-based line of the last line of `text` containing `pat`.
fn line_of(text: &str, pat: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    lines
        .iter()
        .rposition(|l| l.contains(pat))
        .expect("pattern in text")
        + 1
}

/// Replaces the first `from` by `to` in the cube deck, parses it, and checks that the error
/// is at the line holding `at` (in the modified deck) and that its message contains `needle`.
fn check(from: &str, to: &str, at: &str, needle: &str) -> DeckError {
    assert!(CUBE.contains(from), "{from}");
    let text = CUBE.replacen(from, to, 1);
    let err = parse_str(&text, "deck.inp").expect_err(to);
    let msg = err.to_string();
    let line = line_of(&text, at);
    assert_eq!(err.line(), Some(line), "{msg}");
    assert!(msg.starts_with(&format!("deck.inp:{line}: ")), "{msg}");
    assert!(msg.contains(needle), "{msg} lacks {needle:?}");
    err
}

#[test]
fn the_reference_deck_is_valid() {
    parse_str(CUBE, "deck.inp").unwrap();
}

#[test]
fn element_references_undefined_node() {
    check(
        "1, 1, 2, 3, 4, 5, 6, 7, 8",
        "17, 1, 2, 3, 4, 5, 6, 7, 999",
        "17, 1, 2",
        "element 17 references node 999, which is not defined",
    );
}

#[test]
fn duplicate_labels() {
    check(
        "3, 1, 1, 0",
        "2, 1, 1, 0",
        "2, 1, 1, 0",
        "node 2 is defined twice (first at deck.inp:3)",
    );
    check(
        "1, 1, 2, 3, 4, 5, 6, 7, 8",
        "1, 1, 2, 3, 4, 5, 6, 7, 8\n1, 1, 2, 3, 4, 5, 6, 7, 8",
        "1, 1, 2, 3, 4, 5, 6, 7, 8",
        "element 1 is defined twice",
    );
    let text = CUBE.replacen("*NSET", "*MATERIAL, NAME=m\n*NSET", 1);
    let err = parse_str(&text, "deck.inp").unwrap_err();
    assert_eq!(err.line(), Some(line_of(&text, "*MATERIAL, NAME=M")));
    assert!(err.to_string().contains("material M is defined twice"));
}

#[test]
fn unknown_element_type_lists_supported() {
    let e = check(
        "TYPE=C3D8,",
        "TYPE=C3D8R,",
        "*ELEMENT",
        "unknown element type C3D8R",
    );
    assert!(e.to_string().contains("C3D20H") && e.to_string().contains("CPS4"));
}

#[test]
fn wrong_node_count() {
    check(
        "1, 1, 2, 3, 4, 5, 6, 7, 8",
        "1, 1, 2, 3, 4, 5, 6, 7",
        "1, 1, 2, 3, 4, 5, 6, 7",
        "element 1 (C3D8) has 7 nodes, expected 8",
    );
    check(
        "1, 1, 2, 3, 4, 5, 6, 7, 8",
        "1, 1, 2, 3, 4, 5, 6, 7, 8, 8",
        "1, 1, 2, 3",
        "has 9 nodes",
    );
}

#[test]
fn undefined_names() {
    check(
        "BOTTOM, 1, 3",
        "BOTOM, 1, 3",
        "BOTOM",
        "node set BOTOM is not defined",
    );
    check(
        "*CLOAD\n7, 3",
        "*CLOAD\n77, 3",
        "77, 3",
        "node 77 is not defined",
    );
    check(
        "ELSET=EALL, MATERIAL",
        "ELSET=EAL, MATERIAL",
        "*SOLID",
        "element set EAL is not defined",
    );
    check(
        "MATERIAL=M",
        "MATERIAL=STEEL",
        "*SOLID",
        "material STEEL is not defined",
    );
    check(
        "MATERIAL=M",
        "MATERIAL=M, ORIENTATION=OR",
        "*SOLID",
        "orientation OR is not defined",
    );
    check(
        "1, 2, 3, 4\n*MAT",
        "1, 2, 3, 44\n*MAT",
        "1, 2, 3, 44",
        "node 44 is not defined",
    );
    check(
        "1, 2, 3, 4\n*MAT",
        "1, 2, TOP\n*MAT",
        "1, 2, TOP",
        "node set TOP is not defined",
    );
}

#[test]
fn bad_numbers() {
    check(
        "5, 0, 0, 1",
        "5, 0, abc, 1",
        "5, 0, abc",
        "field 3 is \"abc\", expected a coordinate",
    );
    check(
        "5, 0, 0, 1",
        "5, 0, nan, 1",
        "5, 0, nan",
        "field 3 is \"nan\"",
    );
    check("5, 0, 0, 1", "5, inf, 0, 1", "5, inf", "field 2 is \"inf\"");
    check(
        "5, 0, 0, 1",
        "5.5, 0, 0, 1",
        "5.5, 0",
        "expected a node label",
    );
    check("100, 0.3", "100, 1e999", "100, 1e999", "field 2");
    check("7, 3, -1", "7, 3, x", "7, 3, x", "expected a force");
    check(
        "7, 3, -1",
        "7, 9, -1",
        "7, 9, -1",
        "expected a degree of freedom 1-6",
    );
}

#[test]
fn invalid_elastic_constants() {
    check(
        "100, 0.3",
        "100, 0.5",
        "*ELASTIC",
        "nu = 0.5 is invalid (-1 < nu < 0.5)",
    );
    check("100, 0.3", "-1, 0.3", "*ELASTIC", "E = -1 is invalid");
    check("100, 0.3", "100", "100", "1 values, expected 2");
}

#[test]
fn truncated_decks() {
    let e = parse_str("*HEADING\nx\n*NODE\n", "deck.inp").unwrap_err();
    assert_eq!(e.line(), Some(3));
    assert!(e.to_string().contains("*NODE needs data lines"), "{e}");
    assert!(e.to_string().contains("the file ends"), "{e}");
    check(
        "*ELASTIC\n100, 0.3\n",
        "*ELASTIC\n",
        "*ELASTIC",
        "*ELASTIC needs data lines",
    );
    let cut = &CUBE[..CUBE.find("*END STEP").unwrap()];
    let e = parse_str(cut, "deck.inp").unwrap_err();
    assert!(
        matches!(e, DeckError::UnterminatedStep { line: 18, .. }),
        "{e}"
    );
    let text = CUBE.replacen("*END STEP\n", "*STEP\n*STATIC\n*END STEP\n", 1);
    let e = parse_str(&text, "deck.inp").unwrap_err();
    assert!(
        matches!(e, DeckError::UnterminatedStep { line: 18, .. }),
        "{e}"
    );
}

#[test]
fn missing_include() {
    let dir = tempfile::tempdir().unwrap();
    let main = dir.path().join("main.inp");
    std::fs::write(&main, "*HEADING\nx\n*INCLUDE, INPUT=nodes.inp\n").unwrap();
    let e = read(&main).unwrap_err();
    assert_eq!(e.line(), Some(3));
    assert!(
        e.to_string().contains("cannot read the included file"),
        "{e}"
    );
    assert!(e.to_string().contains("nodes.inp"), "{e}");
    std::fs::write(&main, "*INCLUDE, INPUT=main.inp\n").unwrap();
    assert!(read(&main).unwrap_err().to_string().contains("nested"));
    let e = read(&dir.path().join("none.inp")).unwrap_err();
    assert!(matches!(e, DeckError::Io { .. }));
}

#[test]
fn unsupported_keywords_are_errors() {
    for kw in [
        "*EQUATION\n2\n1, 1, 1.0, 2, 1, -1.0",
        "*CONTACT PAIR, INTERACTION=I\nA, B",
        "*FREQUENCY\n10",
        "*SPRING, ELSET=S\n1",
        "*TRANSFORM, NSET=BOTTOM\n1, 0, 0, 0, 1, 0",
        "*DSLOAD\nS, P, 1",
        "*AMPLITUDE, NAME=A\n0, 0, 1, 1",
        "*FOO",
    ] {
        let keyword = kw.lines().next().unwrap().split(',').next().unwrap();
        let at = if ["*FREQUENCY", "*DSLOAD"].contains(&keyword) {
            "*CLOAD"
        } else {
            "*NSET"
        };
        check(
            at,
            &format!("{kw}\n{at}"),
            keyword,
            &format!("{keyword} is not supported"),
        );
    }
    check(
        "*ELASTIC\n100, 0.3",
        "*HYPERELASTIC\n1, 0",
        "*HYPER",
        "*HYPERELASTIC is not supported",
    );
    check(
        "*ELASTIC\n100, 0.3",
        "*ELASTIC\n100, 0.3\n*PLASTIC\n1, 0",
        "*PLASTIC",
        "*PLASTIC is not",
    );
    check(
        "*CLOAD\n",
        "*CLOAD, AMPLITUDE=A\n",
        "*CLOAD",
        "*CLOAD is not supported by maxillo (AMPLITUDE=A)",
    );
    check("*BOUNDARY\n", "*BOUNDARY, FIXED\n", "*BOUNDARY", "(FIXED)");
}

#[test]
fn face_pressure_face_number_checked() {
    check(
        "*CLOAD\n7, 3, -1",
        "*DLOAD\nEALL, P7, 1",
        "EALL, P7",
        "*DLOAD P7 on element 1 (C3D8): a face number 1-6",
    );
    check(
        "*CLOAD\n7, 3, -1",
        "*DLOAD\nEALL, BX, 1",
        "EALL, BX",
        "load type \"BX\"",
    );
    check(
        "*CLOAD\n7, 3, -1",
        "*DLOAD\n2, P1, 1",
        "2, P1",
        "element 2 is not defined",
    );
}

#[test]
fn element_without_section() {
    check(
        "*MATERIAL",
        "*ELEMENT, TYPE=C3D4\n9, 1, 2, 3, 5\n*MATERIAL",
        "9, 1, 2, 3, 5",
        "element 9 has no *SOLID SECTION",
    );
    check(
        "*STEP",
        "*SOLID SECTION, ELSET=EALL, MATERIAL=M\n*STEP",
        "*SOLID SECTION",
        "section of element 1 is defined twice",
    );
}

#[test]
fn misplaced_keywords() {
    check(
        "*STEP\n",
        "*CLOAD, OP=MOD\n7, 3, 1\n*STEP\n",
        "*CLOAD, OP",
        "must be inside *STEP",
    );
    check(
        "*STEP",
        "*ELASTIC\n1, 0.3\n*STEP",
        "*ELASTIC",
        "must follow a *MATERIAL",
    );
    check(
        "*SOLID SECTION",
        "*ELASTIC\n1, 0.3\n*SOLID SECTION",
        "*ELASTIC",
        "*ELASTIC of material M is defined twice",
    );
    check(
        "*END STEP\n",
        "*END STEP\n*NODE\n99, 0, 0, 0\n",
        "*NODE",
        "model data must come before",
    );
    check(
        "*END STEP\n",
        "*END STEP\n*BOUNDARY\n1, 1\n",
        "*BOUNDARY",
        "between steps",
    );
    check(
        "*END STEP\n",
        "*END STEP\n*END STEP\n",
        "*END STEP",
        "must close a *STEP",
    );
    check(
        "*STATIC\n",
        "",
        "*STEP",
        "a procedure keyword (*STATIC or *DYNAMIC)",
    );
    let e = parse_str("1, 2, 3\n*NODE\n1, 0, 0\n", "deck.inp").unwrap_err();
    assert_eq!(e.line(), Some(1));
}

#[test]
fn missing_parameters() {
    check(
        "TYPE=C3D8, ",
        "",
        "*ELEMENT",
        "*ELEMENT needs the parameter TYPE=",
    );
    check(
        "*MATERIAL, NAME=M",
        "*MATERIAL",
        "*MATERIAL",
        "needs the parameter NAME=",
    );
    check(
        "*BOUNDARY\n",
        "*BOUNDARY, OP=REPLACE\n",
        "*BOUNDARY",
        "OP=REPLACE: expected NEW or MOD",
    );
}
