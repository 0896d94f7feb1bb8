//! NRRD reading: a real head CT (detached header, a `%d` list of 93 slice files), and small
//! hand-written files covering attached raw and gzip data, `LIST` data files, RAS space,
//! big-endian samples, byte and line skips, and malformed headers.

mod common;

use std::path::{Path, PathBuf};

use maxillo_imaging::{marching_cubes, nrrd, read_volume, ImagingError, Volume};

const HEADSQ: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/headsq/headsq.nhdr"
);

#[test]
fn headsq_real_ct_reads_as_a_head() {
    let Some(path) = common::optional_input(HEADSQ, "the headsq CT") else {
        return;
    };
    let vol = read_volume(&path, None).unwrap();
    assert_eq!(vol.dims, [128, 128, 93]);
    // space directions (1.6,0,0) (0,1.6,0) (0,0,-1.5), origin (0,0,0), LPS already.
    let want = [
        [1.6, 0.0, 0.0, 0.0],
        [0.0, 1.6, 0.0, 0.0],
        [0.0, 0.0, -1.5, 0.0],
    ];
    for r in 0..3 {
        for c in 0..4 {
            assert!(
                (vol.affine.m[r][c] - want[r][c]).abs() < 1e-12,
                "affine {:?}",
                vol.affine.m
            );
        }
    }
    let sp = vol.affine.spacing();
    assert!((sp[0] - 1.6).abs() < 1e-12 && (sp[1] - 1.6).abs() < 1e-12);
    assert!((sp[2] - 1.5).abs() < 1e-12);
    // Scanner numbers 0..4095, with skin (~500) and bone (~1150) present.
    let (lo, hi) = vol.range();
    println!("headsq value range {lo} .. {hi}");
    assert!(lo >= 0.0 && hi <= 4095.0, "range {lo} .. {hi}");
    let frac = |t: f32| vol.data.iter().filter(|&&v| v > t).count() as f64 / vol.data.len() as f64;
    let (soft, bone) = (frac(500.0), frac(1150.0));
    println!("headsq fraction above 500: {soft:.3}, above 1150: {bone:.3}");
    assert!(soft > 0.1 && soft < 0.8, "fraction above skin level {soft}");
    assert!(
        bone > 0.005 && bone < soft,
        "fraction above bone level {bone}"
    );
    // Slice 1 (k = 0) cuts the head at the orbits, slice 93 the neck below the chin: the
    // neck's cross-section is the smaller.
    let tissue = |k: usize| {
        (0..128 * 128)
            .filter(|&l| vol.data[k * 128 * 128 + l] > 500.0)
            .count()
    };
    println!(
        "headsq voxels above 500: {:?}",
        [0, 23, 46, 69, 92].map(tissue)
    );
    assert!(tissue(92) < tissue(0), "{} vs {}", tissue(92), tissue(0));

    let skin = marching_cubes(&vol, 500.0).largest_components(1);
    let (min, max) = skin.bounding_box().unwrap();
    let size = [0, 1, 2].map(|a| max[a] - min[a]);
    let (area, volume, chi) = (skin.area(), skin.volume(), skin.euler_characteristic());
    println!(
        "headsq skin at 500: box {size:.1?} mm, {} triangles, area {area:.0} mm^2, \
         volume {:.2} L, Euler characteristic {chi}",
        skin.triangles.len(),
        volume * 1e-6
    );
    // A head: 120 mm across or more, within the 204.8 mm field of view and the 138 mm of
    // slices (plus the padding layer that closes the surface at the grid's border).
    for a in 0..2 {
        assert!(
            size[a] > 120.0 && size[a] < 204.8 + 2.0 * 1.6,
            "box {size:?}"
        );
    }
    assert!(
        size[2] > 100.0 && size[2] < 138.0 + 2.0 * 1.5,
        "box {size:?}"
    );
    // The head's volume within the slab: 1.5 to 6 litres; area of that order too.
    assert!(volume > 1.5e6 && volume < 6e6, "volume {volume} mm^3");
    assert!(area > 4e4 && area < 3e5, "area {area} mm^2");
    // Closed (marching cubes pads the border) and of modest genus: sinuses, ears, nose.
    assert_eq!(skin.edge_stats().boundary, 0);
    assert!(
        chi % 2 == 0 && chi <= 2 && chi > -200,
        "Euler characteristic {chi}"
    );
}

/// Voxel (i, j, k) of the synthetic volumes holds `i + 10 j + 100 k - 50` (so values,
/// signs and axis order are all checked).
fn value(i: usize, j: usize, k: usize) -> f64 {
    i as f64 + 10.0 * j as f64 + 100.0 * k as f64 - 50.0
}

const DIMS: [usize; 3] = [4, 3, 2];

fn samples_i16(big: bool) -> Vec<u8> {
    let mut out = Vec::new();
    for k in 0..DIMS[2] {
        for j in 0..DIMS[1] {
            for i in 0..DIMS[0] {
                let v = value(i, j, k) as i16;
                out.extend_from_slice(&if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                });
            }
        }
    }
    out
}

fn check_values(vol: &Volume) {
    assert_eq!(vol.dims, DIMS);
    for k in 0..DIMS[2] {
        for j in 0..DIMS[1] {
            for i in 0..DIMS[0] {
                assert_eq!(vol.get(i, j, k) as f64, value(i, j, k), "voxel {i} {j} {k}");
            }
        }
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

const LPS_HEADER: &str = "NRRD0004\n# a comment\ntype: int16\ndimension: 3\nsizes: 4 3 2\n\
    space: left-posterior-superior\nspace directions: (0.5,0,0) (0,0.75,0) (0,0,2.5)\n\
    space origin: (-10,20,30)\nkinds: domain domain domain\nmy key:=my: value\n";

#[test]
fn attached_raw_little_endian() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = format!("{LPS_HEADER}endian: little\nencoding: raw\n\n").into_bytes();
    b.extend(samples_i16(false));
    let vol = nrrd::read(&write(dir.path(), "v.nrrd", &b)).unwrap();
    check_values(&vol);
    let p = vol.position(1, 2, 1);
    assert_eq!(p, [-10.0 + 0.5, 20.0 + 1.5, 30.0 + 2.5]);
}

#[test]
fn attached_gzip_big_endian_of_two_members() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = format!("{LPS_HEADER}endian: big\nencoding: gzip\n\n").into_bytes();
    let data = samples_i16(true);
    b.extend(common::gzip(&data[..10]));
    b.extend(common::gzip(&data[10..]));
    let vol = nrrd::read(&write(dir.path(), "v.nrrd", &b)).unwrap();
    check_values(&vol);
}

#[test]
fn detached_list_in_ras_space_is_converted_to_lps() {
    let dir = tempfile::tempdir().unwrap();
    let data = samples_i16(false);
    let half = data.len() / 2;
    write(dir.path(), "a.raw", &data[..half]);
    write(dir.path(), "b.raw", &data[half..]);
    let h = "NRRD0005\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\n\
        encoding: raw\nspace: right-anterior-superior\n\
        space directions: (0.5,0,0) (0,0.75,0) (0,0,2.5)\nspace origin: (-10,20,30)\n\
        data file: LIST\na.raw\nb.raw\n";
    let path = write(dir.path(), "v.nhdr", h.as_bytes());
    let vol = read_volume(&path, None).unwrap();
    check_values(&vol);
    // RAS (x, y, z) is LPS (-x, -y, z).
    assert_eq!(vol.position(0, 0, 0), [10.0, -20.0, 30.0]);
    assert_eq!(
        vol.position(1, 1, 1),
        [10.0 - 0.5, -20.0 - 0.75, 30.0 + 2.5]
    );
}

#[test]
fn detached_pattern_with_skips_spacings_and_a_size_one_axis() {
    let dir = tempfile::tempdir().unwrap();
    let data = samples_i16(false);
    let half = data.len() / 2;
    // Each slice file: one text line, then 3 junk bytes, then the samples.
    for (n, part) in [&data[..half], &data[half..]].iter().enumerate() {
        let mut b = b"junk line\nxyz".to_vec();
        b.extend_from_slice(part);
        write(dir.path(), &format!("s{:03}.raw", 2 * n + 1), &b);
    }
    let h = "NRRD0004\ntype: int16_t\ndimension: 4\nsizes: 1 4 3 2\nendian: little\n\
        encoding: raw\nspacings: nan 0.5 0.75 2.5\nline skip: 1\nbyte skip: 3\n\
        datafile: s%03d.raw 1 3 2\n";
    let vol = nrrd::read(&write(dir.path(), "v.nhdr", h.as_bytes())).unwrap();
    check_values(&vol);
    assert_eq!(vol.affine.spacing(), [0.5, 0.75, 2.5]);
    assert_eq!(vol.position(0, 0, 0), [0.0; 3]);
}

#[test]
fn raw_byte_skip_minus_one_takes_the_last_bytes_and_types_convert() {
    let dir = tempfile::tempdir().unwrap();
    let vals: Vec<f64> = (0..24).map(|l| l as f64 * 0.25 - 3.0).collect();
    let mut f = b"some leading bytes".to_vec();
    for v in &vals {
        f.extend_from_slice(&v.to_le_bytes());
    }
    write(dir.path(), "d.raw", &f);
    let h = "NRRD0004\ntype: double\ndimension: 3\nsizes: 4 3 2\nendian: little\n\
        encoding: raw\nspacings: 1 1 1\nbyte skip: -1\ndata file: d.raw\n";
    let vol = nrrd::read(&write(dir.path(), "v.nhdr", h.as_bytes())).unwrap();
    let got: Vec<f64> = vol.data.iter().map(|&v| v as f64).collect();
    assert_eq!(got, vals);
    for (ty, bytes, want) in [
        ("unsigned char", vec![200u8; 24], 200.0),
        ("signed char", vec![0xFFu8; 24], -1.0),
        ("uint16", [0xFF, 0xFF].repeat(24), 65535.0),
        ("int", (-7i32).to_le_bytes().repeat(24), -7.0),
        ("unsigned long long", 5u64.to_le_bytes().repeat(24), 5.0),
        ("float", 1.5f32.to_le_bytes().repeat(24), 1.5),
    ] {
        let mut b = format!(
            "NRRD0004\ntype: {ty}\ndimension: 3\nsizes: 4 3 2\nendian: little\n\
             encoding: raw\nspacings: 1 1 1\n\n"
        )
        .into_bytes();
        b.extend(bytes);
        let vol = nrrd::read(&write(dir.path(), "t.nrrd", &b)).unwrap();
        assert!(vol.data.iter().all(|&v| v as f64 == want), "{ty}");
    }
}

fn err_of(dir: &Path, header: &str, data: &[u8]) -> ImagingError {
    let mut b = header.as_bytes().to_vec();
    b.extend_from_slice(data);
    nrrd::read(&write(dir, "bad.nrrd", &b)).unwrap_err()
}

#[test]
fn malformed_headers_name_the_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let data = samples_i16(false);
    let base = |extra: &str| {
        format!(
            "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\n\
             encoding: raw\nspacings: 1 1 1\n{extra}{}\n",
            if extra.is_empty() { "" } else { "\n" }
        )
    };
    let cases = [
        (base("type: complex"), "line 8, field `type`"),
        (
            base("space directions: (1,0,0) (0,1) (0,0,1)"),
            "space directions",
        ),
        (
            base("space directions: (1,0,0) (2,0,0) (0,0,1)"),
            "degenerate",
        ),
        (base("space origin: (nan,0,0)"), "space origin"),
        (base("byte skip: -2"), "byte skip"),
        (base("encoding: bzip2"), "bzip2"),
        (base("space: 3D-left-handed"), "3D-left-handed"),
        (base("sizes: 4 3"), "2 sizes"),
        (
            "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n\n".into(),
            "endian",
        ),
        (
            "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: raw\n\n"
                .into(),
            "voxel size is unknown",
        ),
        (
            "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2 5\n\n".into(),
            "4 sizes",
        ),
        ("P5 not a nrrd\n".into(), "magic"),
        (base("sizes: 40 30 20"), "file holds only"),
    ];
    for (header, want) in cases {
        let msg = err_of(dir.path(), &header, &data).to_string();
        assert!(msg.contains(want), "{want:?} not in: {msg}");
        assert!(msg.contains("bad.nrrd"), "file not named: {msg}");
    }
    // Data a little shorter than the sizes imply.
    let msg = err_of(dir.path(), &base(""), &data[..data.len() - 1]).to_string();
    assert!(msg.contains("47 bytes"), "{msg}");
}

#[test]
fn four_axes_with_a_size_one_axis_without_direction_read_as_3d() {
    let dir = tempfile::tempdir().unwrap();
    let head = |sizes: &str| {
        format!(
            "NRRD0004\ntype: short\ndimension: 4\nsizes: {sizes}\nendian: little\n\
             encoding: raw\nspace: LPS\n\
             space directions: (0.5,0,0) (0,0.75,0) none (0,0,2.5)\n\n"
        )
    };
    let mut b = head("4 3 1 2").into_bytes();
    b.extend(samples_i16(false));
    let vol = nrrd::read(&write(dir.path(), "v.nrrd", &b)).unwrap();
    check_values(&vol);
    assert_eq!(vol.position(1, 1, 1), [0.5, 0.75, 2.5]);
    // A real fourth axis (two time points) is refused.
    let mut b = head("4 3 2 2").into_bytes();
    b.extend(samples_i16(false).repeat(2));
    let msg = nrrd::read(&write(dir.path(), "t.nrrd", &b))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("expected a 3D volume"), "{msg}");
}

#[test]
fn read_volume_finds_nrrd_by_magic_and_names_missing_data_files() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = format!("{LPS_HEADER}endian: little\nencoding: raw\n\n").into_bytes();
    b.extend(samples_i16(false));
    let vol = read_volume(&write(dir.path(), "scan.img", &b), None).unwrap();
    check_values(&vol);
    let h = format!("{LPS_HEADER}endian: little\nencoding: raw\ndata file: absent.raw\n");
    let msg = read_volume(&write(dir.path(), "v.nhdr", h.as_bytes()), None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("absent.raw"), "{msg}");
    let h = format!("{LPS_HEADER}endian: little\nencoding: ascii\n\n1 2 3");
    let msg = nrrd::read(&write(dir.path(), "a.nrrd", h.as_bytes()))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("encoding `ascii`") && msg.contains("raw or gzip"),
        "{msg}"
    );
}
