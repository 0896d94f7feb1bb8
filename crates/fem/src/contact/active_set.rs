//! The contact state of each slave node and its augmented-Lagrangian update after a
//! solve: the closest point and normal, the multiplier, the active set, and the extra
//! planes a node in a concave corner of the obstacle is held on (see [`super`]).

use super::{Obstacle, Plane};

/// Per slave node: whether it touches, its normal force and its gap.
pub(super) fn outcome(state: &[SlaveState]) -> (Vec<bool>, Vec<f64>, Vec<f64>) {
    (
        state
            .iter()
            .map(|st| st.active || !st.held.is_empty())
            .collect(),
        state.iter().map(SlaveState::force).collect(),
        state.iter().map(|st| st.gap).collect(),
    )
}

/// One plane a slave node is held on beside its closest one (a concave corner of the
/// obstacle), with its multiplier.
#[derive(Debug, Clone, Copy)]
struct Held {
    plane: Plane,
    lambda: f64,
}

/// A slave node's contact state: its closest point and normal (`frame`), whether it is
/// held there and with what multiplier, and the planes it is also held on.
#[derive(Debug, Clone)]
pub(super) struct SlaveState {
    pub(super) frame: Option<Plane>,
    pub(super) lambda: f64,
    pub(super) active: bool,
    pub(super) gap: f64,
    /// The normals of the last [`HISTORY`] frames before `frame`, newest last: a node
    /// whose closest point comes back to one of them cycles between the facets of a
    /// concave corner.
    before: Vec<[f64; 3]>,
    held: Vec<Held>,
}

/// Normals this close (cosine, about 2.6 degrees) are one plane's: at an edge or a vertex
/// the contact normal is the direction to the node, which turns a little from one
/// iteration to the next.
const SAME_NORMAL: f64 = 1.0 - 1e-3;

/// How many earlier frames a node's closest point may come back to and count as cycling.
const HISTORY: usize = 4;

/// At most this many planes hold one node beside its closest one (a corner of four
/// facets).
const MAX_HELD: usize = 3;

fn same_normal(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).map(|k| a[k] * b[k]).sum::<f64>() > SAME_NORMAL
}

impl SlaveState {
    pub(super) fn new(frame: Option<([f64; 3], [f64; 3])>) -> SlaveState {
        SlaveState {
            frame: frame.map(|(point, normal)| Plane { point, normal }),
            lambda: 0.0,
            active: false,
            gap: f64::INFINITY,
            before: Vec::new(),
            held: Vec::new(),
        }
    }

    /// The planes the node is held on, with their multipliers.
    pub(super) fn planes(&self) -> impl Iterator<Item = (Plane, f64)> + '_ {
        let closest = self.frame.filter(|_| self.active).map(|f| (f, self.lambda));
        closest
            .into_iter()
            .chain(self.held.iter().map(|h| (h.plane, h.lambda)))
    }

    /// The magnitude of the normal force on the node.
    pub(super) fn force(&self) -> f64 {
        let mut f = [0.0; 3];
        for (plane, lambda) in self.planes() {
            for k in 0..3 {
                f[k] += lambda * plane.normal[k];
            }
        }
        (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt()
    }
}

pub(super) fn plane_gap(x: [f64; 3], f: &Plane) -> f64 {
    (0..3).map(|k| f.normal[k] * (x[k] - f.point[k])).sum()
}

/// One multiplier update on one plane: the new multiplier and whether the node stays
/// (or comes) in contact there.
fn uzawa(lambda: f64, active: bool, g: f64, penalty: f64) -> (f64, bool) {
    let p = lambda - penalty * g;
    let now = if active { p > 0.0 } else { g < 0.0 };
    // a node that comes into contact starts with no multiplier: the penalty alone
    // pushes it out in the next solve
    (if now && active { p.max(0.0) } else { 0.0 }, now)
}

/// One augmented-Lagrangian update after a solve: each slave node's gap to its closest
/// surface point, whether it is in contact and its multiplier, and the planes of a
/// concave corner it is held on; returns how many nodes changed state beyond
/// `tolerance`, the deepest penetration and its node.
///
/// A node in a concave corner, held on one facet, penetrates the other; held on that
/// one, the first: its closest point alternates between the two and no multiplier
/// settles. When the closest point comes back to the facet it left, the node keeps the
/// plane it is on as well (with its multiplier) for as long as that plane pushes.
pub(super) fn update_active_set(
    slaves: &[usize],
    coords: &[[f64; 3]],
    u: &[f64],
    obstacle: &dyn Obstacle,
    penalty: f64,
    tolerance: f64,
    state: &mut [SlaveState],
) -> (usize, f64, usize) {
    let mut changed = 0usize;
    let mut deepest: f64 = 0.0;
    let mut deepest_node = slaves.first().copied().unwrap_or(0);
    for (&a, st) in slaves.iter().zip(state.iter_mut()) {
        let x = [0, 1, 2].map(|k| coords[a][k] + u[3 * a + k]);
        let g = st.frame.map_or(f64::INFINITY, |f| plane_gap(x, &f));
        let (lambda, now) = uzawa(st.lambda, st.active, g, penalty);
        // a change counts when the node is off its surface by more than the
        // tolerance: one touching within it may flip without changing the answer
        if now != st.active && g.abs() > tolerance {
            changed += 1;
        }
        (st.lambda, st.active) = (lambda, now);
        st.held.retain_mut(|h| {
            let gh = plane_gap(x, &h.plane);
            let (lambda, now) = uzawa(h.lambda, true, gh, penalty);
            if !now && gh.abs() > tolerance {
                changed += 1;
            }
            h.lambda = lambda;
            now
        });
        match obstacle.closest(x) {
            Some((point, normal)) => {
                let next = Plane { point, normal };
                if let Some(f) = st.frame.filter(|f| !same_normal(f.normal, normal)) {
                    let was = st.active.then_some(Held {
                        plane: f,
                        lambda: st.lambda,
                    });
                    let held = st
                        .held
                        .iter()
                        .position(|h| same_normal(h.plane.normal, normal));
                    let back = st.before.iter().any(|&b| same_normal(b, normal));
                    if let Some(k) = held {
                        // back to a plane it is held on: that one is the closest again
                        let h = st.held.remove(k);
                        st.held.extend(was);
                        (st.lambda, st.active) = (h.lambda, true);
                    } else if let (true, Some(was)) = (back, was) {
                        if st.held.len() < MAX_HELD {
                            st.held.push(was);
                            st.lambda = 0.0;
                        }
                    }
                    if st.before.len() == HISTORY {
                        st.before.remove(0);
                    }
                    st.before.push(f.normal);
                }
                st.frame = Some(next);
                st.gap = plane_gap(x, &next);
            }
            None => st.gap = g,
        }
        if -st.gap > deepest {
            deepest = -st.gap;
            deepest_node = a;
        }
    }
    (changed, deepest, deepest_node)
}
