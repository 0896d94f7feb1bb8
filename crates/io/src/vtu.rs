//! VTK XML unstructured grids (`.vtu`: ASCII, or binary compressed with zlib as ParaView
//! writes them) and `.pvd` time-series indexes, for ParaView.
//!
//! Every maxillo element maps to the VTK cell of the same shape. Abaqus and VTK number the
//! nodes of these cells the same way (corners first with the same orientation, then the
//! mid-edge nodes: for Hex20 the 4 bottom edges, the 4 top edges, the 4 vertical edges; for
//! Wedge15 the 3 bottom, 3 top and 3 vertical edges), so connectivity is written as is;
//! [`vtk_node_order`] states it and the tests check it geometrically.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use maxillo_fem::element::Shape;
use maxillo_fem::mesh::Mesh;
use thiserror::Error;

use crate::atomic;

/// How the arrays of a `.vtu` are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// Text, one value per number: readable and large.
    #[default]
    Ascii,
    /// Little-endian binary, zlib-compressed, base64 inline (`vtkZLibDataCompressor`,
    /// `header_type="UInt64"`, blocks of 128 KiB compressed in parallel): what ParaView and
    /// meshio read fastest.
    Compressed,
}

/// Values attached to the points or cells of a grid, one entry per point or cell.
#[derive(Clone, Copy, Debug)]
pub enum Values<'a> {
    Scalars(&'a [f64]),
    Vectors(&'a [[f64; 3]]),
    /// Symmetric tensors in maxillo's Voigt order `[11, 22, 33, 12, 13, 23]` (tensor
    /// components, not engineering shear); written as full 9-component tensors.
    SymTensors(&'a [[f64; 6]]),
    /// Integer ids (set, material, label).
    Integers(&'a [i64]),
}

impl Values<'_> {
    fn len(&self) -> usize {
        match self {
            Values::Scalars(v) => v.len(),
            Values::Vectors(v) => v.len(),
            Values::SymTensors(v) => v.len(),
            Values::Integers(v) => v.len(),
        }
    }
}

/// A failed VTU/PVD write.
#[derive(Debug, Error)]
pub enum VtuError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    #[error("data array {name:?} has {found} values, expected {expected} (one per {per})")]
    Length {
        name: String,
        found: usize,
        expected: usize,
        per: &'static str,
    },
    #[error("data array {name:?} is given twice among the {per} arrays (node_label and element_label are written by the writer itself)")]
    Duplicate { name: String, per: &'static str },
}

/// The VTK cell type id of a shape.
pub fn vtk_cell_type(shape: Shape) -> u8 {
    match shape {
        Shape::Tri3 => 5,
        Shape::Tri6 => 22,
        Shape::Quad4 => 9,
        Shape::Quad8 => 23,
        Shape::Tet4 => 10,
        Shape::Tet10 => 24,
        Shape::Wedge6 => 13,
        Shape::Wedge15 => 26,
        Shape::Hex8 => 12,
        Shape::Hex20 => 25,
    }
}

/// VTK node `i` of a cell is Abaqus node `vtk_node_order(shape)[i]` (0-based). The
/// orderings coincide for every maxillo shape, so this is the identity.
pub fn vtk_node_order(shape: Shape) -> Vec<usize> {
    (0..shape.nodes()).collect()
}

/// Writes `mesh` with point and cell data to `path` as an ASCII `.vtu`, whole or not at
/// all. Arrays `node_label` (points) and `element_label` (cells) with the deck's labels
/// are always written first. 2D meshes are written with z = 0.
///
/// # Errors
/// [`VtuError::Length`] when an array does not have one value per point or per cell;
/// [`VtuError::Duplicate`] when a name is given twice (or is one the writer writes);
/// [`VtuError::Io`].
pub fn write_vtu(
    path: &Path,
    mesh: &Mesh,
    point_data: &[(&str, Values)],
    cell_data: &[(&str, Values)],
) -> Result<(), VtuError> {
    write_vtu_with(path, mesh, point_data, cell_data, Encoding::Ascii)
}

/// As [`write_vtu`], with the arrays stored as `encoding` says.
///
/// # Errors
/// As [`write_vtu`].
pub fn write_vtu_with(
    path: &Path,
    mesh: &Mesh,
    point_data: &[(&str, Values)],
    cell_data: &[(&str, Values)],
    encoding: Encoding,
) -> Result<(), VtuError> {
    let (np, nc) = (mesh.num_nodes(), mesh.elements.len());
    let own = [("point", "node_label"), ("cell", "element_label")];
    for (arrays, expected, per) in [(point_data, np, "point"), (cell_data, nc, "cell")] {
        let mut seen = std::collections::BTreeSet::new();
        for (name, _) in arrays {
            if own.contains(&(per, *name)) || !seen.insert(*name) {
                return Err(VtuError::Duplicate {
                    name: name.to_string(),
                    per,
                });
            }
        }
        for (name, v) in arrays {
            if v.len() != expected {
                return Err(VtuError::Length {
                    name: name.to_string(),
                    found: v.len(),
                    expected,
                    per,
                });
            }
        }
    }
    atomic::write_with(path, |w| {
        write_grid(w, mesh, point_data, cell_data, encoding)
    })
    .map_err(|source| VtuError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn write_grid(
    w: &mut dyn Write,
    mesh: &Mesh,
    point_data: &[(&str, Values)],
    cell_data: &[(&str, Values)],
    encoding: Encoding,
) -> io::Result<()> {
    let flat = mesh.dim() == 2;
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    let compressor = match encoding {
        Encoding::Ascii => "",
        Encoding::Compressed => r#" compressor="vtkZLibDataCompressor""#,
    };
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64"{compressor}>"#
    )?;
    writeln!(w, "<UnstructuredGrid>")?;
    writeln!(
        w,
        r#"<Piece NumberOfPoints="{}" NumberOfCells="{}">"#,
        mesh.num_nodes(),
        mesh.elements.len()
    )?;
    writeln!(w, "<Points>")?;
    let points: Vec<[f64; 3]> = mesh
        .coords
        .iter()
        .map(|&[x, y, z]| [x, y, if flat { 0.0 } else { z }])
        .collect();
    write_array(w, "Points", Values::Vectors(&points), encoding)?;
    writeln!(w, "</Points>")?;
    writeln!(w, "<Cells>")?;
    let connectivity: Vec<i64> = mesh
        .elements
        .iter()
        .flat_map(|e| {
            vtk_node_order(e.kind.shape)
                .into_iter()
                .map(|i| e.nodes[i] as i64)
        })
        .collect();
    let offsets: Vec<i64> = mesh
        .elements
        .iter()
        .scan(0i64, |o, e| {
            *o += e.nodes.len() as i64;
            Some(*o)
        })
        .collect();
    write_array(w, "connectivity", Values::Integers(&connectivity), encoding)?;
    write_array(w, "offsets", Values::Integers(&offsets), encoding)?;
    let types: Vec<u8> = mesh
        .elements
        .iter()
        .map(|e| vtk_cell_type(e.kind.shape))
        .collect();
    write_bytes_array(w, "types", "UInt8", 1, &types, encoding, |w| {
        for t in &types {
            writeln!(w, "{t}")?;
        }
        Ok(())
    })?;
    writeln!(w, "</Cells>")?;
    let node_labels: Vec<i64> = mesh.node_labels.iter().map(|&l| l as i64).collect();
    let element_labels: Vec<i64> = mesh.elements.iter().map(|e| e.label as i64).collect();
    writeln!(w, "<PointData>")?;
    write_array(w, "node_label", Values::Integers(&node_labels), encoding)?;
    for (name, v) in point_data {
        write_array(w, name, *v, encoding)?;
    }
    writeln!(w, "</PointData>")?;
    writeln!(w, "<CellData>")?;
    write_array(
        w,
        "element_label",
        Values::Integers(&element_labels),
        encoding,
    )?;
    for (name, v) in cell_data {
        write_array(w, name, *v, encoding)?;
    }
    writeln!(w, "</CellData>")?;
    writeln!(w, "</Piece>")?;
    writeln!(w, "</UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

/// One data array: as text written by `ascii`, or as `bytes` compressed.
fn write_bytes_array(
    w: &mut dyn Write,
    name: &str,
    ty: &str,
    components: usize,
    bytes: &[u8],
    encoding: Encoding,
    ascii: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let format = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::Compressed => "binary",
    };
    writeln!(
        w,
        r#"<DataArray type="{ty}" Name="{}" NumberOfComponents="{components}" format="{format}">"#,
        escape(name)
    )?;
    match encoding {
        Encoding::Ascii => ascii(w)?,
        Encoding::Compressed => writeln!(w, "{}", compressed_base64(bytes)?)?,
    }
    writeln!(w, "</DataArray>")
}

/// Uncompressed bytes per zlib block of the compressed encoding (the blocks are
/// compressed in parallel).
const BLOCK_BYTES: usize = 1 << 17;

/// VTK's inline compressed form (`vtkZLibDataCompressor`): base64 of the header (the block
/// count, the block size, the last block's size, then each block's compressed size, as
/// UInt64) followed by base64 of the zlib-compressed blocks one after another. Every block
/// but the last holds [`BLOCK_BYTES`] bytes; an array of at most that size is one block
/// whose size is the array's.
fn compressed_base64(bytes: &[u8]) -> io::Result<String> {
    use base64::Engine;
    use rayon::prelude::*;
    let b64 = base64::engine::general_purpose::STANDARD;
    if bytes.is_empty() {
        let header: Vec<u8> = [0u64, 0, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
        return Ok(b64.encode(header));
    }
    let blocks: Vec<Vec<u8>> = bytes
        .par_chunks(BLOCK_BYTES)
        .map(|chunk| {
            let mut z = flate2::write::ZlibEncoder::new(
                Vec::with_capacity(chunk.len() / 2),
                flate2::Compression::fast(),
            );
            z.write_all(chunk)?;
            z.finish()
        })
        .collect::<io::Result<_>>()?;
    let n = bytes.len();
    let count = blocks.len();
    let block_size = n.min(BLOCK_BYTES);
    let last = n - (count - 1) * BLOCK_BYTES;
    let mut header = Vec::with_capacity(8 * (3 + count));
    for v in [count, block_size, last]
        .into_iter()
        .chain(blocks.iter().map(Vec::len))
    {
        header.extend_from_slice(&(v as u64).to_le_bytes());
    }
    let packed = blocks.concat();
    drop(blocks);
    let mut out = b64.encode(header);
    b64.encode_string(packed, &mut out);
    Ok(out)
}

/// The little-endian bytes of `values`, in order.
fn le_bytes<const K: usize>(values: impl ExactSizeIterator<Item = [f64; K]>) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * K * 8);
    for v in values {
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    out
}

fn write_array(
    w: &mut dyn Write,
    name: &str,
    values: Values,
    encoding: Encoding,
) -> io::Result<()> {
    let (ty, components) = match values {
        Values::Scalars(_) => ("Float64", 1),
        Values::Vectors(_) => ("Float64", 3),
        Values::SymTensors(_) => ("Float64", 9),
        Values::Integers(_) => ("Int64", 1),
    };
    let bytes: Vec<u8> = match (encoding, values) {
        (Encoding::Ascii, _) => Vec::new(),
        (_, Values::Scalars(v)) => le_bytes(v.iter().map(|&x| [x])),
        (_, Values::Vectors(v)) => le_bytes(v.iter().copied()),
        (_, Values::SymTensors(v)) => {
            le_bytes(v.iter().map(|&[t11, t22, t33, t12, t13, t23]| {
                [t11, t12, t13, t12, t22, t23, t13, t23, t33]
            }))
        }
        (_, Values::Integers(v)) => {
            let mut out = Vec::with_capacity(v.len() * 8);
            for x in v.iter() {
                out.extend_from_slice(&x.to_le_bytes());
            }
            out
        }
    };
    write_bytes_array(
        w,
        name,
        ty,
        components,
        &bytes,
        encoding,
        |w| match values {
            Values::Scalars(v) => v.iter().try_for_each(|x| writeln!(w, "{x:e}")),
            Values::Vectors(v) => v
                .iter()
                .try_for_each(|[x, y, z]| writeln!(w, "{x:e} {y:e} {z:e}")),
            Values::SymTensors(v) => v.iter().try_for_each(|&[t11, t22, t33, t12, t13, t23]| {
                writeln!(
                    w,
                    "{t11:e} {t12:e} {t13:e} {t12:e} {t22:e} {t23:e} {t13:e} {t23:e} {t33:e}"
                )
            }),
            Values::Integers(v) => v.iter().try_for_each(|x| writeln!(w, "{x}")),
        },
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes a ParaView time-series index: one `(time, file)` per entry, `file` as it should
/// appear in the index (normally relative to the `.pvd`'s folder). Written whole or not at
/// all.
///
/// # Errors
/// [`VtuError::Io`].
pub fn write_pvd(path: &Path, entries: &[(f64, &str)]) -> Result<(), VtuError> {
    atomic::write_with(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="1.0" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "<Collection>")?;
        for (time, file) in entries {
            writeln!(
                w,
                r#"<DataSet timestep="{time:e}" group="" part="0" file="{}"/>"#,
                escape(file)
            )?;
        }
        writeln!(w, "</Collection>")?;
        writeln!(w, "</VTKFile>")
    })
    .map_err(|source| VtuError::Io {
        path: path.to_path_buf(),
        source,
    })
}
