//! A seeded mutation harness: valid decks (the benchmark decks, a unit cube and a small
//! NLGEOM deck) are mutated (byte flips, truncations, duplicated and deleted lines, numbers
//! replaced by NaN/inf/1e308/-0/huge integers, keyword case, CRLF/CR line endings,
//! non-UTF-8 bytes, include tricks) and each result must read to a deck or a typed error
//! within a time limit and without a panic; a deck that reads is solved (first step,
//! linear) and must give an error or finite displacements.
//!
//! Every input that fails is kept as `tests/regressions/<class>-<n>.inp`, and
//! `regressions_read_cleanly` reads them all on every run.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use maxillo_fem::model::{Model, Procedure};
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::newton::{solve_static_nonlinear, StepStart, System};
use maxillo_io::deck::{self, ReadOptions};

/// Mutations per run.
const CASES: usize = 2400;
const SEED: u64 = 0x6d61_7869_6c6c_6f21;
/// Longest a single read and solve may take.
const CASE_LIMIT: Duration = Duration::from_secs(10);

const CUBE: &str = "*HEADING
cube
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
*NSET, NSET=BOTTOM
1, 2, 3, 4
*NSET, NSET=TOP, GENERATE
5, 8, 1
*ELSET, ELSET=ALL
EALL
*MATERIAL, NAME=M
*ELASTIC
100, 0.3
*DENSITY
1e-9
*SOLID SECTION, ELSET=ALL, MATERIAL=M
*BOUNDARY
BOTTOM, 1, 3
*STEP
*STATIC
*CLOAD
TOP, 3, -1
*DLOAD
1, P2, 0.5
EALL, GRAV, 9.81, 0, 0, -1
*NODE PRINT, NSET=NALL
U
*END STEP
";

const NLGEOM: &str = "*NODE, NSET=NALL
1, 0, 0, 0
2, 1, 0, 0
3, 1, 1, 0
4, 0, 1, 0
5, 0, 0, 1
6, 1, 0, 1
7, 1, 1, 1
8, 0, 1, 1
9, 2, 0, 0
10, 2, 1, 0
11, 2, 0, 1
12, 2, 1, 1
*ELEMENT, TYPE=C3D8, ELSET=EALL
1, 1, 2, 3, 4, 5, 6, 7, 8
2, 2, 9, 10, 3, 6, 11, 12, 7
*NSET, NSET=FIXED
1, 4, 5, 8
*NSET, NSET=END
9, 10, 11, 12
*MATERIAL, NAME=SKIN
*HYPERELASTIC, NEO HOOKE
0.5, 0.05
*SOLID SECTION, ELSET=EALL, MATERIAL=SKIN
*BOUNDARY
FIXED, ENCASTRE
*STEP, NLGEOM, INC=20
*STATIC
0.25, 1, 1e-3, 0.5
*CONTROLS, PARAMETERS=FIELD
0.005, 0.01
*CLOAD
END, 3, -0.01
*END STEP
";

/// xorshift64*: small, seeded, the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const CLASSES: &[&str] = &[
    "byte-flip",
    "truncation",
    "duplicate-line",
    "delete-line",
    "numeric",
    "keyword-case",
    "line-ending",
    "non-utf8",
    "include",
];

const NUMBERS: &[&str] = &[
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e309",
    "-0",
    "0",
    "1e-320",
    "99999999999999999999",
    "18446744073709551615",
    "9223372036854775808",
    "-1",
    "4294967297",
    "1e200",
];

const INCLUDES: &[&str] = &[
    "main.inp",
    "./sub/../main.inp",
    "/dev/zero",
    "/dev/urandom",
    "/dev/null",
    ".",
    "sub",
    "missing.inp",
    "loop.inp",
    "pipe",
    "/",
    "empty.inp",
    "sub/empty.inp",
];

fn line_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = 0;
    for (i, &b) in bytes.iter().enumerate() {
        if b == b'\n' {
            spans.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < bytes.len() {
        spans.push((start, bytes.len()));
    }
    spans
}

/// Replaces one numeric field of a data line.
fn mutate_number(rng: &mut Rng, text: &[u8]) -> Vec<u8> {
    let spans = line_spans(text);
    for _ in 0..20 {
        let (a, b) = spans[rng.below(spans.len())];
        let line = &text[a..b];
        if line.first() == Some(&b'*') {
            continue;
        }
        let fields: Vec<(usize, usize)> = {
            let mut v = Vec::new();
            let mut s = 0;
            for (i, &c) in line.iter().enumerate() {
                if c == b',' || c == b'\n' {
                    v.push((s, i));
                    s = i + 1;
                }
            }
            v
        };
        if fields.is_empty() {
            continue;
        }
        let (fa, fb) = fields[rng.below(fields.len())];
        let mut out = text[..a + fa].to_vec();
        out.extend_from_slice(NUMBERS[rng.below(NUMBERS.len())].as_bytes());
        out.extend_from_slice(&text[a + fb..]);
        return out;
    }
    text.to_vec()
}

/// One mutation of `text` in `class`; include tricks name a file next to `main.inp`.
fn mutate(rng: &mut Rng, class: &str, text: &[u8]) -> Vec<u8> {
    let spans = line_spans(text);
    let (a, b) = spans[rng.below(spans.len())];
    let mut out = text.to_vec();
    match class {
        "byte-flip" => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(out.len());
                const SPECIAL: &[u8] = b"*,=\n\r -.eE0123456789";
                out[i] = match rng.below(4) {
                    0 => SPECIAL[rng.below(SPECIAL.len())],
                    _ => rng.next() as u8,
                };
            }
        }
        "truncation" => out.truncate(rng.below(out.len())),
        "duplicate-line" => {
            let line = text[a..b].to_vec();
            for _ in 0..1 + rng.below(3) {
                out.splice(a..a, line.iter().copied());
            }
        }
        "delete-line" => {
            out.drain(a..b);
        }
        "numeric" => out = mutate_number(rng, text),
        "keyword-case" => {
            let keyword_lines: Vec<_> = spans.iter().filter(|(s, _)| text[*s] == b'*').collect();
            let &(ka, kb) = keyword_lines[rng.below(keyword_lines.len())];
            for c in &mut out[ka..kb] {
                if rng.below(2) == 0 {
                    *c = if c.is_ascii_uppercase() {
                        c.to_ascii_lowercase()
                    } else {
                        c.to_ascii_uppercase()
                    };
                }
            }
        }
        "line-ending" => {
            let s = String::from_utf8_lossy(text);
            out = match rng.below(3) {
                0 => s.replace('\n', "\r\n"),
                1 => s.replace('\n', "\r"),
                _ => s.replacen('\n', "\r", 1 + rng.below(10)),
            }
            .into_bytes();
        }
        "non-utf8" => {
            let bad: &[&[u8]] = &[b"\xff", b"\xe9", b"\xc3", b"\xed\xa0\x80", b"\xf8\x88"];
            let at = a + rng.below(b - a);
            out.splice(at..at, bad[rng.below(bad.len())].iter().copied());
        }
        _ => {
            let line = format!("*INCLUDE, INPUT={}\n", INCLUDES[rng.below(INCLUDES.len())]);
            out.splice(a..a, line.bytes());
        }
    }
    out
}

#[derive(Debug)]
enum Outcome {
    ReadError,
    SolveError,
    Finite,
    NoStep,
    NonFinite,
    Panic(String),
}

/// Reads the deck at `path` and, when it reads, solves its first step: linear static, or
/// with large deformation (bounded by its increment limit and a deadline).
fn read_and_solve(path: &Path, options: ReadOptions) -> Outcome {
    let d = match deck::read_with(path, &options) {
        Ok(d) => d,
        Err(e) => {
            // A typed error that names a file, and short.
            assert!(e.to_string().len() < 2000, "{e}");
            return Outcome::ReadError;
        }
    };
    let m: &Model = &d.model;
    let Some(step) = m.steps.first() else {
        return Outcome::NoStep;
    };
    let solver = Options {
        deadline: Some(Instant::now() + Duration::from_secs(5)),
        ..Options::default()
    };
    let u = match &step.procedure {
        Procedure::Static(inc) if step.nlgeom => System::new(m, step, true, &solver)
            .and_then(|mut sys| {
                solve_static_nonlinear(&mut sys, step, inc, &StepStart::default(), &mut |_, _| {})
            })
            .map(|s| s.u),
        _ => solve_static(m, step, &solver).map(|s| s.u),
    };
    match u {
        Err(_) => Outcome::SolveError,
        Ok(u) if u.iter().all(|v| v.is_finite()) => Outcome::Finite,
        Ok(_) => Outcome::NonFinite,
    }
}

/// [`read_and_solve`] on a worker thread, within [`CASE_LIMIT`]; `None` on a hang.
fn guarded(path: PathBuf, options: ReadOptions) -> Option<Outcome> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = catch_unwind(AssertUnwindSafe(|| read_and_solve(&path, options)));
        let _ = tx.send(r.unwrap_or_else(|p| {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Outcome::Panic(msg)
        }));
    });
    rx.recv_timeout(CASE_LIMIT).ok()
}

fn regressions_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions")
}

fn bases() -> Vec<(&'static str, Vec<u8>, usize)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks/decks");
    let bench = |name: &str| std::fs::read(dir.join(format!("{name}.inp"))).unwrap();
    // (name, text, weight)
    vec![
        ("cube", CUBE.as_bytes().to_vec(), 10),
        ("nlgeom", NLGEOM.as_bytes().to_vec(), 6),
        ("cook_membrane_ps_16", bench("cook_membrane_ps_16"), 3),
        ("square_block", bench("square_block_seed_E6k_nu049"), 2),
        ("cantilever_hex", bench("cantilever_hex"), 1),
        ("tet10_block", bench("tet10_block"), 1),
        ("layered_slab", bench("layered_slab_hexwedge"), 1),
    ]
}

#[test]
fn mutated_decks_read_or_fail_cleanly() {
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    std::fs::create_dir(dir.join("sub")).unwrap();
    std::fs::write(dir.join("loop.inp"), "*INCLUDE, INPUT=main.inp\n").unwrap();
    std::fs::write(dir.join("empty.inp"), "** nothing\n").unwrap();
    std::fs::write(dir.join("sub/empty.inp"), "").unwrap();
    let _ = std::process::Command::new("mkfifo")
        .arg(dir.join("pipe"))
        .status();
    let bases = bases();
    let total_weight: usize = bases.iter().map(|b| b.2).sum();
    let mut rng = Rng(SEED);
    let mut counts: BTreeMap<(&str, String), usize> = BTreeMap::new();
    let mut failures = Vec::new();
    let started = Instant::now();
    for n in 0..CASES {
        let mut pick = rng.below(total_weight);
        let base = bases
            .iter()
            .find(|b| {
                if pick < b.2 {
                    true
                } else {
                    pick -= b.2;
                    false
                }
            })
            .unwrap_or(&bases[0]);
        let class = CLASSES[n % CLASSES.len()];
        let bytes = mutate(&mut rng, class, &base.1);
        let main = dir.join("main.inp");
        std::fs::write(&main, &bytes).unwrap();
        let options = ReadOptions {
            safe: rng.below(4) == 0,
            ..ReadOptions::default()
        };
        let outcome = guarded(main, options);
        let (label, failed) = match &outcome {
            None => ("hang".to_string(), true),
            Some(Outcome::Panic(msg)) => (format!("panic: {msg:.60}"), true),
            Some(Outcome::NonFinite) => ("non-finite answer".to_string(), true),
            Some(o) => (format!("{o:?}"), false),
        };
        if failed {
            let name = format!("{class}-{n}.inp");
            let _ = std::fs::create_dir_all(regressions_dir());
            let _ = std::fs::write(regressions_dir().join(&name), &bytes);
            failures.push(format!("{name} ({}): {label}", base.0));
        }
        *counts.entry((class, label)).or_default() += 1;
    }
    println!(
        "{CASES} mutations (seed {SEED:#x}) in {:.1} s:",
        started.elapsed().as_secs_f64()
    );
    for ((class, outcome), count) in &counts {
        println!("  {class:15} {outcome:20} {count}");
    }
    let mut by_outcome: BTreeMap<&str, usize> = BTreeMap::new();
    for ((_, outcome), count) in &counts {
        *by_outcome.entry(outcome.as_str()).or_default() += count;
    }
    println!("  totals: {by_outcome:?}");
    assert!(
        failures.is_empty(),
        "{} failing inputs kept under tests/regressions: {failures:#?}",
        failures.len()
    );
    assert!(
        by_outcome.get("Finite").copied().unwrap_or(0) > CASES / 10,
        "too few mutations still solve: {by_outcome:?}"
    );
}

#[test]
fn regressions_read_cleanly() {
    let Ok(entries) = std::fs::read_dir(regressions_dir()) else {
        panic!("tests/regressions is missing");
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "inp"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for path in files {
        for safe in [false, true] {
            let options = ReadOptions {
                safe,
                ..ReadOptions::default()
            };
            match guarded(path.clone(), options) {
                None => panic!("{}: hangs", path.display()),
                Some(Outcome::Panic(m)) => panic!("{}: panics: {m}", path.display()),
                Some(Outcome::NonFinite) => {
                    panic!("{}: gives a non-finite answer", path.display())
                }
                Some(_) => {}
            }
        }
    }
}
