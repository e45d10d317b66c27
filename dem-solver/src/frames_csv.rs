//! Plain CSV frames for the coordinator's report (force-chain pictures), beside the VTK frames
//! that ParaView opens: `dem_particles_NNNNNN.csv` (`x,y,radius,vx,vy,omega`) and
//! `dem_contacts_NNNNNN.csv` (`x1,y1,x2,y2,normal_force,tangential_force,kind`; for wall and
//! boundary contacts the second point is the contact point). SI units, shortest round-trip
//! float text.

use std::fmt::Write as _;
use std::path::Path;

use crate::simulation::Simulation;

/// Write both CSV frames of number `index` into `frames`.
pub fn write(sim: &Simulation, frames: &Path, index: u64) -> std::io::Result<()> {
    let d = &sim.disks;
    let mut s = String::with_capacity(80 * d.len() + 64);
    s.push_str("x,y,radius,vx,vy,omega\n");
    for i in 0..d.len() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            d.packed[i].x,
            d.packed[i].y,
            d.packed[i].radius,
            d.packed[i].vx,
            d.packed[i].vy,
            d.packed[i].omega
        );
    }
    std::fs::write(frames.join(format!("dem_particles_{index:06}.csv")), s)?;

    let mut s = String::with_capacity(120 * (d.len() * 2 + sim.boundary_contacts.len()) + 64);
    s.push_str("x1,y1,x2,y2,normal_force,tangential_force,kind\n");
    sim.visit_pairs(|c| {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},particle",
            d.packed[c.i].x,
            d.packed[c.i].y,
            d.packed[c.j].x,
            d.packed[c.j].y,
            c.normal_force,
            c.tangential_force
        );
    });
    for b in &sim.boundary_contacts {
        let i = b.disk as usize;
        let kind = if b.set == 0 { "wall" } else { "boundary" };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{kind}",
            d.packed[i].x,
            d.packed[i].y,
            b.point[0],
            b.point[1],
            b.normal_force,
            b.tangential_force
        );
    }
    std::fs::write(frames.join(format!("dem_contacts_{index:06}.csv")), s)
}
