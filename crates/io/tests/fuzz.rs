//! No input panics: a valid deck cut at every line and with characters replaced always gives
//! a deck or an error.

use std::panic::catch_unwind;

use maxillo_io::deck::parse_str;

const DECK: &str = "*HEADING
fuzz
*NODE, NSET=NALL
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
*ELEMENT, TYPE=C3D4, ELSET=T
2, 1, 2, 4, 5
*NSET, NSET=BOTTOM, GENERATE
1, 4, 1
*ELSET, ELSET=ALL
EALL, T
*MATERIAL, NAME=M
*ELASTIC, TYPE=ENGINEERING CONSTANTS
10, 20, 30, 0.1, 0.2, 0.3, 5, 6,
7
*DENSITY
1e-9
*DISTRIBUTION, NAME=D, LOCATION=ELEMENT
, 1, 0, 0, 0, 1, 0
2, 0, 1, 0, 1, 0, 0
*ORIENTATION, NAME=O
D
3, 30
*SOLID SECTION, ELSET=ALL, MATERIAL=M, ORIENTATION=O
*BOUNDARY
BOTTOM, 1, 3
*STEP, NLGEOM
*STATIC
0.1, 1, 1e-5, 1
*CLOAD
7, 3, -1
*DLOAD
1, P2, 1.5
ALL, GRAV, 9.81, 0, 0, -1
*NODE PRINT, NSET=NALL
U
*END STEP
*STEP
*STATIC, DIRECT
*BOUNDARY, OP=NEW
5, 1, 1, 0.1
*END STEP
";

fn survives(text: &str) -> bool {
    catch_unwind(|| {
        let _ = parse_str(text, "fuzz.inp");
    })
    .is_ok()
}

#[test]
fn the_fuzz_deck_is_valid() {
    let d = parse_str(DECK, "fuzz.inp").unwrap();
    assert_eq!(d.model.steps.len(), 2);
}

#[test]
fn truncation_at_every_line_and_character_never_panics() {
    for cut in 0..=DECK.len() {
        assert!(survives(&DECK[..cut]), "cut at byte {cut}");
    }
}

#[test]
fn replaced_characters_never_panic() {
    let bytes = DECK.as_bytes();
    for i in 0..bytes.len() {
        for c in [b'*', b',', b'\n', b'9', b'0', b'-', b'x', b' ', b'=', b'.'] {
            let mut v = bytes.to_vec();
            v[i] = c;
            let text = String::from_utf8_lossy(&v);
            assert!(survives(&text), "byte {i} set to {:?}", c as char);
        }
    }
}

#[test]
fn deleted_and_doubled_lines_never_panic() {
    let lines: Vec<&str> = DECK.lines().collect();
    for i in 0..lines.len() {
        let mut without = lines.clone();
        without.remove(i);
        assert!(survives(&without.join("\n")), "without line {}", i + 1);
        let mut doubled = lines.clone();
        doubled.insert(i, lines[i]);
        assert!(survives(&doubled.join("\n")), "line {} doubled", i + 1);
    }
}

#[test]
fn truncated_benchmark_decks_never_panic() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benchmarks/decks/tet10_block.inp"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let ends: Vec<usize> = text.match_indices('\n').map(|(i, _)| i).collect();
    for &end in ends.iter().step_by(37) {
        assert!(survives(&text[..end]), "cut at byte {end}");
    }
}
