//! Frictionless contact in large deformation: the augmented-Lagrangian iterations of
//! [`super`] around Newton's method, every held node's planes penalty terms of the
//! internal forces and the tangent ([`crate::solve::newton::System`]). The first iteration
//! solves the whole nonlinear static step from its start, the planes moving with the load
//! from where the obstacle was at the start (`point - shift`) to where it is at the end,
//! so the obstacle is carried into the body as the body is loaded, not put there at once.
//! The later ones start from the previous solution with the planes at the step's end, in
//! one increment (the laws are hyperelastic and the contact frictionless: the equilibrium
//! does not depend on the path to it), and fall back to the whole step from its start.
//! Between iterations the multipliers, the active set and the closest points are updated
//! as in the linear case (a node cycling round a corner held on its facets).

use std::time::Instant;

use super::{
    check_input, default_penalty, not_settled, outcome, plane_gap, update_active_set, ContactError,
    ContactOptions, Obstacle, SlaveState,
};
use crate::model::{Incrementation, Step};
use crate::solve::newton::{
    failure_error, solve_static_nonlinear, MovingPlane, NonlinearSolution, StepStart, System,
};

/// The large-deformation solution with contact.
#[derive(Debug, Clone)]
pub struct NonlinearContactSolution {
    /// The last iteration's nonlinear solution.
    pub solution: NonlinearSolution,
    /// Per slave node, as [`super::ContactSolution`].
    pub active: Vec<bool>,
    pub force: Vec<f64>,
    pub gap: Vec<f64>,
    pub max_penetration: f64,
    /// Augmented-Lagrangian iterations (nonlinear solves).
    pub iterations: usize,
    /// The increments of the first solve, from the step's start (the later ones start
    /// from the previous solution in one increment).
    pub increments: usize,
    pub penalty: f64,
    pub time_s: f64,
}

/// Solves the nonlinear static `step` on `sys` (built for its constraints) with the
/// `slaves` nodes kept outside `obstacle`, frictionless. The obstacle is where it is at
/// the end of the step; `shifts[i]` is how far it moved under slave `i` during the step
/// (zero for a fixed obstacle).
///
/// # Errors
/// [`ContactError::Input`] for a plane model, slaves out of range, `shifts` of another
/// length or bad options; [`ContactError::Solve`] as
/// [`solve_static_nonlinear`]; [`ContactError::NotConverged`] when the iterations run out.
pub fn solve_static_contact_nonlinear(
    sys: &mut System,
    step: &Step,
    inc: &Incrementation,
    slaves: &[usize],
    shifts: &[[f64; 3]],
    obstacle: &dyn Obstacle,
    options: &ContactOptions,
) -> Result<NonlinearContactSolution, ContactError> {
    let t = Instant::now();
    let model = sys.model;
    check_input(model, slaves.iter(), options)?;
    if shifts.len() != slaves.len() {
        return Err(ContactError::Input {
            what: format!("{} shifts for {} slave nodes", shifts.len(), slaves.len()),
        });
    }
    let coords = &model.mesh.coords;
    // a node resting on the obstacle at the start (within the tolerance of it, moved
    // back by its shift) is held from the first solve on
    let mut state: Vec<SlaveState> = slaves
        .iter()
        .zip(shifts)
        .map(|(&a, shift)| {
            let x = [0, 1, 2].map(|k| coords[a][k] + shift[k]);
            let mut st = SlaveState::new(obstacle.closest(x));
            if let Some(f) = st.frame {
                st.gap = plane_gap(x, &f);
                st.active = st.gap <= options.tolerance;
            }
            st
        })
        .collect();
    let penalty = match options.penalty {
        Some(k) => k,
        None => {
            // 10 times the stiffest slave dof of the tangent at rest
            sys.planes.clear();
            let zero = vec![0.0; sys.dofs.dofs.len()];
            sys.assemble(&zero, true, None)
                .map_err(|f| ContactError::from(failure_error(model, f)))?;
            default_penalty(&sys.dofs, &sys.pattern, &sys.values, slaves)
        }
    };
    let planes_of = |state: &[SlaveState]| -> Vec<MovingPlane> {
        slaves
            .iter()
            .zip(state)
            .zip(shifts)
            .flat_map(|((&node, st), &shift)| {
                st.planes().map(move |(plane, lambda)| MovingPlane {
                    node,
                    point: plane.point,
                    normal: plane.normal,
                    shift,
                    penalty,
                    lambda,
                })
            })
            .collect()
    };
    sys.planes = planes_of(&state);
    let mut it = 0;
    let mut last: Option<NonlinearSolution> = None;
    let mut increments = 0;
    loop {
        it += 1;
        let solution = match solve_pass(sys, step, inc, last.as_ref()) {
            Ok(s) => s,
            Err(e) => {
                sys.planes.clear();
                return Err(e.into());
            }
        };
        if it == 1 {
            increments = solution.increments.len();
        }
        let (changed, deepest, deepest_node) = update_active_set(
            slaves,
            coords,
            &solution.u,
            obstacle,
            penalty,
            options.tolerance,
            &mut state,
        );
        if changed == 0 && deepest <= options.tolerance {
            sys.planes.clear();
            let (active, force, gap) = outcome(&state);
            return Ok(NonlinearContactSolution {
                solution,
                force,
                active,
                gap,
                max_penetration: deepest.max(0.0),
                iterations: it,
                increments,
                penalty,
                time_s: t.elapsed().as_secs_f64(),
            });
        }
        if it == options.max_iterations {
            sys.planes.clear();
            return Err(not_settled(
                &model.mesh.node_labels,
                it,
                deepest,
                deepest_node,
                changed,
                options,
            ));
        }
        sys.planes = planes_of(&state);
        last = Some(solution);
    }
}

/// One solve with the current planes. After the first it starts from the previous
/// solution, the planes at the step's end, in one increment (cut back as needed): the
/// laws are hyperelastic and the contact frictionless, so the equilibrium does not depend
/// on the path to it. Should that fail, the step is solved again from its start, the
/// planes moving with the load.
fn solve_pass(
    sys: &mut System,
    step: &Step,
    inc: &Incrementation,
    last: Option<&NonlinearSolution>,
) -> Result<NonlinearSolution, crate::solve::SolveError> {
    if let Some(last) = last {
        let whole = Incrementation {
            initial: inc.total,
            maximum: inc.total,
            direct: false,
            ..*inc
        };
        let start = StepStart {
            u: Some(last.u.clone()),
            f_ext: Some(last.f_ext.clone()),
        };
        sys.planes_at_end = true;
        let warm = solve_static_nonlinear(sys, step, &whole, &start, &mut |_, _| {});
        sys.planes_at_end = false;
        if let Ok(s) = warm {
            return Ok(s);
        }
    }
    solve_static_nonlinear(sys, step, inc, &StepStart::default(), &mut |_, _| {})
}
