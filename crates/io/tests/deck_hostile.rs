//! Hostile decks: includes of things that are not regular files, include cycles, oversized
//! files and lines, safe mode, line endings, encodings, set-expansion bombs, empty models,
//! increment limits and loads that overflow. Each gives a typed error naming the file and
//! line (or entity), quickly, never a hang, a panic or a memory blow-up.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use maxillo_fem::model::Procedure;
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::newton::{solve_static_nonlinear, StepStart, System};
use maxillo_fem::solve::SolveError;
use maxillo_io::deck::{
    self, parse_bytes, parse_str, read, read_with, Deck, DeckError, ReadOptions, Refusal,
};

/// A unit C3D8 cube clamped at the bottom, loaded by `load` (history data) in a step with
/// `step` and `procedure` lines.
fn cube(step: &str, procedure: &str, load: &str) -> String {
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
*DENSITY
1e-9
*SOLID SECTION, ELSET=EALL, MATERIAL=M
*BOUNDARY
BOTTOM, 1, 3
{step}
{procedure}
{load}
*END STEP
"
    )
}

fn linear_cube(load: &str) -> String {
    cube("*STEP", "*STATIC", load)
}

/// Runs `f` on another thread; fails the test when it takes longer than `limit` (a hang).
fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| panic!("did not finish within {limit:?} (a hang)"))
}

fn write_main(dir: &Path, include: &str) -> PathBuf {
    let main = dir.join("main.inp");
    let text = linear_cube("*CLOAD\nTOP, 3, -1").replace(
        "*MATERIAL, NAME=M",
        &format!("*INCLUDE, INPUT={include}\n*MATERIAL, NAME=M"),
    );
    std::fs::write(&main, text).unwrap();
    main
}

fn read_err(path: &Path, options: ReadOptions) -> DeckError {
    let path = path.to_path_buf();
    within(Duration::from_secs(10), move || read_with(&path, &options))
        .expect_err("the deck must be refused")
}

fn refused(e: &DeckError) -> &Refusal {
    match e {
        DeckError::BadInclude { reason, .. } | DeckError::BadDeckFile { reason, .. } => reason,
        other => panic!("expected a refused include, got: {other}"),
    }
}

#[test]
fn include_of_a_fifo_is_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.inp");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("mkfifo unavailable: skipped");
        return;
    }
    let main = write_main(dir.path(), "pipe.inp");
    let e = read_err(&main, ReadOptions::default());
    assert!(
        matches!(refused(&e), Refusal::NotRegular { kind } if kind.contains("FIFO")),
        "{e}"
    );
    assert_eq!(e.line(), Some(16), "{e}");
    assert!(e.to_string().contains("main.inp:16"), "{e}");
    // The deck itself as a FIFO.
    let e = read_err(&fifo, ReadOptions::default());
    assert!(matches!(e, DeckError::BadDeckFile { .. }), "{e}");
}

#[test]
fn include_of_devices_and_directories_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("folder")).unwrap();
    for (target, kind) in [
        ("/dev/zero", "character device"),
        ("/dev/urandom", "character device"),
        ("folder", "directory"),
    ] {
        if !Path::new(target).exists() && target.starts_with('/') {
            continue;
        }
        let main = write_main(dir.path(), target);
        let e = read_err(&main, ReadOptions::default());
        assert!(
            matches!(refused(&e), Refusal::NotRegular { kind: k } if k.contains(kind)),
            "{target}: {e}"
        );
        assert!(e.to_string().contains("only regular files"), "{e}");
    }
    let e = read_err(Path::new("/dev/zero"), ReadOptions::default());
    assert!(matches!(e, DeckError::BadDeckFile { .. }), "{e}");
}

#[test]
fn include_cycles_are_found_by_canonical_path() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    // a.inp -> sub/b.inp -> ../a.inp: the second visit of a.inp is a cycle at once, not
    // after sixteen levels of nesting.
    std::fs::write(dir.path().join("a.inp"), "*INCLUDE, INPUT=sub/b.inp\n").unwrap();
    std::fs::write(
        dir.path().join("sub/b.inp"),
        "** b\n*INCLUDE, INPUT=./../sub/../a.inp\n",
    )
    .unwrap();
    let e = read_err(&dir.path().join("a.inp"), ReadOptions::default());
    assert!(matches!(refused(&e), Refusal::Cycle), "{e}");
    assert_eq!(e.line(), Some(2));
    assert!(e.file().ends_with("sub/b.inp"), "{e}");
}

#[test]
fn oversized_files_and_lines_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    // A sparse 3 GiB file: refused from its size, never read.
    let big = dir.path().join("big.inp");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(3 << 30).unwrap();
    drop(f);
    let main = write_main(dir.path(), "big.inp");
    let t = Instant::now();
    let e = read_err(&main, ReadOptions::default());
    assert!(matches!(refused(&e), Refusal::TooLarge { .. }), "{e}");
    assert!(e.to_string().contains("2 GiB"), "{e}");
    let e = read_err(&big, ReadOptions::default());
    assert!(matches!(e, DeckError::BadDeckFile { .. }), "{e}");
    assert!(t.elapsed() < Duration::from_secs(5));
    // One line of more than 1 MiB.
    let mut text = linear_cube("*CLOAD\nTOP, 3, -1");
    text.insert_str(0, &format!("** {}\n", "x".repeat(deck::MAX_LINE_BYTES)));
    let e = parse_str(&text, "long.inp").unwrap_err();
    assert!(matches!(e, DeckError::LineTooLong { line: 1, .. }), "{e}");
    // More significant lines than allowed (blank and comment lines do not count).
    let text = format!("**\n\n{}", linear_cube("*CLOAD\nTOP, 3, -1"));
    let few = ReadOptions {
        max_lines: 10,
        ..ReadOptions::default()
    };
    let e = parse_bytes(text.as_bytes(), Path::new("many.inp"), &few).unwrap_err();
    assert!(
        matches!(
            e,
            DeckError::TooManyLines {
                line: 13,
                limit: 10,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(deck::MAX_DECK_LINES, 50_000_000);
}

#[test]
fn safe_mode_keeps_includes_inside_the_deck_folder() {
    let outer = tempfile::tempdir().unwrap();
    let dir = outer.path().join("deck");
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    std::fs::write(outer.path().join("secret.inp"), "*HEADING\nsecret\n").unwrap();
    std::fs::write(dir.join("parts/mat.inp"), "** inside\n").unwrap();
    let safe = ReadOptions {
        safe: true,
        ..ReadOptions::default()
    };
    // Inside the folder: fine in both modes.
    let main = write_main(&dir, "parts/mat.inp");
    read_with(&main, &safe).unwrap();
    // `..` out of the folder: read normally, refused in safe mode.
    let main = write_main(&dir, "../secret.inp");
    read(&main).unwrap();
    let e = read_err(&main, safe);
    assert!(matches!(refused(&e), Refusal::OutsideFolder), "{e}");
    assert!(!e.to_string().contains("secret\n"), "{e}");
    // An absolute path.
    let abs = outer.path().join("secret.inp");
    let main = write_main(&dir, abs.to_str().unwrap());
    read(&main).unwrap();
    let e = read_err(&main, safe);
    assert!(matches!(refused(&e), Refusal::Absolute), "{e}");
    let main = write_main(&dir, "/dev/zero");
    let e = read_err(&main, safe);
    assert!(matches!(refused(&e), Refusal::Absolute), "{e}");
    // A symbolic link inside the folder that leads out of it.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(outer.path().join("secret.inp"), dir.join("link.inp")).unwrap();
        let main = write_main(&dir, "link.inp");
        read(&main).unwrap();
        let e = read_err(&main, safe);
        assert!(matches!(refused(&e), Refusal::OutsideFolder), "{e}");
    }
}

#[test]
fn messages_echo_at_most_80_characters_of_a_token() {
    let long = "Q".repeat(10_000);
    let text = linear_cube(&format!("*CLOAD\nTOP, 3, {long}"));
    let e = parse_str(&text, "deck.inp").unwrap_err();
    let msg = e.to_string();
    assert!(msg.len() < 300, "{} characters: {msg:.400}", msg.len());
    assert!(
        msg.contains(&format!("{}...", "Q".repeat(80))),
        "{msg:.400}"
    );
    let text = linear_cube(&format!("*{long}"));
    let msg = parse_str(&text, "deck.inp").unwrap_err().to_string();
    assert!(msg.len() < 300, "{msg:.400}");
    let text = format!("{long}, 1\n{}", linear_cube(""));
    let msg = parse_str(&text, "deck.inp").unwrap_err().to_string();
    assert!(msg.len() < 300, "{msg:.400}");
    // Ignored parameters are listed cut too.
    let text = linear_cube("").replace("*STATIC", &format!("*STATIC, {long}=1"));
    let d = parse_str(&text, "deck.inp").unwrap();
    assert!(d.ignored.iter().all(|i| i.len() < 200), "{:?}", d.ignored);
}

#[test]
fn crlf_and_cr_only_line_endings_read_alike() {
    let lf = linear_cube("*CLOAD\nTOP, 3, -1");
    let reference = parse_str(&lf, "lf.inp").unwrap();
    for (name, text) in [
        ("crlf", lf.replace('\n', "\r\n")),
        ("cr", lf.replace('\n', "\r")),
        (
            "mixed",
            lf.replacen('\n', "\r", 5).replacen('\n', "\r\n", 5),
        ),
    ] {
        let d = parse_str(&text, "deck.inp").unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(d.model, reference.model, "{name}");
        assert_eq!(d.element_lines, reference.element_lines, "{name}");
    }
}

#[test]
fn non_utf8_bytes_are_accepted_in_comments_only() {
    let text = linear_cube("*CLOAD\nTOP, 3, -1");
    let mut bytes = b"** caf\xe9 (Latin-1 comment)\n".to_vec();
    bytes.extend_from_slice(text.as_bytes());
    let name = Path::new("latin.inp");
    let d = parse_bytes(&bytes, name, &ReadOptions::default()).unwrap();
    assert_eq!(d.model.mesh.num_nodes(), 8);
    let mut bytes = text.into_bytes();
    let at = bytes.windows(4).position(|w| w == b"100,").unwrap();
    bytes[at + 1] = 0xff;
    let e = parse_bytes(&bytes, name, &ReadOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            DeckError::Encoding {
                line: 18,
                byte: 2,
                value: 0xff,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("latin.inp:18"), "{e}");
}

#[test]
fn nested_set_doubling_is_a_union_not_a_bomb() {
    for (kind, levels) in [("NSET", 40), ("ELSET", 40)] {
        let mut text = linear_cube("*CLOAD\nTOP, 3, -1");
        let mut sets = format!("*{kind}, {kind}=L0\n1, 2, 3, 4\n");
        for k in 1..=levels {
            let p = k - 1;
            sets += &format!("*{kind}, {kind}=L{k}\nL{p}, L{p}, l{p}\nL{p}\n");
        }
        let first = if kind == "NSET" { "1, 2, 3, 4" } else { "1" };
        let sets = sets.replace("1, 2, 3, 4", first);
        text = text.replace("*MATERIAL", &format!("{sets}*MATERIAL"));
        let t = Instant::now();
        let d = within(Duration::from_secs(20), move || {
            parse_str(&text, "bomb.inp")
        })
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
        let (sets, n) = if kind == "NSET" {
            (&d.model.node_sets, d.model.mesh.num_nodes())
        } else {
            (&d.model.element_sets, d.model.mesh.elements.len())
        };
        let last = &sets[&format!("L{levels}")];
        assert!(last.len() <= n);
        assert!(last.windows(2).all(|w| w[0] < w[1]));
    }
}

#[test]
fn many_overlapping_generate_ranges_in_many_sets_stay_linear() {
    // 20,000 nodes; set A of 2,000 overlapping GENERATE ranges; 300 sets naming A.
    let mut text = String::from("*NODE, NSET=NALL\n");
    for n in 1..=20_000 {
        text += &format!("{n}, {}, {}, 0\n", n % 200, n / 200);
    }
    text += "*ELEMENT, TYPE=C3D4, ELSET=EALL\n1, 1, 2, 201, 402\n";
    text += "*NSET, NSET=A, GENERATE\n";
    for k in 1..=2000 {
        text += &format!("{k}, 1000000000000, 1\n");
    }
    text += "*NSET, NSET=EVEN, GENERATE\n2, 1000000000000, 2\n4, 30000, 2\n";
    for s in 0..300 {
        text +=
            &format!("*NSET, NSET=B{s}\nA, EVEN\n*NSET, NSET=B{s}, GENERATE\n{s}1, 99999999, 7\n");
    }
    text += "*MATERIAL, NAME=M\n*ELASTIC\n1, 0.3\n*SOLID SECTION, ELSET=EALL, MATERIAL=M\n";
    let t = Instant::now();
    let d = within(Duration::from_secs(60), move || {
        parse_str(&text, "ranges.inp")
    })
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    let sets = &d.model.node_sets;
    assert_eq!(sets["A"].len(), 20_000);
    assert_eq!(sets["EVEN"].len(), 10_000);
    assert_eq!(sets["EVEN"][0], 1);
    assert_eq!(sets["B7"].len(), 20_000);
    // A step that is not 1, merged with the right residue.
    let b0 = &sets["B0"];
    assert!(b0.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn generate_ranges_match_a_direct_expansion() {
    // Overlapping ranges of several steps and residues against a brute-force expansion.
    let labels: Vec<u64> = (1..=300).map(|k| k * 3 - (k % 4)).collect();
    let mut text = String::from("*NODE, NSET=NALL\n");
    for &l in &labels {
        text += &format!("{l}, {l}, 0, 0\n");
    }
    text += &format!(
        "*ELEMENT, TYPE=C3D4, ELSET=EALL\n1, {}, {}, {}, {}\n",
        labels[0], labels[1], labels[2], labels[3]
    );
    let ranges = [
        (1, 50, 1),
        (40, 90, 1),
        (91, 120, 1),
        (5, 400, 7),
        (12, 60, 7),
        (61, 700, 7),
        (6, 900, 5),
        (800, 2000, 13),
        (3, 3, 1),
    ];
    text += "*NSET, NSET=R, GENERATE\n";
    for (a, b, s) in ranges {
        text += &format!("{a}, {b}, {s}\n");
    }
    text += "*MATERIAL, NAME=M\n*ELASTIC\n1, 0.3\n*SOLID SECTION, ELSET=EALL, MATERIAL=M\n";
    let d = parse_str(&text, "ranges.inp").unwrap();
    let expected: Vec<usize> = labels
        .iter()
        .enumerate()
        .filter(|(_, &l)| {
            ranges
                .iter()
                .any(|&(a, b, s)| l >= a && l <= b && (l - a) % s == 0)
        })
        .map(|(i, _)| i)
        .collect();
    assert_eq!(d.model.node_sets["R"], expected);
}

#[test]
fn a_deck_without_elements_is_an_error() {
    let e = parse_str("*NODE\n1, 0, 0, 0\n", "nodes.inp").unwrap_err();
    assert!(matches!(e, DeckError::EmptyModel { nodes: 1, .. }), "{e}");
    let e = parse_str("*HEADING\nnothing\n", "empty.inp").unwrap_err();
    assert!(matches!(e, DeckError::EmptyModel { nodes: 0, .. }), "{e}");
    assert!(e.to_string().contains("no elements"), "{e}");
    let e = parse_str("", "empty.inp").unwrap_err();
    assert!(matches!(e, DeckError::EmptyModel { .. }), "{e}");
    // The engine refuses an empty model too.
    let model = maxillo_fem::model::Model {
        steps: vec![maxillo_fem::model::Step::new_static("S")],
        ..Default::default()
    };
    let e = solve_static(&model, &model.steps[0], &Options::default()).unwrap_err();
    assert_eq!(e, SolveError::EmptyModel);
}

#[test]
fn step_inc_is_read_with_the_abaqus_default() {
    let d = parse_str(
        &cube("*STEP, NLGEOM, INC=7", "*STATIC", "*CLOAD\nTOP, 3, -1"),
        "deck.inp",
    )
    .unwrap();
    assert_eq!(d.model.steps[0].max_increments, Some(7));
    let d = parse_str(&linear_cube(""), "deck.inp").unwrap();
    assert_eq!(d.model.steps[0].max_increments, Some(100));
    let e = parse_str(&cube("*STEP, INC=0", "*STATIC", ""), "deck.inp").unwrap_err();
    assert!(e.to_string().contains("INC=0"), "{e}");
}

fn nonlinear(d: &Deck, options: &Options) -> Result<usize, SolveError> {
    let model = &d.model;
    let step = &model.steps[0];
    let Procedure::Static(inc) = step.procedure else {
        let Procedure::Dynamic(dy) = step.procedure else {
            unreachable!()
        };
        let mut sys = System::new(model, step, step.nlgeom, options)?;
        let r = maxillo_fem::solve::dynamic::solve_dynamic(
            &mut sys,
            step,
            &dy,
            &StepStart::default(),
            None,
            maxillo_fem::element::mass::MassKind::Lumped,
            &mut |_, _| {},
        )?;
        return Ok(r.increments.len());
    };
    let mut sys = System::new(model, step, step.nlgeom, options)?;
    let r = solve_static_nonlinear(&mut sys, step, &inc, &StepStart::default(), &mut |_, _| {})?;
    Ok(r.increments.len())
}

#[test]
fn tiny_increments_stop_at_the_increment_limit() {
    let load = "*CLOAD\nTOP, 3, -0.01";
    for (procedure, limit) in [
        ("*STATIC, DIRECT\n1e-7, 1", 100),
        ("*STATIC\n1e-7, 1, 1e-9, 1e-7", 100),
        ("*DYNAMIC, DIRECT\n1e-9, 1", 100),
        ("*DYNAMIC\n1e-9, 1, 1e-12, 1e-9", 100),
    ] {
        let d = parse_str(&cube("*STEP, NLGEOM", procedure, load), "deck.inp").unwrap();
        let t = Instant::now();
        let e = within(Duration::from_secs(60), move || {
            nonlinear(&d, &Options::default())
        })
        .expect_err(procedure);
        assert!(
            matches!(&e, SolveError::TooManyIncrements { step, limit: l, time, .. }
                if step == "Step-1" && *l == limit && *time > 0.0),
            "{procedure}: {e}"
        );
        assert!(e.to_string().contains("step Step-1"), "{e}");
        assert!(t.elapsed() < Duration::from_secs(30), "{procedure}");
    }
    // INC= raises or lowers the limit; the options replace it.
    let text = cube("*STEP, NLGEOM, INC=5", "*STATIC, DIRECT\n0.1, 1", load);
    let d = parse_str(&text, "deck.inp").unwrap();
    let e = nonlinear(&d, &Options::default()).unwrap_err();
    assert!(
        matches!(e, SolveError::TooManyIncrements { limit: 5, .. }),
        "{e}"
    );
    let options = Options {
        max_increments: Some(10),
        ..Options::default()
    };
    assert_eq!(nonlinear(&d, &options).unwrap(), 10);
    let options = Options {
        deadline: Some(Instant::now()),
        ..Options::default()
    };
    let e = nonlinear(&d, &options).unwrap_err();
    assert!(
        matches!(e, SolveError::TimeLimit { increments: 0, .. }),
        "{e}"
    );
}

#[test]
fn overflowing_loads_are_errors_not_answers() {
    for (load, names) in [
        (
            "*CLOAD\nTOP, 3, 1e308\n7, 3, 1e308",
            "1.000e308 on node 5, dof 3",
        ),
        ("*CLOAD\nTOP, 3, 1e200", "1.000e200"),
        ("*DLOAD\n1, P2, 1e308", "2.500e307"),
        ("*DLOAD\nEALL, GRAV, 1e308, 0, 0, -1", "1.250e298"),
        ("*DLOAD\nEALL, GRAV, 1e300, 0, 0, -1", ""),
    ] {
        let d = parse_str(&linear_cube(load), "deck.inp").unwrap();
        let step = &d.model.steps[0];
        match solve_static(&d.model, step, &Options::default()) {
            Err(e @ SolveError::NonFinite { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(names), "{load}: {e}");
                assert!(msg.contains("step Step-1"), "{load}: {e}");
            }
            Err(e) => panic!("{load}: unexpected error {e}"),
            Ok(s) => assert!(
                s.u.iter().all(|v| v.is_finite()),
                "{load}: a non-finite answer was returned"
            ),
        }
        // With large deformation too.
        let text = cube("*STEP, NLGEOM", "*STATIC", load);
        let d = parse_str(&text, "deck.inp").unwrap();
        if let Ok(n) = nonlinear(&d, &Options::default()) {
            panic!("{load}: NLGEOM solved in {n} increments")
        }
    }
    // Numbers beyond double precision are refused where they are read.
    let e = parse_str(&linear_cube("*CLOAD\nTOP, 3, 1e309"), "deck.inp").unwrap_err();
    assert!(matches!(e, DeckError::BadField { .. }), "{e}");
}
