//! A CT volume on a regular grid, placed in patient space by an affine.

use crate::ImagingError;

/// A voxel-index-to-patient affine: `p = M [i, j, k, 1]^T`, with `p` in DICOM LPS mm
/// (x to the patient's left, y posterior, z superior).
///
/// The 3x3 part holds the grid directions scaled by the voxel spacing; it may be oblique
/// and may flip handedness (negative determinant).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// Rows of the upper 3x4 block; the last row is implicitly `[0, 0, 0, 1]`.
    pub m: [[f64; 4]; 3],
}

impl Affine {
    /// The identity: voxel index = mm.
    pub const IDENTITY: Affine = Affine {
        m: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ],
    };

    /// From grid axis directions (unit vectors, columns), spacing (mm) and origin (mm, the
    /// centre of voxel (0,0,0)).
    pub fn from_axes(axes: [[f64; 3]; 3], spacing: [f64; 3], origin: [f64; 3]) -> Affine {
        let mut m = [[0.0; 4]; 3];
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] = axes[c][r] * spacing[c];
            }
            m[r][3] = origin[r];
        }
        Affine { m }
    }

    /// Maps a (fractional) voxel index to patient mm.
    #[inline]
    pub fn apply(&self, ijk: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        [
            m[0][0] * ijk[0] + m[0][1] * ijk[1] + m[0][2] * ijk[2] + m[0][3],
            m[1][0] * ijk[0] + m[1][1] * ijk[1] + m[1][2] * ijk[2] + m[1][3],
            m[2][0] * ijk[0] + m[2][1] * ijk[1] + m[2][2] * ijk[2] + m[2][3],
        ]
    }

    /// Column `c` of the 3x3 part: the step in mm of one voxel along grid axis `c`.
    pub fn column(&self, c: usize) -> [f64; 3] {
        [self.m[0][c], self.m[1][c], self.m[2][c]]
    }

    /// The origin: patient position of voxel (0,0,0), mm.
    pub fn origin(&self) -> [f64; 3] {
        [self.m[0][3], self.m[1][3], self.m[2][3]]
    }

    /// Voxel spacing along each grid axis, mm.
    pub fn spacing(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| norm(self.column(c)))
    }

    /// Determinant of the 3x3 part (mm^3 per voxel, signed).
    pub fn det3(&self) -> f64 {
        let m = &self.m;
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }

    /// The inverse map, patient mm to voxel index; `None` when singular.
    pub fn inverse(&self) -> Option<Affine> {
        let d = self.det3();
        if d.is_nan() || d.abs() <= 1e-12 {
            return None;
        }
        let m = &self.m;
        let mut inv = [[0.0; 4]; 3];
        for r in 0..3 {
            for c in 0..3 {
                // cofactor transpose
                let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
                let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
                inv[r][c] = (m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]) / d;
            }
        }
        for r in 0..3 {
            inv[r][3] = -(inv[r][0] * m[0][3] + inv[r][1] * m[1][3] + inv[r][2] * m[2][3]);
        }
        Some(Affine { m: inv })
    }
}

/// A scalar volume: `data[i + nx * (j + ny * k)]` is the value (CT: Hounsfield units; a
/// scanner's own numbers when the file carries no rescale, as NRRD files do) of
/// voxel `(i, j, k)`, whose centre lies at `affine.apply([i, j, k])` in patient LPS mm.
#[derive(Debug, Clone)]
pub struct Volume {
    pub dims: [usize; 3],
    pub data: Vec<f32>,
    pub affine: Affine,
}

impl Volume {
    /// A volume filled with `value`.
    ///
    /// # Errors
    /// [`ImagingError::InvalidParameter`] when a dimension is zero or the affine is singular.
    pub fn filled(dims: [usize; 3], affine: Affine, value: f32) -> Result<Volume, ImagingError> {
        Self::check_geometry(dims, &affine)?;
        Ok(Volume {
            dims,
            data: vec![value; dims[0] * dims[1] * dims[2]],
            affine,
        })
    }

    /// Wraps existing data.
    ///
    /// # Errors
    /// [`ImagingError::InvalidParameter`] when `data` does not hold `nx*ny*nz` values, a
    /// dimension is zero, or the affine is singular.
    pub fn new(dims: [usize; 3], data: Vec<f32>, affine: Affine) -> Result<Volume, ImagingError> {
        Self::check_geometry(dims, &affine)?;
        if data.len() != dims[0] * dims[1] * dims[2] {
            return Err(ImagingError::InvalidParameter {
                what: "volume data".into(),
                reason: format!("{} values for dimensions {dims:?}", data.len()),
            });
        }
        Ok(Volume { dims, data, affine })
    }

    fn check_geometry(dims: [usize; 3], affine: &Affine) -> Result<(), ImagingError> {
        if dims.contains(&0) {
            return Err(ImagingError::InvalidParameter {
                what: "volume dimensions".into(),
                reason: format!("{dims:?} has a zero extent"),
            });
        }
        if affine.inverse().is_none() {
            return Err(ImagingError::InvalidParameter {
                what: "voxel-to-patient affine".into(),
                reason: "singular (zero voxel spacing or collinear axes)".into(),
            });
        }
        Ok(())
    }

    /// Linear index of voxel `(i, j, k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Value of voxel `(i, j, k)`.
    #[inline]
    pub fn get(&self, i: usize, j: usize, k: usize) -> f32 {
        self.data[self.index(i, j, k)]
    }

    /// Smallest and largest value.
    pub fn range(&self) -> (f32, f32) {
        self.data
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Patient position (mm) of a voxel centre.
    pub fn position(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        self.affine.apply([i as f64, j as f64, k as f64])
    }

    /// Trilinear interpolation at a patient point (mm); `None` outside the grid.
    pub fn sample(&self, p: [f64; 3]) -> Option<f64> {
        let ijk = self.affine.inverse()?.apply(p);
        let mut base = [0usize; 3];
        let mut frac = [0.0; 3];
        for a in 0..3 {
            let x = ijk[a];
            if !(x >= 0.0 && x <= (self.dims[a] - 1) as f64) {
                return None;
            }
            let b = (x.floor() as usize).min(self.dims[a].saturating_sub(2));
            base[a] = b;
            frac[a] = x - b as f64;
        }
        let mut acc = 0.0;
        for c in 0..8usize {
            let d = [c & 1, (c >> 1) & 1, (c >> 2) & 1];
            let mut w = 1.0;
            let mut idx = [0usize; 3];
            for a in 0..3 {
                idx[a] = (base[a] + d[a]).min(self.dims[a] - 1);
                w *= if d[a] == 1 { frac[a] } else { 1.0 - frac[a] };
            }
            if w != 0.0 {
                acc += w * self.get(idx[0], idx[1], idx[2]) as f64;
            }
        }
        Some(acc)
    }

    /// Fills enclosed cavities: every voxel at or below `iso` that is not connected
    /// (6-connectivity) to the volume border through voxels at or below `iso` is raised to
    /// `iso + 1`. Airway and
    /// sinuses that do not reach the border then no longer produce inner surfaces.
    ///
    /// Returns the number of voxels filled.
    pub fn fill_cavities(&mut self, iso: f32) -> usize {
        let [nx, ny, nz] = self.dims;
        let n = self.data.len();
        // 0 = not reached, 1 = outside (reached from border)
        let mut outside = vec![false; n];
        let mut stack: Vec<u32> = Vec::new();
        let low = |v: f32| v <= iso;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1 {
                        let l = self.index(i, j, k);
                        if low(self.data[l]) && !outside[l] {
                            outside[l] = true;
                            stack.push(l as u32);
                        }
                    }
                }
            }
        }
        while let Some(l) = stack.pop() {
            let l = l as usize;
            let i = l % nx;
            let j = (l / nx) % ny;
            let k = l / (nx * ny);
            let mut visit = |m: usize| {
                if !outside[m] && low(self.data[m]) {
                    outside[m] = true;
                    stack.push(m as u32);
                }
            };
            if i > 0 {
                visit(l - 1);
            }
            if i + 1 < nx {
                visit(l + 1);
            }
            if j > 0 {
                visit(l - nx);
            }
            if j + 1 < ny {
                visit(l + nx);
            }
            if k > 0 {
                visit(l - nx * ny);
            }
            if k + 1 < nz {
                visit(l + nx * ny);
            }
        }
        let mut filled = 0;
        for l in 0..n {
            if !outside[l] && low(self.data[l]) {
                self.data[l] = iso + 1.0;
                filled += 1;
            }
        }
        filled
    }
}

pub(crate) fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
