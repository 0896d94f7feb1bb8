//! Marching cubes on analytic fields: closed, manifold, oriented, accurate.

use maxillo_imaging::{marching_cubes, Affine, TriMesh, Volume};

/// Samples `f` on an `n^3` grid of spacing `h` centred on the origin.
fn sample(n: usize, h: f64, f: impl Fn([f64; 3]) -> f64) -> Volume {
    let o = -0.5 * h * (n - 1) as f64;
    let affine = Affine::from_axes(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [h; 3],
        [o; 3],
    );
    let mut data = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                data.push(f(affine.apply([i as f64, j as f64, k as f64])) as f32);
            }
        }
    }
    Volume::new([n; 3], data, affine).unwrap()
}

fn assert_closed_manifold(m: &TriMesh) {
    let s = m.edge_stats();
    assert_eq!(s.boundary, 0, "boundary edges");
    assert_eq!(s.non_manifold, 0, "non-manifold edges");
    assert_eq!(s.misoriented, 0, "inconsistently oriented edges");
}

fn len(p: [f64; 3]) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

#[test]
fn sphere_is_closed_and_accurate() {
    let (r, h) = (10.0, 0.25);
    let n = (2.0 * r / h) as usize + 8;
    // inside = value > iso: use r - |p|
    let vol = sample(n, h, |p| r - len(p));
    let m = marching_cubes(&vol, 0.0);
    assert_closed_manifold(&m);
    assert_eq!(m.euler_characteristic(), 2);
    let (v, a) = (m.volume(), m.area());
    let (v0, a0) = (
        4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
        4.0 * std::f64::consts::PI * r * r,
    );
    assert!((v / v0 - 1.0).abs() < 0.01, "volume {v} vs {v0}");
    assert!((a / a0 - 1.0).abs() < 0.01, "area {a} vs {a0}");
    let half_diag = 0.5 * h * 3f64.sqrt();
    for p in &m.vertices {
        assert!((len(*p) - r).abs() < half_diag);
    }
    // outward normals
    for t in m.triangles.iter().step_by(97) {
        let n = m.triangle_normal(t);
        let c = m.corners(t)[0];
        assert!(n[0] * c[0] + n[1] * c[1] + n[2] * c[2] > 0.0);
    }
}

#[test]
fn torus_has_genus_one() {
    let (big, small, h) = (8.0, 3.0, 0.2);
    let n = (2.0 * (big + small) / h) as usize + 8;
    let vol = sample(n, h, |p| {
        let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - big;
        small - (q * q + p[2] * p[2]).sqrt()
    });
    let m = marching_cubes(&vol, 0.0);
    assert_closed_manifold(&m);
    assert_eq!(m.euler_characteristic(), 0);
    let pi = std::f64::consts::PI;
    let (v0, a0) = (
        2.0 * pi * pi * big * small * small,
        4.0 * pi * pi * big * small,
    );
    assert!(
        (m.volume() / v0 - 1.0).abs() < 0.01,
        "volume {} vs {v0}",
        m.volume()
    );
    assert!(
        (m.area() / a0 - 1.0).abs() < 0.01,
        "area {} vs {a0}",
        m.area()
    );
    let half_diag = 0.5 * h * 3f64.sqrt();
    for p in &m.vertices {
        let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - big;
        assert!(((q * q + p[2] * p[2]).sqrt() - small).abs() < half_diag);
    }
}

#[test]
fn touching_spheres_stay_manifold() {
    // Two unit-ish spheres whose surfaces touch at the origin, sampled so that grid points
    // fall on the contact: ambiguous faces appear there.
    for (h, offset) in [(0.5, 4.0), (0.5, 4.25), (0.37, 4.0)] {
        let n = 40;
        let vol = sample(n, h, |p| {
            let a = 4.0 - len([p[0] - offset, p[1], p[2]]);
            let b = 4.0 - len([p[0] + offset, p[1], p[2]]);
            a.max(b)
        });
        let m = marching_cubes(&vol, 0.0);
        assert_closed_manifold(&m);
        let (_, sizes) = m.components();
        let chi = m.euler_characteristic();
        // two spheres (chi 4) or, when joined by a neck, one (chi 2)
        assert!(chi == 4 || chi == 2, "chi {chi}, components {sizes:?}");
        assert_eq!(chi, 2 * sizes.len() as i64);
    }
}

#[test]
fn white_noise_is_closed_manifold() {
    // Every one of the 256 cases, ambiguous faces and cubes included, occurs in noise.
    let n = 24;
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut data = Vec::new();
    for _ in 0..n * n * n {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        data.push(((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) as f32);
    }
    for flip in [false, true] {
        let mut affine = Affine::IDENTITY;
        if flip {
            affine.m[0][0] = -1.0;
        }
        let vol = Volume::new([n; 3], data.clone(), affine).unwrap();
        let m = marching_cubes(&vol, 0.0);
        assert!(m.triangles.len() > 1000);
        assert_closed_manifold(&m);
        // each closed component encloses positive volume
        assert!(m.volume() > 0.0);
        // per-vertex link is a single fan: V - E + F = sum over components of 2 - 2g
        let chi = m.euler_characteristic();
        assert_eq!(chi % 2, 0);
    }
}

#[test]
fn output_is_independent_of_thread_count() {
    let vol = sample(70, 0.3, |p| 9.0 - len(p) + 0.5 * (p[0] * 0.7).sin());
    let a = marching_cubes(&vol, 0.0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| marching_cubes(&vol, 0.0));
    assert_eq!(a, b);
}
