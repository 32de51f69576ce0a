//! VTK XML PolyData (`.vtp`) particle snapshots that ParaView opens.

use std::fmt::Write as _;
use std::path::Path;

/// Writes points (x, 0, z) with named scalar point-data arrays, as ASCII VTP.
pub fn write_points(
    path: &Path,
    x: &[f64],
    z: &[f64],
    fields: &[(&str, Vec<f64>)],
) -> std::io::Result<()> {
    let n = x.len();
    let mut s = String::with_capacity(64 * n * (1 + fields.len()));
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">");
    s.push_str("<PointData>\n");
    for (name, v) in fields {
        let _ = writeln!(
            s,
            "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
        );
        for val in v {
            let _ = write!(s, "{} ", if val.is_finite() { *val } else { 0.0 });
        }
        s.push_str("\n</DataArray>\n");
    }
    s.push_str("</PointData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = write!(s, "{} 0 {} ", x[i], z[i]);
    }
    s.push_str("\n</DataArray>\n</Points>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = write!(s, "{i} ");
    }
    s.push_str("\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = write!(s, "{} ", i + 1);
    }
    s.push_str("\n</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    std::fs::write(path, s)
}

#[cfg(test)]
mod tests {
    #[test]
    fn writes_a_well_formed_file() {
        let dir = std::env::temp_dir().join(format!("weirsph-vtp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.vtp");
        super::write_points(&f, &[0.0, 1.0], &[0.5, 0.25], &[("p", vec![1.0, f64::NAN])]).unwrap();
        let s = std::fs::read_to_string(&f).unwrap();
        assert!(
            s.contains("NumberOfPoints=\"2\"") && s.contains("Name=\"p\"") && !s.contains("NaN")
        );
        assert_eq!(
            s.matches("<DataArray").count(),
            s.matches("</DataArray>").count()
        );
    }
}
