//! Files for people: the deformed centreline as VTK XML PolyData for ParaView.

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use crate::beam::Beam;

/// The VTK XML PolyData text of the deformed centreline: one polyline through the nodes at
/// `(x0 + x + u, y0 + w)`, with point data `w` (m), `theta` (rad) and `velocity` (m/s, 3
/// components as ParaView expects vectors).
pub fn centreline_vtp(beam: &Beam, d: &[f64], v: &[f64]) -> String {
    let n = beam.nodes();
    let o = beam.config().origin;
    let mut s = String::with_capacity(200 * n + 800);
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        r#"<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">"#
    );
    let _ = writeln!(s, "<PolyData>");
    let _ = writeln!(
        s,
        r#"<Piece NumberOfPoints="{n}" NumberOfVerts="0" NumberOfLines="1" NumberOfStrips="0" NumberOfPolys="0">"#
    );
    let _ = writeln!(s, r#"<PointData Scalars="w" Vectors="velocity">"#);
    let column = |s: &mut String, name: &str, offset: usize| {
        let _ = write!(
            s,
            r#"<DataArray type="Float64" Name="{name}" format="ascii">"#
        );
        for i in 0..n {
            let _ = write!(s, " {:e}", d[3 * i + offset]);
        }
        let _ = writeln!(s, " </DataArray>");
    };
    column(&mut s, "w", 1);
    column(&mut s, "theta", 2);
    let _ = write!(
        s,
        r#"<DataArray type="Float64" Name="velocity" NumberOfComponents="3" format="ascii">"#
    );
    for i in 0..n {
        let _ = write!(s, " {:e} {:e} 0", v[3 * i], v[3 * i + 1]);
    }
    let _ = writeln!(s, " </DataArray>");
    let _ = writeln!(s, "</PointData>");
    let _ = writeln!(s, "<Points>");
    let _ = write!(
        s,
        r#"<DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">"#
    );
    for i in 0..n {
        let x = o[0] + beam.node_x(i) + d[3 * i];
        let y = o[1] + d[3 * i + 1];
        let _ = write!(s, " {x:e} {y:e} 0");
    }
    let _ = writeln!(s, " </DataArray>");
    let _ = writeln!(s, "</Points>");
    let _ = writeln!(s, "<Lines>");
    let _ = write!(
        s,
        r#"<DataArray type="Int32" Name="connectivity" format="ascii">"#
    );
    for i in 0..n {
        let _ = write!(s, " {i}");
    }
    let _ = writeln!(s, " </DataArray>");
    let _ = writeln!(
        s,
        r#"<DataArray type="Int32" Name="offsets" format="ascii"> {n} </DataArray>"#
    );
    let _ = writeln!(s, "</Lines>");
    let _ = writeln!(s, "</Piece>");
    let _ = writeln!(s, "</PolyData>");
    let _ = writeln!(s, "</VTKFile>");
    s
}

/// Write [`centreline_vtp`] to `path`, creating the parent folder.
pub fn write_centreline_vtp(path: &Path, beam: &Beam, d: &[f64], v: &[f64]) -> io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, centreline_vtp(beam, d, v))
}
