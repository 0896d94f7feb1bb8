//! Real-time planning: the model is factored once and solved for each segment's six rigid
//! unit motions (three 1 mm translations along x, y, z and three 1 rad linearised
//! rotations about x, y, z through the segment's default pivot); any plan is then their
//! linear combination, small rotations linearised ([`Kinematics::Linearised`]). The
//! combination is the linear solve of the linearised plan, up to round-off.
//!
//! A rotation `w` about a pivot `q` is the rotation `w` about the default pivot `p` plus
//! the translation `w x (p - q)`.
//!
//! The linear problem solved: the bone-attached nodes prescribed, the tissue released by
//! the Le Fort I access tied to the bone's tangent plane at rest (bilateral, linear:
//! [`SurgeryModel::ties`] with [`Kinematics::Linearised`]), the mucosa over the teeth free.
//! It equals [`SurgeryModel::predict`] without `sliding`, linearised, to round-off.
//!
//! With `sliding` the mucosa over the teeth and the released tissue slide in contact on
//! the moved bone and teeth instead. Contact is not linear in the motion, so the planner
//! also keeps the model's flexibility at those nodes (their response to a unit force
//! each, [`Flexibility`]): a plan's combined responses are the answer without contact,
//! and the contact iterations run on the flexibility, each a dense solve of the size of
//! the nodes touching ([`maxillo_fem::contact::solve_contact_condensed`]). That equals
//! [`SurgeryModel::predict`] with `sliding`, linearised, to round-off, in the same
//! iterations.

use std::time::Instant;

use maxillo_fem::assembly::{self, Dof, DofMap};
use maxillo_fem::contact::{default_penalty, solve_contact_condensed, Flexibility};
use maxillo_fem::solve::linear::{analyse, element_stiffness, singular_error, Options};
use maxillo_fem::solve::SolveError;
use rayon::prelude::*;

use super::plan::Segment;
use super::predict::{
    contact_options, Deformation, Kinematics, Prediction, RigidMotion, SolveRecord, SurgeryModel,
};
use super::segments;
use super::OsteotomyError;

/// The largest flexibility a sliding planner keeps (three fields per sliding node), bytes:
/// it grows as the sliding nodes times the nodes, 9 MB on the default atlas.
pub const MAX_FLEXIBILITY_BYTES: usize = 2_000_000_000;

/// The unit responses of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Planner {
    /// The segments, in response order.
    pub segments: Vec<Segment>,
    /// Each segment's default pivot, LPS mm.
    pub pivots: Vec<[f64; 3]>,
    /// `6 * segments.len()` displacement fields (3 per node, mm per unit motion): for each
    /// segment translations x, y, z then rotations about x, y, z.
    pub responses: Vec<Vec<f64>>,
    /// With the mucosa sliding: the flexibility at the sliding nodes
    /// ([`SurgeryModel::slaves`]); `None`: the mucosa free, the released tissue tied.
    pub contact: Option<Flexibility>,
    pub equations: usize,
    /// Seconds: assembly, factorization, the unit solves.
    pub time_assemble: f64,
    pub time_factor: f64,
    pub time_solve: f64,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl Planner {
    /// Factors the model once and solves its `6 x 3` unit responses; with `s.sliding`
    /// also its flexibility at the sliding nodes.
    ///
    /// # Errors
    /// [`OsteotomyError::Solve`] when the model cannot be solved; as
    /// [`segments::default_pivot`]; [`OsteotomyError::Model`] when the flexibility would
    /// take more than [`MAX_FLEXIBILITY_BYTES`].
    pub fn build(s: &SurgeryModel) -> Result<Planner, OsteotomyError> {
        Planner::build_within(s, MAX_FLEXIBILITY_BYTES)
    }

    /// [`Planner::build`] with a flexibility of at most `max_bytes`.
    fn build_within(s: &SurgeryModel, max_bytes: usize) -> Result<Planner, OsteotomyError> {
        let model = &s.model;
        let options = Options::default();
        let zero = s.step("PLANNER", &[], Kinematics::Linearised);
        let prescribed: Vec<(usize, usize, f64)> = zero
            .prescribed
            .iter()
            .map(|p| (p.node, p.dof, 0.0))
            .collect();
        maxillo_fem::solve::linear::check_elements(model)?;
        let mut dofs = DofMap::new(&model.mesh, 3, &prescribed);
        let t = Instant::now();
        let (mut solver, _, _, _) = analyse(model, &mut dofs, &options)?;
        let n = dofs.num_equations();
        let mut values = vec![0.0; solver.pattern().nnz()];
        let mut rhs = vec![0.0; n];
        assembly::assemble(
            &model.mesh,
            &dofs,
            solver.pattern(),
            &mut values,
            &mut rhs,
            |e| element_stiffness(model, e).map(|k| (k, None)),
        )?;
        let coupling = free_fixed_coupling(model, &dofs)?;
        // sliding: the contact penalty of the full solve, on the stiffness without ties
        let slaves = s.slaves();
        let penalty = default_penalty(&dofs, solver.pattern(), &values, &slaves);
        let tied = !s.sliding && !s.released.is_empty();
        // the released tissue's ties: the same penalty as the full solve's
        let k_tie = maxillo_fem::contact::TIE_PENALTY_FACTOR
            * maxillo_fem::contact::largest_diagonal(
                &dofs,
                solver.pattern(),
                &values,
                s.released.iter().copied(),
            );
        let coords = &model.mesh.coords;
        if tied {
            let mut scratch = vec![0.0; n];
            let ties = s.ties(&[], Kinematics::Linearised);
            maxillo_fem::contact::add_ties(
                &dofs,
                solver.pattern(),
                coords,
                &ties,
                k_tie,
                Some(&mut values),
                &mut scratch,
            );
        }
        let time_assemble = t.elapsed().as_secs_f64();
        let t = Instant::now();
        solver
            .factor(&values)
            .map_err(|e| singular_error(model, &dofs, e))?;
        drop(values);
        let time_factor = t.elapsed().as_secs_f64();

        let t = Instant::now();
        let mut segments_ = Vec::new();
        let mut pivots = Vec::new();
        let mut responses = Vec::new();
        for seg in [Segment::Mandible, Segment::Maxilla, Segment::Chin] {
            let pivot = segments::default_pivot(seg, &s.landmarks, &s.segments.cuts)?;
            for k in 0..6 {
                let mut unit = RigidMotion {
                    segment: seg,
                    translation: [0.0; 3],
                    rotation: [0.0; 3],
                    pivot,
                };
                if k < 3 {
                    unit.translation[k] = 1.0;
                } else {
                    unit.rotation[k - 3] = 1.0;
                }
                let step = s.step("UNIT", &[unit], Kinematics::Linearised);
                let mut g = vec![0.0; dofs.fixed.len()];
                for p in &step.prescribed {
                    if let Dof::Fixed(c) = dofs.dofs[3 * p.node + p.dof] {
                        g[c] = p.value;
                    }
                }
                let mut b = vec![0.0; n];
                for &(r, c, v) in &coupling {
                    b[r] -= v * g[c];
                }
                if tied {
                    let ties = s.ties(&[unit], Kinematics::Linearised);
                    maxillo_fem::contact::add_ties(
                        &dofs,
                        solver.pattern(),
                        coords,
                        &ties,
                        k_tie,
                        None,
                        &mut b,
                    );
                }
                solver.solve_in_place(&mut b);
                let mut u = vec![0.0; dofs.dofs.len()];
                for (eq, &gd) in dofs.equations.iter().enumerate() {
                    u[gd] = b[eq];
                }
                for (c, &(gd, _)) in dofs.fixed.iter().enumerate() {
                    u[gd] = g[c];
                }
                responses.push(u);
            }
            segments_.push(seg);
            pivots.push(pivot);
        }
        let contact = if s.sliding {
            let bytes = 8 * 3 * slaves.len() * dofs.dofs.len();
            if bytes > max_bytes {
                return Err(OsteotomyError::Model {
                    what: format!(
                        "the flexibility at the {} sliding nodes of {} nodes would take {:.1} GB (at most {:.1}): solve each plan in full (face osteotomy --sliding)",
                        slaves.len(),
                        model.mesh.num_nodes(),
                        bytes as f64 / 1e9,
                        max_bytes as f64 / 1e9
                    ),
                });
            }
            Some(Flexibility::new(&solver, &dofs, &slaves, penalty)?)
        } else {
            None
        };
        Ok(Planner {
            segments: segments_,
            pivots,
            responses,
            contact,
            equations: n,
            time_assemble,
            time_factor,
            time_solve: t.elapsed().as_secs_f64(),
        })
    }

    /// The coefficients of the unit responses for the motions.
    pub fn coefficients(&self, motions: &[RigidMotion]) -> Vec<f64> {
        let mut c = vec![0.0; self.responses.len()];
        for m in motions {
            let Some(i) = self.segments.iter().position(|&s| s == m.segment) else {
                continue;
            };
            let p = self.pivots[i];
            let shift = cross(m.rotation, [0, 1, 2].map(|k| p[k] - m.pivot[k]));
            for k in 0..3 {
                c[6 * i + k] += m.translation[k] + shift[k];
                c[6 * i + 3 + k] += m.rotation[k];
            }
        }
        c
    }

    /// The displacement field of the motions (3 per node, mm), small rotations
    /// linearised.
    pub fn predict(&self, motions: &[RigidMotion]) -> Vec<f64> {
        let c = self.coefficients(motions);
        let len = self.responses.first().map_or(0, Vec::len);
        let mut u = vec![0.0; len];
        for (r, &ci) in self.responses.iter().zip(&c) {
            if ci != 0.0 {
                for (x, &y) in u.iter_mut().zip(r) {
                    *x += ci * y;
                }
            }
        }
        u
    }
}

impl Planner {
    /// The fast prediction of the motions as a [`Prediction`]: the combined responses
    /// (with the mucosa sliding, the contact iterations on the flexibility), the landmarks
    /// and ratios measured on them (small rotations linearised), the penetration into the
    /// moved bone and teeth.
    ///
    /// # Errors
    /// [`OsteotomyError::Contact`] when the sliding contact does not settle, or the
    /// flexibility does not fit the model.
    pub fn prediction(
        &self,
        surgery: &SurgeryModel,
        motions: &[RigidMotion],
    ) -> Result<Prediction, OsteotomyError> {
        let t = Instant::now();
        let mut u = self.predict(motions);
        let moved = surgery.surface.moved(surgery, motions, Kinematics::Exact);
        let (mut contact_iterations, mut contact_nodes) = (0, 0);
        if let Some(flex) = &self.contact {
            let mesh = &surgery.model.mesh;
            let c = solve_contact_condensed(
                &u,
                &mesh.coords,
                &mesh.node_labels,
                flex,
                &moved,
                &contact_options(),
            )?;
            u = c.u;
            (contact_iterations, contact_nodes) = (c.iterations, flex.slaves.len());
        }
        let time_s = t.elapsed().as_secs_f64();
        let (landmarks, ratios) = surgery.assess(motions, Kinematics::Linearised, &u);
        let max_penetration_mm = Some(surgery.penetration(&moved, &u));
        let sliding = self.contact.is_some();
        Ok(Prediction {
            motions: motions.to_vec(),
            landmarks,
            ratios,
            solve: SolveRecord {
                deformation: Deformation::Linear,
                sliding,
                contact_iterations,
                contact_nodes,
                tied_nodes: if sliding { 0 } else { surgery.released.len() },
                max_penetration_mm,
                equations: self.equations,
                prescribed_nodes: surgery.segments.bone.len() - surgery.released.len()
                    + surgery.cap_top.len(),
                increments: 0,
                time_s,
            },
            step: surgery.step("OSTEOTOMY", motions, Kinematics::Linearised),
            u,
        })
    }
}

/// The stiffness between free and prescribed dofs, K_fc, as (free row, fixed index, value)
/// entries: what a unit motion of the bone loads the soft tissue with.
fn free_fixed_coupling(
    model: &maxillo_fem::model::Model,
    dofs: &DofMap,
) -> Result<Vec<(usize, usize, f64)>, SolveError> {
    let touching: Vec<usize> = (0..model.mesh.elements.len())
        .filter(|&e| {
            model.mesh.elements[e]
                .nodes
                .iter()
                .any(|&a| (0..3).any(|d| matches!(dofs.dofs[3 * a + d], Dof::Fixed(_))))
        })
        .collect();
    let blocks: Vec<Result<Vec<(usize, usize, f64)>, SolveError>> = touching
        .par_iter()
        .map(|&e| {
            let k = element_stiffness(model, e)?;
            let g = dofs.element_dofs(&model.mesh.elements[e].nodes);
            let mut out = Vec::new();
            for (q, &gq) in g.iter().enumerate() {
                let Dof::Fixed(c) = dofs.dofs[gq] else {
                    continue;
                };
                for (p, &gp) in g.iter().enumerate() {
                    if let Dof::Free(r) = dofs.dofs[gp] {
                        out.push((r, c, k[(p, q)]));
                    }
                }
            }
            Ok(out)
        })
        .collect();
    let mut coupling = Vec::new();
    for b in blocks {
        coupling.extend(b?);
    }
    Ok(coupling)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atlas::{Atlas, AtlasParams};

    /// A sliding planner whose flexibility would pass the limit is refused with the
    /// reason; within it, it keeps three fields per sliding node.
    #[test]
    fn a_flexibility_beyond_the_limit_is_refused() {
        let atlas = Atlas::generate(&AtlasParams::default()).unwrap();
        let mut s = SurgeryModel::of_atlas(&atlas).unwrap();
        s.sliding = true;
        let need = 8 * 3 * s.slaves().len() * 3 * s.model.mesh.num_nodes();
        let e = Planner::build_within(&s, need - 1).unwrap_err().to_string();
        assert!(
            e.contains("flexibility") && e.contains("face osteotomy --sliding"),
            "{e}"
        );
        let p = Planner::build_within(&s, need).unwrap();
        let flex = p.contact.unwrap();
        assert_eq!(flex.columns.len(), 3 * s.slaves().len());
        assert_eq!(8 * flex.columns.iter().map(Vec::len).sum::<usize>(), need);
    }
}
