//! Explicit Runge-Kutta and BDF agree on a small soft body under a time-varying load.

use maxillo_fem::element::mass::MassKind;
use maxillo_fem::element::stiffness::pressure_load;
use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::{Material, Rayleigh};
use maxillo_fem::model::{ElementSection, Model};
use maxillo_fem::time::{
    integrate, Control, LinearStructure, Loaded, Method, Options, SecondOrderSystem,
};

#[test]
fn explicit_and_bdf_agree_on_a_soft_block() {
    let kind = ElementType::from_abaqus("CPE4H").unwrap();
    let mesh = generate::block(kind, [6, 3, 1], [0.03, 0.01, 0.0]);
    let mut mat = Material::isotropic("SOFT", 10e3, 0.45).unwrap();
    mat.density = Some(1000.0);
    let sections = vec![
        ElementSection {
            material: 0,
            orientation: None,
            thickness: 0.03,
        };
        mesh.elements.len()
    ];
    let fixed: Vec<(usize, usize)> = mesh
        .nodes_where(|p| p[0] < 1e-12)
        .into_iter()
        .flat_map(|n| [(n, 0), (n, 1)])
        .collect();
    let model = Model {
        mesh,
        materials: vec![mat],
        sections,
        ..Model::default()
    };
    let s = LinearStructure::new(
        &model,
        &fixed,
        MassKind::Lumped,
        Rayleigh {
            alpha: 5.0,
            beta: 1e-4,
        },
    )
    .unwrap();
    // A unit pressure on the top face, scaled by 50 Pa * sin(2 pi 4 t) and by (1 + 20 u_tip):
    // time-varying and solution-dependent.
    let mut unit = vec![0.0; model.mesh.num_nodes() * 2];
    for (e, f) in model.mesh.faces_where(|p| (p[1] - 0.01).abs() < 1e-12) {
        let el = &model.mesh.elements[e];
        let fe = pressure_load(el.kind, &model.mesh.element_coords(e), f, 1.0, 0.03).unwrap();
        for (a, &n) in el.nodes.iter().enumerate() {
            unit[2 * n] += fe[2 * a];
            unit[2 * n + 1] += fe[2 * a + 1];
        }
    }
    let unit = s.restrict(&unit);
    let tip = model
        .mesh
        .nodes_where(|p| (p[0] - 0.03).abs() < 1e-12 && (p[1] - 0.01).abs() < 1e-12)[0];
    let tip_eq = s
        .dof_map()
        .equations
        .iter()
        .position(|&g| g == 2 * tip + 1)
        .unwrap();
    let system = Loaded {
        structure: &s,
        load: |t: f64, u: &[f64], _v: &[f64], out: &mut [f64]| {
            let a = 50.0 * (2.0 * std::f64::consts::PI * 4.0 * t).sin() * (1.0 + 20.0 * u[tip_eq]);
            for i in 0..out.len() {
                out[i] = a * unit[i];
            }
        },
    };
    let n = s.dofs();
    let mut results = Vec::new();
    for method in [Method::Tsit45, Method::Bdf] {
        let options = Options {
            method,
            rtol: 1e-8,
            atol_u: 1e-12,
            atol_v: 1e-10,
            output_times: (1..=50).map(|i| i as f64 * 0.01).collect(),
            ..Options::default()
        };
        let mut hist = Vec::new();
        let stats = integrate(
            &system,
            &vec![0.0; n],
            &vec![0.0; n],
            &options,
            |_, u, _| {
                hist.push(u[tip_eq]);
                Control::Continue
            },
        )
        .unwrap();
        println!("{}: {stats:?}", method.name());
        results.push(hist);
    }
    let scale = results[0].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = results[0]
        .iter()
        .zip(&results[1])
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!("tip amplitude {scale:.3e} m, largest difference {diff:.3e} m");
    assert!(scale > 1e-5);
    assert!(diff < 1e-3 * scale, "difference {diff} vs {scale}");
}
