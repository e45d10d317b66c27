//! The `dem-solver` command line: `run` a scene and print one JSON object, `check` a scene's
//! stability figures, `convert-lammps` a LAMMPS data file into a scene.

use crate::config::SceneConfig;
use crate::output::RunReport;
use clap::{Parser, Subcommand};
use interface::scene::{FieldError, SceneError, load_toml};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// 2D discrete element solver for disks.
#[derive(Debug, Parser)]
#[command(name = "dem-solver", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene and print one JSON object (time, particles, contacts_completed, energy, ...).
    Run {
        /// The scene file (TOML).
        file: PathBuf,
    },
    /// Print a scene's mass, contact duration and critical step as JSON, without running it.
    Check {
        /// The scene file (TOML).
        file: PathBuf,
    },
    /// Print a scene (TOML) of a LAMMPS 2D granular data file (`atom_style sphere`) with the
    /// LAMMPS peer's model: linear law, mass-proportional dashpot, walls at x = xlo, x = xhi and
    /// a floor at y = 0.
    ConvertLammps {
        /// The LAMMPS data file.
        file: PathBuf,
        /// Normal stiffness kn, N/m.
        #[arg(long, default_value_t = 1e5)]
        kn: f64,
        /// kt / kn.
        #[arg(long, default_value_t = 2.0 / 7.0)]
        kt_ratio: f64,
        /// Mass-proportional normal damping gamma_n, 1/s.
        #[arg(long, default_value_t = 100.0)]
        gamma_n: f64,
        /// Friction coefficient.
        #[arg(long, default_value_t = 0.5)]
        mu: f64,
        /// Gravity magnitude (downwards), m/s^2.
        #[arg(long, default_value_t = 1.0)]
        gravity: f64,
        /// Step, s.
        #[arg(long, default_value_t = 2.25e-4)]
        dt: f64,
        /// Number of steps (duration = steps * dt).
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Neighbour skin, m.
        #[arg(long, default_value_t = 0.2)]
        skin: f64,
    },
}

/// A failure of a subcommand, with the exit code it maps to.
#[derive(Debug)]
pub enum CliError {
    /// The scene is malformed or impossible (exit code 2).
    Scene(SceneError),
    /// Anything else: I/O, a non-finite state (exit code 1).
    Other(String),
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::Scene(e) => write!(f, "{e}"),
            CliError::Other(m) => f.write_str(m),
        }
    }
}

impl CliError {
    /// Process exit code.
    pub fn code(&self) -> i32 {
        match self {
            CliError::Scene(_) => 2,
            CliError::Other(_) => 1,
        }
    }
}

fn scene_error(file: &Path, e: FieldError) -> CliError {
    CliError::Scene(SceneError::field(file.display().to_string(), e))
}

/// Load a scene file and build its simulation.
pub fn load(file: &Path) -> Result<(crate::Simulation, f64, SceneConfig), CliError> {
    let scene: SceneConfig = load_toml(file).map_err(CliError::Scene)?;
    let base = file.parent().unwrap_or(Path::new("."));
    let (sim, dt) = scene.build(base).map_err(|e| scene_error(file, e))?;
    Ok((sim, dt, scene))
}

/// Run a subcommand, writing its output to `out`.
pub fn execute(cli: &Cli, out: &mut dyn std::io::Write) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError::Other(format!("cannot write output: {e}"));
    match &cli.command {
        Command::Run { file } => {
            let (mut sim, dt, scene) = load(file)?;
            let duration = scene.duration.ok_or_else(|| {
                scene_error(
                    file,
                    FieldError::new("duration", "is required by `run` (s)"),
                )
            })?;
            let steps = (duration / dt).round() as u64;
            let clock = Instant::now();
            let mut completed = Vec::new();
            let mut left = steps;
            while left > 0 {
                // Chunks: the finished contacts are drained and the state checked between them.
                let n = left.min(1024);
                sim.advance(n as usize, dt);
                left -= n;
                completed.append(&mut sim.completed);
                if !sim.disks.is_finite() {
                    return Err(CliError::Other(format!(
                        "the state became non-finite by t = {:e} s; reduce dt",
                        sim.time
                    )));
                }
            }
            let wall = clock.elapsed().as_secs_f64();
            if !sim.disks.is_finite() {
                return Err(CliError::Other(
                    "the final state is not finite; reduce dt".into(),
                ));
            }
            let report = RunReport::new(&sim, dt, &completed, wall);
            serde_json::to_writer(&mut *out, &report)
                .map_err(|e| CliError::Other(format!("cannot write output: {e}")))?;
            writeln!(out).map_err(io)?;
        }
        Command::Check { file } => {
            let (sim, dt, _) = load(file)?;
            let lim = sim.step_limits();
            let v = serde_json::json!({
                "particles": sim.disks.len(),
                "total_mass": sim.disks.total_mass(),
                "contact_duration": lim.contact_duration,
                "critical_step": lim.critical_step,
                "max_step": lim.max_step,
                "dt": dt,
            });
            writeln!(out, "{v}").map_err(io)?;
        }
        Command::ConvertLammps {
            file,
            kn,
            kt_ratio,
            gamma_n,
            mu,
            gravity,
            dt,
            steps,
            skin,
        } => {
            let text = std::fs::read_to_string(file)
                .map_err(|e| CliError::Other(format!("{}: cannot read: {e}", file.display())))?;
            let bed = parse_lammps(&text)
                .map_err(|e| CliError::Other(format!("{}: {e}", file.display())))?;
            let mut s = String::with_capacity(160 * bed.disks.len() + 1000);
            let _ = writeln!(
                s,
                "# Converted from {} by dem-solver convert-lammps.",
                file.display()
            );
            let _ = writeln!(s, "depth = 1.0\ngravity = [0.0, {:?}]", -gravity);
            let _ = writeln!(
                s,
                "dt = {dt:?}\nduration = {:?}\nskin = {skin:?}",
                *steps as f64 * dt
            );
            let _ = writeln!(
                s,
                "\n[contact]\nlaw = \"linear\"\nnormal_stiffness = {kn:?}\n\
                 tangential_stiffness_ratio = {kt_ratio:?}\nnormal_damping_rate = {gamma_n:?}\n\
                 friction = {mu:?}\n"
            );
            let (x0, x1, top) = (bed.xlo, bed.xhi, 2.0 * bed.yhi.max(1.0));
            for (a, b) in [
                ([x0, 0.0], [x1, 0.0]),
                ([x0, 0.0], [x0, top]),
                ([x1, 0.0], [x1, top]),
            ] {
                let _ = writeln!(
                    s,
                    "[[walls]]\nfrom = [{:?}, {:?}]\nto = [{:?}, {:?}]\n",
                    a[0], a[1], b[0], b[1]
                );
            }
            for d in &bed.disks {
                let _ = writeln!(
                    s,
                    "[[particles]]\nx = {:?}\ny = {:?}\nradius = {:?}\ndensity = {:?}\nvx = {:?}\n\
                     vy = {:?}\nomega = {:?}",
                    d.x, d.y, d.radius, d.density, d.vx, d.vy, d.omega
                );
            }
            out.write_all(s.as_bytes()).map_err(io)?;
        }
    }
    Ok(())
}

/// A LAMMPS 2D granular bed.
#[derive(Debug, Clone)]
pub struct LammpsBed {
    /// Box x range.
    pub xlo: f64,
    /// Box x range.
    pub xhi: f64,
    /// Box top.
    pub yhi: f64,
    /// Disks with the 2D density of unit depth (`mass / (pi r^2)`), velocities and spin.
    pub disks: Vec<crate::body::DiskInit>,
}

/// Parse a LAMMPS data file of `atom_style sphere` (rows `id type diameter density x y z ...`,
/// `density` = mass over the sphere volume) with an optional `Velocities` section.
pub fn parse_lammps(text: &str) -> Result<LammpsBed, String> {
    use std::collections::HashMap;
    let (mut xlo, mut xhi, mut yhi) = (None, None, None);
    let mut section = "";
    let mut atoms: Vec<(u64, crate::body::DiskInit)> = Vec::new();
    let mut vel: HashMap<u64, [f64; 3]> = HashMap::new();
    for (ln, line) in text.lines().enumerate().skip(1) {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let w: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| -> Result<f64, String> {
            w.get(k)
                .ok_or_else(|| format!("line {}: too few columns", ln + 1))?
                .parse::<f64>()
                .map_err(|e| format!("line {}: {e}", ln + 1))
        };
        if w[0].chars().next().is_some_and(|c| c.is_alphabetic()) {
            section = w[0];
            continue;
        }
        match (section, w.last().copied()) {
            ("", Some("xhi")) => {
                xlo = Some(num(0)?);
                xhi = Some(num(1)?);
            }
            ("", Some("yhi")) => yhi = Some(num(1)?),
            ("Atoms", _) => {
                let id = num(0)? as u64;
                let (diameter, rho, x, y) = (num(2)?, num(3)?, num(4)?, num(5)?);
                let r = 0.5 * diameter;
                let mass = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
                atoms.push((
                    id,
                    crate::body::DiskInit {
                        x,
                        y,
                        radius: r,
                        density: mass / (std::f64::consts::PI * r * r),
                        vx: 0.0,
                        vy: 0.0,
                        omega: 0.0,
                    },
                ));
            }
            ("Velocities", _) => {
                vel.insert(num(0)? as u64, [num(1)?, num(2)?, num(6)?]);
            }
            _ => {}
        }
    }
    atoms.sort_by_key(|a| a.0);
    let disks = atoms
        .into_iter()
        .map(|(id, mut d)| {
            if let Some(v) = vel.get(&id) {
                d.vx = v[0];
                d.vy = v[1];
                d.omega = v[2];
            }
            d
        })
        .collect::<Vec<_>>();
    if disks.is_empty() {
        return Err("no Atoms section".into());
    }
    Ok(LammpsBed {
        xlo: xlo.ok_or("no xlo xhi line")?,
        xhi: xhi.ok_or("no xlo xhi line")?,
        yhi: yhi.ok_or("no ylo yhi line")?,
        disks,
    })
}
