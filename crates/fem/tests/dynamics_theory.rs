//! HHT dynamics against theory: a one-degree-of-freedom bar, a cantilever's first bending
//! period, and energy conservation of the undamped trapezoidal rule (alpha = 0).

mod common;

use maxillo_fem::element::mass::MassKind;
use maxillo_fem::generate;
use maxillo_fem::material::LinearElastic;
use maxillo_fem::model::{Dynamic, NodalLoad, Prescribed, Procedure, Step};
use maxillo_fem::solve::dynamic::{self, DynamicRecord, DynamicState};
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::newton::{StepStart, System};

fn dynamic_step(dt: f64, total: f64, alpha: f64) -> Step {
    Step {
        procedure: Procedure::Dynamic(Dynamic {
            initial: dt,
            total,
            minimum: dt,
            maximum: dt,
            direct: true,
            alpha,
        }),
        ..Step::new_static("DYN")
    }
}

/// Times at which `x(t)` crosses `level` downwards... or upwards, linearly interpolated.
fn crossings(hist: &[(f64, f64)], level: f64) -> Vec<f64> {
    hist.windows(2)
        .filter(|w| (w[0].1 - level) * (w[1].1 - level) < 0.0)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .collect()
}

#[test]
fn one_dof_bar_oscillates_at_sqrt_k_over_m() {
    // One C3D8 cube, nu = 0, lumped mass; the x = 0 face fixed, y and z fixed everywhere:
    // the x = L face moves as one mass m = rho L^3 / 2 on a spring k = E L.
    let (e, rho, l) = (100.0, 2.0, 1.0);
    let mesh = generate::block(common::kind("C3D8"), [1, 1, 1], [l, l, l]);
    let mut model = common::model_with(
        mesh,
        LinearElastic::Isotropic {
            young: e,
            poisson: 0.0,
        },
        None,
    );
    model.materials[0].density = Some(rho);
    let (k, m) = (e * l, rho * l * l * l / 2.0);
    let omega = (k / m).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let f = 0.4;
    let mut step = dynamic_step(period / 400.0, 2.0 * period, 0.0);
    for n in 0..model.mesh.num_nodes() {
        let x = model.mesh.coords[n][0];
        for d in 1..3 {
            step.prescribed.push(Prescribed {
                node: n,
                dof: d,
                value: 0.0,
            });
        }
        if x < 1e-12 {
            step.prescribed.push(Prescribed {
                node: n,
                dof: 0,
                value: 0.0,
            });
        } else {
            step.nodal_loads.push(NodalLoad {
                node: n,
                dof: 0,
                value: f / 4.0,
            });
        }
    }
    let free = model.mesh.nodes_where(|p| p[0] > 0.5)[0];
    let mut sys = System::new(&model, &step, false, &Options::default()).unwrap();
    let Procedure::Dynamic(d) = step.procedure else {
        unreachable!()
    };
    let mut hist = Vec::new();
    let mut cb = |r: &DynamicRecord, s: &DynamicState| hist.push((r.increment.time, s.u[free * 3]));
    dynamic::solve_dynamic(
        &mut sys,
        &step,
        &d,
        &StepStart::default(),
        None,
        MassKind::Lumped,
        &mut cb,
    )
    .unwrap();
    // u(t) = F/k (1 - cos wt): crossings of F/k at T/4, 3T/4, 5T/4, 7T/4.
    let c = crossings(&hist, f / k);
    assert_eq!(c.len(), 4, "{c:?}");
    let measured = (c[3] - c[1] + c[2] - c[0]) / 2.0;
    let umax = hist.iter().map(|h| h.1).fold(0.0, f64::max);
    println!(
        "1-dof bar: period {measured:.6} vs {period:.6}, peak {umax:.6} vs {:.6}",
        2.0 * f / k
    );
    assert!(
        (measured / period - 1.0).abs() < 1e-4,
        "period {measured} vs {period}"
    );
    assert!((umax / (2.0 * f / k) - 1.0).abs() < 1e-3, "peak {umax}");
}

/// A C3D20 cantilever released from its static deflection under a tip load, or (`kick`)
/// started from rest at u = 0 with the velocity field `v_z = 0.01 x / L`. Returns the
/// theoretical period, omega, the tip history, the records and the initial kinetic energy.
fn cantilever_free_vibration(
    alpha: f64,
    steps_per_period: f64,
    periods: f64,
    kick: bool,
) -> (f64, f64, Vec<(f64, f64)>, Vec<DynamicRecord>) {
    let (l, b, e, rho) = (20.0, 1.0, 1000.0, 1e-3);
    let mesh = generate::block(common::kind("C3D20"), [20, 1, 1], [l, b, b]);
    let mut model = common::model_with(
        mesh,
        LinearElastic::Isotropic {
            young: e,
            poisson: 0.3,
        },
        None,
    );
    model.materials[0].density = Some(rho);
    let inertia = b.powi(4) / 12.0;
    let omega = 1.875_104_f64.powi(2) * (e * inertia / (rho * b * b * l.powi(4))).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut load = Step::new_static("LOAD");
    for n in model.mesh.nodes_where(|p| p[0] < 1e-12) {
        for d in 0..3 {
            load.prescribed.push(Prescribed {
                node: n,
                dof: d,
                value: 0.0,
            });
        }
    }
    let tip = model.mesh.nodes_where(|p| (p[0] - l).abs() < 1e-12);
    for &n in &tip {
        load.nodal_loads.push(NodalLoad {
            node: n,
            dof: 2,
            value: -0.01 / tip.len() as f64,
        });
    }
    let u0 = solve_static(&model, &load, &Options::default()).unwrap().u;
    let mut free = dynamic_step(period / steps_per_period, periods * period, alpha);
    free.prescribed = load.prescribed.clone();
    let mut sys = System::new(&model, &free, false, &Options::default()).unwrap();
    let Procedure::Dynamic(d) = free.procedure else {
        unreachable!()
    };
    let probe = tip[0] * 3 + 2;
    let mut hist = vec![(0.0, u0[probe])];
    let mut records = Vec::new();
    let mut cb = |r: &DynamicRecord, s: &DynamicState| {
        hist.push((r.increment.time, s.u[probe]));
        records.push(r.clone());
    };
    let mut v0 = vec![0.0; u0.len()];
    let start = if kick {
        for (n, c) in model.mesh.coords.iter().enumerate() {
            v0[n * 3 + 2] = 0.01 * c[0] / l;
        }
        StepStart::default()
    } else {
        StepStart {
            u: Some(u0),
            f_ext: None,
        }
    };
    dynamic::solve_dynamic(
        &mut sys,
        &free,
        &d,
        &start,
        kick.then_some(v0.as_slice()),
        MassKind::Consistent,
        &mut cb,
    )
    .unwrap();
    (period, omega, hist, records)
}

#[test]
fn cantilever_first_bending_period_matches_beam_theory() {
    let (period, _, hist, _) = cantilever_free_vibration(-0.05, 80.0, 3.0, false);
    let c = crossings(&hist, 0.0);
    assert!(c.len() >= 5, "{c:?}");
    let measured = (c[4] - c[0]) / 2.0;
    println!(
        "cantilever: first bending period {measured:.5} vs Euler-Bernoulli {period:.5} ({:+.2} %)",
        100.0 * (measured / period - 1.0)
    );
    assert!(
        (measured / period - 1.0).abs() < 0.02,
        "{measured} vs {period}"
    );
}

#[test]
fn undamped_trapezoidal_rule_conserves_energy() {
    // From rest at u = 0 with an initial velocity (so a_0 = 0 exactly): kinetic plus strain
    // energy stays at the initial kinetic energy with alpha = 0.
    let (_, _, _, records) = cantilever_free_vibration(0.0, 40.0, 2.0, true);
    let e0 = records[0].kinetic + records[0].internal;
    let drift = records
        .iter()
        .map(|r| (r.kinetic + r.internal - r.external_work - e0).abs())
        .fold(0.0, f64::max);
    println!(
        "trapezoidal: largest energy drift {:.2e} of the energy",
        drift / e0
    );
    assert!(drift <= 1e-9 * e0, "drift {drift} vs {e0}");
    // HHT with alpha < 0 dissipates.
    let (_, _, _, damped) = cantilever_free_vibration(-0.3, 40.0, 2.0, true);
    let last = damped.last().unwrap();
    assert!(last.kinetic + last.internal < (1.0 - 1e-4) * e0);
}
