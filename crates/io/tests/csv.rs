//! Displacement tables round-trip and read CalculiX's layouts.

use std::path::Path;

use maxillo_io::csv::{
    parse_ccx_dat, parse_displacements, read_displacements, write_displacements, CsvError,
};

#[test]
fn displacements_round_trip_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("displacements.csv");
    let u = [[0.1, -2.0 / 3.0, 1e-300], [f64::MAX, -0.0, 123456.789]];
    write_displacements(&path, &[7, 3], &u).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("node,ux,uy,uz\n7,1e-1,"), "{text}");
    let back = read_displacements(&path).unwrap();
    assert_eq!(back[&7], u[0]);
    assert_eq!(back[&3], u[1]);
    assert!(matches!(
        write_displacements(&path, &[1], &u),
        Err(CsvError::Length { labels: 1, rows: 2 })
    ));
}

#[test]
fn bad_rows_name_their_line() {
    let err =
        parse_displacements("node,ux,uy,uz\n1,0,0,0\n2,0,x,0\n", Path::new("a.csv")).unwrap_err();
    assert_eq!(err.to_string(), "a.csv:3: a row: node label, ux, uy, uz");
}

#[test]
fn ccx_dat_blocks() {
    let text = "
 displacements (vx,vy,vz) for set NALL and time  0.5000000E+00

         1  0.000000E+00  0.000000E+00  0.000000E+00
         2 -6.838893E-04 -3.411296E-04 -2.584922E-04

 stresses (elem, integ.pnt.,sxx,syy,szz,sxy,sxz,syz) for set EALL and time  0.5000000E+00

         1   1  1.0 2.0 3.0 4.0 5.0 6.0

 displacements (vx,vy,vz) for set TIP and time  0.1000000E+01

         2 -1.0E-03 -2.0E-03 -3.0E-03
";
    let blocks = parse_ccx_dat(text, Path::new("job.dat")).unwrap();
    assert_eq!(blocks.len(), 2);
    assert_eq!(blocks[0].time, 0.5);
    assert_eq!(
        blocks[0].values[&2],
        [-6.838893e-4, -3.411296e-4, -2.584922e-4]
    );
    assert_eq!(blocks[0].values.len(), 2);
    assert_eq!(blocks[1].set, "TIP");
    assert_eq!(blocks[1].values[&2], [-1e-3, -2e-3, -3e-3]);
}
