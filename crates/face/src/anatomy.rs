//! A parametric adult head: skull segments and skin as smooth implicit surfaces.
//!
//! Coordinates are DICOM LPS millimetres: x toward the patient's left, y posterior, z
//! superior; the face looks toward -y. The mid-sagittal plane is x = 0 and the head is
//! left/right symmetric. Nasion lies near the origin.
//!
//! Every surface is the zero set of a signed-distance-like function (negative inside, in
//! mm, close to the Euclidean distance near the surface): [`Head::bone_sdf`] for the whole
//! skull, [`Head::segment_sdf`] for each [`BoneSegment`] (cranium, zygomatic arches,
//! maxilla, mandible; the last two carry the teeth), and [`Head::skin_sdf`] for the skin.
//! The skin is the skull's outer envelope offset by a soft-tissue depth field that is
//! interpolated smoothly between the standard craniometric landmarks and calibrated so that
//! the depth measured along the bone normal at each landmark matches the adult means of
//! Stephan's facial soft-tissue depth tables (see [`DEPTH_TABLE`]); nose, lips with a mouth
//! opening, chin and neck are added on top.

mod implicit;

use serde::Serialize;

use implicit::{add, normalize, scale, smax, smin, sub, ArchBand, Capsule, Ellipsoid};
pub use implicit::{gradient, project, ray_crossing, P3};

/// Sagittal jaw relation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SkeletalClass {
    /// Normal relation of mandible to maxilla.
    I,
    /// Retruded mandible (convex profile): the chin sits about 6 mm further back.
    II,
    /// Protruded mandible (concave profile): the chin sits about 6 mm further forward.
    III,
}

/// A patient's head parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeadParams {
    /// Overall size factor (1 = average adult), 0.7 ..= 1.3.
    pub scale: f64,
    /// Nasion-menton face height, mm, 90 ..= 160 (average 116 at scale 1), before `scale`.
    pub face_height: f64,
    /// Mandible length factor about the condyles (1 = average), 0.8 ..= 1.2.
    pub mandible_length: f64,
    /// Sagittal jaw relation.
    pub skeletal_class: SkeletalClass,
    /// Extra forward projection of the bony chin, mm, -5 ..= 10.
    pub chin_prominence: f64,
    /// Factor on every soft-tissue depth, 0.5 ..= 2.
    pub soft_tissue_scale: f64,
}

impl Default for HeadParams {
    fn default() -> Self {
        HeadParams {
            scale: 1.0,
            face_height: BASE_FACE_HEIGHT,
            mandible_length: 1.0,
            skeletal_class: SkeletalClass::I,
            chin_prominence: 0.0,
            soft_tissue_scale: 1.0,
        }
    }
}

/// Nasion-menton height of the unscaled model, mm.
pub const BASE_FACE_HEIGHT: f64 = 116.0;

/// A head parameter outside its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("head parameter {name} = {value} is outside its valid range {} ..= {}", range.0, range.1)]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub range: (f64, f64),
}

impl HeadParams {
    /// Checks every parameter against its range.
    ///
    /// # Errors
    /// The first [`ParamError`] found.
    pub fn validate(&self) -> Result<(), ParamError> {
        let checks = [
            ("scale", self.scale, (0.7, 1.3)),
            ("face_height", self.face_height, (90.0, 160.0)),
            ("mandible_length", self.mandible_length, (0.8, 1.2)),
            ("chin_prominence", self.chin_prominence, (-5.0, 10.0)),
            ("soft_tissue_scale", self.soft_tissue_scale, (0.5, 2.0)),
        ];
        for (name, value, range) in checks {
            if !(value >= range.0 && value <= range.1) {
                return Err(ParamError { name, value, range });
            }
        }
        Ok(())
    }
}

/// The bone segments an osteotomy plan can move independently.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum BoneSegment {
    /// Cranial vault and base, mid-face above the Le Fort I level, nasal bones, zygomas.
    Cranium,
    /// Both zygomatic arches.
    ZygomaticArches,
    /// Maxilla below the Le Fort I level, with the upper teeth.
    Maxilla,
    /// Mandible (body, symphysis, rami, condyles) with the lower teeth.
    Mandible,
}

impl BoneSegment {
    pub const ALL: [BoneSegment; 4] = [
        BoneSegment::Cranium,
        BoneSegment::ZygomaticArches,
        BoneSegment::Maxilla,
        BoneSegment::Mandible,
    ];
    fn index(self) -> usize {
        self as usize
    }
}

/// Hard (bone) or soft (skin) landmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum LandmarkKind {
    Hard,
    Soft,
}

/// A named landmark in patient LPS mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Landmark {
    /// Cephalometric abbreviation: N, A, B, Pg, Me, Go_L, Go_R, UI, LI, N', Sn, Ls, Li,
    /// Pg', Me', Ch_L, Ch_R, Sto.
    pub name: &'static str,
    pub kind: LandmarkKind,
    pub position: P3,
    pub description: &'static str,
}

/// Target soft-tissue depths (mm) at bone landmarks: adult means of Stephan's facial
/// soft-tissue depth tables (T-tables), as (name, depth).
pub const DEPTH_TABLE: [(&str, f64); 8] = [
    ("glabella", 5.5),
    ("subnasale", 15.0),
    ("labrale superius", 12.0),
    ("labrale inferius", 13.0),
    ("pogonion", 11.0),
    ("menton", 7.0),
    ("zygomatic", 7.0),
    ("buccal (occlusal line)", 20.0),
];

/// Scalp depth away from the face, mm.
const SCALP_DEPTH: f64 = 6.0;

/// A soft-tissue depth control: bone point, outward bone normal, depth measured along it.
#[derive(Debug, Clone, Serialize)]
pub struct DepthControl {
    pub name: &'static str,
    pub bone_point: P3,
    pub normal: P3,
    /// Depth the table asks for (after `soft_tissue_scale`), mm.
    pub target: f64,
    /// Internal depth value at the control point after calibration, mm.
    depth: f64,
    /// Whether the control comes from [`DEPTH_TABLE`] (else it shapes the face in between).
    pub tabulated: bool,
}

impl DepthControl {
    fn skin_point(&self) -> P3 {
        add(self.bone_point, scale(self.normal, self.depth))
    }
}

/// The cranium's pieces (kept apart: the skin envelope uses the solid vault).
#[derive(Debug, Clone)]
struct Cranium {
    outer: Ellipsoid,
    base_z: f64,
    inner: Ellipsoid,
    inner_floor_z: f64,
    foramen: Capsule,
    midface: Ellipsoid,
    nasal: Capsule,
    zygoma: [Ellipsoid; 2],
}

impl Cranium {
    fn solid(&self, p: P3) -> f64 {
        smax(self.outer.sdf(p), self.base_z - p[2], 6.0)
    }
    fn cavity(&self, p: P3) -> f64 {
        let c = smax(self.inner.sdf(p), self.inner_floor_z - p[2], 5.0);
        smin(c, self.foramen.sdf(p), 4.0)
    }
    fn face(&self, p: P3) -> f64 {
        let mut d = smin(self.midface.sdf(p), self.nasal.sdf(p), 4.0);
        for z in &self.zygoma {
            d = smin(d, z.sdf(p), 5.0);
        }
        d
    }
    fn sdf(&self, p: P3) -> f64 {
        let vault = self.solid(p).max(-self.cavity(p));
        smin(vault, self.face(p), 5.0)
    }
}

/// A parametric head. Build with [`Head::new`]; query distances, projections, landmarks.
#[derive(Debug, Clone)]
pub struct Head {
    params: HeadParams,
    cranium: Cranium,
    arches: Vec<Capsule>,
    maxilla: Ellipsoid,
    upper_teeth: ArchBand,
    lower_teeth: ArchBand,
    mandible_body: ArchBand,
    chin: Ellipsoid,
    rami: Vec<Capsule>,
    condyles: [Ellipsoid; 2],
    nose: Vec<Capsule>,
    nose_tip: Ellipsoid,
    alae: [Ellipsoid; 2],
    /// The oral fissure: a slit along the lip line, cut into the lips.
    mouth: ArchBand,
    neck: Capsule,
    airway: Capsule,
    controls: Vec<DepthControl>,
    offsets: [P3; 4],
    /// Height of the lip line (stomion), mm.
    stomion_z: f64,
}

/// Maps a point of the average head to this patient: overall scale, face height below
/// nasion.
struct Placer {
    s: f64,
    fz: f64,
}

impl Placer {
    fn p(&self, p: P3) -> P3 {
        let z = if p[2] < 0.0 { p[2] * self.fz } else { p[2] };
        [p[0] * self.s, p[1] * self.s, z * self.s]
    }
    fn r(&self, r: f64) -> f64 {
        r * self.s
    }
    fn ell(&self, c: P3, r: P3) -> Ellipsoid {
        let fz = if c[2] < 0.0 { self.fz } else { 1.0 };
        Ellipsoid {
            centre: self.p(c),
            radii: [r[0] * self.s, r[1] * self.s, r[2] * self.s * fz],
        }
    }
    fn cap(&self, a: P3, b: P3, ra: f64, rb: f64) -> Capsule {
        Capsule {
            a: self.p(a),
            b: self.p(b),
            ra: self.r(ra),
            rb: self.r(rb),
        }
    }
    fn band(&self, path: &[[f64; 2]], z0: f64, half_height: f64, half_width: f64) -> ArchBand {
        let fz = if z0 < 0.0 { self.fz } else { 1.0 };
        ArchBand {
            path: path
                .iter()
                .map(|q| [q[0] * self.s, q[1] * self.s])
                .collect(),
            z0: z0 * fz * self.s,
            half_height: half_height * fz * self.s,
            half_width: half_width * self.s,
        }
    }
}

/// The lips' surface on the lip line from the midline to the left mouth corner's end of the
/// oral fissure (x, y), average head, mm.
const MOUTH_HALF: [[f64; 2]; 5] = [
    [0.0, -100.0],
    [8.0, -98.2],
    [14.0, -96.0],
    [19.0, -92.4],
    [21.0, -90.7],
];

fn mirror(path: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = path.iter().rev().map(|q| [-q[0], q[1]]).collect();
    out.extend(path.iter().skip(1).copied());
    out
}

impl Head {
    /// Builds the head for `params` and calibrates its soft-tissue depths.
    ///
    /// # Errors
    /// [`ParamError`] when a parameter is outside its range.
    pub fn new(params: HeadParams) -> Result<Head, ParamError> {
        params.validate()?;
        let pl = Placer {
            s: params.scale,
            fz: params.face_height / BASE_FACE_HEIGHT,
        };
        let class = match params.skeletal_class {
            SkeletalClass::I => 1.0,
            SkeletalClass::II => 0.93,
            SkeletalClass::III => 1.07,
        };
        let lm = params.mandible_length * class;
        // Mandibular points scale in y about the condyles (y = 14).
        let mand = |p: P3| -> P3 { [p[0], 14.0 + (p[1] - 14.0) * lm, p[2]] };
        let mand_path = |path: &[[f64; 2]]| -> Vec<[f64; 2]> {
            path.iter()
                .map(|q| [q[0], 14.0 + (q[1] - 14.0) * lm])
                .collect()
        };
        let cranium = Cranium {
            outer: pl.ell([0.0, 5.0, 30.0], [72.0, 92.0, 82.0]),
            base_z: pl.p([0.0, 0.0, -22.0])[2],
            inner: pl.ell([0.0, 5.0, 32.0], [65.0, 85.0, 75.0]),
            inner_floor_z: pl.p([0.0, 0.0, -15.0])[2],
            foramen: pl.cap([0.0, 25.0, -45.0], [0.0, 25.0, -5.0], 13.0, 13.0),
            midface: pl.ell([0.0, -50.0, -28.0], [36.0, 32.0, 17.0]),
            nasal: pl.cap([0.0, -80.0, -2.0], [0.0, -87.0, -21.0], 4.5, 3.5),
            zygoma: [1.0, -1.0].map(|sx| pl.ell([44.0 * sx, -60.0, -12.0], [13.0, 10.0, 13.0])),
        };
        let mut arches = Vec::new();
        for sx in [1.0, -1.0] {
            arches.push(pl.cap(
                [50.0 * sx, -52.0, -14.0],
                [64.0 * sx, -22.0, -15.0],
                5.5,
                5.5,
            ));
            arches.push(pl.cap(
                [64.0 * sx, -22.0, -15.0],
                [63.0 * sx, 10.0, -16.0],
                5.5,
                5.0,
            ));
        }
        let upper_half = [
            [0.0, -84.0],
            [8.0, -82.0],
            [18.0, -74.0],
            [26.0, -58.0],
            [28.0, -42.0],
        ];
        let lower_half = [
            [0.0, -82.0],
            [8.0, -80.0],
            [18.0, -72.0],
            [26.0, -56.0],
            [28.0, -40.0],
        ];
        let body_half = [
            [0.0, -76.0],
            [10.0, -74.0],
            [24.0, -66.0],
            [38.0, -48.0],
            [46.0, -20.0],
            [48.0, 4.0],
        ];
        let chin_centre = mand([0.0, -78.0 - params.chin_prominence / lm, -106.0]);
        let mut rami = Vec::new();
        for sx in [1.0, -1.0] {
            rami.push(pl.cap(
                mand([48.0 * sx, 8.0, -102.0]),
                mand([50.0 * sx, 14.0, -24.0]),
                6.0,
                6.0,
            ));
            rami.push(pl.cap(
                mand([46.0 * sx, -12.0, -88.0]),
                mand([47.0 * sx, -8.0, -40.0]),
                5.0,
                5.0,
            ));
            rami.push(pl.cap(
                mand([47.0 * sx, -2.0, -96.0]),
                mand([49.0 * sx, 3.0, -40.0]),
                6.0,
                6.0,
            ));
        }
        let stomion_z = pl.p([0.0, 0.0, -66.0])[2];
        let mut head = Head {
            params,
            cranium,
            arches,
            maxilla: pl.ell([0.0, -54.0, -46.0], [31.0, 28.0, 16.0]),
            upper_teeth: pl.band(&mirror(&upper_half), -62.0, 7.0, 4.0),
            lower_teeth: pl.band(&mand_path(&mirror(&lower_half)), -73.0, 6.0, 4.0),
            mandible_body: pl.band(&mand_path(&mirror(&body_half)), -97.0, 18.0, 6.0),
            chin: pl.ell(chin_centre, [14.0, 8.0, 10.0]),
            rami,
            condyles: [1.0, -1.0].map(|sx| pl.ell([50.0 * sx, 14.0, -22.0], [10.0, 6.0, 6.0])),
            nose: vec![
                pl.cap([0.0, -88.0, -6.0], [0.0, -110.0, -27.0], 5.0, 7.0),
                pl.cap([0.0, -110.0, -33.0], [0.0, -100.0, -37.0], 3.5, 3.5),
            ],
            nose_tip: pl.ell([0.0, -112.0, -31.0], [9.0, 8.0, 7.0]),
            alae: [1.0, -1.0].map(|sx| pl.ell([13.0 * sx, -99.0, -34.0], [7.0, 8.0, 6.0])),
            // Along the lips' surface on the lip line, 5 mm either side of it, to the mouth
            // corners at the canine-premolar level: an intercommissural width of about
            // 50 mm, the adult mean (Farkas: 54 mm in men, 50 mm in women).
            mouth: pl.band(&mirror(&MOUTH_HALF), -66.0, 1.6, 5.0),
            neck: pl.cap([0.0, 22.0, -55.0], [0.0, 30.0, -150.0], 46.0, 46.0),
            airway: pl.cap([0.0, 22.0, -52.0], [0.0, 24.0, -140.0], 7.0, 7.0),
            controls: Vec::new(),
            offsets: [[0.0; 3]; 4],
            stomion_z,
        };
        head.controls = head.place_controls();
        head.calibrate();
        Ok(head)
    }

    /// The parameters this head was built from.
    pub fn params(&self) -> &HeadParams {
        &self.params
    }

    /// Signed distance (mm, negative inside) to one bone segment at its current position.
    pub fn segment_sdf(&self, seg: BoneSegment, p: P3) -> f64 {
        let q = sub(p, self.offsets[seg.index()]);
        self.segment_rest(seg, q)
    }

    fn segment_rest(&self, seg: BoneSegment, p: P3) -> f64 {
        match seg {
            BoneSegment::Cranium => self.cranium.sdf(p),
            BoneSegment::ZygomaticArches => self
                .arches
                .iter()
                .map(|c| c.sdf(p))
                .fold(f64::INFINITY, |a, b| smin(a, b, 3.0)),
            BoneSegment::Maxilla => smin(self.maxilla.sdf(p), rounded(&self.upper_teeth, p), 8.0),
            BoneSegment::Mandible => self.mandible(p),
        }
    }

    fn mandible(&self, p: P3) -> f64 {
        let mut d = smin(rounded(&self.mandible_body, p), self.chin.sdf(p), 6.0);
        d = smin(d, rounded(&self.lower_teeth, p), 4.0);
        for r in &self.rami {
            d = smin(d, r.sdf(p), 6.0);
        }
        for c in &self.condyles {
            d = smin(d, c.sdf(p), 4.0);
        }
        d
    }

    /// Signed distance (mm) to the whole skull: the union of the segments.
    pub fn bone_sdf(&self, p: P3) -> f64 {
        BoneSegment::ALL
            .iter()
            .map(|&s| self.segment_sdf(s, p))
            .fold(f64::INFINITY, f64::min)
    }

    /// Signed distance (mm) to the teeth (upper and lower crowns, with their segments).
    pub fn teeth_sdf(&self, p: P3) -> f64 {
        let up = rounded(
            &self.upper_teeth,
            sub(p, self.offsets[BoneSegment::Maxilla.index()]),
        );
        let lo = rounded(
            &self.lower_teeth,
            sub(p, self.offsets[BoneSegment::Mandible.index()]),
        );
        up.min(lo)
    }

    /// Signed distance (mm) to the brain (the cranial cavity, 0.5 mm inside the bone).
    pub fn brain_sdf(&self, p: P3) -> f64 {
        let q = sub(p, self.offsets[BoneSegment::Cranium.index()]);
        let c = smax(
            self.cranium.inner.sdf(q),
            self.cranium.inner_floor_z - q[2],
            5.0,
        );
        c + 0.5
    }

    /// Signed distance (mm) to the pharyngeal airway, a closed air cavity in the neck.
    pub fn airway_sdf(&self, p: P3) -> f64 {
        self.airway.sdf(p)
    }

    /// The skull's outer envelope at rest (vault closed, segments blended), mm.
    fn envelope(&self, p: P3) -> f64 {
        let mut d = smin(self.cranium.solid(p), self.cranium.face(p), 8.0);
        for seg in [
            BoneSegment::ZygomaticArches,
            BoneSegment::Maxilla,
            BoneSegment::Mandible,
        ] {
            d = smin(d, self.segment_rest(seg, p), 10.0);
        }
        d
    }

    /// Soft-tissue depth field (mm): inverse-distance weighting of the controls' depths,
    /// with the scalp depth far from the face.
    fn depth(&self, p: P3) -> f64 {
        let bg = 1.0 / (35.0f64 * 35.0).powi(2);
        let (mut num, mut den) = (bg * SCALP_DEPTH * self.params.soft_tissue_scale, bg);
        for c in &self.controls {
            let r = sub(p, c.skin_point());
            let w = 1.0 / (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + 16.0).powi(2);
            num += w * c.depth;
            den += w;
        }
        num / den
    }

    /// Signed distance (mm, negative inside) to the skin surface.
    pub fn skin_sdf(&self, p: P3) -> f64 {
        let mut d = self.envelope(p) - self.depth(p);
        let mut nose = self.nose_tip.sdf(p);
        for c in &self.nose {
            nose = smin(nose, c.sdf(p), 5.0);
        }
        for a in &self.alae {
            nose = smin(nose, a.sdf(p), 4.0);
        }
        d = smin(d, nose, 4.0);
        d = smin(d, self.neck.sdf(p), 20.0);
        smax(d, -self.mouth_sdf(p), 1.0)
    }

    /// Signed distance (mm) to the oral fissure's slit.
    fn mouth_sdf(&self, p: P3) -> f64 {
        self.mouth
            .sdf_with(p, self.mouth.half_width, self.mouth.half_height)
    }

    /// Moves a bone segment rigidly by `t` mm (osteotomy). The skin is not changed.
    pub fn translate_segment(&mut self, seg: BoneSegment, t: P3) {
        let o = &mut self.offsets[seg.index()];
        *o = add(*o, t);
    }

    /// Closest point (mm) on the skull surface to `p`.
    pub fn project_to_skull(&self, p: P3) -> Option<P3> {
        project(&|q| self.bone_sdf(q), p)
    }

    /// Closest point (mm) on the skin surface to `p`.
    pub fn project_to_skin(&self, p: P3) -> Option<P3> {
        project(&|q| self.skin_sdf(q), p)
    }

    /// Outward unit normal of the skull surface near `p`.
    pub fn skull_normal(&self, p: P3) -> P3 {
        normalize(gradient(&|q| self.bone_sdf(q), p, 0.05))
    }

    /// Outward unit normal of the skin surface near `p`.
    pub fn skin_normal(&self, p: P3) -> P3 {
        normalize(gradient(&|q| self.skin_sdf(q), p, 0.05))
    }

    /// A box (min, max) in mm that contains the whole head with a margin of about 5 mm.
    pub fn bounds(&self) -> (P3, P3) {
        let pl = Placer {
            s: self.params.scale,
            fz: self.params.face_height / BASE_FACE_HEIGHT,
        };
        let t = self.params.soft_tissue_scale;
        let lo = pl.p([-84.0 - 8.0 * (t - 1.0), -130.0 - 15.0 * (t - 1.0), -203.0]);
        let hi = pl.p([
            84.0 + 8.0 * (t - 1.0),
            110.0 + 6.0 * (t - 1.0),
            126.0 + 6.0 * (t - 1.0),
        ]);
        let extra =
            12.0 * (self.params.mandible_length - 1.0).abs() + self.params.chin_prominence.abs();
        (sub(lo, [0.0, extra, 0.0]), hi)
    }

    /// The soft-tissue depth controls (bone point, normal, target depth).
    pub fn depth_controls(&self) -> &[DepthControl] {
        &self.controls
    }

    /// Soft-tissue depth at a bone point measured along `normal`: the distance to where the
    /// ray leaves the skin, mm; `None` when it does not within 80 mm.
    pub fn depth_along(&self, bone_point: P3, normal: P3) -> Option<f64> {
        ray_crossing(&|q| self.skin_sdf(q), bone_point, normal, 80.0, true)
    }

    fn bone_hit(&self, from: P3, dir: P3) -> P3 {
        let f = |q: P3| self.bone_sdf(q);
        let d = normalize(dir);
        match ray_crossing(&f, from, d, 400.0, false) {
            Some(t) => add(from, scale(d, t)),
            None => from,
        }
    }

    fn skin_hit(&self, from: P3, dir: P3) -> P3 {
        let f = |q: P3| self.skin_sdf(q);
        let d = normalize(dir);
        match ray_crossing(&f, from, d, 400.0, false) {
            Some(t) => add(from, scale(d, t)),
            None => from,
        }
    }

    /// Hard landmarks at rest, keyed by name.
    fn hard(&self) -> Vec<(&'static str, P3, &'static str)> {
        let pl = Placer {
            s: self.params.scale,
            fz: self.params.face_height / BASE_FACE_HEIGHT,
        };
        let front = |z: f64| self.bone_hit([0.0, -300.0, pl.p([0.0, 0.0, z])[2]], [0.0, 1.0, 0.0]);
        // A: deepest point of the anterior maxillary concavity, between ANS and prosthion.
        let a = (0..=40).map(|i| front(-44.0 - 0.4 * i as f64)).fold(
            [0.0, -1e9, 0.0],
            |best: P3, p| if p[1] > best[1] { p } else { best },
        );
        // B: deepest point of the anterior mandibular concavity.
        let b = (0..=40).map(|i| front(-82.0 - 0.4 * i as f64)).fold(
            [0.0, -1e9, 0.0],
            |best: P3, p| if p[1] > best[1] { p } else { best },
        );
        // Pg: most anterior point of the bony chin.
        let pg =
            (0..=60)
                .map(|i| front(-92.0 - 0.4 * i as f64))
                .fold(
                    [0.0, 1e9, 0.0],
                    |best: P3, p| if p[1] < best[1] { p } else { best },
                );
        // Me: lowest point of the symphysis.
        let me = (0..=40)
            .map(|i| {
                let y = pg[1] + 0.5 * i as f64;
                self.bone_hit([0.0, y, -400.0], [0.0, 0.0, 1.0])
            })
            .fold(
                [0.0, 0.0, 1e9],
                |best: P3, p| if p[2] < best[2] { p } else { best },
            );
        // N: most posterior point of the frontonasal curve near z = 0.
        let n =
            (0..=40)
                .map(|i| front(8.0 - 0.4 * i as f64))
                .fold(
                    [0.0, -1e9, 0.0],
                    |best: P3, p| if p[1] > best[1] { p } else { best },
                );
        let gonion = |sx: f64| {
            let corner = self.rami[if sx > 0.0 { 0 } else { 3 }].a;
            self.bone_hit(add(corner, [sx * 40.0, 40.0, -40.0]), [-sx, -1.0, 1.0])
        };
        let ui = self.incisal(&self.upper_teeth, BoneSegment::Maxilla, -1.0);
        let li = self.incisal(&self.lower_teeth, BoneSegment::Mandible, 1.0);
        vec![
            ("N", n, "nasion: frontonasal suture, mid-sagittal"),
            ("A", a, "subspinale: deepest point of the anterior maxilla"),
            (
                "B",
                b,
                "supramentale: deepest point of the anterior mandible",
            ),
            ("Pg", pg, "pogonion: most anterior point of the bony chin"),
            ("Me", me, "menton: lowest point of the symphysis"),
            ("Go_L", gonion(1.0), "gonion, left: mandibular angle"),
            ("Go_R", gonion(-1.0), "gonion, right: mandibular angle"),
            ("UI", ui, "upper incisor tip"),
            ("LI", li, "lower incisor tip"),
        ]
    }

    /// Incisal edge of a dental band at the midline: the band's lowest (`dir_z = -1`) or
    /// highest (`dir_z = 1`) point above its centre line, on the tooth's own surface.
    fn incisal(&self, band: &ArchBand, seg: BoneSegment, dir_z: f64) -> P3 {
        let yc = band.path[band.path.len() / 2][1];
        let from = [0.0, yc, band.z0 + dir_z * 100.0];
        let f = |q: P3| rounded(band, q);
        let tip = ray_crossing(&f, from, [0.0, 0.0, -dir_z], 200.0, false)
            .map(|t| [0.0, yc, from[2] - dir_z * t])
            .unwrap_or([0.0, yc, band.z0]);
        add(tip, self.offsets[seg.index()])
    }

    /// All landmarks, hard (bone) and soft (skin), in patient LPS mm.
    pub fn landmarks(&self) -> Vec<Landmark> {
        let hard = self.hard();
        let get = |n: &str| {
            hard.iter()
                .find(|h| h.0 == n)
                .map(|h| h.1)
                .unwrap_or([0.0; 3])
        };
        let mut out: Vec<Landmark> = hard
            .iter()
            .map(|&(name, position, description)| Landmark {
                name,
                kind: LandmarkKind::Hard,
                position,
                description,
            })
            .collect();
        let along_normal = |b: P3| {
            let n = self.skull_normal(b);
            let t = self.depth_along(b, n).unwrap_or(0.0);
            add(b, scale(n, t))
        };
        let ctrl = |name: &str| {
            self.controls
                .iter()
                .find(|c| c.name == name)
                .map(|c| {
                    add(
                        c.bone_point,
                        scale(
                            c.normal,
                            self.depth_along(c.bone_point, c.normal).unwrap_or(0.0),
                        ),
                    )
                })
                .unwrap_or([0.0; 3])
        };
        let zs = self.stomion_z;
        let gap = self.mouth.half_height;
        let front_skin = |x: f64, z: f64| self.skin_hit([x, -300.0, z], [0.0, 1.0, 0.0]);
        let sto = {
            let (u, l) = (
                front_skin(0.0, zs + gap + 0.8),
                front_skin(0.0, zs - gap - 0.8),
            );
            [0.0, 0.5 * (u[1] + l[1]), zs]
        };
        let cheilion = |sx: f64| {
            // the lateral end of the mouth opening on the skin
            let mut last = front_skin(0.0, zs);
            let mut x = 0.0;
            while x < 60.0 {
                x += 0.25;
                let p = front_skin(sx * x, zs);
                if self.mouth_sdf(p).abs() > 0.6 {
                    break;
                }
                last = p;
            }
            last
        };
        let soft: [(&'static str, P3, &'static str); 9] = [
            ("N'", along_normal(get("N")), "soft-tissue nasion"),
            (
                "Sn",
                ctrl("subnasale"),
                "subnasale: junction of columella and upper lip",
            ),
            (
                "Ls",
                ctrl("labrale superius"),
                "labrale superius: upper lip",
            ),
            (
                "Li",
                ctrl("labrale inferius"),
                "labrale inferius: lower lip",
            ),
            ("Pg'", ctrl("pogonion"), "soft-tissue pogonion"),
            ("Me'", ctrl("menton"), "soft-tissue menton"),
            ("Ch_L", cheilion(1.0), "cheilion, left: mouth corner"),
            ("Ch_R", cheilion(-1.0), "cheilion, right: mouth corner"),
            ("Sto", sto, "stomion: midpoint of the lip line"),
        ];
        out.extend(soft.iter().map(|&(name, position, description)| Landmark {
            name,
            kind: LandmarkKind::Soft,
            position,
            description,
        }));
        out
    }

    /// Bone points and normals of the depth controls, targets from [`DEPTH_TABLE`] and a few
    /// untabulated ones that shape the face between them.
    fn place_controls(&self) -> Vec<DepthControl> {
        let hard = self.hard();
        let get = |n: &str| {
            hard.iter()
                .find(|h| h.0 == n)
                .map(|h| h.1)
                .unwrap_or([0.0; 3])
        };
        let pl = Placer {
            s: self.params.scale,
            fz: self.params.face_height / BASE_FACE_HEIGHT,
        };
        let ts = self.params.soft_tissue_scale;
        let table = |name: &str| {
            DEPTH_TABLE
                .iter()
                .find(|t| t.0 == name)
                .map(|t| t.1)
                .unwrap_or(6.0)
        };
        let mut c: Vec<(&'static str, P3, f64, bool)> = Vec::new();
        let front = |z: f64| self.bone_hit([0.0, -300.0, pl.p([0.0, 0.0, z])[2]], [0.0, 1.0, 0.0]);
        c.push(("glabella", front(12.0), table("glabella"), true));
        // subnasale depth: over the upper part of the maxillary concavity, below the nose
        let sn_bone = front(0.5 * (-44.0 + get("A")[2] / (pl.fz * pl.s)));
        c.push(("subnasale", sn_bone, table("subnasale"), true));
        let ui = get("UI");
        let li = get("LI");
        let upper_mid = self.bone_hit([0.0, -300.0, ui[2] + 6.0 * pl.fz * pl.s], [0.0, 1.0, 0.0]);
        let lower_mid = self.bone_hit([0.0, -300.0, li[2] - 5.0 * pl.fz * pl.s], [0.0, 1.0, 0.0]);
        c.push((
            "labrale superius",
            upper_mid,
            table("labrale superius"),
            true,
        ));
        c.push((
            "labrale inferius",
            lower_mid,
            table("labrale inferius"),
            true,
        ));
        c.push(("pogonion", get("Pg"), table("pogonion"), true));
        c.push(("menton", get("Me"), table("menton"), true));
        // Buccal depth is taken over the upper molar crowns, whose face is vertical; the
        // crease at the occlusal plane itself has no well-defined normal.
        let occlusal = self.upper_teeth.z0 + self.offsets[BoneSegment::Maxilla.index()][2];
        for sx in [1.0, -1.0] {
            let zyg = (0..=40)
                .map(|i| {
                    let y = pl.p([0.0, -40.0 + i as f64, 0.0])[1];
                    self.bone_hit([sx * 300.0, y, pl.p([0.0, 0.0, -15.0])[2]], [-sx, 0.0, 0.0])
                })
                .fold(
                    [0.0; 3],
                    |best: P3, p| if p[0] * sx > best[0] * sx { p } else { best },
                );
            c.push(("zygomatic", zyg, table("zygomatic"), true));
            let buccal = self.bone_hit(
                [sx * 300.0, pl.p([0.0, -50.0, 0.0])[1], occlusal],
                [-sx, 0.0, 0.0],
            );
            c.push((
                "buccal (occlusal line)",
                buccal,
                table("buccal (occlusal line)"),
                true,
            ));
            c.push((
                "gonion",
                get(if sx > 0.0 { "Go_L" } else { "Go_R" }),
                12.0,
                false,
            ));
            let mental = self.bone_hit(
                [
                    sx * 300.0,
                    pl.p([0.0, -55.0, 0.0])[1],
                    pl.p([0.0, 0.0, -100.0])[2],
                ],
                [-sx, 0.0, 0.0],
            );
            c.push(("mental", mental, 10.0, false));
            let temporal = self.bone_hit(
                [
                    sx * 300.0,
                    pl.p([0.0, -10.0, 0.0])[1],
                    pl.p([0.0, 0.0, 25.0])[2],
                ],
                [-sx, 0.0, 0.0],
            );
            c.push(("temporal", temporal, 8.0, false));
            let cheek = self.bone_hit(
                [
                    sx * 300.0,
                    pl.p([0.0, -60.0, 0.0])[1],
                    pl.p([0.0, 0.0, -35.0])[2],
                ],
                [-sx, 0.0, 0.0],
            );
            c.push(("infraorbital", cheek, 11.0, false));
        }
        c.push(("nasion", get("N"), 6.5, false));
        c.push(("supramentale", get("B"), 11.0, false));
        c.push(("frontal", front(45.0), 5.0, false));
        c.into_iter()
            .map(|(name, b, d, tabulated)| {
                let normal = self.skull_normal(b);
                DepthControl {
                    name,
                    bone_point: b,
                    normal,
                    target: d * ts,
                    depth: d * ts,
                    tabulated,
                }
            })
            .collect()
    }

    /// Adjusts control depths until the depth measured along each bone normal matches its
    /// target (fixed-point iteration; the blend of neighbouring controls and the nose, lips
    /// and neck shift the raw offsets).
    fn calibrate(&mut self) {
        for _ in 0..12 {
            let mut worst: f64 = 0.0;
            let measured: Vec<Option<f64>> = self
                .controls
                .iter()
                .map(|c| self.depth_along(c.bone_point, c.normal))
                .collect();
            for (c, m) in self.controls.iter_mut().zip(measured) {
                if let Some(m) = m {
                    let e = c.target - m;
                    worst = worst.max(e.abs());
                    c.depth = (c.depth + e).max(0.5);
                }
            }
            if worst < 0.05 {
                break;
            }
        }
    }
}

/// An arch band with its edges rounded (radius 80% of the smaller half-extent).
fn rounded(b: &ArchBand, p: P3) -> f64 {
    let rho = 0.8 * b.half_width.min(b.half_height);
    b.sdf_with(p, b.half_width - rho, b.half_height - rho) - rho
}
