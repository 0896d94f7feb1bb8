//! Quadrature rules on reference elements, chosen to match CalculiX 2.20's element
//! semantics (so a deck gives the answer CalculiX gives).
//!
//! | element | rule |
//! |---|---|
//! | C3D8, CPE4, CPS4 | 2x2x2 / 2x2 Gauss |
//! | C3D20, CPE8, CPS8 | 3x3x3 / 3x3 Gauss |
//! | C3D4, CPE3, CPS3 | 1 point |
//! | C3D10 | 4 points |
//! | C3D6 | 2 points: triangle centroid x 2-point Gauss in zeta (CalculiX's rule, softer than exact) |
//! | C3D15 | 9 points: 3-point triangle x 3-point Gauss in zeta |
//! | CPE6, CPS6 | 3 points |

use crate::element::Shape;

/// A quadrature point: natural coordinates and weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub xi: [f64; 3],
    pub weight: f64,
}

/// Gauss-Legendre points and weights on [-1, 1].
pub fn gauss_1d(n: usize) -> Vec<(f64, f64)> {
    match n {
        1 => vec![(0.0, 2.0)],
        2 => {
            let a = 1.0 / 3f64.sqrt();
            vec![(-a, 1.0), (a, 1.0)]
        }
        3 => {
            let a = (0.6f64).sqrt();
            vec![(-a, 5.0 / 9.0), (0.0, 8.0 / 9.0), (a, 5.0 / 9.0)]
        }
        _ => {
            let a = (3.0 / 7.0 - 2.0 / 7.0 * (1.2f64).sqrt()).sqrt();
            let b = (3.0 / 7.0 + 2.0 / 7.0 * (1.2f64).sqrt()).sqrt();
            let wa = (18.0 + 30f64.sqrt()) / 36.0;
            let wb = (18.0 - 30f64.sqrt()) / 36.0;
            vec![(-b, wb), (-a, wa), (a, wa), (b, wb)]
        }
    }
}

/// Tensor-product Gauss rule with `n` points per direction in `dim` dimensions.
pub fn gauss_box(n: usize, dim: usize) -> Vec<Point> {
    let g = gauss_1d(n);
    let mut pts = Vec::new();
    match dim {
        1 => {
            for &(x, w) in &g {
                pts.push(Point {
                    xi: [x, 0.0, 0.0],
                    weight: w,
                });
            }
        }
        2 => {
            for &(y, wy) in &g {
                for &(x, wx) in &g {
                    pts.push(Point {
                        xi: [x, y, 0.0],
                        weight: wx * wy,
                    });
                }
            }
        }
        _ => {
            for &(z, wz) in &g {
                for &(y, wy) in &g {
                    for &(x, wx) in &g {
                        pts.push(Point {
                            xi: [x, y, z],
                            weight: wx * wy * wz,
                        });
                    }
                }
            }
        }
    }
    pts
}

/// Triangle rules on the unit triangle (area 1/2): 1 point (degree 1), 3 points (degree 2),
/// 7 points (degree 5).
pub fn triangle(n: usize) -> Vec<Point> {
    match n {
        1 => vec![Point {
            xi: [1.0 / 3.0, 1.0 / 3.0, 0.0],
            weight: 0.5,
        }],
        3 => [[1. / 6., 1. / 6.], [2. / 3., 1. / 6.], [1. / 6., 2. / 3.]]
            .iter()
            .map(|p| Point {
                xi: [p[0], p[1], 0.0],
                weight: 1.0 / 6.0,
            })
            .collect(),
        _ => {
            let s = 15f64.sqrt();
            let a1 = (6.0 - s) / 21.0;
            let a2 = (6.0 + s) / 21.0;
            let w1 = (155.0 - s) / 2400.0;
            let w2 = (155.0 + s) / 2400.0;
            let mut v = vec![Point {
                xi: [1. / 3., 1. / 3., 0.0],
                weight: 9.0 / 80.0,
            }];
            for (a, w) in [(a1, w1), (a2, w2)] {
                let b = 1.0 - 2.0 * a;
                for p in [[a, a], [b, a], [a, b]] {
                    v.push(Point {
                        xi: [p[0], p[1], 0.0],
                        weight: w,
                    });
                }
            }
            v
        }
    }
}

/// Tetrahedron rules on the unit tetrahedron (volume 1/6): 1 point or 4 points (degree 2),
/// or 15 points (degree 5) for reference computations.
pub fn tetrahedron(n: usize) -> Vec<Point> {
    match n {
        1 => vec![Point {
            xi: [0.25, 0.25, 0.25],
            weight: 1.0 / 6.0,
        }],
        4 => {
            let a = 0.585_410_196_624_968_5;
            let b = 0.138_196_601_125_010_5;
            [[b, b, b], [a, b, b], [b, a, b], [b, b, a]]
                .iter()
                .map(|&xi| Point {
                    xi,
                    weight: 1.0 / 24.0,
                })
                .collect()
        }
        _ => {
            // Keast's 15-point rule of degree 5 (positive weights).
            let mut v = vec![Point {
                xi: [0.25; 3],
                weight: 0.030_283_678_097_089 / 1.0,
            }];
            let groups = [
                (0.0, 1.0 / 3.0, 0.006_026_785_714_286),
                (
                    0.727_272_727_272_727,
                    0.090_909_090_909_091,
                    0.011_645_249_086_029,
                ),
            ];
            for &(a, b, w) in &groups {
                let pts = [[a, b, b], [b, a, b], [b, b, a], [b, b, b]];
                for xi in pts {
                    v.push(Point { xi, weight: w });
                }
            }
            let c = 0.433_449_846_426_336;
            let d = 0.066_550_153_573_664;
            for xi in [
                [c, c, d],
                [c, d, c],
                [d, c, c],
                [c, d, d],
                [d, c, d],
                [d, d, c],
            ] {
                v.push(Point {
                    xi,
                    weight: 0.010_949_141_561_386,
                });
            }
            v
        }
    }
}

/// Wedge rule: a triangle rule times a Gauss rule in zeta.
pub fn wedge(tri_points: usize, line_points: usize) -> Vec<Point> {
    let mut v = Vec::new();
    for &(z, wz) in &gauss_1d(line_points) {
        for t in triangle(tri_points) {
            v.push(Point {
                xi: [t.xi[0], t.xi[1], z],
                weight: t.weight * wz,
            });
        }
    }
    v
}

/// The stiffness integration rule CalculiX uses for a displacement element of `shape`.
pub fn stiffness_rule(shape: Shape) -> Vec<Point> {
    match shape {
        Shape::Tri3 => triangle(1),
        Shape::Tri6 => triangle(3),
        Shape::Quad4 => gauss_box(2, 2),
        Shape::Quad8 => gauss_box(3, 2),
        Shape::Tet4 => tetrahedron(1),
        Shape::Tet10 => tetrahedron(4),
        Shape::Wedge6 => wedge(1, 2),
        Shape::Wedge15 => wedge(3, 3),
        Shape::Hex8 => gauss_box(2, 3),
        Shape::Hex20 => gauss_box(3, 3),
    }
}

/// A rule that integrates the mass matrix of `shape` exactly on undistorted elements.
pub fn mass_rule(shape: Shape) -> Vec<Point> {
    match shape {
        Shape::Tri3 => triangle(3),
        Shape::Tri6 => triangle(7),
        Shape::Quad4 => gauss_box(2, 2),
        Shape::Quad8 => gauss_box(3, 2),
        Shape::Tet4 => tetrahedron(4),
        Shape::Tet10 => tetrahedron(15),
        Shape::Wedge6 => wedge(3, 2),
        Shape::Wedge15 => wedge(7, 3),
        Shape::Hex8 => gauss_box(2, 3),
        Shape::Hex20 => gauss_box(3, 3),
    }
}
