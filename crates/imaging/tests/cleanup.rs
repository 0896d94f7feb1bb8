//! Surface clean-up: components, cavity filling, Taubin smoothing, decimation.

use maxillo_imaging::decimate::decimate;
use maxillo_imaging::smooth::taubin;
use maxillo_imaging::{marching_cubes, Affine, Volume};

fn field(n: usize, h: f64, f: impl Fn([f64; 3]) -> f64) -> Volume {
    let o = -0.5 * h * (n - 1) as f64;
    let a = Affine::from_axes(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [h; 3],
        [o; 3],
    );
    let mut data = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                data.push(f(a.apply([i as f64, j as f64, k as f64])) as f32);
            }
        }
    }
    Volume::new([n; 3], data, a).unwrap()
}

fn len(p: [f64; 3]) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

#[test]
fn taubin_smooths_without_shrinking() {
    // a binary (staircase) ball
    let vol = field(48, 0.5, |p| if len(p) < 10.0 { 1.0 } else { 0.0 });
    let mut m = marching_cubes(&vol, 0.5);
    let v0 = m.volume();
    let spread = |m: &maxillo_imaging::TriMesh| {
        let r: Vec<f64> = m.vertices.iter().map(|&p| len(p)).collect();
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64).sqrt()
    };
    let s0 = spread(&m);
    taubin(&mut m, 10);
    assert!(
        (m.volume() / v0 - 1.0).abs() < 0.01,
        "volume {} vs {v0}",
        m.volume()
    );
    assert!(spread(&m) < s0, "radius spread {} vs {s0}", spread(&m));
    assert_eq!(m.edge_stats().boundary, 0);
}

#[test]
fn decimation_keeps_a_closed_manifold() {
    let vol = field(48, 0.5, |p| 10.0 - len(p));
    let m = marching_cubes(&vol, 0.0);
    let target = m.triangles.len() / 10;
    let d = decimate(&m, target);
    assert!(
        d.triangles.len() <= target + 2,
        "{} > {target}",
        d.triangles.len()
    );
    let s = d.edge_stats();
    assert_eq!((s.boundary, s.non_manifold, s.misoriented), (0, 0, 0));
    assert_eq!(d.euler_characteristic(), 2);
    assert!((d.volume() / m.volume() - 1.0).abs() < 0.01);
    for p in &d.vertices {
        assert!((len(*p) - 10.0).abs() < 0.3);
    }
}

#[test]
fn components_and_cavities() {
    // a hollow ball (a shell) next to a small solid ball
    let vol = field(60, 0.5, |p| {
        let shell = (len(p) - 9.0).abs() - 2.0;
        let small = len([p[0] - 12.5, p[1] - 12.5, p[2] - 12.5]) - 1.5;
        -(shell.min(small))
    });
    let m = marching_cubes(&vol, 0.0);
    let (_, sizes) = m.components();
    assert_eq!(sizes.len(), 3, "outer, inner and small sphere");
    assert_eq!(m.largest_components(1).euler_characteristic(), 2);
    let mut filled = vol.clone();
    assert!(filled.fill_cavities(0.0) > 0);
    let f = marching_cubes(&filled, 0.0);
    let (_, sizes) = f.components();
    assert_eq!(sizes.len(), 2, "the cavity is gone");
}
