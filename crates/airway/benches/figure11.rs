//! Figure 11's run (0.25 s command, pmax = 800 Pa, default mesh) and the physical breath
//! (time scale 10): wall time per phase and integrator counts.
//!
//! Run: `cargo bench -p maxillo-airway --bench figure11`.

use std::time::Instant;

use maxillo_airway::{simulate, Command, Setup};
use maxillo_fem::time::Method;

fn run(label: &str, setup: &Setup) {
    let t = Instant::now();
    match simulate(setup) {
        Ok(sim) => {
            let s = &sim.stats;
            println!(
                "{label}: {:.3} s wall (mesh {:.4}, assemble {:.4}, integrate {:.3}); rhs {}, steps {}, rejected {}, jacobians {}; FLI {:.4}, peak flow {:.4e} m^3/s",
                t.elapsed().as_secs_f64(),
                sim.timings.mesh,
                sim.timings.assemble,
                sim.timings.integrate,
                s.rhs_evaluations,
                s.steps,
                s.rejected_steps,
                s.jacobian_evaluations,
                sim.summary.flow_limitation_index,
                sim.summary.peak_flow
            );
        }
        Err(e) => println!("{label}: failed: {e}"),
    }
}

fn main() {
    println!("host: {}", maxillo_geometry::host::describe());
    let fig11 = Setup::default();
    run("figure 11, 0.25 s, tsit45", &fig11);
    run(
        "figure 11, 0.25 s, esdirk34",
        &Setup {
            method: Method::Esdirk34,
            ..fig11.clone()
        },
    );
    run(
        "figure 11, 0.25 s, bdf",
        &Setup {
            method: Method::Bdf,
            ..fig11.clone()
        },
    );
    for method in [Method::Tsit45, Method::Esdirk34] {
        let breath = Setup {
            command: Command::Sine {
                pmax: 800.0,
                time_scale: 10.0,
            },
            method,
            ..Setup::default()
        };
        run(
            &format!("physical breath, 2.5 s, {}", method.name()),
            &breath,
        );
    }
}
