//! Packings through the scene file: generated, settled, saved, and loaded back.

use dem_solver::SceneConfig;
use dem_solver::packing::Packing;

fn scene(packing: &str) -> SceneConfig {
    let text = format!(
        r#"
depth = 0.01
gravity = [0.0, -9.81]
[contact]
law = "linear"
normal_stiffness = 1e4
restitution = 0.3
friction = 0.5
[packing]
{packing}
"#
    );
    interface::scene::parse_toml("packing", &text).unwrap()
}

#[test]
fn a_generated_layer_settles_saves_and_loads_identically() {
    let dir = std::env::temp_dir().join(format!("dem-packing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let generated = scene(
        r#"kind = "random"
seed = 5
width = 0.012
layers = 3
radius_range = [0.8e-3, 1.0e-3]
density = 2650.0
save = "layer.json""#,
    );
    let disks = generated.disks(&dir).unwrap();
    assert_eq!(disks.len(), 3 * 5, "3 rows of 5 sites");
    // Settled: on the floor y = 0 inside the region, with a mean kinetic energy per disk
    // below the default threshold 1e-6 m g r of the mean disk (translation; the settling test
    // counts rotation too, so this is looser than what it ensured).
    let mass = |r: f64| 2650.0 * std::f64::consts::PI * r * r * 0.01;
    let n = disks.len() as f64;
    let mean_r = disks.iter().map(|d| d.radius).sum::<f64>() / n;
    let mean_m = disks.iter().map(|d| mass(d.radius)).sum::<f64>() / n;
    let mut ke = 0.0;
    for d in &disks {
        assert!(d.y - d.radius > -0.02 * d.radius, "below the floor: {d:?}");
        assert!(d.x - d.radius > -0.02 * d.radius && d.x + d.radius < 0.012 + 0.02 * d.radius);
        ke += 0.5 * mass(d.radius) * (d.vx * d.vx + d.vy * d.vy);
    }
    assert!(
        ke / n < 1e-6 * mean_m * 9.81 * mean_r,
        "moving: {} J per disk",
        ke / n
    );
    let saved = Packing::load(&dir.join("layer.json")).unwrap();
    assert_eq!(
        saved.disks, disks,
        "the file holds exactly the settled layer"
    );
    let loaded = scene(r#"file = "layer.json""#).disks(&dir).unwrap();
    assert_eq!(loaded, disks, "loading gives the same disks, bit for bit");
    // Another depth is refused, naming the field.
    let mut other = scene(r#"file = "layer.json""#);
    other.depth = 0.02;
    let e = other.disks(&dir).unwrap_err();
    assert_eq!(e.field, "packing.file");
    // A hexagonal layer packs rows of equal disks.
    let hex = scene(
        r#"kind = "hexagonal"
width = 0.01
layers = 2
radius = 1e-3
density = 2650.0
settle = false"#,
    );
    let d = hex.disks(&dir).unwrap();
    // Five diameters fit the width exactly, but disks are placed 0.1 % apart: 4 per row.
    assert_eq!(d.len(), 4 + 4);
    dem_solver::config::check_overlaps(&d, "hex").unwrap();
    assert!(d.iter().all(|p| p.radius == 1e-3));
}
