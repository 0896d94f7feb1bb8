//! Mesh-Matching on problems with known answers: a plane bent by a known bump, a
//! hexahedral shell between two surfaces registered to a bent copy, a sphere matched to
//! an ellipsoid.

use maxillo_geometry::shapes::icosphere;
use maxillo_geometry::{SurfaceDistance, TriMesh};
use maxillo_registration::{
    invalid_cells, mesh_matching, Cell, CellKind, Correspondence, Group, IcpOptions, MatchInput,
    MatchOptions, Similarity,
};

/// A grid surface `z = f(x, y)` over `[-a, a] x [-b, b]` with spacing `h`, normals +z.
fn height_field(a: f64, b: f64, h: f64, f: &dyn Fn(f64, f64) -> f64) -> TriMesh {
    let (nx, ny) = ((2.0 * a / h).round() as u32, (2.0 * b / h).round() as u32);
    let mut vertices = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (-a + h * i as f64, -b + h * j as f64);
            vertices.push([x, y, f(x, y)]);
        }
    }
    let id = |i: u32, j: u32| i + (nx + 1) * j;
    let mut triangles = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh {
        vertices,
        triangles,
    }
}

fn fixed_start() -> MatchOptions {
    MatchOptions {
        initial: Some(Similarity::identity()),
        icp: IcpOptions {
            max_iterations: 0,
            ..IcpOptions::default()
        },
        ..MatchOptions::default()
    }
}

#[test]
fn a_known_bump_is_recovered_from_distances_and_nine_points() {
    let bump = |x: f64, y: f64| 3.0 * (-(x * x + y * y) / 400.0).exp();
    let target = SurfaceDistance::new(&height_field(80.0, 80.0, 1.0, &bump)).unwrap();
    let points: Vec<[f64; 3]> = height_field(40.0, 40.0, 2.0, &|_, _| 0.0).vertices;
    let input = MatchInput {
        points: &points,
        cells: &[],
        groups: vec![Group {
            name: "PLANE".into(),
            nodes: (0..points.len()).collect(),
            target: &target,
            weight: 1.0,
            surface: Vec::new(),
        }],
        directions: &[],
        // distances alone leave sliding along the plane free: a few known points pin it
        correspondences: (0..9)
            .map(|k| [-30.0 + 30.0 * (k % 3) as f64, -30.0 + 30.0 * (k / 3) as f64])
            .map(|[x, y]| Correspondence {
                name: "pin",
                source: [x, y, 0.0],
                target: [x, y, bump(x, y)],
                weight: 0.2,
            })
            .collect(),
    };
    let out = mesh_matching(&input, &fixed_start()).unwrap();
    let g = &out.report.groups[0];
    println!(
        "bump: mean {:.4} p95 {:.4} max {:.4} mm",
        g.mean, g.p95, g.max
    );
    assert!(g.mean < 0.02 && g.max < 0.1, "{g:?}");
    // the known displacement (0, 0, bump) away from the border
    let mut worst: f64 = 0.0;
    for (p, q) in points.iter().zip(&out.points) {
        if p[0].abs() < 30.0 && p[1].abs() < 30.0 {
            let e = [q[0] - p[0], q[1] - p[1], q[2] - bump(p[0], p[1])];
            worst = worst.max((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt());
        }
    }
    println!("bump: largest error against the known displacement {worst:.3} mm");
    // distances fix the normal component exactly; along the bump's flanks the points may
    // slide a little between the pins
    assert!(worst < 0.5, "{worst}");
}

/// A block of `nx x ny x 2` hexahedra of 5 mm on `z in [0, 10]`.
fn shell() -> (Vec<[f64; 3]>, Vec<Cell>, Vec<usize>, Vec<usize>) {
    let (nx, ny, nz) = (16usize, 12usize, 2usize);
    let id = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut p = Vec::new();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                p.push([
                    -40.0 + 5.0 * i as f64,
                    -30.0 + 5.0 * j as f64,
                    5.0 * k as f64,
                ]);
            }
        }
    }
    let mut cells = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let b = [
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                ];
                let mut nodes = b.to_vec();
                nodes.extend(b.iter().map(|&a| a + (nx + 1) * (ny + 1)));
                cells.push(Cell {
                    kind: CellKind::Hex8,
                    nodes,
                });
            }
        }
    }
    let inner = (0..p.len()).filter(|&a| p[a][2] == 0.0).collect();
    let outer = (0..p.len()).filter(|&a| p[a][2] == 10.0).collect();
    (p, cells, inner, outer)
}

#[test]
fn a_shell_block_follows_a_bent_target_and_stays_valid() {
    let (points, cells, inner, outer) = shell();
    let bend = |x: f64, _: f64| 0.004 * x * x;
    // targets larger than the block (partial overlap)
    let lower = SurfaceDistance::new(&height_field(60.0, 45.0, 1.5, &bend)).unwrap();
    let upper =
        SurfaceDistance::new(&height_field(60.0, 45.0, 1.5, &|x, y| 10.0 + bend(x, y))).unwrap();
    let input = MatchInput {
        points: &points,
        cells: &cells,
        groups: vec![
            Group {
                name: "INNER".into(),
                nodes: inner,
                target: &lower,
                weight: 1.0,
                surface: Vec::new(),
            },
            Group {
                name: "OUTER".into(),
                nodes: outer,
                target: &upper,
                weight: 1.0,
                surface: Vec::new(),
            },
        ],
        directions: &[],
        correspondences: Vec::new(),
    };
    let out = mesh_matching(&input, &MatchOptions::default()).unwrap();
    for g in &out.report.groups {
        println!("shell {}: mean {:.4} p95 {:.4} mm", g.name, g.mean, g.p95);
        assert!(g.mean < 0.05 && g.p95 < 0.1, "{g:?}");
    }
    let (bad, min_sj) = invalid_cells(&out.points, &cells, 0.5);
    println!(
        "shell: {} cells below 0.5, min scaled Jacobian {min_sj:.3}",
        bad.len()
    );
    assert!(bad.is_empty() && out.report.repair.invalid_after == 0);
    // the middle layer follows between the two surfaces
    for (p, q) in points.iter().zip(&out.points) {
        if p[2] == 5.0 && p[0].abs() < 30.0 {
            assert!(
                (q[2] - 5.0 - bend(q[0], q[1])).abs() < 0.5,
                "{p:?} -> {q:?}"
            );
        }
    }
}

#[test]
fn a_sphere_is_matched_to_an_ellipsoid() {
    let mut ell = icosphere([0.0; 3], 1.0, 5);
    for v in ell.vertices.iter_mut() {
        *v = [36.0 * v[0] + 2.0, 30.0 * v[1] - 1.0, 25.0 * v[2] + 3.0];
    }
    let target = SurfaceDistance::new(&ell).unwrap();
    let points = icosphere([0.0; 3], 30.0, 2).vertices;
    let input = MatchInput {
        points: &points,
        cells: &[],
        groups: vec![Group {
            name: "S".into(),
            nodes: (0..points.len()).collect(),
            target: &target,
            weight: 1.0,
            surface: Vec::new(),
        }],
        directions: &[],
        correspondences: Vec::new(),
    };
    let out = mesh_matching(&input, &MatchOptions::default()).unwrap();
    let g = &out.report.groups[0];
    println!(
        "sphere -> ellipsoid: initial scale {:.3}, rms {:.3} mm; after: mean {:.4} p95 {:.4} max {:.4} mm",
        out.report.initial.scale, out.report.initial_rms, g.mean, g.p95, g.max
    );
    assert!(g.mean < 0.05 && g.p95 < 0.15, "{g:?}");
    // same input, same thread count: bitwise the same nodes
    let again = mesh_matching(&input, &MatchOptions::default()).unwrap();
    assert_eq!(again.points, out.points);
}

#[test]
fn bad_input_is_a_typed_error() {
    use maxillo_registration::{ElasticOptions, MatchError};
    let target = SurfaceDistance::new(&icosphere([0.0; 3], 30.0, 3)).unwrap();
    let points = icosphere([0.0; 3], 29.0, 1).vertices;
    let group = |nodes: Vec<usize>| Group {
        name: "S".into(),
        nodes,
        target: &target,
        weight: 1.0,
        surface: Vec::new(),
    };
    let input = |nodes: Vec<usize>| MatchInput {
        points: &points,
        cells: &[],
        groups: vec![group(nodes)],
        directions: &[],
        correspondences: Vec::new(),
    };
    let all: Vec<usize> = (0..points.len()).collect();
    let opt = MatchOptions {
        elastic: ElasticOptions {
            spacings: vec![10.0, 0.0],
            ..ElasticOptions::default()
        },
        ..MatchOptions::default()
    };
    assert!(matches!(
        mesh_matching(&input(all.clone()), &opt),
        Err(MatchError::BadOption {
            name: "spacing",
            ..
        })
    ));
    assert!(matches!(
        mesh_matching(&input(vec![0, 1, points.len()]), &MatchOptions::default()),
        Err(MatchError::NodeOutOfRange { .. })
    ));
    assert!(matches!(
        mesh_matching(&input(Vec::new()), &MatchOptions::default()),
        Err(MatchError::EmptyGroup { .. })
    ));
    // a target 500 mm away: nothing overlaps after the alignment
    let far = SurfaceDistance::new(&icosphere([500.0, 0.0, 0.0], 5.0, 2)).unwrap();
    let far_input = MatchInput {
        points: &points,
        cells: &[],
        groups: vec![Group {
            name: "S".into(),
            nodes: all,
            target: &far,
            weight: 1.0,
            surface: Vec::new(),
        }],
        directions: &[],
        correspondences: Vec::new(),
    };
    let err = mesh_matching(&far_input, &MatchOptions::default()).unwrap_err();
    assert!(matches!(err, MatchError::NoOverlap { .. }), "{err}");
}
