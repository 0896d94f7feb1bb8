//! The paper's trends (Figures 10-12) as assertions, and time and mesh convergence.

use maxillo_airway::simulate::{simulate, Setup};
use maxillo_airway::{Command, Resolution};

fn setup(pmax: f64, young: f64) -> Setup {
    let mut s = Setup {
        command: Command::Sine {
            pmax,
            time_scale: 1.0,
        },
        ..Setup::default()
    };
    s.tissue.young = young;
    s
}

fn run(s: &Setup) -> maxillo_airway::Summary {
    let sim = simulate(s).unwrap();
    let (pmax, young) = match s.command {
        Command::Sine { pmax, .. } => (pmax, s.tissue.young),
        _ => (f64::NAN, s.tissue.young),
    };
    println!(
        "pmax {pmax} Pa, E {young} Pa, lateral span {} m: FLI {:.4}, peak flow {:.4e} m^3/s, min area {:.3e} m^2 (initial {:.3e}), closure {}, {} steps, {} rejected",
        s.geometry.lateral_span,
        sim.summary.flow_limitation_index,
        sim.summary.peak_flow,
        sim.summary.min_area,
        sim.summary.initial_min_area,
        sim.summary.closure,
        sim.stats.steps,
        sim.stats.rejected_steps,
    );
    sim.summary
}

#[test]
fn flow_limitation_grows_with_pressure_and_falls_with_stiffness() {
    let low = run(&setup(200.0, 10e3));
    let high = run(&setup(800.0, 10e3));
    // Figure 11: limitation at 800 Pa, fading at 200 Pa.
    assert!(!low.closure && !high.closure);
    assert!(
        low.flow_limitation_index < 0.05,
        "FLI at 200 Pa {}",
        low.flow_limitation_index
    );
    assert!(
        high.flow_limitation_index > 3.0 * low.flow_limitation_index,
        "FLI 800 Pa {} vs 200 Pa {}",
        high.flow_limitation_index,
        low.flow_limitation_index
    );
    // Figure 10: the constriction narrows during inspiration.
    assert!(high.min_area < 0.9 * high.initial_min_area);
    assert!(low.min_area < high.initial_min_area);
    // Figure 12: a stiffer velum limits the flow less.
    let soft = run(&setup(800.0, 5e3));
    let stiff = run(&setup(800.0, 20e3));
    assert!(soft.flow_limitation_index > high.flow_limitation_index);
    assert!(high.flow_limitation_index > stiff.flow_limitation_index);
    // The flow still rises with the drop; less than the rigid channel's sqrt(4) = 2.
    let ratio = high.flow_at_peak_pressure / low.flow_at_peak_pressure;
    assert!(
        ratio > 1.0 && ratio < 2.0,
        "flow ratio 800 / 200 Pa {ratio}"
    );
}

#[test]
fn without_lateral_attachment_the_velum_closes_at_any_breath() {
    // The pure plane-strain velum is a cantilever strip: at 10 kPa it reaches the wall
    // even at 200 Pa.
    let mut s = setup(200.0, 10e3);
    s.geometry.lateral_span = 0.0;
    let free = run(&s);
    assert!(free.closure, "{free:?}");
}

#[test]
fn time_and_mesh_convergence() {
    let base = Setup::default();
    let a = run(&base);
    let b = run(&Setup {
        rtol: base.rtol / 2.0,
        ..base.clone()
    });
    let dq = (a.peak_flow - b.peak_flow).abs() / b.peak_flow;
    let dfli =
        (a.flow_limitation_index - b.flow_limitation_index).abs() / b.flow_limitation_index.abs();
    println!("time: halving the tolerance changes peak flow by {dq:.2e}, FLI by {dfli:.2e}");
    assert!(dq < 5e-3 && dfli < 5e-3);
    let mut runs = Vec::new();
    for k in [1usize, 2, 4] {
        let r = Resolution {
            along: 8 * k,
            through: k,
        };
        let s = run(&Setup {
            resolution: r,
            ..base.clone()
        });
        println!(
            "mesh {} x {}: FLI {:.6}, peak flow {:.7e}, min area {:.7e}",
            r.along, r.through, s.flow_limitation_index, s.peak_flow, s.min_area
        );
        runs.push(s);
    }
    let (e1, e2) = (
        (runs[0].peak_flow - runs[1].peak_flow).abs(),
        (runs[1].peak_flow - runs[2].peak_flow).abs(),
    );
    println!(
        "mesh: peak flow differences {e1:.3e}, {e2:.3e}, observed order {:.2}",
        (e1 / e2).log2()
    );
    assert!(e2 < e1, "no mesh convergence of the peak flow");
    assert!(e2 < 2e-3 * runs[2].peak_flow);
    // The index is read at one output time and the separation point moves from node to
    // node: it converges, but not monotonically.
    let dfli = (runs[1].flow_limitation_index - runs[2].flow_limitation_index).abs();
    assert!(
        dfli < 0.01 * runs[2].flow_limitation_index,
        "FLI change {dfli}"
    );
}
