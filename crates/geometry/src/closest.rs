//! Exact closest point on a triangle (Ericson, *Real-Time Collision Detection*, 5.1.5):
//! the Voronoi region of the query among the triangle's vertices, edges and face.

use crate::vec3::{add, dot, scale, sub, V3};

/// Where on the triangle the closest point lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// Vertex `0`, `1` or `2`.
    Vertex(u8),
    /// Edge `k` from vertex `k` to vertex `(k + 1) % 3`.
    Edge(u8),
    /// The interior of the face.
    Face,
}

/// The closest point on a triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleClosest {
    /// The closest point, same units as the input.
    pub point: V3,
    /// Its barycentric coordinates on `(a, b, c)` (non-negative, summing to 1).
    pub barycentric: V3,
    pub feature: Feature,
}

/// The point of triangle `(a, b, c)` closest to `p`. Degenerate triangles (zero area)
/// are handled: the result is then a closest point of one of their edges or vertices.
pub fn closest_on_triangle(p: V3, a: V3, b: V3, c: V3) -> TriangleClosest {
    let at = |point: V3, barycentric: V3, feature| TriangleClosest {
        point,
        barycentric,
        feature,
    };
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return at(a, [1.0, 0.0, 0.0], Feature::Vertex(0));
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return at(b, [0.0, 1.0, 0.0], Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return at(add(a, scale(ab, v)), [1.0 - v, v, 0.0], Feature::Edge(0));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return at(c, [0.0, 0.0, 1.0], Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return at(add(a, scale(ac, w)), [1.0 - w, 0.0, w], Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return at(
            add(b, scale(sub(c, b), w)),
            [0.0, 1.0 - w, w],
            Feature::Edge(1),
        );
    }
    let denom = va + vb + vc;
    if denom <= 0.0 || !denom.is_finite() {
        // degenerate (collinear) triangle: the best of its three edges
        return degenerate(p, a, b, c);
    }
    let v = vb / denom;
    let w = vc / denom;
    at(
        add(a, add(scale(ab, v), scale(ac, w))),
        [1.0 - v - w, v, w],
        Feature::Face,
    )
}

fn on_segment(p: V3, a: V3, b: V3) -> (V3, f64) {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (add(a, scale(ab, t)), t)
}

fn degenerate(p: V3, a: V3, b: V3, c: V3) -> TriangleClosest {
    let corners = [a, b, c];
    let mut best: Option<(f64, TriangleClosest)> = None;
    for k in 0..3 {
        let (q, t) = on_segment(p, corners[k], corners[(k + 1) % 3]);
        let mut bary = [0.0; 3];
        bary[k] = 1.0 - t;
        bary[(k + 1) % 3] = t;
        let d = dot(sub(p, q), sub(p, q));
        if best.is_none_or(|(bd, _)| d < bd) {
            let res = TriangleClosest {
                point: q,
                barycentric: bary,
                feature: Feature::Edge(k as u8),
            };
            best = Some((d, res));
        }
    }
    best.map_or(
        TriangleClosest {
            point: a,
            barycentric: [1.0, 0.0, 0.0],
            feature: Feature::Vertex(0),
        },
        |b| b.1,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vec3::{dist, norm};

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn matches_dense_sampling() {
        let mut s = 7u64;
        let mut r = || 4.0 * lcg(&mut s) - 2.0;
        for _ in 0..300 {
            let (a, b, c, p) = (
                [r(), r(), r()],
                [r(), r(), r()],
                [r(), r(), r()],
                [r(), r(), r()],
            );
            let q = closest_on_triangle(p, a, b, c);
            let bsum: f64 = q.barycentric.iter().sum();
            assert!((bsum - 1.0).abs() < 1e-12);
            let rec = add(
                scale(a, q.barycentric[0]),
                add(scale(b, q.barycentric[1]), scale(c, q.barycentric[2])),
            );
            assert!(dist(rec, q.point) < 1e-9);
            let d = dist(p, q.point);
            // no sample of the triangle is closer
            let n = 60;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let x = add(a, add(scale(sub(b, a), u), scale(sub(c, a), v)));
                    assert!(dist(p, x) >= d - 1e-9);
                }
            }
        }
    }

    #[test]
    fn regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let f = closest_on_triangle([0.2, 0.2, 3.0], a, b, c);
        assert_eq!(f.feature, Feature::Face);
        assert!(norm(sub(f.point, [0.2, 0.2, 0.0])) < 1e-14);
        assert_eq!(
            closest_on_triangle([-1.0, -1.0, 0.5], a, b, c).feature,
            Feature::Vertex(0)
        );
        assert_eq!(
            closest_on_triangle([0.5, -1.0, 0.0], a, b, c).feature,
            Feature::Edge(0)
        );
        assert_eq!(
            closest_on_triangle([1.0, 1.0, 0.0], a, b, c).feature,
            Feature::Edge(1)
        );
        assert_eq!(
            closest_on_triangle([-1.0, 0.5, 0.0], a, b, c).feature,
            Feature::Edge(2)
        );
        let line = closest_on_triangle([0.5, 1.0, 0.0], a, b, [2.0, 0.0, 0.0]);
        assert!((line.point[1]).abs() < 1e-14 && (line.point[0] - 0.5).abs() < 1e-14);
    }
}
