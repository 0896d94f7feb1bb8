//! The binary under mutated decks: every run exits 0 with complete outputs or 2 with one
//! error paragraph and nothing written; never a panic, a signal, a time-out or more memory
//! than a set limit (each run goes under `prlimit --as` and a time limit). Seeded, so a
//! failure replays; a failing input is printed with its seed and mutation.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// A small deterministic generator (xorshift64*).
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

/// One mutation of `deck`, and its name.
fn mutate(deck: &str, rng: &mut Rng) -> (Vec<u8>, String) {
    let lines: Vec<&str> = deck.lines().collect();
    let mut bytes = deck.as_bytes().to_vec();
    match rng.below(8) {
        0 => {
            let i = rng.below(bytes.len());
            bytes[i] ^= 1 << rng.below(8);
            (bytes, format!("flip byte {i}"))
        }
        1 => {
            let n = rng.below(bytes.len());
            bytes.truncate(n);
            (bytes, format!("truncate at {n}"))
        }
        2 => {
            let i = rng.below(lines.len());
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            (
                l.join("\n").into_bytes(),
                format!("duplicate line {}", i + 1),
            )
        }
        3 => {
            let i = rng.below(lines.len());
            let mut l = lines.clone();
            l.remove(i);
            (l.join("\n").into_bytes(), format!("delete line {}", i + 1))
        }
        4 | 5 => {
            // A numeric field replaced by something hostile.
            let hostile = [
                "nan",
                "inf",
                "-inf",
                "1e308",
                "-1e308",
                "1e-320",
                "99999999999999999999",
                "-0",
                "",
            ];
            let h = hostile[rng.below(hostile.len())];
            let i = rng.below(lines.len());
            let mut fields: Vec<String> = lines[i].split(',').map(str::to_string).collect();
            let k = rng.below(fields.len());
            fields[k] = h.to_string();
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            l[i] = fields.join(",");
            (
                l.join("\n").into_bytes(),
                format!("line {} field {k} = {h:?}", i + 1),
            )
        }
        6 => (deck.replace('\n', "\r").into_bytes(), "CR line ends".into()),
        _ => {
            let i = rng.below(lines.len());
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            l[i] = l[i].to_lowercase();
            (
                l.join("\n").into_bytes(),
                format!("lower-case line {}", i + 1),
            )
        }
    }
}

#[test]
fn mutated_decks_never_crash_hang_or_leave_partial_output() {
    if Command::new("prlimit").arg("--version").output().is_err() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI needs prlimit (util-linux)"
        );
        eprintln!("skipped: prlimit is not here");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks/decks");
    let decks: Vec<String> = [
        "cantilever_hex.inp",
        "layered_slab_hexwedge.inp",
        "tet10_block.inp",
    ]
    .iter()
    .map(|n| std::fs::read_to_string(root.join(n)).unwrap())
    .collect();
    let tmp = tempfile::tempdir().unwrap();
    let seed = 20261217u64;
    let mut rng = Rng(seed);
    let (mut solved, mut refused) = (0, 0);
    let runs = 300;
    for k in 0..runs {
        let deck = &decks[k % decks.len()];
        let (text, what) = mutate(deck, &mut rng);
        let path = tmp.path().join(format!("m{k}.inp"));
        std::fs::write(&path, &text).unwrap();
        let out = tmp.path().join(format!("out{k}"));
        let t = Instant::now();
        let o = Command::new("prlimit")
            .args(["--as=4000000000", "--"])
            .arg("timeout")
            .args(["60", env!("CARGO_BIN_EXE_maxillo"), "solve"])
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let replay = format!("seed {seed}, run {k}: {what}");
        match o.status.code() {
            Some(0) => {
                solved += 1;
                for f in ["displacements.csv", "result.vtu", "summary.json"] {
                    assert!(out.join(f).is_file(), "{replay}: exit 0 without {f}");
                }
            }
            Some(2) => {
                refused += 1;
                let errors = err.lines().filter(|l| l.starts_with("error:")).count();
                assert_eq!(errors, 1, "{replay}: {err}");
                assert!(!err.contains("panicked"), "{replay}: {err}");
                let kept = out.join("summary.json").is_file()
                    && std::fs::read_to_string(out.join("summary.json"))
                        .unwrap()
                        .contains("\"completed\": false");
                assert!(
                    !out.exists() || kept,
                    "{replay}: exit 2 left {}",
                    out.display()
                );
            }
            code => panic!("{replay}: exit {code:?} after {:?}: {err}", t.elapsed()),
        }
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{replay}: {:?}",
            t.elapsed()
        );
        let _ = std::fs::remove_dir_all(&out);
    }
    println!("{runs} mutated decks through `maxillo solve`: {solved} solved, {refused} refused with exit 2");
    assert_eq!(solved + refused, runs);
}
