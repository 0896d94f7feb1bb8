//! The generic face model ("atlas"): two layers of hexahedra and wedges between the skull
//! and the skin of the lower and middle face, with six muscles, generated from the
//! parametric [`Head`].
//!
//! **Layout.** A fan of rays ([`geometry::Fan`]) from a centre behind the lips, in the
//! mid-sagittal plane at the height of the lip line, is swept in azimuth from ear to ear
//! (-110 to 110 degrees from straight forward) and in elevation from the lower border of
//! the mandible to the infraorbital level (below the nose near the midline). Each ray
//! crosses the skin and then the skull; the inner layer (hypodermis, with the muscles)
//! fills the first `1 - dermis_fraction` of the tissue depth from the skull, the outer
//! layer (dermis) the rest. Azimuth and elevation are divided piecewise uniformly with
//! knots at the mouth corners and at the lip line, so an atlas refined by an integer
//! factor has the same geometry with smaller elements.
//!
//! **Mouth.** Along the lip line between the mouth corners the nodes are doubled: the upper
//! lip's copies sit on the rays just above the anatomy's mouth slit, the lower lip's just
//! below, so the lips are free surfaces that meet at the corners (cheilion nodes). The two
//! cells of each lip that end at a corner are split into wedges fanning around it; all
//! other cells are hexahedra (`C3D8H`; wedges `C3D6H`).
//!
//! **Symmetry.** The left half (x >= 0) is built and mirrored, so the mesh is left/right
//! symmetric exactly; [`Atlas::mirror_nodes`] and [`Atlas::mirror_elements`] map each
//! entity to its mirror image.
//!
//! **Sets.** Node sets: `SKIN` (outer surface), `SKULL_FIXED` (inner nodes on the cranium
//! and zygomatic arches), `MAXILLA`, `MANDIBLE` (inner nodes on those segments), `FREE_INNER`
//! (inner nodes over the teeth or the oral cavity: lips and cheeks), `INNER` (all inner
//! nodes), `UPPER_LIP` and `LOWER_LIP` (the mouth-slit nodes of each lip). Element sets:
//! `DERMIS`, `HYPODERMIS` (a partition of all elements) and one per muscle (subsets of
//! `HYPODERMIS`, disjoint), see [`crate::muscles`].
//!
//! Units: mm, N, MPa. Materials: passive skin (both layers) linear isotropic E = 15 kPa,
//! nu = 0.49; muscles Payan et al.'s [`LinearMuscle`] (6.2 kPa at rest, 110 kPa along the
//! fibre at full activation) with per-element fibre axes. For large deformation
//! ([`Atlas::finite_strain_model`], [`Atlas::muscle_step_nlgeom`]) passive skin is
//! neo-Hookean and each muscle element the hyperelastic [`TransverselyIsotropicMuscle`]
//! about its fibre, both with the same small-strain moduli, so the two analyses agree at
//! small strain.

pub mod geometry;

use std::collections::{BTreeMap, BTreeSet, HashMap};

use maxillo_fem::element::{Analysis, ElementType, Shape, Technique};
use maxillo_fem::material::hyperelastic::{HyperelasticLaw, NeoHooke};
use maxillo_fem::material::muscle::{LinearMuscle, MuscleParameters, TransverselyIsotropicMuscle};
use maxillo_fem::material::{Material, Orientation};
use maxillo_fem::mesh::{Element, Mesh};
use maxillo_fem::model::{
    ElementSection, Incrementation, Model, NodalLoad, Prescribed, Procedure, Step,
};
use serde::Serialize;

use crate::anatomy::{BoneSegment, Head, HeadParams, ParamError, P3};
use crate::muscles::{
    self, beyond_start, closest_segment, tangent_to_start, MuscleInfo, MuscleKind, Side,
};
use geometry::{Fan, Ray, Support};

/// Passive skin Young's modulus, MPa (15 kPa).
pub const SKIN_YOUNG: f64 = 0.015;
/// Poisson's ratio of all the face's tissues.
pub const SKIN_POISSON: f64 = 0.49;

/// Half opening of the azimuth fan, degrees (ear to ear is twice this).
pub const AZIMUTH_MAX_DEG: f64 = 110.0;

/// Fraction of the half-fan (in columns) between the midline and the mouth corner.
const CORNER_FRACTION: f64 = 0.25;
/// Fraction of the rows below the lip line.
const SLIT_FRACTION: f64 = 0.5;

/// Resolution and layout of an atlas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AtlasParams {
    /// The head the atlas is built on.
    pub head: HeadParams,
    /// Element columns from ear to ear, even, 4 ..= 400 (default 24).
    pub columns: usize,
    /// Element rows from the mandible's lower border to the infraorbital level,
    /// 2 ..= 200 (default 14).
    pub rows: usize,
    /// Element layers through each tissue (dermis, hypodermis), 1 ..= 16; 1 gives the
    /// paper's two layers (default).
    pub layers: usize,
    /// Fraction of the soft-tissue depth taken by the outer layer (dermis), 0.1 ..= 0.6
    /// (default 0.3).
    pub dermis_fraction: f64,
}

impl Default for AtlasParams {
    fn default() -> Self {
        AtlasParams {
            head: HeadParams::default(),
            columns: 24,
            rows: 14,
            layers: 1,
            dermis_fraction: 0.3,
        }
    }
}

impl AtlasParams {
    /// The default atlas refined `factor` times in every direction (same geometry).
    pub fn refined(factor: usize) -> Self {
        let d = AtlasParams::default();
        AtlasParams {
            columns: d.columns * factor,
            rows: d.rows * factor,
            layers: d.layers * factor,
            ..d
        }
    }

    /// Checks the resolution parameters and the head.
    ///
    /// # Errors
    /// [`AtlasError::Param`] naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), AtlasError> {
        let bad = |name: &'static str, value: f64, expected: &'static str| {
            Err(AtlasError::Param {
                name,
                value,
                expected,
            })
        };
        if self.columns < 4 || self.columns > 400 || !self.columns.is_multiple_of(2) {
            return bad("columns", self.columns as f64, "an even number, 4 ..= 400");
        }
        if self.rows < 2 || self.rows > 200 {
            return bad("rows", self.rows as f64, "2 ..= 200");
        }
        if self.layers < 1 || self.layers > 16 {
            return bad("layers", self.layers as f64, "1 ..= 16");
        }
        if !(0.1..=0.6).contains(&self.dermis_fraction) {
            return bad("dermis_fraction", self.dermis_fraction, "0.1 ..= 0.6");
        }
        let elements = self.columns * self.rows * 2 * self.layers;
        if elements > 2_000_000 {
            return bad(
                "columns x rows x 2 layers",
                elements as f64,
                "at most 2 000 000 elements",
            );
        }
        self.head.validate().map_err(AtlasError::Head)
    }
}

/// Why an atlas could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AtlasError {
    #[error("atlas parameter {name} = {value} is invalid: expected {expected}")]
    Param {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error(transparent)]
    Head(ParamError),
    #[error("the head's surfaces cannot be meshed: {what}")]
    Geometry { what: String },
    #[error("at this resolution ({columns} columns, {rows} rows, {layers} layers per tissue) element {element} ({kind}) is inverted or degenerate (smallest corner scaled Jacobian {scaled_jacobian:.3}, or a non-positive Jacobian at a Gauss point); choose a finer or better balanced resolution")]
    Inverted {
        columns: usize,
        rows: usize,
        layers: usize,
        element: u64,
        kind: String,
        scaled_jacobian: f64,
    },
    #[error(transparent)]
    UnknownMuscle(#[from] muscles::UnknownMuscle),
    #[error("muscle {muscle}: {what} = {value} is invalid: expected {expected}")]
    MuscleInput {
        muscle: String,
        what: &'static str,
        value: f64,
        expected: &'static str,
    },
}

/// The generic face model.
#[derive(Debug, Clone)]
pub struct Atlas {
    /// The finite-element model (mm, N, MPa) with its sets, materials (muscles at
    /// activation 0) and one load step (the left zygomaticus major pulling with 1 N).
    pub model: Model,
    /// Per element: the unit fibre direction (toward the muscle's bone insertion) for muscle
    /// elements, `None` for passive tissue.
    pub fibres: Vec<Option<[f64; 3]>>,
    pub muscles: Vec<MuscleInfo>,
    /// Soft-tissue landmarks as node indices: Sn, Ls, Sto, Li, Pg', Me', Ch_L, Ch_R.
    pub landmarks: BTreeMap<String, usize>,
    /// Node index of each node's mirror image (x -> -x).
    pub mirror_nodes: Vec<usize>,
    /// Element index of each element's mirror image.
    pub mirror_elements: Vec<usize>,
    /// Through-thickness layer of each element: 0 on the bone, `2 layers - 1` at the skin.
    pub element_layer: Vec<usize>,
    pub params: AtlasParams,
}

/// Grid bookkeeping: columns `i` in `-n..=n`, rows `j` in `0..=m`, layers `k` in `0..=kk`.
struct Grid {
    n: i64,
    m: i64,
    kk: i64,
    corner: i64,
    slit: i64,
}

impl Grid {
    fn node(&self, i: i64, j: i64, k: i64) -> usize {
        (((i + self.n) * (self.m + 1) + j) * (self.kk + 1) + k) as usize
    }
    fn regular_nodes(&self) -> usize {
        ((2 * self.n + 1) * (self.m + 1) * (self.kk + 1)) as usize
    }
    fn in_slit(&self, i: i64) -> bool {
        i.abs() < self.corner
    }
    /// The lower lip's copy of slit node `(i, slit, k)`.
    fn lower(&self, i: i64, k: i64) -> usize {
        self.regular_nodes() + ((i + self.corner - 1) * (self.kk + 1) + k) as usize
    }
    fn num_nodes(&self) -> usize {
        self.regular_nodes() + ((2 * self.corner - 1) * (self.kk + 1)) as usize
    }
    /// Node `(i, j, k)` as seen from a cell below (`below`) or above the lip line.
    fn cell_node(&self, i: i64, j: i64, k: i64, below: bool) -> usize {
        if below && j == self.slit && self.in_slit(i) {
            self.lower(i, k)
        } else {
            self.node(i, j, k)
        }
    }
}

fn deg(x: f64) -> f64 {
    x.to_radians()
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A boundary curve sampled at azimuths `0, step, 2 step, ...`, linearly interpolated.
struct Curve {
    step: f64,
    values: Vec<f64>,
}

impl Curve {
    fn at(&self, theta: f64) -> f64 {
        let s = (theta.abs() / self.step).min((self.values.len() - 1) as f64);
        let k = (s.floor() as usize).min(self.values.len() - 2);
        lerp(self.values[k], self.values[k + 1], s - k as f64)
    }
}

fn geometry_error(what: impl Into<String>) -> AtlasError {
    AtlasError::Geometry { what: what.into() }
}

impl Atlas {
    /// Builds the atlas for `params`.
    ///
    /// # Errors
    /// [`AtlasError::Param`] / [`AtlasError::Head`] for parameters out of range,
    /// [`AtlasError::Geometry`] when a ray misses the head, [`AtlasError::Inverted`] when
    /// the resolution is too coarse for the anatomy (an element with a non-positive
    /// Jacobian).
    pub fn generate(params: &AtlasParams) -> Result<Atlas, AtlasError> {
        params.validate()?;
        let head = Head::new(params.head).map_err(AtlasError::Head)?;
        let marks = head.landmarks();
        let mark = |name: &str| -> Result<P3, AtlasError> {
            marks
                .iter()
                .find(|l| l.name == name)
                .map(|l| l.position)
                .ok_or_else(|| geometry_error(format!("the head has no landmark {name}")))
        };
        let sto = mark("Sto")?;
        let fan = Fan::new(&head, sto[2]);
        let (theta_corner, _) = fan.angles(mark("Ch_L")?);
        let theta_max = deg(AZIMUTH_MAX_DEG);

        let n = (params.columns / 2) as i64;
        let m = params.rows as i64;
        let layers = params.layers as i64;
        let corner = ((n as f64 * CORNER_FRACTION).round() as i64).clamp(1, n - 1);
        let slit = ((m as f64 * SLIT_FRACTION).round() as i64).clamp(1, m - 1);
        let g = Grid {
            n,
            m,
            kk: 2 * layers,
            corner,
            slit,
        };
        let theta_of = |i: i64| -> f64 {
            let a = i.abs();
            let t = if a <= corner {
                theta_corner * a as f64 / corner as f64
            } else {
                lerp(
                    theta_corner,
                    theta_max,
                    (a - corner) as f64 / (n - corner) as f64,
                )
            };
            if i < 0 {
                -t
            } else {
                t
            }
        };

        let (top, bottom) = boundary_curves(&fan, &head, &mark("Sn")?, sto, theta_max)?;
        // The lips' rays inside the mouth, and the heights where they leave the slit; the
        // rows of each lip run from there.
        let mut slit_pairs: HashMap<i64, ((Ray, f64), (Ray, f64))> = HashMap::new();
        for i in 0..corner {
            slit_pairs.insert(i, slit_rays(&fan, theta_of(i))?);
        }
        let s_of = |i: i64, theta: f64, j: i64| -> f64 {
            let (up, lo) = slit_pairs
                .get(&i.abs())
                .map_or((0.0, 0.0), |p| (p.0 .1, p.1 .1));
            if j <= slit {
                lerp(lo, bottom.at(theta), (slit - j) as f64 / slit as f64)
            } else {
                lerp(up, top.at(theta), (j - slit) as f64 / (m - slit) as f64)
            }
        };
        let cast = |theta: f64, s: f64| -> Result<Ray, AtlasError> {
            fan.cast(theta, s).ok_or_else(|| {
                geometry_error(format!(
                    "the ray at azimuth {:.1} deg, height {s:.1} mm misses the skin",
                    theta.to_degrees(),
                ))
            })
        };

        // Rays of the left half (i >= 0), row by row; slit rows get the upper lip's rays,
        // and the lower lip's are kept apart.
        let mut rays: HashMap<(i64, i64), Ray> = HashMap::new();
        let mut lower_rays: HashMap<i64, Ray> = HashMap::new();
        for i in 0..=n {
            let theta = theta_of(i);
            for j in 0..=m {
                if j == slit && g.in_slit(i) {
                    let (up, lo) = slit_pairs[&i];
                    rays.insert((i, j), up.0);
                    lower_rays.insert(i, lo.0);
                } else {
                    rays.insert((i, j), cast(theta, s_of(i, theta, j))?);
                }
            }
        }
        fill_cavity_depths(&mut rays, n, m);

        let df = params.dermis_fraction;
        let frac = |k: i64| -> f64 {
            if k <= layers {
                (1.0 - df) * k as f64 / layers as f64
            } else {
                (1.0 - df) + df * (k - layers) as f64 / layers as f64
            }
        };
        let point = |r: &Ray, s: f64| Fan::at(r, r.t_inner + s * (r.t_skin - r.t_inner));
        let mirror = |p: P3| [-p[0] + 0.0, p[1], p[2]];

        let mut coords = vec![[0.0; 3]; g.num_nodes()];
        let mut support = vec![None; g.num_nodes()];
        let mut mirror_nodes = vec![0usize; g.num_nodes()];
        for i in 0..=n {
            for j in 0..=m {
                let r = &rays[&(i, j)];
                for k in 0..=g.kk {
                    let p = point(r, frac(k));
                    let (a, b) = (g.node(i, j, k), g.node(-i, j, k));
                    coords[a] = if i == 0 { [0.0, p[1], p[2]] } else { p };
                    coords[b] = mirror(coords[a]);
                    mirror_nodes[a] = b;
                    mirror_nodes[b] = a;
                    if k == 0 {
                        support[a] = Some(r.support);
                        support[b] = Some(r.support);
                    }
                }
            }
            if let Some(r) = lower_rays.get(&i) {
                for k in 0..=g.kk {
                    let p = point(r, frac(k));
                    let (a, b) = (g.lower(i, k), g.lower(-i, k));
                    coords[a] = if i == 0 { [0.0, p[1], p[2]] } else { p };
                    coords[b] = mirror(coords[a]);
                    mirror_nodes[a] = b;
                    mirror_nodes[b] = a;
                    if k == 0 {
                        support[a] = Some(r.support);
                        support[b] = Some(r.support);
                    }
                }
            }
        }

        // Elements: cell (i, j) spans columns i..i+1 and rows j..j+1.
        let hex = ElementType {
            shape: Shape::Hex8,
            analysis: Analysis::Solid,
            technique: Technique::Hybrid,
        };
        let wedge = ElementType {
            shape: Shape::Wedge6,
            analysis: Analysis::Solid,
            technique: Technique::Hybrid,
        };
        let mut elements: Vec<Element> = Vec::new();
        let mut inner_layer: Vec<bool> = Vec::new();
        let mut element_layer: Vec<usize> = Vec::new();
        // surface cell of each element, as the (column, row) corners of its footprint
        let mut footprint: Vec<Vec<(i64, i64, bool)>> = Vec::new();
        for j in 0..m {
            let below = j + 1 == slit;
            for i in -n..n {
                let quad = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                // lip ends: split along the diagonal through the mouth corner (local 1 left
                // above, 0 right above, 2 left below, 3 right below)
                let left = i == corner - 1;
                let right = i == -corner;
                let above = j == slit;
                let tris: Option<[[usize; 3]; 2]> = if (left && above) || (right && below) {
                    Some([[0, 1, 3], [1, 2, 3]])
                } else if (right && above) || (left && below) {
                    Some([[0, 1, 2], [0, 2, 3]])
                } else {
                    None
                };
                for k in 0..g.kk {
                    let at = |c: (i64, i64), kk: i64| g.cell_node(c.0, c.1, kk, below);
                    match tris {
                        None => {
                            let mut nodes: Vec<usize> = quad.iter().map(|&c| at(c, k)).collect();
                            nodes.extend(quad.iter().map(|&c| at(c, k + 1)));
                            elements.push(Element {
                                kind: hex,
                                nodes,
                                label: 0,
                            });
                            inner_layer.push(k < layers);
                            element_layer.push(k as usize);
                            footprint.push(quad.iter().map(|&c| (c.0, c.1, below)).collect());
                        }
                        Some(ts) => {
                            for t in ts {
                                let corners: Vec<(i64, i64)> = t.iter().map(|&a| quad[a]).collect();
                                let mut nodes: Vec<usize> =
                                    corners.iter().map(|&c| at(c, k)).collect();
                                nodes.extend(corners.iter().map(|&c| at(c, k + 1)));
                                elements.push(Element {
                                    kind: wedge,
                                    nodes,
                                    label: 0,
                                });
                                inner_layer.push(k < layers);
                                element_layer.push(k as usize);
                                footprint
                                    .push(corners.iter().map(|&c| (c.0, c.1, below)).collect());
                            }
                        }
                    }
                }
            }
        }
        for (e, el) in elements.iter_mut().enumerate() {
            el.label = e as u64 + 1;
        }
        let mesh = Mesh {
            node_labels: (1..=coords.len() as u64).collect(),
            coords,
            elements,
        };

        // Mirror map of elements by their node sets.
        let key = |nodes: &[usize]| {
            let mut v = nodes.to_vec();
            v.sort_unstable();
            v
        };
        let by_nodes: HashMap<Vec<usize>, usize> = mesh
            .elements
            .iter()
            .enumerate()
            .map(|(e, el)| (key(&el.nodes), e))
            .collect();
        let mut mirror_elements = Vec::with_capacity(mesh.elements.len());
        for el in &mesh.elements {
            let mirrored: Vec<usize> = el.nodes.iter().map(|&a| mirror_nodes[a]).collect();
            let e = by_nodes
                .get(&key(&mirrored))
                .copied()
                .ok_or_else(|| geometry_error("the mesh is not symmetric"))?;
            mirror_elements.push(e);
        }

        check_elements(&mesh, params)?;

        // Node sets.
        let mut node_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        let mut add_node =
            |set: &str, a: usize| node_sets.entry(set.to_string()).or_default().push(a);
        for i in -n..=n {
            for j in 0..=m {
                add_node("SKIN", g.node(i, j, g.kk));
                add_node("INNER", g.node(i, j, 0));
            }
            if g.in_slit(i) {
                add_node("SKIN", g.lower(i, g.kk));
                add_node("INNER", g.lower(i, 0));
                for k in 0..=g.kk {
                    add_node("UPPER_LIP", g.node(i, slit, k));
                    add_node("LOWER_LIP", g.lower(i, k));
                }
            }
        }
        for (a, s) in support.iter().enumerate() {
            let set = match s {
                None => continue,
                Some(Support::Bone(BoneSegment::Cranium | BoneSegment::ZygomaticArches)) => {
                    "SKULL_FIXED"
                }
                Some(Support::Bone(BoneSegment::Maxilla)) => "MAXILLA",
                Some(Support::Bone(BoneSegment::Mandible)) => "MANDIBLE",
                Some(Support::Teeth | Support::Cavity) => "FREE_INNER",
            };
            add_node(set, a);
        }
        for v in node_sets.values_mut() {
            v.sort_unstable();
            v.dedup();
        }

        // Muscles: membership and fibres by cell, from the cell's mid-hypodermis centroid.
        let s_mid = 0.5 * (1.0 - df);
        let defs = muscle_paths(
            &fan,
            &head,
            params,
            theta_corner,
            &mark("Ls")?,
            &mark("Li")?,
            s_mid,
        )?;
        let ray_of = |c: &(i64, i64, bool)| -> Ray {
            let (i, j, below) = *c;
            if below && j == slit && g.in_slit(i) {
                lower_rays[&i.abs()]
            } else {
                rays[&(i.abs(), j)]
            }
        };
        // Left cells (columns >= 0) are labelled; the right ones are their mirror images.
        let mirror_muscle = |mi: usize| match defs[mi].side {
            Some(Side::Left) => mi + 1,
            Some(Side::Right) => mi - 1,
            None => mi,
        };
        let mut muscle_of: Vec<Option<usize>> = vec![None; mesh.elements.len()];
        let mut fibres: Vec<Option<[f64; 3]>> = vec![None; mesh.elements.len()];
        let mut best_fallback: Vec<(f64, usize, usize, usize)> =
            vec![(f64::INFINITY, 0, 0, 0); defs.len()];
        for (e, fp) in footprint.iter().enumerate() {
            if !inner_layer[e] || fp.iter().any(|c| c.0 < 0) {
                continue;
            }
            let mut c = [0.0; 3];
            for corner_ in fp {
                let p = point(&ray_of(corner_), s_mid);
                for a in 0..3 {
                    c[a] += p[a] / fp.len() as f64;
                }
            }
            let mut best: Option<(f64, usize, usize, usize)> = None;
            for (mi, d) in defs.iter().enumerate() {
                if d.side == Some(Side::Right) {
                    continue;
                }
                for (pi, path) in d.paths.iter().enumerate() {
                    let (dist, seg) = closest_segment(path, c);
                    let q = dist / d.radius;
                    if q < best_fallback[mi].0 {
                        best_fallback[mi] = (q, e, pi, seg);
                    }
                    if seg == 0 && beyond_start(path, c) {
                        continue;
                    }
                    if q <= 1.0 && best.is_none_or(|b| q < b.0) {
                        best = Some((q, mi, pi, seg));
                    }
                }
            }
            if let Some((_, mi, pi, seg)) = best {
                muscle_of[e] = Some(mi);
                fibres[e] = Some(tangent_to_start(&defs[mi].paths[pi], seg));
            }
        }
        // A muscle too thin for this resolution gets its nearest element.
        for (mi, d) in defs.iter().enumerate() {
            if d.side == Some(Side::Right) || muscle_of.contains(&Some(mi)) {
                continue;
            }
            let (_, e, pi, seg) = best_fallback[mi];
            muscle_of[e] = Some(mi);
            fibres[e] = Some(tangent_to_start(&d.paths[pi], seg));
        }
        for e in 0..mesh.elements.len() {
            let me = mirror_elements[e];
            if me == e || muscle_of[e].is_none() || footprint[e].iter().any(|c| c.0 < 0) {
                continue;
            }
            if let (Some(mi), Some(f)) = (muscle_of[e], fibres[e]) {
                muscle_of[me] = Some(mirror_muscle(mi));
                fibres[me] = Some([-f[0] + 0.0, f[1], f[2]]);
            }
        }

        // Materials: 0 dermis, 1 hypodermis, 2.. one per muscle part.
        let mut materials = vec![material_iso("DERMIS")?, material_iso("HYPODERMIS")?];
        let mut infos = Vec::new();
        for d in &defs {
            let law =
                LinearMuscle::payan(&d.name, 0.0).map_err(|e| geometry_error(e.to_string()))?;
            let mut mat = Material::new(&format!("MUSCLE_{}", d.name));
            mat.elastic = Some(law.engineering_constants());
            infos.push(MuscleInfo {
                name: d.name.clone(),
                kind: d.kind,
                side: d.side,
                elements: Vec::new(),
                nodes: Vec::new(),
                insertions: d.insertions.clone(),
                paths: d.paths.clone(),
                material: materials.len(),
                activation: 0.0,
            });
            materials.push(mat);
        }
        let mut element_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        let mut sections = Vec::with_capacity(mesh.elements.len());
        for e in 0..mesh.elements.len() {
            let tissue = if inner_layer[e] {
                "HYPODERMIS"
            } else {
                "DERMIS"
            };
            element_sets.entry(tissue.to_string()).or_default().push(e);
            let (material, orientation) = match (muscle_of[e], fibres[e]) {
                (Some(mi), Some(f)) => {
                    infos[mi].elements.push(e);
                    (infos[mi].material, Orientation::from_fibre(f))
                }
                _ => (usize::from(inner_layer[e]), None),
            };
            sections.push(ElementSection {
                material,
                orientation,
                thickness: 1.0,
            });
        }
        for info in &mut infos {
            let mut nodes: BTreeSet<usize> = BTreeSet::new();
            for &e in &info.elements {
                nodes.extend(mesh.elements[e].nodes.iter().copied());
            }
            info.nodes = nodes.into_iter().collect();
            element_sets.insert(info.name.clone(), info.elements.clone());
        }

        // Landmarks: the corner and lip-line nodes by construction, the others as the
        // midline skin node nearest to the anatomy's landmark.
        let mut landmarks = BTreeMap::new();
        landmarks.insert("Ch_L".to_string(), g.node(corner, slit, g.kk));
        landmarks.insert("Ch_R".to_string(), g.node(-corner, slit, g.kk));
        landmarks.insert("Sto".to_string(), g.node(0, slit, g.kk));
        for name in ["Sn", "Ls", "Li", "Pg'", "Me'"] {
            let p = mark(name)?;
            let mut best = (f64::INFINITY, 0);
            let mut consider = |a: usize| {
                let c = mesh.coords[a];
                let d = (c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2) + (c[2] - p[2]).powi(2);
                if d < best.0 {
                    best = (d, a);
                }
            };
            for j in 0..=m {
                consider(g.node(0, j, g.kk));
            }
            if g.in_slit(0) {
                consider(g.lower(0, g.kk));
            }
            landmarks.insert(name.to_string(), best.1);
        }

        let mut atlas = Atlas {
            model: Model {
                heading: "maxillo generic face atlas (units mm, N, MPa)".to_string(),
                mesh,
                materials,
                sections,
                node_sets,
                element_sets,
                steps: Vec::new(),
            },
            fibres,
            muscles: infos,
            landmarks,
            mirror_nodes,
            mirror_elements,
            element_layer,
            params: *params,
        };
        let step = atlas.muscle_step("ZYGOMATICUS_MAJOR_L_1N", &[("ZYGOMATICUS_MAJOR_L", 1.0)])?;
        atlas.model.steps.push(step);
        Ok(atlas)
    }

    /// The muscle part with this set name (exact, upper case).
    pub fn muscle(&self, set: &str) -> Option<&MuscleInfo> {
        self.muscles.iter().find(|m| m.name == set)
    }

    /// Sets the activation (in `[0, 1]`) of the muscles a user's name resolves to
    /// ([`muscles::resolve`]): their fibre modulus becomes `E_rest + a (E_max - E_rest)`.
    ///
    /// # Errors
    /// [`AtlasError::UnknownMuscle`] or [`AtlasError::MuscleInput`] for an activation
    /// outside `[0, 1]`.
    pub fn set_activation(&mut self, name: &str, activation: f64) -> Result<(), AtlasError> {
        for set in muscles::resolve(name)? {
            let Some(mi) = self.muscles.iter().position(|m| m.name == set) else {
                continue;
            };
            let law =
                LinearMuscle::payan(&set, activation).map_err(|_| AtlasError::MuscleInput {
                    muscle: set.clone(),
                    what: "activation",
                    value: activation,
                    expected: "0 <= activation <= 1",
                })?;
            let info = &mut self.muscles[mi];
            info.activation = activation;
            self.model.materials[info.material].elastic = Some(law.engineering_constants());
        }
        Ok(())
    }

    /// The model with finite-strain laws, for large deformation: passive skin (dermis,
    /// hypodermis) neo-Hookean with the linear law's `E` and `nu` (`C10 = mu / 2`,
    /// `D1 = 2 / kappa`), and every muscle element its own material, the hyperelastic
    /// [`TransverselyIsotropicMuscle`] ([`MuscleParameters::face`]: a neo-Hookean matrix
    /// of 6.2 kPa, nu = 0.49, stiffened along the element's fibre by the muscle's
    /// activation to 110 kPa at full activation). Linearised at rest these are the linear
    /// laws (exactly at activation 0 and 1, within 8 % in between); the `*ELASTIC`
    /// constants are kept. Mesh, sets and steps are the atlas's.
    ///
    /// # Errors
    /// [`AtlasError::MuscleInput`] for a muscle activation out of range (not reachable
    /// through [`Atlas::set_activation`]).
    pub fn finite_strain_model(&self) -> Result<Model, AtlasError> {
        let mut model = self.model.clone();
        for name in ["DERMIS", "HYPODERMIS"] {
            let Some(mat) = model.materials.iter_mut().find(|m| m.name == name) else {
                continue;
            };
            let law = NeoHooke::from_young_poisson(name, SKIN_YOUNG, SKIN_POISSON)
                .map_err(|e| geometry_error(e.to_string()))?;
            mat.hyperelastic = Some(HyperelasticLaw::NeoHooke(law));
        }
        for info in &self.muscles {
            let bad = |_| AtlasError::MuscleInput {
                muscle: info.name.clone(),
                what: "activation",
                value: info.activation,
                expected: "0 <= activation <= 1",
            };
            for &e in &info.elements {
                let Some(fibre) = self.fibres[e] else {
                    continue;
                };
                let name = format!("MUSCLE_{}_{}", info.name, model.mesh.elements[e].label);
                let law = TransverselyIsotropicMuscle::new(
                    &name,
                    MuscleParameters::face(),
                    fibre,
                    info.activation,
                )
                .map_err(bad)?;
                let mut mat = self.model.materials[info.material].clone();
                mat.name = name;
                mat.hyperelastic = Some(HyperelasticLaw::Muscle(law));
                model.sections[e].material = model.materials.len();
                model.materials.push(mat);
            }
        }
        Ok(model)
    }

    /// Every node attached to bone: `SKULL_FIXED`, `MAXILLA` and `MANDIBLE`.
    pub fn bone_nodes(&self) -> Vec<usize> {
        let mut v: Vec<usize> = ["SKULL_FIXED", "MAXILLA", "MANDIBLE"]
            .iter()
            .filter_map(|s| self.model.node_sets.get(*s))
            .flatten()
            .copied()
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Nodal forces of the muscles pulling with the given forces (N), distributed as
    /// described in [`crate::muscles`]; nodes in `bone_nodes` get none.
    ///
    /// # Errors
    /// [`AtlasError::UnknownMuscle`], or [`AtlasError::MuscleInput`] for a negative or
    /// non-finite force.
    pub fn muscle_loads(&self, forces: &[(&str, f64)]) -> Result<Vec<NodalLoad>, AtlasError> {
        let fixed: BTreeSet<usize> = self.bone_nodes().into_iter().collect();
        let mut f = vec![[0.0; 3]; self.model.mesh.num_nodes()];
        for &(name, force) in forces {
            if !(force.is_finite() && force >= 0.0) {
                return Err(AtlasError::MuscleInput {
                    muscle: name.to_string(),
                    what: "force (N)",
                    value: force,
                    expected: "a finite force >= 0 N",
                });
            }
            for set in muscles::resolve(name)? {
                let Some(info) = self.muscle(&set) else {
                    continue;
                };
                let vols: Vec<f64> = info
                    .elements
                    .iter()
                    .map(|&e| element_volume(&self.model.mesh, e))
                    .collect();
                let total: f64 = vols.iter().sum();
                for (&e, v) in info.elements.iter().zip(&vols) {
                    let Some(dir) = self.fibres[e] else { continue };
                    let nodes = &self.model.mesh.elements[e].nodes;
                    let share = force * v / total / nodes.len() as f64;
                    for &a in nodes {
                        for d in 0..3 {
                            f[a][d] += share * dir[d];
                        }
                    }
                }
            }
        }
        let mut loads = Vec::new();
        for (a, v) in f.iter().enumerate() {
            if fixed.contains(&a) {
                continue;
            }
            for d in 0..3 {
                if v[d] != 0.0 {
                    loads.push(NodalLoad {
                        node: a,
                        dof: d,
                        value: v[d],
                    });
                }
            }
        }
        Ok(loads)
    }

    /// A linear static step: bone-attached nodes fixed, the muscles pulling with the given
    /// forces (N).
    ///
    /// # Errors
    /// As [`Atlas::muscle_loads`].
    pub fn muscle_step(&self, name: &str, forces: &[(&str, f64)]) -> Result<Step, AtlasError> {
        let mut step = Step::new_static(name);
        for a in self.bone_nodes() {
            for dof in 0..3 {
                step.prescribed.push(Prescribed {
                    node: a,
                    dof,
                    value: 0.0,
                });
            }
        }
        step.nodal_loads = self.muscle_loads(forces)?;
        Ok(step)
    }

    /// A large-deformation static step (`*STEP, NLGEOM`) for [`Atlas::finite_strain_model`]:
    /// as [`Atlas::muscle_step`], the forces applied in `increments` equal increments
    /// (automatically cut back when one does not converge). The forces keep their
    /// reference directions (dead loads).
    ///
    /// # Errors
    /// As [`Atlas::muscle_loads`]; [`AtlasError::Param`] for `increments` outside
    /// 1 ..= 1000.
    pub fn muscle_step_nlgeom(
        &self,
        name: &str,
        forces: &[(&str, f64)],
        increments: usize,
    ) -> Result<Step, AtlasError> {
        if !(1..=1000).contains(&increments) {
            return Err(AtlasError::Param {
                name: "increments",
                value: increments as f64,
                expected: "1 ..= 1000",
            });
        }
        let mut step = self.muscle_step(name, forces)?;
        let size = 1.0 / increments as f64;
        step.nlgeom = true;
        step.procedure = Procedure::Static(Incrementation {
            initial: size,
            maximum: size,
            ..Incrementation::default()
        });
        Ok(step)
    }

    /// The skin surface as triangles (node indices), oriented outward.
    pub fn skin_triangles(&self) -> Vec<[usize; 3]> {
        let kk = 2 * self.params.layers;
        self.outer_faces(|e| self.layer_of(e) + 1 == kk)
    }

    /// The outer faces of the muscles' elements (toward the dermis) as triangles, with the
    /// muscle index of each.
    pub fn muscle_triangles(&self) -> Vec<([usize; 3], usize)> {
        let l = self.params.layers;
        let mut out = Vec::new();
        for (mi, info) in self.muscles.iter().enumerate() {
            let set: BTreeSet<usize> = info.elements.iter().copied().collect();
            for t in self.outer_faces(|e| set.contains(&e) && self.layer_of(e) + 1 == l) {
                out.push((t, mi));
            }
        }
        out
    }

    /// The faces toward the skin (quadrilaterals and triangles, node indices, oriented
    /// outward) of the elements in through-thickness layer `layer` (`0` on the bone,
    /// `2 layers - 1` at the skin): the element faces of that layer's outer surface.
    pub fn layer_outer_faces(&self, layer: usize) -> Vec<Vec<usize>> {
        self.outer_polygons(|e| self.layer_of(e) == layer)
    }

    fn layer_of(&self, e: usize) -> usize {
        self.element_layer[e]
    }

    fn outer_polygons(&self, pick: impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        for (e, el) in self.model.mesh.elements.iter().enumerate() {
            if pick(e) {
                let half = el.nodes.len() / 2;
                out.push(el.nodes[half..].to_vec());
            }
        }
        out
    }

    fn outer_faces(&self, pick: impl Fn(usize) -> bool) -> Vec<[usize; 3]> {
        let mut out = Vec::new();
        for f in self.outer_polygons(pick) {
            for k in 1..f.len() - 1 {
                out.push([f[0], f[k], f[k + 1]]);
            }
        }
        out
    }
}

fn material_iso(name: &str) -> Result<Material, AtlasError> {
    Material::isotropic(name, SKIN_YOUNG, SKIN_POISSON).map_err(|e| geometry_error(e.to_string()))
}

/// Element volume, mm^3 (0 for an inverted element).
pub fn element_volume(mesh: &Mesh, e: usize) -> f64 {
    let el = &mesh.elements[e];
    maxillo_fem::element::stiffness::volume(el.kind.shape, &mesh.element_coords(e), 1.0)
        .unwrap_or(0.0)
}

fn check_elements(mesh: &Mesh, params: &AtlasParams) -> Result<(), AtlasError> {
    for (e, el) in mesh.elements.iter().enumerate() {
        let coords = mesh.element_coords(e);
        let corner = crate::quality::corner_scaled_jacobian(el.kind.shape, &coords);
        let gauss = maxillo_fem::element::stiffness::check_jacobian(el.kind.shape, &coords);
        if corner <= 0.0 || gauss.is_err() {
            return Err(AtlasError::Inverted {
                columns: params.columns,
                rows: params.rows,
                layers: params.layers,
                element: el.label,
                kind: el.kind.name(),
                scaled_jacobian: corner,
            });
        }
    }
    Ok(())
}

/// The upper and lower lips' rays at azimuth `theta` inside the mouth: the rays just above
/// and below the anatomy's mouth slit (where the skin crossing comes back to within 2 mm of
/// the lip surface 4 mm away), with their vertical coordinates `s`.
fn slit_rays(fan: &Fan, theta: f64) -> Result<((Ray, f64), (Ray, f64)), AtlasError> {
    let miss = || {
        geometry_error(format!(
            "no lip surface at azimuth {:.1} deg",
            theta.to_degrees()
        ))
    };
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        let reference = fan.cast(theta, sign * 4.0).ok_or_else(miss)?;
        let on_lip = |s: f64| {
            fan.cast(theta, s)
                .is_some_and(|r| r.t_skin >= reference.t_skin - 2.0)
        };
        let (mut a, mut b) = (0.0, sign * 4.0);
        if on_lip(sign * 1e-9) {
            b = sign * 1e-9;
        } else {
            for _ in 0..40 {
                let mid = 0.5 * (a + b);
                if on_lip(mid) {
                    b = mid;
                } else {
                    a = mid;
                }
            }
        }
        out.push((fan.cast(theta, b).ok_or_else(miss)?, b));
    }
    Ok((out[0], out[1]))
}

/// Depths of the rays that found no bone (the cheek over the oral cavity): the discrete
/// harmonic interpolation of their neighbours' depths over the grid of the left half
/// (Gauss-Seidel; column 0's left neighbour is its mirror image, column 1), capped at
/// [`geometry::MAX_DEPTH`].
fn fill_cavity_depths(rays: &mut HashMap<(i64, i64), Ray>, n: i64, m: i64) {
    let free: Vec<(i64, i64)> = (0..=n)
        .flat_map(|i| (0..=m).map(move |j| (i, j)))
        .filter(|c| rays[c].support == Support::Cavity)
        .collect();
    if free.is_empty() {
        return;
    }
    let width = (m + 1) as usize;
    let idx = |i: i64, j: i64| i as usize * width + j as usize;
    let mut depth = vec![0.0; (n as usize + 1) * width];
    for (&(i, j), r) in rays.iter() {
        depth[idx(i, j)] = r.t_skin - r.t_inner;
    }
    for _ in 0..200_000 {
        let mut change: f64 = 0.0;
        for &(i, j) in &free {
            let mut sum = 0.0;
            let mut count = 0.0;
            for (a, b) in [(i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)] {
                let a = a.abs();
                if a <= n && (0..=m).contains(&b) {
                    sum += depth[idx(a, b)];
                    count += 1.0;
                }
            }
            let v = sum / count;
            change = change.max((v - depth[idx(i, j)]).abs());
            depth[idx(i, j)] = v;
        }
        if change < 1e-10 {
            break;
        }
    }
    for (i, j) in free {
        let r = rays.get_mut(&(i, j)).expect("grid node");
        let d = depth[idx(i, j)]
            .min(geometry::MAX_DEPTH)
            .min(r.t_skin - 1.0);
        r.t_inner = r.t_skin - d;
    }
}
/// Upper boundary (below the nose near the midline, infraorbital level laterally) and lower
/// boundary (the lower border of the mandible) as curves of the vertical coordinate `s`
/// over the azimuth.
fn boundary_curves(
    fan: &Fan,
    head: &Head,
    sn: &P3,
    sto: P3,
    theta_max: f64,
) -> Result<(Curve, Curve), AtlasError> {
    let step = deg(5.0);
    let count = (theta_max / step).round() as usize;
    let marks = head.landmarks();
    let nasion_z = marks
        .iter()
        .find(|l| l.name == "N")
        .map_or(0.0, |l| l.position[2]);
    let lateral = 0.73 * (nasion_z - sto[2]);
    let midline = sn[2] - 1.0 - sto[2];
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for c in 0..=count {
        let theta = c as f64 * step;
        let w = smoothstep((theta - deg(12.0)) / deg(22.0));
        let s = lerp(midline, lateral, w);
        if fan.cast(theta, s).is_none() {
            return Err(geometry_error(format!(
                "no skin {s:.1} mm above the lip line at azimuth {:.0} deg",
                theta.to_degrees()
            )));
        }
        top.push(s);
        bottom.push(lower_border(fan, theta)?);
    }
    Ok((
        Curve { step, values: top },
        Curve {
            step,
            values: bottom,
        },
    ))
}

/// The vertical coordinate `s` of the lower border of the mandible at azimuth `theta`: the
/// lowest fan ray that still rests on the mandible with at most 25 mm of tissue, plus
/// 1.5 degrees of elevation.
fn lower_border(fan: &Fan, theta: f64) -> Result<f64, AtlasError> {
    let r = geometry::FAN_RADIUS;
    let ok = |s: f64| {
        fan.cast(theta, s).is_some_and(|ray| {
            ray.support == Support::Bone(BoneSegment::Mandible) && ray.t_skin - ray.t_inner <= 25.0
        })
    };
    let mut good = r * deg(-20.0);
    if !ok(good) {
        return Err(geometry_error(format!(
            "no mandible below the lips at azimuth {:.0} deg",
            theta.to_degrees()
        )));
    }
    let mut bad = good;
    while bad > r * deg(-80.0) {
        bad -= r * deg(2.0);
        if !ok(bad) {
            break;
        }
        good = bad;
    }
    for _ in 0..30 {
        let mid = 0.5 * (good + bad);
        if ok(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Ok(good + r * deg(1.5))
}

/// A muscle part's geometry before the mesh is labelled.
struct MuscleDef {
    name: String,
    kind: MuscleKind,
    side: Option<Side>,
    radius: f64,
    paths: Vec<Vec<P3>>,
    insertions: Vec<P3>,
}

/// Samples a path through guide directions (azimuth, elevation) on the mid-hypodermis.
fn sample_path(fan: &Fan, guides: &[(f64, f64)], s_mid: f64) -> Result<(Vec<P3>, P3), AtlasError> {
    const PER_LEG: usize = 12;
    let mut pts = Vec::new();
    let mut insertion = [0.0; 3];
    for leg in 0..guides.len() - 1 {
        let (a, b) = (guides[leg], guides[leg + 1]);
        let first = if leg == 0 { 0 } else { 1 };
        for s in first..=PER_LEG {
            let t = s as f64 / PER_LEG as f64;
            let (th, ph) = (lerp(a.0, b.0, t), lerp(a.1, b.1, t));
            let r = fan.cast(th, ph).ok_or_else(|| {
                geometry_error(format!(
                    "a muscle path leaves the face at azimuth {:.1} deg",
                    th.to_degrees()
                ))
            })?;
            if leg == 0 && s == 0 {
                let p = Fan::at(&r, r.t_inner);
                insertion = fan.head.project_to_skull(p).unwrap_or(p);
            }
            pts.push(Fan::at(&r, r.t_inner + s_mid * (r.t_skin - r.t_inner)));
        }
    }
    Ok((pts, insertion))
}

fn muscle_paths(
    fan: &Fan,
    head: &Head,
    params: &AtlasParams,
    theta_corner: f64,
    ls: &P3,
    li: &P3,
    s_mid: f64,
) -> Result<Vec<MuscleDef>, AtlasError> {
    let hp = head.params();
    let fz = hp.face_height / crate::anatomy::BASE_FACE_HEIGHT;
    let place = |p: &[f64; 3]| -> P3 {
        let z = if p[2] < 0.0 { p[2] * fz } else { p[2] };
        [p[0] * hp.scale, p[1] * hp.scale, z * hp.scale]
    };
    let mirror = |p: &P3| [-p[0] + 0.0, p[1], p[2]];
    let scale = hp.scale * params.head.soft_tissue_scale.sqrt();
    let mut out = Vec::new();
    for kind in MuscleKind::ALL {
        if kind.bilateral() {
            let guides: Vec<(f64, f64)> = kind
                .guide_left()
                .iter()
                .map(|p| fan.angles(place(p)))
                .collect();
            let (path, ins) = sample_path(fan, &guides, s_mid)?;
            for side in [Side::Left, Side::Right] {
                let (path, ins) = match side {
                    Side::Left => (path.clone(), ins),
                    Side::Right => (path.iter().map(mirror).collect(), mirror(&ins)),
                };
                out.push(MuscleDef {
                    name: format!("{}{}", kind.base_name(), side.suffix()),
                    kind,
                    side: Some(side),
                    radius: kind.radius() * scale,
                    paths: vec![path],
                    insertions: vec![ins],
                });
            }
        } else {
            // Orbicularis oris: half-arcs through the middle of each lip, from the midline
            // to just beyond the mouth corner.
            let (_, s_upper) = fan.angles(*ls);
            let (_, s_lower) = fan.angles(*li);
            let mut paths = Vec::new();
            let mut insertions = Vec::new();
            for s in [0.5 * s_upper, 0.5 * s_lower] {
                let guides = [
                    (0.0, s),
                    (0.5 * theta_corner, 0.9 * s),
                    (theta_corner, 0.35 * s),
                    (1.15 * theta_corner, 0.0),
                ];
                let (path, ins) = sample_path(fan, &guides, s_mid)?;
                let right: Vec<P3> = path.iter().map(mirror).collect();
                paths.push(path);
                paths.push(right);
                insertions.push([0.0, ins[1], ins[2]]);
            }
            out.push(MuscleDef {
                name: kind.base_name().to_string(),
                kind,
                side: None,
                radius: kind.radius() * scale,
                paths,
                insertions,
            });
        }
    }
    Ok(out)
}
