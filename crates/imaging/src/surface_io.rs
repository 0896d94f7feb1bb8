//! Surface files: binary STL, binary little-endian PLY, Wavefront OBJ, VTK XML PolyData
//! (`.vtp`). Coordinates are written as they are held (patient LPS mm).

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use crate::{ImagingError, TriMesh};

/// A surface file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceFormat {
    Stl,
    Ply,
    Obj,
    Vtp,
}

impl SurfaceFormat {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            SurfaceFormat::Stl => "stl",
            SurfaceFormat::Ply => "ply",
            SurfaceFormat::Obj => "obj",
            SurfaceFormat::Vtp => "vtp",
        }
    }

    /// Parses `stl`, `ply`, `obj` or `vtp` (any case).
    pub fn parse(s: &str) -> Option<SurfaceFormat> {
        match s.to_ascii_lowercase().as_str() {
            "stl" => Some(SurfaceFormat::Stl),
            "ply" => Some(SurfaceFormat::Ply),
            "obj" => Some(SurfaceFormat::Obj),
            "vtp" => Some(SurfaceFormat::Vtp),
            _ => None,
        }
    }
}

/// Writes `mesh` in `format` to `w`.
///
/// # Errors
/// The writer's I/O errors.
pub fn write_surface(
    w: &mut dyn Write,
    mesh: &TriMesh,
    format: SurfaceFormat,
) -> std::io::Result<()> {
    match format {
        SurfaceFormat::Stl => write_stl(w, mesh),
        SurfaceFormat::Ply => write_ply(w, mesh),
        SurfaceFormat::Obj => write_obj(w, mesh),
        SurfaceFormat::Vtp => write_vtp(w, mesh),
    }
}

/// Binary STL (single precision, facet normals from the winding).
pub fn write_stl(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    let mut header = [0u8; 80];
    let title = b"maxillo surface, patient LPS mm";
    header[..title.len()].copy_from_slice(title);
    w.write_all(&header)?;
    w.write_all(&(mesh.triangles.len() as u32).to_le_bytes())?;
    let mut buf = Vec::with_capacity(50 * 4096);
    for t in &mesh.triangles {
        let n = mesh.triangle_normal(t);
        for x in n.iter().chain(mesh.corners(t).iter().flatten()) {
            buf.extend_from_slice(&(*x as f32).to_le_bytes());
        }
        buf.extend_from_slice(&[0, 0]);
        if buf.len() >= 50 * 4096 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

/// Binary little-endian PLY with float vertices and int face lists.
pub fn write_ply(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment patient LPS mm\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles.len()
    )?;
    let mut buf = Vec::with_capacity(12 * mesh.vertices.len() + 13 * mesh.triangles.len());
    for v in &mesh.vertices {
        for x in v {
            buf.extend_from_slice(&(*x as f32).to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        buf.push(3);
        for &i in t {
            buf.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    w.write_all(&buf)
}

/// Wavefront OBJ (1-based indices).
pub fn write_obj(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    writeln!(w, "# maxillo surface, patient LPS mm")?;
    for v in &mesh.vertices {
        writeln!(w, "v {} {} {}", v[0], v[1], v[2])?;
    }
    for t in &mesh.triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

/// VTK XML PolyData, ASCII.
pub fn write_vtp(w: &mut dyn Write, mesh: &TriMesh) -> std::io::Result<()> {
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "<PolyData>")?;
    writeln!(
        w,
        "<Piece NumberOfPoints=\"{}\" NumberOfPolys=\"{}\">",
        mesh.vertices.len(),
        mesh.triangles.len()
    )?;
    writeln!(
        w,
        "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">"
    )?;
    for v in &mesh.vertices {
        writeln!(w, "{} {} {}", v[0], v[1], v[2])?;
    }
    writeln!(w, "</DataArray></Points>")?;
    writeln!(
        w,
        "<Polys><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    )?;
    for t in &mesh.triangles {
        writeln!(w, "{} {} {}", t[0], t[1], t[2])?;
    }
    writeln!(
        w,
        "</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    )?;
    for i in 0..mesh.triangles.len() {
        writeln!(w, "{}", 3 * (i + 1))?;
    }
    writeln!(w, "</DataArray></Polys>")?;
    writeln!(w, "</Piece>\n</PolyData>\n</VTKFile>")
}

/// Reads a binary or ASCII STL file, merging vertices with identical coordinates.
///
/// # Errors
/// [`ImagingError::Io`] when unreadable, [`ImagingError::Unsupported`] when the content is
/// not STL (wrong size for its triangle count, or unparsable text).
pub fn read_stl(path: &Path) -> Result<TriMesh, ImagingError> {
    let b = std::fs::read(path).map_err(|e| ImagingError::io(path, e))?;
    let bad = |what: &str| ImagingError::Unsupported {
        path: path.to_path_buf(),
        what: format!("STL content: {what}"),
    };
    let mut corners: Vec<[f32; 3]> = Vec::new();
    let binary_len = if b.len() >= 84 {
        Some(84 + 50 * u32::from_le_bytes([b[80], b[81], b[82], b[83]]) as usize)
    } else {
        None
    };
    if binary_len == Some(b.len()) {
        let n = (b.len() - 84) / 50;
        for t in 0..n {
            let rec = &b[84 + 50 * t..];
            for c in 0..3 {
                let f = |k: usize| {
                    let o = 12 + 12 * c + 4 * k;
                    f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]])
                };
                corners.push([f(0), f(1), f(2)]);
            }
        }
    } else {
        let text = std::str::from_utf8(&b).map_err(|_| bad("neither binary nor ASCII"))?;
        for line in text.lines() {
            let mut it = line.split_whitespace();
            if it.next() == Some("vertex") {
                let xs: Vec<f32> = it.filter_map(|s| s.parse().ok()).collect();
                if xs.len() != 3 {
                    return Err(bad("a vertex line without three numbers"));
                }
                corners.push([xs[0], xs[1], xs[2]]);
            }
        }
        if !corners.len().is_multiple_of(3) {
            return Err(bad("vertex count not a multiple of three"));
        }
    }
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut triangles = Vec::with_capacity(corners.len() / 3);
    for tri in corners.chunks_exact(3) {
        let mut t = [0u32; 3];
        for (k, c) in tri.iter().enumerate() {
            let key = c.map(f32::to_bits);
            t[k] = *index.entry(key).or_insert_with(|| {
                vertices.push(c.map(|x| x as f64));
                (vertices.len() - 1) as u32
            });
        }
        triangles.push(t);
    }
    Ok(TriMesh {
        vertices,
        triangles,
    })
}
