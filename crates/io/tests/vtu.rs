//! VTU/PVD output: structure, values, and the Abaqus -> VTK node ordering of every shape,
//! checked geometrically against VTK's own cell definitions.

use maxillo_fem::element::shape::node_coords;
use maxillo_fem::element::{ElementType, Shape};
use maxillo_fem::mesh::{Element, Mesh};
use maxillo_io::vtu::{write_pvd, write_vtu, Values, VtuError};

/// The numbers inside `<DataArray ... Name="name" ...>` ... `</DataArray>`.
fn array(xml: &str, name: &str) -> Vec<f64> {
    let start = xml
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("{name}"));
    let body = &xml[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
    body.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

/// Cells read back: (VTK type, point coordinates in VTK order).
fn cells(xml: &str) -> Vec<(u8, Vec<[f64; 3]>)> {
    let points: Vec<[f64; 3]> = array(xml, "Points")
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let conn = array(xml, "connectivity");
    let offsets = array(xml, "offsets");
    let types = array(xml, "types");
    let mut start = 0;
    offsets
        .iter()
        .zip(types)
        .map(|(&end, t)| {
            let pts = conn[start..end as usize]
                .iter()
                .map(|&i| points[i as usize])
                .collect();
            start = end as usize;
            (t as u8, pts)
        })
        .collect()
}

/// VTK's edges of each cell type (vtkQuadraticTriangle, vtkQuadraticQuad, vtkQuadraticTetra,
/// vtkQuadraticWedge, vtkQuadraticHexahedron): the mid-edge point of edge k is point
/// `corners + k`.
fn vtk_edges(vtk_type: u8) -> &'static [(usize, usize)] {
    match vtk_type {
        22 => &[(0, 1), (1, 2), (2, 0)],
        23 => &[(0, 1), (1, 2), (2, 3), (3, 0)],
        24 => &[(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)],
        26 => &[
            (0, 1),
            (1, 2),
            (2, 0),
            (3, 4),
            (4, 5),
            (5, 3),
            (0, 3),
            (1, 4),
            (2, 5),
        ],
        25 => &[
            (0, 1),
            (1, 2),
            (2, 3),
            (3, 0),
            (4, 5),
            (5, 6),
            (6, 7),
            (7, 4),
            (0, 4),
            (1, 5),
            (2, 6),
            (3, 7),
        ],
        _ => &[],
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn det(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
}

/// The Jacobian determinant at corner 0 in VTK's parametric directions: positive for a
/// properly ordered VTK cell (tetra: 1, 2, 3; wedge: 1, 2, 3; hexahedron: 1, 3, 4;
/// triangle and quad: counter-clockwise in the xy plane).
fn vtk_orientation(vtk_type: u8, p: &[[f64; 3]]) -> f64 {
    let d = |i: usize| sub(p[i], p[0]);
    match vtk_type {
        10 | 24 | 13 | 26 => det(d(1), d(2), d(3)),
        12 | 25 => det(d(1), d(3), d(4)),
        5 | 22 => det(d(1), d(2), [0.0, 0.0, 1.0]),
        9 | 23 => det(d(1), d(3), [0.0, 0.0, 1.0]),
        t => panic!("type {t}"),
    }
}

/// One element of every maxillo shape, at its Abaqus natural coordinates under an affine
/// map (so that no two edges are parallel by accident), side by side.
fn every_shape() -> Mesh {
    let shapes = [
        "CPE3", "CPE6", "CPE4", "CPE8", "C3D4", "C3D10", "C3D6", "C3D15", "C3D8", "C3D20",
    ];
    let mut mesh = Mesh::default();
    for (k, name) in shapes.iter().enumerate() {
        let kind = ElementType::from_abaqus(name).unwrap();
        let first = mesh.coords.len();
        for [x, y, z] in node_coords(kind.shape) {
            let p = [
                3.0 * k as f64 + x + 0.2 * y + 0.1 * z,
                0.1 * x + 1.3 * y + 0.2 * z,
                0.1 * x - 0.1 * y + 0.9 * z,
            ];
            mesh.coords.push(p);
            mesh.node_labels.push(100 + mesh.node_labels.len() as u64);
        }
        mesh.elements.push(Element {
            kind,
            nodes: (first..mesh.coords.len()).collect(),
            label: 10 + k as u64,
        });
    }
    mesh
}

#[test]
fn every_shape_keeps_vtk_node_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("shapes.vtu");
    write_vtu(&path, &every_shape(), &[], &[]).unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    let cells = cells(&xml);
    let types: Vec<u8> = cells.iter().map(|c| c.0).collect();
    assert_eq!(types, [5, 22, 9, 23, 10, 24, 13, 26, 12, 25]);
    for (t, p) in &cells {
        let edges = vtk_edges(*t);
        let corners = p.len() - edges.len();
        for (k, &(a, b)) in edges.iter().enumerate() {
            let m = p[corners + k];
            for c in 0..3 {
                assert!(
                    (m[c] - 0.5 * (p[a][c] + p[b][c])).abs() < 1e-12,
                    "type {t}: point {} is not mid-edge {a}-{b}",
                    corners + k
                );
            }
        }
        assert!(vtk_orientation(*t, p) > 0.0, "type {t} inverted");
    }
}

#[test]
fn plane_meshes_are_written_in_z_zero() {
    let mesh = Mesh {
        coords: vec![[0., 0., 5.], [1., 0., 5.], [1., 1., 5.], [0., 1., 5.]],
        node_labels: vec![1, 2, 3, 4],
        elements: vec![Element {
            kind: ElementType::from_abaqus("CPS4").unwrap(),
            nodes: vec![0, 1, 2, 3],
            label: 1,
        }],
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plane.vtu");
    write_vtu(&path, &mesh, &[], &[]).unwrap();
    let cells = cells(&std::fs::read_to_string(&path).unwrap());
    assert!(cells[0].1.iter().all(|x| x[2] == 0.0));
}

#[test]
fn benchmark_hex_and_wedge_cells_are_positive_in_vtk() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benchmarks/decks/layered_slab_hexwedge.inp"
    );
    let deck = maxillo_io::deck::read(std::path::Path::new(path)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("slab.vtu");
    write_vtu(&out, &deck.model.mesh, &[], &[]).unwrap();
    let cells = cells(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(cells.len(), 2048);
    assert!(cells.iter().all(|(t, p)| vtk_orientation(*t, p) > 0.0));
    assert!(cells.iter().any(|c| c.0 == 13) && cells.iter().any(|c| c.0 == 12));
}

#[test]
fn data_arrays_round_trip() {
    let mesh = every_shape();
    let n = mesh.num_nodes();
    let e = mesh.elements.len();
    let u: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, 0.1, -1e-300]).collect();
    let s: Vec<f64> = (0..n).map(|i| 1.0 / (i as f64 + 3.0)).collect();
    let t: Vec<[f64; 6]> = (0..e).map(|i| [1., 2., 3., 4., 5., i as f64]).collect();
    let ids: Vec<i64> = (0..e as i64).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("data.vtu");
    write_vtu(
        &path,
        &mesh,
        &[("U", Values::Vectors(&u)), ("s<&>", Values::Scalars(&s))],
        &[
            ("S", Values::SymTensors(&t)),
            ("material", Values::Integers(&ids)),
        ],
    )
    .unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    assert!(xml.contains(r#"Name="s&lt;&amp;&gt;""#));
    assert!(xml.contains(&format!(r#"NumberOfPoints="{n}" NumberOfCells="{e}""#)));
    let back = array(&xml, "U");
    assert_eq!(back.len(), 3 * n);
    assert_eq!(back[3 * 5], 5.0);
    assert_eq!(back[2], -1e-300);
    let sb = array(&xml, "s&lt;&amp;&gt;");
    assert!(
        sb.iter().zip(&s).all(|(a, b)| a == b),
        "shortest repr round-trips"
    );
    let tb = array(&xml, "S");
    assert_eq!(&tb[9 * 3..9 * 4], &[1., 4., 5., 4., 2., 3., 5., 3., 3.]);
    assert_eq!(array(&xml, "node_label")[0], 100.0);
    assert_eq!(array(&xml, "element_label")[9], 19.0);
    assert_eq!(
        array(&xml, "material"),
        (0..e).map(|i| i as f64).collect::<Vec<_>>()
    );
    // A wrong length is refused and nothing is written.
    let bad = dir.path().join("bad.vtu");
    let err = write_vtu(&bad, &mesh, &[("U", Values::Vectors(&u[1..]))], &[]).unwrap_err();
    assert!(matches!(err, VtuError::Length { expected, .. } if expected == n));
    assert!(!bad.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn pvd_lists_the_series() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("series.pvd");
    write_pvd(&path, &[(0.0, "step_0.vtu"), (0.5, "step_1.vtu")]).unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    assert!(xml.contains(r#"type="Collection""#));
    assert!(xml.contains(r#"timestep="5e-1" group="" part="0" file="step_1.vtu""#));
    assert_eq!(xml.matches("<DataSet").count(), 2);
}

#[test]
fn vtk_types_cover_every_shape() {
    use maxillo_io::vtu::{vtk_cell_type, vtk_node_order};
    for name in ElementType::NAMES {
        let shape: Shape = ElementType::from_abaqus(name).unwrap().shape;
        assert!(vtk_cell_type(shape) > 0);
        assert_eq!(vtk_node_order(shape).len(), shape.nodes());
    }
}

/// The compressed encoding holds the same numbers as the ASCII one: decode it back here
/// (base64 header and zlib block, as VTK reads it) and compare bit for bit.
#[test]
fn compressed_arrays_decode_to_the_ascii_values() {
    use base64::Engine;
    use maxillo_io::vtu::{write_vtu_with, Encoding, Values};
    use std::io::Read;
    let kind = maxillo_fem::element::ElementType::from_abaqus("C3D8").unwrap();
    let mesh = maxillo_fem::generate::block(kind, [3, 2, 2], [3.0, 2.0, 1.0]);
    let values: Vec<f64> = (0..mesh.num_nodes())
        .map(|i| (i as f64).sin() * 1e-3)
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.vtu");
    write_vtu_with(
        &path,
        &mesh,
        &[("f", Values::Scalars(&values))],
        &[],
        Encoding::Compressed,
    )
    .unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    assert!(xml.contains(r#"compressor="vtkZLibDataCompressor""#));
    let start = xml.find(r#"Name="f""#).unwrap();
    let body_start = start + xml[start..].find('>').unwrap() + 1;
    let body_end = body_start + xml[body_start..].find("</DataArray>").unwrap();
    let text = xml[body_start..body_end].trim();
    let b64 = base64::engine::general_purpose::STANDARD;
    // The header is 4 UInt64 (32 bytes): 44 base64 characters.
    let header = b64.decode(&text[..44]).unwrap();
    let h: Vec<u64> = header
        .chunks(8)
        .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!((h[0], h[1] as usize), (1, 8 * values.len()));
    let packed = b64.decode(&text[44..]).unwrap();
    assert_eq!(packed.len() as u64, h[3]);
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&packed[..])
        .read_to_end(&mut raw)
        .unwrap();
    let back: Vec<f64> = raw
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(back, values);
}

/// The raw bytes of a compressed `<DataArray>` body, decoded as VTK reads it: the base64
/// header (block count, block size, last block size, compressed sizes, UInt64) and then
/// base64 of the zlib blocks one after another. Returns the header too.
fn decode_compressed(text: &str) -> (Vec<u64>, Vec<u8>) {
    use base64::Engine;
    use std::io::Read;
    let b64 = base64::engine::general_purpose::STANDARD;
    let first = b64.decode(&text[..32]).unwrap();
    let count = u64::from_le_bytes(first[..8].try_into().unwrap()) as usize;
    let header_bytes = 8 * (3 + count);
    let header_chars = header_bytes.div_ceil(3) * 4;
    let header: Vec<u64> = b64
        .decode(&text[..header_chars])
        .unwrap()
        .chunks(8)
        .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(header.len(), 3 + count);
    let packed = b64.decode(&text[header_chars..]).unwrap();
    let sizes = &header[3..];
    assert_eq!(sizes.iter().sum::<u64>(), packed.len() as u64);
    let (block, last) = (header[1] as usize, header[2] as usize);
    let mut raw = Vec::new();
    let mut at = 0;
    for (i, &c) in sizes.iter().enumerate() {
        let mut out = Vec::new();
        flate2::read::ZlibDecoder::new(&packed[at..at + c as usize])
            .read_to_end(&mut out)
            .unwrap();
        // vtkXMLDataParser::FindBlockSize: every block but the last is full; the last holds
        // the partial size (a full block when that is zero).
        let expected = if i + 1 < count || last == 0 {
            block
        } else {
            last
        };
        assert_eq!(out.len(), expected, "block {i} of {count}");
        raw.extend_from_slice(&out);
        at += c as usize;
    }
    (header, raw)
}

/// The bodies of every `<DataArray>`, by name, in file order.
fn bodies(xml: &str) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find("<DataArray ") {
        let tag_end = start + rest[start..].find('>').unwrap();
        let tag = &rest[start..tag_end];
        let name = tag.split("Name=\"").nth(1).unwrap();
        let name = name[..name.find('"').unwrap()].to_string();
        let ty = tag.split("type=\"").nth(1).unwrap();
        let ty = ty[..ty.find('"').unwrap()].to_string();
        let body_end = tag_end + rest[tag_end..].find("</DataArray>").unwrap();
        out.push((name, ty, rest[tag_end + 1..body_end].trim().to_string()));
        rest = &rest[body_end..];
    }
    out
}

/// Arrays larger than one block are split into several zlib blocks (compressed in
/// parallel): every array, decoded as VTK reads it, holds exactly the numbers the ASCII
/// file holds, and the same file is written byte for byte again.
#[test]
fn multi_block_arrays_decode_to_the_ascii_values() {
    use maxillo_io::vtu::{write_vtu_with, Encoding};
    let kind = ElementType::from_abaqus("C3D8").unwrap();
    let mesh = maxillo_fem::generate::block(kind, [30, 30, 12], [3.0, 2.0, 1.0]);
    let np = mesh.num_nodes();
    let nc = mesh.elements.len();
    let scalars: Vec<f64> = (0..np).map(|i| (i as f64).sin() * 1e-3).collect();
    let vectors: Vec<[f64; 3]> = (0..np)
        .map(|i| [(i as f64).cos(), -(i as f64) * 1e-7, 1.0 / (1.0 + i as f64)])
        .collect();
    let tensors: Vec<[f64; 6]> = (0..np)
        .map(|i| {
            let x = i as f64;
            [x, -x, x.sqrt(), 1e-9 * x, x.ln_1p(), (x * 0.1).tan()]
        })
        .collect();
    let ids: Vec<i64> = (0..nc as i64).map(|i| (i * 7919) % 1013 - 500).collect();
    let point_data = [
        ("s", Values::Scalars(&scalars)),
        ("v", Values::Vectors(&vectors)),
        ("t", Values::SymTensors(&tensors)),
    ];
    let cell_data = [("ids", Values::Integers(&ids))];
    let dir = tempfile::tempdir().unwrap();
    let (ascii, packed, again) = (
        dir.path().join("a.vtu"),
        dir.path().join("c.vtu"),
        dir.path().join("c2.vtu"),
    );
    write_vtu_with(&ascii, &mesh, &point_data, &cell_data, Encoding::Ascii).unwrap();
    write_vtu_with(
        &packed,
        &mesh,
        &point_data,
        &cell_data,
        Encoding::Compressed,
    )
    .unwrap();
    write_vtu_with(&again, &mesh, &point_data, &cell_data, Encoding::Compressed).unwrap();
    assert_eq!(
        std::fs::read(&packed).unwrap(),
        std::fs::read(&again).unwrap()
    );
    let ascii = bodies(&std::fs::read_to_string(&ascii).unwrap());
    let packed = bodies(&std::fs::read_to_string(&packed).unwrap());
    assert_eq!(ascii.len(), packed.len());
    let mut several = 0;
    for ((name, ty, text), (name_c, ty_c, body)) in ascii.iter().zip(&packed) {
        assert_eq!((name, ty), (name_c, ty_c));
        let (header, raw) = decode_compressed(body);
        if header[0] > 1 {
            several += 1;
            assert_eq!(header[1], 1 << 17, "{name}");
        }
        match ty.as_str() {
            "Float64" => {
                let want: Vec<u64> = text
                    .split_whitespace()
                    .map(|v| v.parse::<f64>().unwrap().to_bits())
                    .collect();
                let got: Vec<u64> = raw
                    .chunks(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()).to_bits())
                    .collect();
                assert_eq!(got, want, "{name}");
            }
            "Int64" => {
                let want: Vec<i64> = text
                    .split_whitespace()
                    .map(|v| v.parse().unwrap())
                    .collect();
                let got: Vec<i64> = raw
                    .chunks(8)
                    .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
                    .collect();
                assert_eq!(got, want, "{name}");
            }
            "UInt8" => {
                let want: Vec<u8> = text
                    .split_whitespace()
                    .map(|v| v.parse().unwrap())
                    .collect();
                assert_eq!(raw, want, "{name}");
            }
            other => panic!("{other}"),
        }
    }
    // Points, connectivity, the vectors and the tensors span several blocks.
    assert!(several >= 4, "{several} arrays of several blocks");
}
