//! The velum in the midsagittal plane (after the paper's Figure 8), plane strain, SI units.
//!
//! Coordinates: x runs along the posterior pharyngeal wall from the nasopharynx (x = 0)
//! toward the oropharynx; the wall is the rigid line y = 0 and the velum lies in y > 0.
//! The velum spans 0 <= x <= length; its channel-side (posterior) surface is at
//! y = gap(x) and its opposite (nasal/oral) surface at y = gap(x) + thickness(x). The
//! anterior end x = 0 is attached to the hard palate: all its nodes are fixed. The channel
//! between the velum and the wall has area gap(x) * width (the transverse width, 30 mm).

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::{Material, Rayleigh};
use maxillo_fem::mesh::Mesh;
use maxillo_fem::model::{ElementSection, Model};

use crate::AirwayError;

/// A profile given by (s, value) points, s = x / length in [0, 1], linear in between.
pub type Profile = Vec<[f64; 2]>;

/// The velum and channel geometry.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Geometry {
    /// Velum length along the wall, m (30 mm).
    pub length: f64,
    /// Velum thickness along it, (x / length, m); mean about 5 mm.
    pub thickness: Profile,
    /// Gap between the velum and the posterior pharyngeal wall, (x / length, m).
    pub gap: Profile,
    /// Transverse width of the channel and of the velum, m (30 mm).
    pub width: f64,
    /// Area of the oropharynx past the velum's tip, m^2 (the channel widens there).
    pub outlet_area: f64,
    /// Transverse span between the velum's lateral attachments (the palatopharyngeal
    /// arches), m; 0 for a velum free along its sides (the pure plane-strain model).
    /// See [`Geometry::lateral_support`].
    pub lateral_span: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        Geometry {
            length: 0.030,
            // Thin at the palatine aponeurosis, thickest at the free end: mean 5 mm.
            thickness: vec![[0.0, 0.003], [1.0, 0.007]],
            // The velum hangs toward the wall: the gap narrows to its minimum at the tip,
            // 4 mm (a retropalatal area of 120 mm^2).
            gap: vec![[0.0, 0.010], [0.8, 0.0045], [1.0, 0.004]],
            width: 0.030,
            outlet_area: 6.0e-4,
            lateral_span: 0.020,
        }
    }
}

/// Tissue properties.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tissue {
    /// Young's modulus, Pa (10 kPa), > 0.
    pub young: f64,
    /// Poisson's ratio (0.49), in (-1, 0.5).
    pub poisson: f64,
    /// Density, kg/m^3 (1000), > 0.
    pub density: f64,
    /// Rayleigh damping C = alpha M + beta K: alpha in 1/s, beta in s.
    pub alpha: f64,
    pub beta: f64,
}

impl Default for Tissue {
    fn default() -> Self {
        Tissue {
            young: 10.0e3,
            poisson: 0.49,
            density: 1000.0,
            alpha: 2.0,
            beta: 2.0e-6,
        }
    }
}

/// Mesh resolution: quadratic hybrid quadrilaterals (CPE8H).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Resolution {
    /// Elements along the velum.
    pub along: usize,
    /// Elements through the thickness.
    pub through: usize,
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution {
            along: 16,
            through: 2,
        }
    }
}

/// Linear interpolation in a profile (clamped at its ends).
pub fn profile_at(profile: &[[f64; 2]], s: f64) -> f64 {
    let xs: Vec<f64> = profile.iter().map(|p| p[0]).collect();
    let ys: Vec<f64> = profile.iter().map(|p| p[1]).collect();
    crate::flow::interpolate(&xs, &ys, s)
}

impl Geometry {
    /// Checks the geometry.
    ///
    /// # Errors
    /// [`AirwayError::Parameter`] for a non-positive length, width, thickness or outlet
    /// area, a profile that is empty or not increasing in x / length, or a velum that
    /// touches or crosses the wall (gap <= 0).
    pub fn validate(&self) -> Result<(), AirwayError> {
        positive("velum length", self.length, "m")?;
        positive("channel width", self.width, "m")?;
        positive("outlet area", self.outlet_area, "m^2")?;
        if !(self.lateral_span.is_finite() && self.lateral_span >= 0.0) {
            return Err(AirwayError::parameter(
                "lateral span",
                self.lateral_span,
                ">= 0 m (0: no lateral attachment)",
            ));
        }
        for (name, prof) in [("thickness", &self.thickness), ("gap", &self.gap)] {
            if prof.is_empty() {
                return Err(AirwayError::Geometry(format!(
                    "the {name} profile is empty"
                )));
            }
            for w in prof.windows(2) {
                if w[1][0].partial_cmp(&w[0][0]) != Some(std::cmp::Ordering::Greater) {
                    return Err(AirwayError::Geometry(format!(
                        "the {name} profile must have increasing x / length (found {} after {})",
                        w[1][0], w[0][0]
                    )));
                }
            }
            for p in prof.iter() {
                if !(p[0].is_finite() && p[1].is_finite()) {
                    return Err(AirwayError::Geometry(format!(
                        "the {name} profile has a non-finite point"
                    )));
                }
            }
        }
        for p in &self.thickness {
            if p[1] <= 0.0 {
                return Err(AirwayError::Geometry(format!(
                    "the velum thickness must be positive (found {} m at x / length = {})",
                    p[1], p[0]
                )));
            }
        }
        for p in &self.gap {
            if p[1] <= 0.0 {
                return Err(AirwayError::Geometry(format!(
                    "the velum crosses or touches the posterior pharyngeal wall at x / length = {} (gap {} m); the gap must be positive",
                    p[0], p[1]
                )));
            }
        }
        Ok(())
    }

    /// Stiffness per unit area (Pa/m) of the lateral attachment at abscissa x, for Young's
    /// modulus `young` and Poisson's ratio `poisson`.
    ///
    /// The plane-strain model sees the velum as a strip free along its sides: a cantilever
    /// from the hard palate whose tip moves about 0.7 mm per pascal of suction at 10 kPa,
    /// so any breath closes it. The soft palate is in fact attached along its sides as
    /// well. Across the width, each section is a plate strip of span b (the lateral span)
    /// clamped at both ends; its mean deflection under a pressure q is
    /// q b^4 / (720 D), D = E h^3 / (12 (1 - nu^2)), which the channel-side surface
    /// receives as an elastic support k = 720 D / b^4 = 60 E h^3 / ((1 - nu^2) b^4). It
    /// scales with E like the rest of the velum. Zero when the span is zero.
    pub fn lateral_support(&self, x: f64, young: f64, poisson: f64) -> f64 {
        if self.lateral_span <= 0.0 {
            return 0.0;
        }
        let h = profile_at(&self.thickness, x / self.length);
        60.0 * young * h.powi(3) / ((1.0 - poisson * poisson) * self.lateral_span.powi(4))
    }

    /// Mean thickness, m.
    pub fn mean_thickness(&self) -> f64 {
        let n = 200;
        (0..n)
            .map(|i| profile_at(&self.thickness, (i as f64 + 0.5) / n as f64))
            .sum::<f64>()
            / n as f64
    }
}

fn positive(name: &str, v: f64, unit: &str) -> Result<(), AirwayError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(AirwayError::parameter(name, v, &format!("> 0 {unit}")))
    }
}

impl Tissue {
    /// # Errors
    /// [`AirwayError::Parameter`] for E <= 0, nu outside (-1, 0.5), density <= 0 or
    /// negative damping.
    pub fn validate(&self) -> Result<(), AirwayError> {
        positive("Young's modulus", self.young, "Pa")?;
        positive("tissue density", self.density, "kg/m^3")?;
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(AirwayError::parameter(
                "Poisson's ratio",
                self.poisson,
                "in (-1, 0.5)",
            ));
        }
        if !(self.alpha >= 0.0 && self.beta >= 0.0) {
            return Err(AirwayError::Parameter(format!(
                "Rayleigh damping must be >= 0 (alpha = {}, beta = {})",
                self.alpha, self.beta
            )));
        }
        Ok(())
    }
}

/// The finite-element velum: model, fixed attachment, and the surfaces that carry loads.
#[derive(Clone, Debug)]
pub struct Velum {
    pub model: Model,
    /// (node, dof) pairs held fixed (the attachment to the hard palate).
    pub fixed: Vec<(usize, usize)>,
    /// Channel-side faces (element, face), ordered from x = 0 to x = length.
    pub channel_faces: Vec<(usize, usize)>,
    /// Channel-side nodes ordered by x (the area profile is sampled there).
    pub channel_nodes: Vec<usize>,
    /// Faces of the opposite surface (nasopharynx side).
    pub back_faces: Vec<(usize, usize)>,
    /// Faces of the free end (uvula tip).
    pub tip_faces: Vec<(usize, usize)>,
    pub geometry: Geometry,
    pub tissue: Tissue,
}

impl Velum {
    /// Meshes the velum.
    ///
    /// # Errors
    /// [`AirwayError`] for invalid geometry, tissue or resolution.
    pub fn new(
        geometry: &Geometry,
        tissue: &Tissue,
        resolution: &Resolution,
    ) -> Result<Self, AirwayError> {
        geometry.validate()?;
        tissue.validate()?;
        if resolution.along < 1
            || resolution.through < 1
            || resolution.along * resolution.through > 20_000
        {
            return Err(AirwayError::Parameter(format!(
                "mesh resolution must be between 1 and 20000 elements ({} x {})",
                resolution.along, resolution.through
            )));
        }
        let kind = ElementType::from_abaqus("CPE8H")
            .ok_or_else(|| AirwayError::Parameter("CPE8H missing".into()))?;
        let mut mesh: Mesh = generate::block(
            kind,
            [resolution.along, resolution.through, 1],
            [1.0, 1.0, 0.0],
        );
        let eps = 1e-9;
        let fixed_nodes = mesh.nodes_where(|p| p[0] < eps);
        let channel_faces = sorted_faces(&mesh, |p| p[1] < eps);
        let back_faces = sorted_faces(&mesh, |p| p[1] > 1.0 - eps);
        let tip_faces = sorted_faces(&mesh, |p| p[0] > 1.0 - eps);
        let mut channel_nodes = mesh.nodes_where(|p| p[1] < eps);
        channel_nodes.sort_by(|&a, &b| mesh.coords[a][0].total_cmp(&mesh.coords[b][0]));
        let g = geometry.clone();
        generate::map_coords(&mut mesh, |[s, eta, _]| {
            let y0 = profile_at(&g.gap, s);
            let t = profile_at(&g.thickness, s);
            [s * g.length, y0 + eta * t, 0.0]
        });
        let mut material = Material::isotropic("VELUM", tissue.young, tissue.poisson)
            .map_err(|e| AirwayError::Parameter(e.to_string()))?;
        material.density = Some(tissue.density);
        material.damping = Some(Rayleigh {
            alpha: tissue.alpha,
            beta: tissue.beta,
        });
        let sections = vec![
            ElementSection {
                material: 0,
                orientation: None,
                thickness: geometry.width,
            };
            mesh.elements.len()
        ];
        let mut model = Model {
            heading: "velum (plane strain, SI)".into(),
            mesh,
            materials: vec![material],
            sections,
            ..Model::default()
        };
        model
            .node_sets
            .insert("ATTACHMENT".into(), fixed_nodes.clone());
        let fixed = fixed_nodes.iter().flat_map(|&n| [(n, 0), (n, 1)]).collect();
        Ok(Velum {
            model,
            fixed,
            channel_faces,
            channel_nodes,
            back_faces,
            tip_faces,
            geometry: geometry.clone(),
            tissue: *tissue,
        })
    }

    /// Outline of the velum (closed polyline, reference + displacement `u_full` scaled by
    /// `scale`), counter-clockwise, in m.
    pub fn outline(&self, u_full: Option<&[f64]>) -> Vec<[f64; 2]> {
        let mesh = &self.model.mesh;
        let pos = |n: usize| {
            let c = mesh.coords[n];
            match u_full {
                Some(u) => [c[0] + u[2 * n], c[1] + u[2 * n + 1]],
                None => [c[0], c[1]],
            }
        };
        let mut out = Vec::new();
        let eps = 1e-12;
        let len = self.geometry.length;
        let mut bottom = self.channel_nodes.clone();
        bottom.sort_by(|&a, &b| mesh.coords[a][0].total_cmp(&mesh.coords[b][0]));
        out.extend(bottom.iter().map(|&n| pos(n)));
        let mut tip = mesh.nodes_where(|p| (p[0] - len).abs() < eps * len.max(1.0) * 1e3);
        tip.sort_by(|&a, &b| mesh.coords[a][1].total_cmp(&mesh.coords[b][1]));
        out.extend(tip.iter().skip(1).map(|&n| pos(n)));
        let mut top: Vec<usize> = self
            .back_faces
            .iter()
            .flat_map(|&(e, f)| face_nodes(mesh, e, f))
            .collect();
        top.sort_by(|&a, &b| mesh.coords[b][0].total_cmp(&mesh.coords[a][0]));
        top.dedup();
        out.extend(top.iter().skip(1).map(|&n| pos(n)));
        let mut root = mesh.nodes_where(|p| p[0].abs() < 1e-12);
        root.sort_by(|&a, &b| mesh.coords[b][1].total_cmp(&mesh.coords[a][1]));
        out.extend(root.iter().skip(1).map(|&n| pos(n)));
        out
    }
}

/// Node indices of one element face.
pub fn face_nodes(mesh: &Mesh, e: usize, f: usize) -> Vec<usize> {
    let el = &mesh.elements[e];
    maxillo_fem::element::faces::face_nodes(el.kind.shape, f)
        .map(|l| l.iter().map(|&a| el.nodes[a]).collect())
        .unwrap_or_default()
}

fn sorted_faces(mesh: &Mesh, pred: impl Fn([f64; 3]) -> bool) -> Vec<(usize, usize)> {
    let mut faces = mesh.faces_where(pred);
    let centre = |&(e, f): &(usize, usize)| {
        let nodes = face_nodes(mesh, e, f);
        let s: f64 = nodes
            .iter()
            .map(|&n| mesh.coords[n][0] + mesh.coords[n][1])
            .sum();
        s / nodes.len().max(1) as f64
    };
    faces.sort_by(|a, b| centre(a).total_cmp(&centre(b)));
    faces
}
