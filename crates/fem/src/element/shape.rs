//! Shape functions in natural coordinates, Abaqus node ordering.
//!
//! Natural coordinates: triangles and tetrahedra use area/volume coordinates on the unit
//! simplex (node 1 at the origin); quadrilaterals and hexahedra span [-1, 1]; wedges are a
//! triangle (xi, eta) times [-1, 1] in zeta, nodes 1-3 at zeta = -1.
//!
//! Each shape function is written once, generic over a forward-mode dual number, so values
//! and first derivatives come from the same formula.

use super::Shape;
use std::ops::{Add, Mul, Sub};

/// A value with its gradient with respect to the three natural coordinates.
#[derive(Clone, Copy, Debug)]
struct Dual {
    v: f64,
    d: [f64; 3],
}

impl Dual {
    fn c(v: f64) -> Self {
        Dual { v, d: [0.0; 3] }
    }
    fn var(v: f64, i: usize) -> Self {
        let mut d = [0.0; 3];
        d[i] = 1.0;
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            d: [self.d[0] + o.d[0], self.d[1] + o.d[1], self.d[2] + o.d[2]],
        }
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual {
            v: self.v - o.v,
            d: [self.d[0] - o.d[0], self.d[1] - o.d[1], self.d[2] - o.d[2]],
        }
    }
}

impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            d: [
                self.d[0] * o.v + self.v * o.d[0],
                self.d[1] * o.v + self.v * o.d[1],
                self.d[2] * o.v + self.v * o.d[2],
            ],
        }
    }
}

impl Mul<Dual> for f64 {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self * o.v,
            d: [self * o.d[0], self * o.d[1], self * o.d[2]],
        }
    }
}

/// Natural coordinates of the nodes of `shape`, in Abaqus order.
pub fn node_coords(shape: Shape) -> Vec<[f64; 3]> {
    const Q4: [[f64; 3]; 4] = [[-1., -1., 0.], [1., -1., 0.], [1., 1., 0.], [-1., 1., 0.]];
    let mid =
        |a: [f64; 3], b: [f64; 3]| [(a[0] + b[0]) / 2., (a[1] + b[1]) / 2., (a[2] + b[2]) / 2.];
    let with_edges = |corners: &[[f64; 3]], edges: &[(usize, usize)]| {
        let mut v = corners.to_vec();
        v.extend(edges.iter().map(|&(a, b)| mid(corners[a], corners[b])));
        v
    };
    let tri = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]];
    let tet = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
    let wedge = [
        [0., 0., -1.],
        [1., 0., -1.],
        [0., 1., -1.],
        [0., 0., 1.],
        [1., 0., 1.],
        [0., 1., 1.],
    ];
    let hex = [
        [-1., -1., -1.],
        [1., -1., -1.],
        [1., 1., -1.],
        [-1., 1., -1.],
        [-1., -1., 1.],
        [1., -1., 1.],
        [1., 1., 1.],
        [-1., 1., 1.],
    ];
    match shape {
        Shape::Tri3 => tri.to_vec(),
        Shape::Tri6 => with_edges(&tri, &[(0, 1), (1, 2), (2, 0)]),
        Shape::Quad4 => Q4.to_vec(),
        Shape::Quad8 => with_edges(&Q4, &[(0, 1), (1, 2), (2, 3), (3, 0)]),
        Shape::Tet4 => tet.to_vec(),
        Shape::Tet10 => with_edges(&tet, &[(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]),
        Shape::Wedge6 => wedge.to_vec(),
        Shape::Wedge15 => with_edges(
            &wedge,
            &[
                (0, 1),
                (1, 2),
                (2, 0),
                (3, 4),
                (4, 5),
                (5, 3),
                (0, 3),
                (1, 4),
                (2, 5),
            ],
        ),
        Shape::Hex8 => hex.to_vec(),
        Shape::Hex20 => with_edges(
            &hex,
            &[
                (0, 1),
                (1, 2),
                (2, 3),
                (3, 0),
                (4, 5),
                (5, 6),
                (6, 7),
                (7, 4),
                (0, 4),
                (1, 5),
                (2, 6),
                (3, 7),
            ],
        ),
    }
}

fn eval_dual(shape: Shape, xi: [f64; 3]) -> Vec<Dual> {
    let x = Dual::var(xi[0], 0);
    let y = Dual::var(xi[1], 1);
    let z = Dual::var(xi[2], 2);
    let one = Dual::c(1.0);
    let nodes = node_coords(shape);
    match shape {
        Shape::Tri3 | Shape::Tri6 | Shape::Tet4 | Shape::Tet10 => {
            let l = if shape.dim() == 2 {
                vec![one - x - y, x, y]
            } else {
                vec![one - x - y - z, x, y, z]
            };
            if !shape.is_quadratic() {
                return l;
            }
            let edges: &[(usize, usize)] = if shape.dim() == 2 {
                &[(0, 1), (1, 2), (2, 0)]
            } else {
                &[(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
            };
            let mut n: Vec<Dual> = l.iter().map(|&li| li * (2.0 * li - one)).collect();
            n.extend(edges.iter().map(|&(a, b)| 4.0 * (l[a] * l[b])));
            n
        }
        Shape::Quad4 | Shape::Hex8 => nodes
            .iter()
            .map(|p| {
                let mut v = (one + p[0] * x) * (one + p[1] * y);
                let mut s = 0.25;
                if shape == Shape::Hex8 {
                    v = v * (one + p[2] * z);
                    s = 0.125;
                }
                s * v
            })
            .collect(),
        Shape::Quad8 => nodes
            .iter()
            .map(|p| {
                let fx = one + p[0] * x;
                let fy = one + p[1] * y;
                if p[0] == 0.0 {
                    0.5 * ((one - x * x) * fy)
                } else if p[1] == 0.0 {
                    0.5 * (fx * (one - y * y))
                } else {
                    0.25 * (fx * fy * (p[0] * x + p[1] * y - one))
                }
            })
            .collect(),
        Shape::Hex20 => nodes
            .iter()
            .map(|p| {
                let fx = one + p[0] * x;
                let fy = one + p[1] * y;
                let fz = one + p[2] * z;
                if p[0] == 0.0 {
                    0.25 * ((one - x * x) * fy * fz)
                } else if p[1] == 0.0 {
                    0.25 * (fx * (one - y * y) * fz)
                } else if p[2] == 0.0 {
                    0.25 * (fx * fy * (one - z * z))
                } else {
                    0.125 * (fx * fy * fz * (p[0] * x + p[1] * y + p[2] * z - 2.0 * one))
                }
            })
            .collect(),
        Shape::Wedge6 => {
            let l = [one - x - y, x, y];
            let lo = 0.5 * (one - z);
            let hi = 0.5 * (one + z);
            let mut n: Vec<Dual> = l.iter().map(|&li| li * lo).collect();
            n.extend(l.iter().map(|&li| li * hi));
            n
        }
        Shape::Wedge15 => {
            let l = [one - x - y, x, y];
            let bub = one - z * z;
            let mut n = Vec::with_capacity(15);
            for (zs, f) in [(-1.0, one - z), (1.0, one + z)] {
                let _ = zs;
                for &li in &l {
                    n.push(0.5 * (li * (2.0 * li - one) * f) - 0.5 * (li * bub));
                }
            }
            for f in [one - z, one + z] {
                for &(a, b) in &[(0, 1), (1, 2), (2, 0)] {
                    n.push(2.0 * (l[a] * l[b] * f));
                }
            }
            for &li in &l {
                n.push(li * bub);
            }
            n
        }
    }
}

/// Shape function values at natural coordinates `xi` (unused coordinates ignored).
pub fn values(shape: Shape, xi: [f64; 3]) -> Vec<f64> {
    eval_dual(shape, xi).iter().map(|d| d.v).collect()
}

/// Shape function values and natural derivatives `dN_a/dxi_j` (j < shape.dim()).
///
/// The elements of a mesh ask for the same few points (their quadrature points and nodes)
/// over and over: each thread keeps the last [`CACHED_POINTS`] points it evaluated and
/// hands out copies of the very same values.
pub fn values_and_derivatives(shape: Shape, xi: [f64; 3]) -> (Vec<f64>, Vec<[f64; 3]>) {
    let key = (shape, xi.map(f64::to_bits));
    CACHE.with(|cache| {
        let mut cache = cache.borrow_mut();
        if let Some(hit) = cache.entries.iter().find(|e| e.0 == key) {
            return (hit.1.clone(), hit.2.clone());
        }
        let n = eval_dual(shape, xi);
        let values: Vec<f64> = n.iter().map(|d| d.v).collect();
        let derivatives: Vec<[f64; 3]> = n.iter().map(|d| d.d).collect();
        let entry = (key, values.clone(), derivatives.clone());
        if cache.entries.len() < CACHED_POINTS {
            cache.entries.push(entry);
        } else {
            let at = cache.next;
            cache.entries[at] = entry;
            cache.next = (at + 1) % CACHED_POINTS;
        }
        (values, derivatives)
    })
}

/// Points each thread keeps evaluated (enough for the stiffness points and the nodes of the
/// largest shape).
const CACHED_POINTS: usize = 128;

type CacheKey = (Shape, [u64; 3]);

/// The last points a thread evaluated, replaced oldest first.
#[derive(Default)]
struct PointCache {
    entries: Vec<(CacheKey, Vec<f64>, Vec<[f64; 3]>)>,
    next: usize,
}

thread_local! {
    static CACHE: std::cell::RefCell<PointCache> = std::cell::RefCell::new(PointCache::default());
}
