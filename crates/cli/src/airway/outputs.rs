//! What `airway simulate` writes: the flow over time, the velum VTUs and Figures 9-10.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use maxillo_airway::simulate::{Setup, Simulation};
use maxillo_airway::Command as Breath;
use maxillo_io::vtu::{write_pvd, Values};

use crate::output;
use crate::plot::{self, Curve, MeshPanel};
use crate::results::write_vtu;

pub(super) fn write_simulation(dir: &Path, setup: &Setup, sim: &Simulation) -> Result<()> {
    output::ensure_dir(dir)?;
    let mut csv = String::from(
        "t_s,dp_Pa,flow_m3_per_s,flow_rigid_m3_per_s,min_area_m2,x_min_m,x_separation_m,min_gap_m,contact\n",
    );
    for r in &sim.records {
        let _ = writeln!(
            csv,
            "{},{},{:e},{:e},{:e},{},{},{:e},{}",
            r.t,
            r.dp,
            r.flow,
            r.flow_rigid,
            r.min_area,
            r.x_min,
            r.x_separation,
            r.min_gap,
            u8::from(r.contact)
        );
    }
    output::write_bytes(&dir.join("flow.csv"), csv.as_bytes())?;
    // VTUs of the deformed velum with the wall pressure on the channel side.
    let velum = &sim.velum;
    let mesh = &velum.model.mesh;
    let stride = (sim.records.len() / 25).max(1);
    let mut entries = Vec::new();
    for (k, r) in sim.records.iter().enumerate() {
        if k % stride != 0 && k + 1 != sim.records.len() {
            continue;
        }
        let disp: Vec<[f64; 3]> = (0..mesh.num_nodes())
            .map(|n| [r.u[2 * n], r.u[2 * n + 1], 0.0])
            .collect();
        let mut pressure = vec![setup.pressures.p_nose; mesh.num_nodes()];
        for (i, &n) in velum.channel_nodes.iter().enumerate() {
            pressure[n] = r.channel_pressure[i];
        }
        let name = format!("velum_{k:04}.vtu");
        write_vtu(
            &dir.join(&name),
            mesh,
            &[
                ("displacement", Values::Vectors(&disp)),
                ("pressure", Values::Scalars(&pressure)),
            ],
            &[],
        )?;
        entries.push((r.t, name));
    }
    let refs: Vec<(f64, &str)> = entries.iter().map(|(t, n)| (*t, n.as_str())).collect();
    write_pvd(&dir.join("velum.pvd"), &refs)?;
    figures(dir, setup, sim)
}

fn closed_mm(points: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points.iter().map(|p| (p[0] * 1e3, p[1] * 1e3)).collect();
    if let Some(&first) = v.first() {
        v.push(first);
    }
    v
}

/// Figure 9 (the command), Figure 10 (the velum's outline over the breath) and the flow.
fn figures(dir: &Path, setup: &Setup, sim: &Simulation) -> Result<()> {
    let velum = &sim.velum;
    // Figure 9: the command.
    let (t0, t1) = setup.command.span();
    let cmd: Vec<(f64, f64)> = (0..=200)
        .map(|i| {
            let t = t0 + (t1 - t0) * i as f64 / 200.0;
            (t, setup.command.dp(t))
        })
        .collect();
    plot::lines(
        &dir.join("command.png"),
        "Command p1 - p2 (Figure 9)",
        "t (s)",
        "p1 - p2 (Pa)",
        &[Curve {
            label: "p1 - p2".into(),
            points: cmd,
        }],
    )?;
    // Figure 10: outlines at t = 0, 0.025, ..., 0.125 (times the time scale).
    let ts = match setup.command {
        Breath::Sine { time_scale, .. } => time_scale,
        _ => (t1 - t0) / 0.25,
    };
    let reference: Vec<(f64, f64)> = closed_mm(&velum.outline(None));
    let wall = vec![(-2.0, 0.0), (velum.geometry.length * 1e3 + 4.0, 0.0)];
    let mut panels = Vec::new();
    for i in 0..6 {
        let want = t0 + 0.025 * i as f64 * ts;
        if let Some(r) = sim
            .records
            .iter()
            .min_by(|a, b| (a.t - want).abs().total_cmp(&(b.t - want).abs()))
        {
            panels.push(MeshPanel {
                title: format!("t = {:.3} s", r.t),
                reference: vec![reference.clone(), wall.clone()],
                deformed: vec![closed_mm(&velum.outline(Some(&r.u)))],
            });
        }
    }
    plot::mesh_panels(
        &dir.join("outline.png"),
        &panels,
        3,
        "Velum outline, reference (grey) and deformed (Figure 10), mm",
    )?;
    let flow: Vec<(f64, f64)> = sim.records.iter().map(|r| (r.t, r.flow * 1e3)).collect();
    let rigid: Vec<(f64, f64)> = sim
        .records
        .iter()
        .map(|r| (r.t, r.flow_rigid * 1e3))
        .collect();
    plot::lines(
        &dir.join("flow.png"),
        "Volume flow",
        "t (s)",
        "Phi (L/s)",
        &[
            Curve {
                label: "deformable velum".into(),
                points: flow,
            },
            Curve {
                label: "rigid velum".into(),
                points: rigid,
            },
        ],
    )?;
    Ok(())
}
