//! The airflow load on the velum: consistent nodal forces equal the integral of the
//! pressure over the surface; a rigid velum passes the flow of eq. 3.

use maxillo_airway::coupling::CoupledVelum;
use maxillo_airway::simulate::{simulate, Setup};
use maxillo_airway::{Command, Geometry, Pressures, Resolution, Tissue, Velum};

#[test]
fn nodal_forces_equal_the_pressure_integral() {
    let velum = Velum::new(
        &Geometry::default(),
        &Tissue::default(),
        &Resolution::default(),
    )
    .unwrap();
    let sys = CoupledVelum::new(
        &velum,
        Default::default(),
        Command::Constant {
            dp: 500.0,
            duration: 1.0,
        },
        Pressures {
            p_nose: 0.0,
            p_back: 0.0,
        },
    )
    .unwrap();
    let u = vec![0.0; velum.model.mesh.num_nodes() * 2];
    let (f, state) = sys.load(0.0, &u);
    // Only the channel side is loaded (back at 0, tip at p2 = -500): total y force.
    let fy: f64 = f.iter().skip(1).step_by(2).sum();
    let fx: f64 = f.iter().step_by(2).sum();
    // Reference: integrate -p n over the channel surface y = gap(x) (outward normal points
    // to the wall, n ~ (g'(x), -1) / norm) and p2 over the tip face, midpoint rule.
    let g = &velum.geometry;
    let m = 200_000;
    let (mut ix, mut iy) = (0.0, 0.0);
    let h = g.length / m as f64;
    for k in 0..m {
        let x = (k as f64 + 0.5) * h;
        let s = x / g.length;
        let ds = 1e-7;
        let slope = (maxillo_airway::velum::profile_at(&g.gap, s + ds)
            - maxillo_airway::velum::profile_at(&g.gap, s - ds))
            / (2.0 * ds * g.length);
        let p = state.solution.pressure(x);
        // -p * n * dA with n dA = (slope, -1) dx * width.
        ix += -p * slope * h * g.width;
        iy += p * h * g.width;
    }
    let t_tip = maxillo_airway::velum::profile_at(&g.thickness, 1.0);
    ix += -state.solution.p2 * t_tip * g.width;
    println!("fy {fy:.6e} vs {iy:.6e}; fx {fx:.6e} vs {ix:.6e}");
    // Gauss quadrature of a pressure with a kink and a jump at separation.
    assert!((fy - iy).abs() < 1e-4 * iy.abs(), "fy {fy} vs {iy}");
    assert!((fx - ix).abs() < 1e-4 * iy.abs(), "fx {fx} vs {ix}");
    assert!(fy < 0.0, "suction pulls the velum toward the wall");
}

#[test]
fn rigid_velum_passes_the_flow_of_equation_3() {
    let mut setup = Setup::default();
    setup.tissue.young = 1e12;
    setup.tissue.poisson = 0.3;
    setup.tissue.beta = 0.0;
    setup.method = maxillo_fem::time::Method::Bdf;
    setup.outputs = 20;
    let sim = simulate(&setup).unwrap();
    let a0 = setup.geometry.width * maxillo_airway::velum::profile_at(&setup.geometry.gap, 1.0);
    for r in &sim.records {
        let expected = 1.2 * a0 * (2.0 * r.dp.max(0.0) / 1.2).sqrt();
        let err = (r.flow - expected).abs();
        assert!(
            err <= 1e-3 * expected.abs() + 1e-12,
            "t = {}: {} vs {expected}",
            r.t,
            r.flow
        );
    }
    println!("rigid: FLI {:.2e}", sim.summary.flow_limitation_index);
    assert!(sim.summary.flow_limitation_index.abs() < 1e-3);
}
