//! The Mesh-Matching pipeline: initial similarity, elastic B-spline levels, all nodes
//! moved, directions mapped, cells repaired, and the report.

use std::time::Instant;

use maxillo_geometry::vec3::{max, min, V3};
use maxillo_geometry::SurfaceDistance;
use rayon::prelude::*;
use serde::Serialize;

use crate::elastic::{
    fit_level, orientation, sample_target, Correspondence, ElasticOptions, Group, LevelData,
    LevelReport,
};
use crate::elements::Cell;
use crate::ffd::{ElasticTransform, Lattice};
use crate::repair::{repair, NodeConstraint, RepairOptions, RepairReport};
use crate::similarity::{icp, principal_alignment, IcpOptions, IcpSet, Similarity};
use crate::MatchError;

/// What to register: node positions (mm), the cells over them, the matched groups and
/// one optional direction per cell (e.g. a muscle fibre), mapped by the deformation
/// gradient at the cell's centroid.
#[derive(Debug, Clone)]
pub struct MatchInput<'a> {
    pub points: &'a [V3],
    pub cells: &'a [Cell],
    pub groups: Vec<Group<'a>>,
    pub directions: &'a [Option<V3>],
    /// Point correspondences (e.g. landmarks found on the target) fitted with the groups.
    pub correspondences: Vec<Correspondence>,
}

/// Options of [`mesh_matching`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatchOptions {
    pub icp: IcpOptions,
    pub elastic: ElasticOptions,
    pub repair: RepairOptions,
    /// After the initial alignment at least `min_overlap` of the source nodes must lie
    /// within `overlap_distance` mm of their target, else [`MatchError::NoOverlap`].
    pub overlap_distance: f64,
    pub min_overlap: f64,
    /// Accepted range of the initial similarity's scale.
    pub scale_range: (f64, f64),
    /// Start from this similarity instead of searching one (used as is when
    /// `icp.max_iterations` is 0).
    pub initial: Option<Similarity>,
}

impl Default for MatchOptions {
    fn default() -> Self {
        MatchOptions {
            icp: IcpOptions::default(),
            elastic: ElasticOptions::default(),
            repair: RepairOptions::default(),
            overlap_distance: 10.0,
            min_overlap: 0.6,
            scale_range: (0.5, 2.0),
            initial: None,
        }
    }
}

/// Distances of a group's registered nodes to their target, mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupStats {
    pub name: String,
    pub nodes: usize,
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
    /// Per node of the group, in the group's order.
    pub distances: Vec<f64>,
}

impl GroupStats {
    fn of(name: &str, distances: Vec<f64>) -> GroupStats {
        let mut s = distances.clone();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let mean = s.iter().sum::<f64>() / n.max(1) as f64;
        let p95 = if n == 0 {
            0.0
        } else {
            s[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1]
        };
        GroupStats {
            name: name.to_string(),
            nodes: n,
            mean,
            p95,
            max: s.last().copied().unwrap_or(0.0),
            distances,
        }
    }
}

/// Wall-clock seconds per stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Timings {
    pub setup_s: f64,
    pub alignment_s: f64,
    pub elastic_s: f64,
    pub apply_s: f64,
    pub repair_s: f64,
    pub total_s: f64,
}

/// The report of a registration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatchReport {
    pub initial: Similarity,
    /// Trimmed RMS distance after the initial alignment, mm.
    pub initial_rms: f64,
    /// Fraction of source nodes within `overlap_distance` after the alignment.
    pub overlap: f64,
    pub levels: Vec<LevelReport>,
    /// Distances per group before repair and after it.
    pub groups_registered: Vec<GroupStats>,
    pub groups: Vec<GroupStats>,
    pub repair: RepairReport,
    pub timings: Timings,
}

/// The result: the transform, every node moved, the mapped directions and the report.
#[derive(Debug, Clone)]
pub struct MeshMatch {
    pub transform: ElasticTransform,
    pub points: Vec<V3>,
    pub directions: Vec<Option<V3>>,
    pub report: MatchReport,
}

fn check_input(input: &MatchInput) -> Result<(), MatchError> {
    let n = input.points.len();
    if let Some(a) = input
        .points
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(MatchError::NonFinite { node: a });
    }
    if input.groups.is_empty() {
        return Err(MatchError::NoGroups);
    }
    for g in &input.groups {
        if g.nodes.is_empty() {
            return Err(MatchError::EmptyGroup {
                group: g.name.clone(),
            });
        }
        let bad = g
            .nodes
            .iter()
            .chain(g.surface.iter().flatten())
            .find(|&&a| a >= n);
        if let Some(&a) = bad {
            return Err(MatchError::NodeOutOfRange {
                group: g.name.clone(),
                node: a,
                nodes: n,
            });
        }
        if !(g.weight.is_finite() && g.weight > 0.0) {
            return Err(MatchError::BadOption {
                name: "group weight",
                value: g.weight,
                expected: "a finite weight > 0",
            });
        }
    }
    for (c, cell) in input.cells.iter().enumerate() {
        if cell.nodes.len() != cell.kind.nodes() {
            return Err(MatchError::CellArity {
                cell: c,
                expected: cell.kind.nodes(),
                found: cell.nodes.len(),
            });
        }
        if let Some(&a) = cell.nodes.iter().find(|&&a| a >= n) {
            return Err(MatchError::CellNode { cell: c, node: a });
        }
    }
    if input.directions.len() != input.cells.len() && !input.directions.is_empty() {
        return Err(MatchError::Directions {
            directions: input.directions.len(),
            cells: input.cells.len(),
        });
    }
    Ok(())
}

/// Largest control lattice a level may allocate (control points).
pub const MAX_CONTROL_POINTS: f64 = 2.0e7;

fn check_lattices(
    input: &MatchInput,
    sim: &Similarity,
    opt: &ElasticOptions,
) -> Result<(), MatchError> {
    if let Some(&l) = opt.lambda.iter().find(|l| !(l.is_finite() && **l >= 0.0)) {
        return Err(MatchError::BadOption {
            name: "lambda",
            value: l,
            expected: "finite values >= 0",
        });
    }
    let (lo, hi) =
        input
            .points
            .iter()
            .fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(l, h), p| {
                let y = sim.apply(*p);
                (min(l, y), max(h, y))
            });
    for &h in &opt.spacings {
        if !(h.is_finite() && h > 0.0) {
            return Err(MatchError::BadOption {
                name: "spacing",
                value: h,
                expected: "a finite control spacing > 0 mm",
            });
        }
        let n: f64 = (0..3).map(|a| (hi[a] - lo[a]) / h + 4.0).product();
        if n > MAX_CONTROL_POINTS {
            return Err(MatchError::BadOption {
                name: "spacing",
                value: h,
                expected: "a spacing giving at most 2e7 control points over the model",
            });
        }
    }
    Ok(())
}

/// The initial similarity: trimmed ICP with scale from the identity, from the centroid
/// translation and from the principal axes; the best (lowest trimmed RMS) is kept.
///
/// # Errors
/// [`MatchError::NoOverlap`] when too few nodes end near their target or the scale is
/// out of range.
pub fn align(input: &MatchInput, opt: &MatchOptions) -> Result<(Similarity, f64, f64), MatchError> {
    let sets_pts: Vec<Vec<V3>> = input
        .groups
        .iter()
        .map(|g| g.nodes.iter().map(|&a| input.points[a]).collect())
        .collect();
    let sets: Vec<IcpSet> = input
        .groups
        .iter()
        .zip(&sets_pts)
        .map(|(g, p)| IcpSet {
            points: p,
            target: g.target,
            weight: g.weight / p.len() as f64,
        })
        .collect();
    let mut starts = Vec::new();
    if let Some(s) = opt.initial {
        starts.push(s);
    } else {
        starts.push(Similarity::identity());
        let src: Vec<V3> = sets_pts.iter().flatten().copied().collect();
        let dst: Vec<V3> = input
            .groups
            .iter()
            .flat_map(|g| g.target.vertices().iter().copied())
            .collect();
        if let Some(p) = principal_alignment(&src, &dst) {
            let mut shift = Similarity::identity();
            let cs = crate::similarity::principal_axes(&src).map(|a| a.0);
            let cd = crate::similarity::principal_axes(&dst).map(|a| a.0);
            if let (Some(cs), Some(cd)) = (cs, cd) {
                shift.translation = maxillo_geometry::vec3::sub(cd, cs);
            }
            starts.push(shift);
            starts.push(p);
        }
    }
    let mut best: Option<(Similarity, f64)> = None;
    if let (Some(s), 0) = (opt.initial, opt.icp.max_iterations) {
        // taken as given
        best = Some((s, f64::NAN));
        starts.clear();
    }
    for s in starts {
        if let Some((t, rms)) = icp(&sets, s, &opt.icp) {
            let ok = t.scale >= opt.scale_range.0 && t.scale <= opt.scale_range.1;
            if ok && best.is_none_or(|b| rms < b.1) {
                best = Some((t, rms));
            }
        }
    }
    let Some((t, rms)) = best else {
        return Err(MatchError::NoOverlap {
            fraction: 0.0,
            required: opt.min_overlap,
            distance: opt.overlap_distance,
        });
    };
    let (near, total) = input
        .groups
        .iter()
        .map(|g| {
            let near = g
                .nodes
                .par_iter()
                .filter(|&&a| {
                    g.target
                        .closest_within(t.apply(input.points[a]), opt.overlap_distance)
                        .is_some()
                })
                .count();
            (near, g.nodes.len())
        })
        .fold((0, 0), |acc, x| (acc.0 + x.0, acc.1 + x.1));
    let fraction = near as f64 / total as f64;
    if fraction < opt.min_overlap {
        return Err(MatchError::NoOverlap {
            fraction,
            required: opt.min_overlap,
            distance: opt.overlap_distance,
        });
    }
    Ok((t, rms, fraction))
}

/// Runs the elastic levels after `transform.similarity`, appending each fitted lattice.
pub fn elastic(
    input: &MatchInput,
    transform: &mut ElasticTransform,
    opt: &ElasticOptions,
) -> Vec<LevelReport> {
    let n = input.points.len();
    let mut data_of = vec![usize::MAX; n];
    let mut data_nodes = Vec::new();
    let mut index = Vec::new();
    let mut surfaces = Vec::new();
    for g in &input.groups {
        let mut idx = Vec::with_capacity(g.nodes.len());
        for &a in g.nodes.iter().chain(g.surface.iter().flatten()) {
            if data_of[a] == usize::MAX {
                data_of[a] = data_nodes.len();
                data_nodes.push(a);
            }
        }
        for &a in &g.nodes {
            idx.push(data_of[a]);
        }
        index.push(idx);
        surfaces.push(
            g.surface
                .iter()
                .map(|t| t.map(|a| data_of[a] as u32))
                .collect::<Vec<[u32; 3]>>(),
        );
    }
    let ys: Vec<V3> = input
        .points
        .iter()
        .map(|&p| transform.similarity.apply(p))
        .collect();
    let (lo, hi) = ys
        .iter()
        .fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(l, h), p| {
            (min(l, *p), max(h, *p))
        });
    let mut reports = Vec::new();
    for (l, &h) in opt.spacings.iter().enumerate() {
        let lambda = opt
            .lambda
            .get(l)
            .or(opt.lambda.last())
            .copied()
            .unwrap_or(1.0);
        let mut lattice = Lattice::covering(lo, hi, h);
        let base: Vec<V3> = data_nodes
            .par_iter()
            .map(|&a| transform.apply(input.points[a]))
            .collect();
        let supports = data_nodes.iter().map(|&a| lattice.support(ys[a])).collect();
        let samples = input
            .groups
            .iter()
            .enumerate()
            .map(|(g, group)| {
                if group.surface.is_empty() || opt.symmetric_weight <= 0.0 {
                    return Vec::new();
                }
                let pos: Vec<V3> = index[g].iter().map(|&i| base[i]).collect();
                sample_target(
                    group.target,
                    &pos,
                    opt.symmetric_max_distance,
                    opt.symmetric_cell,
                )
            })
            .collect();
        let orient = input
            .groups
            .iter()
            .zip(&surfaces)
            .map(|(g, t)| orientation(g.target, &base, t))
            .collect();
        let data = LevelData {
            groups: &input.groups,
            index: index.clone(),
            surfaces: surfaces.clone(),
            base,
            supports,
            samples,
            orientation: orient,
            pairs: input
                .correspondences
                .iter()
                .map(|p| {
                    let y = transform.similarity.apply(p.source);
                    (
                        transform.apply(p.source),
                        lattice.support(y),
                        p.target,
                        p.weight,
                    )
                })
                .collect(),
        };
        reports.push(fit_level(&data, &mut lattice, lambda, opt));
        transform.levels.push(lattice);
    }
    reports
}

fn group_stats(input: &MatchInput, points: &[V3]) -> Vec<GroupStats> {
    input
        .groups
        .iter()
        .map(|g| {
            let d = g
                .nodes
                .par_iter()
                .map(|&a| g.target.closest(points[a]).distance)
                .collect();
            GroupStats::of(&g.name, d)
        })
        .collect()
}

/// Mesh-Matching: aligns, registers elastically, moves every node by the transform, maps
/// the directions by its deformation gradient and repairs the cells (group nodes slide on
/// their target surfaces; other nodes are free).
///
/// # Errors
/// [`MatchError`] for inconsistent input (indices out of range, non-finite coordinates,
/// empty groups, bad cells) or surfaces that do not overlap the source.
pub fn mesh_matching(input: &MatchInput, opt: &MatchOptions) -> Result<MeshMatch, MatchError> {
    let t0 = Instant::now();
    check_input(input)?;
    let mut timings = Timings::default();
    let (sim, initial_rms, overlap) = align(input, opt)?;
    timings.alignment_s = t0.elapsed().as_secs_f64();
    check_lattices(input, &sim, &opt.elastic)?;
    let t1 = Instant::now();
    let mut transform = ElasticTransform {
        similarity: sim,
        levels: Vec::new(),
    };
    let levels = elastic(input, &mut transform, &opt.elastic);
    timings.elastic_s = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let mut points: Vec<V3> = input
        .points
        .par_iter()
        .map(|&p| transform.apply(p))
        .collect();
    let directions = map_directions(input, &transform);
    timings.apply_s = t2.elapsed().as_secs_f64();
    let groups_registered = group_stats(input, &points);
    let t3 = Instant::now();
    let mut cons = vec![NodeConstraint::Free; points.len()];
    for (g, group) in input.groups.iter().enumerate() {
        for &a in &group.nodes {
            cons[a] = NodeConstraint::OnSurface(g);
        }
    }
    let project = |g: usize, x: V3| input.groups[g].target.closest(x).point;
    let rep = repair(&mut points, input.cells, &cons, &project, &opt.repair);
    timings.repair_s = t3.elapsed().as_secs_f64();
    let groups = group_stats(input, &points);
    timings.total_s = t0.elapsed().as_secs_f64();
    Ok(MeshMatch {
        transform,
        points,
        directions,
        report: MatchReport {
            initial: sim,
            initial_rms,
            overlap,
            levels,
            groups_registered,
            groups,
            repair: rep,
            timings,
        },
    })
}

/// Maps each cell's direction by the transform's deformation gradient at the cell's
/// centroid (reference coordinates) and renormalises it.
pub fn map_directions(input: &MatchInput, transform: &ElasticTransform) -> Vec<Option<V3>> {
    input
        .cells
        .iter()
        .zip(input.directions)
        .map(|(cell, d)| {
            let d = (*d)?;
            let mut c = [0.0; 3];
            for &a in &cell.nodes {
                c = maxillo_geometry::vec3::add(c, input.points[a]);
            }
            let c = maxillo_geometry::vec3::scale(c, 1.0 / cell.nodes.len() as f64);
            Some(transform.map_direction(c, d))
        })
        .collect()
}

/// A query structure per surface, for building [`Group`]s.
///
/// # Errors
/// [`MatchError::Surface`] naming the surface when it is empty or malformed.
pub fn surface(
    name: &str,
    mesh: &maxillo_geometry::TriMesh,
) -> Result<SurfaceDistance, MatchError> {
    SurfaceDistance::new(mesh).map_err(|e| MatchError::Surface {
        name: name.to_string(),
        source: e,
    })
}
