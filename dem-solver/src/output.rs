//! Output: the JSON report of `dem-solver run` and ParaView frames (VTK XML PolyData).

use crate::contact::CompletedContact;
use crate::energy::EnergyReport;
use crate::integrator::StepLimits;
use crate::simulation::Simulation;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// One disk in the report.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ParticleOut {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Velocity x, m/s.
    pub vx: f64,
    /// Velocity y, m/s.
    pub vy: f64,
    /// Angular velocity, rad/s.
    pub omega: f64,
    /// Rotation angle since the start, rad.
    pub theta: f64,
    /// Radius, m.
    pub radius: f64,
}

/// One finished contact in the report.
#[derive(Debug, Clone, Serialize)]
pub struct ContactOut {
    /// The two bodies, `"disk:3"`, `"wall:0"` or `"boundary:segment:5"`/`"boundary:vertex:5"`.
    pub bodies: [String; 2],
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
    /// Largest overlap, m.
    pub max_overlap: f64,
    /// Largest normal force, N.
    pub max_normal_force: f64,
}

impl From<&CompletedContact> for ContactOut {
    fn from(c: &CompletedContact) -> Self {
        ContactOut {
            bodies: [c.a.to_string(), c.b.to_string()],
            start: c.start,
            end: c.end,
            max_overlap: c.max_overlap,
            max_normal_force: c.max_normal_force,
        }
    }
}

/// Force the disks exert on one rigid wall.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct WallOut {
    /// At the end of the run, N.
    pub fx: f64,
    /// At the end of the run, N.
    pub fy: f64,
    /// Averaged over the run (impulse / duration), N.
    pub fx_mean: f64,
    /// Averaged over the run, N.
    pub fy_mean: f64,
}

/// The object `dem-solver run` prints.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Step, s.
    pub dt: f64,
    /// Disks in scene order.
    pub particles: Vec<ParticleOut>,
    /// Contacts that began and ended, in order of ending.
    pub contacts_completed: Vec<ContactOut>,
    /// Contacts at the end.
    pub contacts: usize,
    /// Energy terms, J.
    pub energy: EnergyReport,
    /// Forces on the rigid walls, in scene order.
    pub walls: Vec<WallOut>,
    /// Stability figures.
    pub limits: StepLimits,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
    /// Wall-clock time of the stepping, s.
    pub wall_time: f64,
    /// Particle-steps per second of wall-clock time.
    pub throughput: f64,
}

impl RunReport {
    /// The report of `sim` after a run of step `dt` that completed `completed` contacts.
    pub fn new(sim: &Simulation, dt: f64, completed: &[CompletedContact], wall_time: f64) -> Self {
        let d = &sim.disks;
        let particles = sim
            .slots()
            .into_iter()
            .map(|k| ParticleOut {
                x: d.packed[k].x,
                y: d.packed[k].y,
                vx: d.packed[k].vx,
                vy: d.packed[k].vy,
                omega: d.packed[k].omega,
                theta: d.theta[k],
                radius: d.packed[k].radius,
            })
            .collect();
        let mean = sim.wall_forces_averaged();
        let walls = sim
            .wall_forces()
            .iter()
            .zip(&mean)
            .map(|(f, m)| WallOut {
                fx: f[0],
                fy: f[1],
                fx_mean: m[0],
                fy_mean: m[1],
            })
            .collect();
        RunReport {
            time: sim.time,
            steps: sim.steps,
            dt,
            particles,
            contacts_completed: completed.iter().map(ContactOut::from).collect(),
            contacts: sim.contact_count(),
            energy: sim.energy(),
            walls,
            limits: sim.step_limits(),
            rebuilds: sim.broad.rebuilds,
            wall_time,
            throughput: if wall_time > 0.0 {
                sim.steps as f64 * d.len() as f64 / wall_time
            } else {
                0.0
            },
        }
    }
}

fn data_array(out: &mut String, name: &str, components: usize, values: impl Iterator<Item = f64>) {
    let _ = write!(
        out,
        "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{components}\" \
         format=\"ascii\">"
    );
    for v in values {
        let _ = write!(out, "{v:e} ");
    }
    out.push_str("</DataArray>\n");
}

fn int_array(out: &mut String, name: &str, values: impl Iterator<Item = usize>) {
    let _ = write!(
        out,
        "<DataArray type=\"Int64\" Name=\"{name}\" format=\"ascii\">"
    );
    for v in values {
        let _ = write!(out, "{v} ");
    }
    out.push_str("</DataArray>\n");
}

fn header(out: &mut String, points: usize, verts: usize, lines: usize) {
    out.push_str(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n<PolyData>\n",
    );
    let _ = writeln!(
        out,
        "<Piece NumberOfPoints=\"{points}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"{lines}\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
}

const FOOTER: &str = "</Piece>\n</PolyData>\n</VTKFile>\n";

/// Write the disks as points with radius, velocity, omega and scene id (ParaView: a Glyph of
/// type Sphere scaled by `radius` shows them).
pub fn write_particles_vtp(sim: &Simulation, path: &Path) -> std::io::Result<()> {
    let d = &sim.disks;
    let n = d.len();
    let mut s = String::with_capacity(200 * n + 1000);
    header(&mut s, n, n, 0);
    s.push_str("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    data_array(&mut s, "radius", 1, d.packed.iter().map(|p| p.radius));
    data_array(
        &mut s,
        "velocity",
        3,
        (0..n).flat_map(|k| [d.packed[k].vx, d.packed[k].vy, 0.0]),
    );
    data_array(&mut s, "omega", 1, d.packed.iter().map(|p| p.omega));
    data_array(&mut s, "id", 1, d.id.iter().map(|&k| k as f64));
    s.push_str("</PointData>\n<Points>\n");
    data_array(
        &mut s,
        "Points",
        3,
        (0..n).flat_map(|k| [d.packed[k].x, d.packed[k].y, 0.0]),
    );
    s.push_str("</Points>\n<Verts>\n");
    int_array(&mut s, "connectivity", 0..n);
    int_array(&mut s, "offsets", 1..n + 1);
    s.push_str("</Verts>\n");
    s.push_str(FOOTER);
    std::fs::write(path, s)
}

/// Write the contacts as lines between the disk centres (disk-disk) or from the centre to the
/// contact point (disk-boundary), with normal and tangential force and the normal as cell data.
pub fn write_contacts_vtp(sim: &Simulation, path: &Path) -> std::io::Result<()> {
    let d = &sim.disks;
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut fnormal = Vec::new();
    let mut ftangent = Vec::new();
    let mut normal: Vec<[f64; 2]> = Vec::new();
    sim.visit_pairs(|c| {
        points.push([d.packed[c.i].x, d.packed[c.i].y]);
        points.push([d.packed[c.j].x, d.packed[c.j].y]);
        fnormal.push(c.normal_force);
        ftangent.push(c.tangential_force);
        normal.push(c.normal);
    });
    for b in &sim.boundary_contacts {
        let i = b.disk as usize;
        let (dx, dy) = (d.packed[i].x - b.point[0], d.packed[i].y - b.point[1]);
        let l = dx.hypot(dy).max(1e-300);
        points.push([d.packed[i].x, d.packed[i].y]);
        points.push(b.point);
        fnormal.push(b.normal_force);
        ftangent.push(b.tangential_force);
        normal.push([dx / l, dy / l]);
    }
    let lines = fnormal.len();
    let mut s = String::with_capacity(200 * lines + 1000);
    header(&mut s, points.len(), 0, lines);
    s.push_str("<CellData Scalars=\"normal_force\">\n");
    data_array(&mut s, "normal_force", 1, fnormal.iter().copied());
    data_array(&mut s, "tangential_force", 1, ftangent.iter().copied());
    data_array(
        &mut s,
        "normal",
        3,
        normal.iter().flat_map(|n| [n[0], n[1], 0.0]),
    );
    s.push_str("</CellData>\n<Points>\n");
    data_array(
        &mut s,
        "Points",
        3,
        points.iter().flat_map(|p| [p[0], p[1], 0.0]),
    );
    s.push_str("</Points>\n<Lines>\n");
    int_array(&mut s, "connectivity", 0..points.len());
    int_array(&mut s, "offsets", (1..=lines).map(|k| 2 * k));
    s.push_str("</Lines>\n");
    s.push_str(FOOTER);
    std::fs::write(path, s)
}
