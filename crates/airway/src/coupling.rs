//! Flow-structure coupling: the velum's channel-side surface carries the flow pressure.
//!
//! At every right-hand-side evaluation the channel area is recomputed from the current
//! displacement (gap between the deformed channel-side surface and the wall, times the
//! width), the flow law gives Phi and p(x), and consistent nodal loads are integrated on
//! the channel faces: p(x) up to separation, the downstream pressure beyond. Small strain:
//! loads act on the reference surface, the pressure of a material point is the one at its
//! reference abscissa.
//!
//! The opposite surface (the nasopharynx side, away from the channel) carries the tissue
//! pressure `p_back`: the upstream pressure at ambient, 0 Pa gauge, by default. A mask
//! pressure (CPAP) raises both ends of the channel but not the back side. The free end
//! (uvula tip) faces the oropharynx and carries the downstream pressure.
//!
//! Lateral attachment: each channel-side node is held by a spring toward its rest
//! position, the transverse bending stiffness of the velum between its lateral
//! attachments times the node's share of the surface (see
//! [`crate::velum::Geometry::lateral_support`]).
//!
//! Contact: the wall is the line y = 0. A channel-side node that passes it receives a
//! penalty force `penalty * penetration * (its share of the channel area)` pushing it back,
//! so the velum touches the wall with a small, controlled penetration; the area is
//! clamped at zero and a zero minimum area is a closure (apnea).

use maxillo_fem::element::stiffness::{pressure_load, surface_load_with};
use maxillo_fem::time::{LinearStructure, SecondOrderSystem};

use crate::flow::{FlowSeparation, FlowSolution};
use crate::velum::Velum;
use crate::{AirwayError, Command};

/// Pressures at the ends of the channel and on the back of the velum.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Pressures {
    /// Upstream (nose/mask) pressure, Pa gauge; p2 = p_nose - dp(t).
    pub p_nose: f64,
    /// Pressure on the velum's opposite surface, Pa gauge.
    pub p_back: f64,
}

impl Default for Pressures {
    fn default() -> Self {
        Pressures {
            p_nose: 0.0,
            p_back: 0.0,
        }
    }
}

/// The coupled velum: a [`SecondOrderSystem`] whose external force is the airflow load.
pub struct CoupledVelum<'a> {
    pub velum: &'a Velum,
    pub structure: LinearStructure,
    pub law: FlowSeparation,
    pub command: Command,
    pub pressures: Pressures,
    /// Contact penalty, Pa per m of penetration.
    pub penalty: f64,
    back_unit: Vec<f64>,
    tip_unit: Vec<f64>,
    /// Channel area share of each channel node, m^2 (for the penalty).
    share: Vec<f64>,
    /// The channel faces' quadrature: abscissa of each point and the full-dof nodal
    /// forces of a unit pressure there (the consistent load of p(x) is their sum
    /// weighted by p at each point).
    channel_quadrature: Vec<(f64, Vec<(usize, f64)>)>,
    x_ref: Vec<f64>,
}

/// What the flow is for one displacement.
#[derive(Clone, Debug)]
pub struct FlowState {
    pub solution: FlowSolution,
    /// Smallest gap (negative: penetration), m.
    pub min_gap: f64,
    pub contact: bool,
}

impl<'a> CoupledVelum<'a> {
    /// Assembles the structure.
    ///
    /// # Errors
    /// [`AirwayError`] when the FE model cannot be assembled.
    pub fn new(
        velum: &'a Velum,
        law: FlowSeparation,
        command: Command,
        pressures: Pressures,
    ) -> Result<Self, AirwayError> {
        law.validate()?;
        command.validate()?;
        let mut structure = LinearStructure::new(
            &velum.model,
            &velum.fixed,
            maxillo_fem::element::mass::MassKind::Lumped,
            maxillo_fem::material::Rayleigh {
                alpha: velum.tissue.alpha,
                beta: velum.tissue.beta,
            },
        )
        .map_err(|e| AirwayError::Model(e.to_string()))?;
        let mesh = &velum.model.mesh;
        let nd = mesh.num_nodes() * 2;
        let unit = |faces: &[(usize, usize)]| {
            let mut f = vec![0.0; nd];
            for &(e, face) in faces {
                let el = &mesh.elements[e];
                let coords = mesh.element_coords(e);
                if let Some(fe) = pressure_load(el.kind, &coords, face, 1.0, velum.geometry.width) {
                    for (a, &n) in el.nodes.iter().enumerate() {
                        f[2 * n] += fe[2 * a];
                        f[2 * n + 1] += fe[2 * a + 1];
                    }
                }
            }
            f
        };
        let back_unit = unit(&velum.back_faces);
        let tip_unit = unit(&velum.tip_faces);
        let channel_unit = unit(&velum.channel_faces);
        let share: Vec<f64> = velum
            .channel_nodes
            .iter()
            .map(|&n| channel_unit[2 * n + 1].abs())
            .collect();
        let (geom, tissue) = (&velum.geometry, &velum.tissue);
        let springs: Vec<(usize, usize, f64)> = velum
            .channel_nodes
            .iter()
            .zip(&share)
            .map(|(&n, &a)| {
                let k = geom.lateral_support(mesh.coords[n][0], tissue.young, tissue.poisson);
                (n, 1, k * a)
            })
            .collect();
        structure
            .add_springs(&springs)
            .map_err(|e| AirwayError::Model(e.to_string()))?;
        let channel_quadrature = quadrature(velum);
        let x_ref = velum
            .channel_nodes
            .iter()
            .map(|&n| mesh.coords[n][0])
            .collect();
        Ok(CoupledVelum {
            velum,
            structure,
            law,
            command,
            pressures,
            penalty: 1.0e8,
            back_unit,
            tip_unit,
            share,
            channel_quadrature,
            x_ref,
        })
    }

    /// The channel area profile (x, A) for a full displacement vector, with the outlet
    /// point past the tip; and the smallest gap.
    pub fn profile(&self, u_full: Option<&[f64]>) -> (Vec<f64>, Vec<f64>, f64) {
        let mesh = &self.velum.model.mesh;
        let w = self.velum.geometry.width;
        let mut x = self.x_ref.clone();
        let mut area = Vec::with_capacity(x.len() + 1);
        let mut min_gap = f64::INFINITY;
        for &n in &self.velum.channel_nodes {
            let uy = u_full.map_or(0.0, |u| u[2 * n + 1]);
            let gap = mesh.coords[n][1] + uy;
            min_gap = min_gap.min(gap);
            area.push(w * gap.max(0.0));
        }
        let len = self.velum.geometry.length;
        x.push(len * (1.0 + 1e-3));
        area.push(self.velum.geometry.outlet_area);
        (x, area, min_gap)
    }

    /// The flow for a full displacement vector at time t.
    pub fn flow(&self, t: f64, u_full: Option<&[f64]>) -> FlowState {
        let p1 = self.pressures.p_nose;
        self.flow_with(p1, p1 - self.command.dp(t), u_full)
    }

    /// The flow for given end pressures p1 (nasopharynx end) and p2 (oropharynx end).
    pub fn flow_with(&self, p1: f64, p2: f64, u_full: Option<&[f64]>) -> FlowState {
        let (x, area, min_gap) = self.profile(u_full);
        let solution = self.law.solve(&x, &area, p1, p2);
        FlowState {
            solution,
            min_gap,
            contact: min_gap <= 0.0,
        }
    }

    /// Nodal forces (full dof vector) of the flow and contact for a full displacement.
    pub fn load(&self, t: f64, u_full: &[f64]) -> (Vec<f64>, FlowState) {
        let state = self.flow(t, Some(u_full));
        let f = self.load_for(&state, u_full);
        (f, state)
    }

    /// Nodal forces (full dof vector) of a given flow state.
    pub fn load_for(&self, state: &FlowState, u_full: &[f64]) -> Vec<f64> {
        let mesh = &self.velum.model.mesh;
        let sol = &state.solution;
        let mut f = vec![0.0; u_full.len()];
        for (x, forces) in &self.channel_quadrature {
            let p = sol.pressure(*x);
            for &(g, c) in forces {
                f[g] += p * c;
            }
        }
        let p_tip = sol.p2;
        for i in 0..f.len() {
            f[i] += self.pressures.p_back * self.back_unit[i] + p_tip * self.tip_unit[i];
        }
        if state.contact {
            for (k, &n) in self.velum.channel_nodes.iter().enumerate() {
                let gap = mesh.coords[n][1] + u_full[2 * n + 1];
                if gap < 0.0 {
                    f[2 * n + 1] += self.penalty * (-gap) * self.share[k];
                }
            }
        }
        f
    }

    /// The flow through the undeformed channel at time t (the rigid-velum reference).
    pub fn rigid_flow(&self, t: f64) -> FlowSolution {
        self.flow(t, None).solution
    }
}

impl SecondOrderSystem for CoupledVelum<'_> {
    fn dofs(&self) -> usize {
        self.structure.dofs()
    }
    fn mass_mul(&self, x: &[f64], out: &mut [f64]) {
        self.structure.mass_mul(x, out)
    }
    fn mass_solve(&self, x: &mut [f64]) {
        self.structure.mass_solve(x)
    }
    fn damping_force(&self, u: &[f64], v: &[f64], out: &mut [f64]) {
        self.structure.damping_force(u, v, out)
    }
    fn internal_force(&self, u: &[f64], out: &mut [f64]) {
        self.structure.internal_force(u, out)
    }
    fn restoring_force(&self, u: &[f64], v: &[f64], out: &mut [f64], scratch: &mut [f64]) {
        self.structure.restoring_force(u, v, out, scratch)
    }
    fn tangent_mul(&self, u: &[f64], du: &[f64], out: &mut [f64]) {
        self.structure.tangent_mul(u, du, out)
    }
    fn damping_mul(&self, u: &[f64], dv: &[f64], out: &mut [f64]) {
        self.structure.damping_mul(u, dv, out)
    }
    fn external_force(&self, t: f64, u: &[f64], _v: &[f64], out: &mut [f64]) {
        let full = self.structure.expand(u);
        let (f, _) = self.load(t, &full);
        for (o, &g) in out.iter_mut().zip(&self.structure.dof_map().equations) {
            *o = f[g];
        }
    }
}

/// The channel faces' quadrature points and the nodal forces of a unit pressure at each,
/// taken from the consistent surface load by applying the pressure at one point at a time.
fn quadrature(velum: &Velum) -> Vec<(f64, Vec<(usize, f64)>)> {
    let mesh = &velum.model.mesh;
    let w = velum.geometry.width;
    let mut out = Vec::new();
    for &(e, face) in &velum.channel_faces {
        let el = &mesh.elements[e];
        let coords = mesh.element_coords(e);
        let points = std::cell::RefCell::new(Vec::new());
        let _ = surface_load_with(el.kind, &coords, face, w, |x, _| {
            points.borrow_mut().push(x);
            [0.0; 3]
        });
        for q in points.into_inner() {
            let fe = surface_load_with(el.kind, &coords, face, w, |x, n| {
                if x == q {
                    [-n[0], -n[1], 0.0]
                } else {
                    [0.0; 3]
                }
            });
            if let Some(fe) = fe {
                let forces = el
                    .nodes
                    .iter()
                    .enumerate()
                    .flat_map(|(a, &nn)| [(2 * nn, fe[2 * a]), (2 * nn + 1, fe[2 * a + 1])])
                    .filter(|&(_, c)| c != 0.0)
                    .collect();
                out.push((q[0], forces));
            }
        }
    }
    out
}
