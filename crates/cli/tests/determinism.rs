//! Same deck, same thread count: bit-identical `displacements.csv`, for a linear, an NLGEOM
//! and a `*DYNAMIC` deck; one thread and two threads agree to 1e-12 of the largest
//! displacement.

use std::path::Path;
use std::process::Command;

fn block_deck(history: &str, material: &str) -> String {
    let mut s = String::from("*NODE, NSET=NALL\n");
    let (nx, ny, nz) = (6, 3, 3);
    let id = |i: usize, j: usize, k: usize| 1 + i + (nx + 1) * (j + (ny + 1) * k);
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                s += &format!(
                    "{}, {}, {}, {}\n",
                    id(i, j, k),
                    i as f64,
                    j as f64 * 0.5,
                    k as f64 * 0.5
                );
            }
        }
    }
    s += "*ELEMENT, TYPE=C3D8, ELSET=EALL\n";
    let mut e = 1;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                s += &format!(
                    "{e}, {}, {}, {}, {}, {}, {}, {}, {}\n",
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1)
                );
                e += 1;
            }
        }
    }
    s += "*NSET, NSET=FIX\n";
    let fix: Vec<String> = (0..=nz)
        .flat_map(|k| (0..=ny).map(move |j| id(0, j, k).to_string()))
        .collect();
    s += &(fix.join(", ") + "\n");
    s += &format!("*NSET, NSET=TIP\n{}\n", id(nx, ny, nz));
    s += &format!("*MATERIAL, NAME=M\n{material}\n*DENSITY\n1e-3\n");
    s += "*SOLID SECTION, ELSET=EALL, MATERIAL=M\n*BOUNDARY\nFIX, 1, 3\n";
    s + history
}

fn solve(deck: &str, dir: &Path, name: &str, threads: &str) -> Vec<u8> {
    let path = dir.join(format!("{name}.inp"));
    std::fs::write(&path, deck).unwrap();
    let out = dir.join(format!("{name}-{threads}-{}", rand_suffix()));
    let o = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args([
            "solve",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(out.join("displacements.csv")).unwrap()
}

fn rand_suffix() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos()
}

fn values(csv: &[u8]) -> Vec<f64> {
    String::from_utf8_lossy(csv)
        .lines()
        .skip(1)
        .flat_map(|l| {
            l.split(',')
                .skip(1)
                .map(|v| v.trim().parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn runs_are_bit_identical_and_thread_counts_agree() {
    let tmp = tempfile::tempdir().unwrap();
    let elastic = "*ELASTIC\n100.0, 0.3";
    let neo = "*HYPERELASTIC, NEO HOOKE\n20.0, 0.01";
    let cases = [
        (
            "linear",
            block_deck("*STEP\n*STATIC\n*CLOAD\nTIP, 3, -0.5\n*END STEP\n", elastic),
        ),
        (
            "nlgeom",
            block_deck(
                "*STEP, NLGEOM\n*STATIC\n0.25, 1.0\n*CLOAD\nTIP, 3, -2.0\n*END STEP\n",
                neo,
            ),
        ),
        (
            "dynamic",
            block_deck(
                "*STEP\n*DYNAMIC\n0.01, 0.1\n*CLOAD\nTIP, 3, -0.5\n*END STEP\n",
                elastic,
            ),
        ),
    ];
    for (name, deck) in &cases {
        let a = solve(deck, tmp.path(), name, "2");
        let b = solve(deck, tmp.path(), name, "2");
        assert!(a == b, "{name}: two runs with 2 threads differ");
        let one = values(&solve(deck, tmp.path(), name, "1"));
        let two = values(&a);
        let umax = two.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(umax > 0.0, "{name}");
        let worst = one
            .iter()
            .zip(&two)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        println!(
            "{name}: largest |u| {umax:.6e}, 1 vs 2 threads {:.2e} of it",
            worst / umax
        );
        assert!(
            worst <= 1e-12 * umax,
            "{name}: 1 vs 2 threads differ by {worst:e} of {umax:e}"
        );
    }
}
