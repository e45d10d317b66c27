//! The gleb `[dem]` table in LAMMPS terms: what maps exactly, what is refused (naming the field),
//! and the input script that sets LAMMPS up. Pure Rust: built and tested without LAMMPS.
//!
//! The scene is parsed by `dem_solver::coupled_scene::validate_scene_table`, the one parser of
//! `[dem]`, so a scene runs on either DEM or is refused for a named reason.

use dem_solver::body::DiskInit;
use dem_solver::config::{LawKind, SceneConfig};
use dem_solver::contact_law::damping_ratio;
use interface::scene::{FieldError, SceneError};

/// LAMMPS atom type of the disks.
pub const DISK_TYPE: i32 = 1;
/// LAMMPS atom type of the boundary particles (the beam's surface).
pub const BOUNDARY_TYPE: i32 = 2;

/// Radius of a boundary particle over the smallest spacing of the interface vertices. The tops
/// of these frozen disks pass through the vertices; between two vertices the surface dips by
/// `s^2 / (8 R) = s / 80` and the contact normal tilts by up to `s / (2 R) = 0.05 rad`.
pub const BOUNDARY_RADIUS_FACTOR: f64 = 10.0;

/// How the normal dashpot is given to LAMMPS (`pair granular ... hooke kn DAMP ... damping ...`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// `damping tsuji` with the coefficient `cor` LAMMPS turns into `alpha = poly(cor)`, so the
    /// dashpot is `alpha sqrt(m_eff kn)`: ours, `2 zeta sqrt(kn m_eff)`, with `alpha = 2 zeta`.
    Tsuji {
        /// The value written in the command.
        cor: f64,
        /// `2 zeta` of our restitution, the `alpha` LAMMPS computes from `cor`.
        alpha: f64,
    },
    /// `damping mass_velocity` (`gamma_n m_eff`): our `normal_damping_rate`, or no damping
    /// (restitution 1).
    MassVelocity {
        /// `gamma_n`, 1/s.
        gamma_n: f64,
    },
}

/// The contact law in LAMMPS's terms (`pair granular hooke ... tangential linear_history`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Tangential stiffness, N/m.
    pub kt: f64,
    /// Coulomb coefficient.
    pub mu: f64,
    /// Normal dashpot.
    pub damping: Damping,
}

/// Which side of a plane wall the disks are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The disks are above (or right of) the plane: `lo` of `fix wall/gran`.
    Lo,
    /// The disks are below (or left of) it: `hi`.
    Hi,
}

/// A rigid wall as a `fix wall/gran` plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneWall {
    /// `xplane` (a vertical wall) or `yplane` (a horizontal one).
    pub axis: char,
    /// The plane's coordinate, m.
    pub at: f64,
    /// Where the disks are.
    pub side: Side,
    /// Its Coulomb coefficient against the disks (`dem.walls[k].friction`, default the
    /// contact's): `fix wall/gran` takes its own model arguments.
    pub mu: f64,
}

/// Everything LAMMPS needs of a scene, and the disks' initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The disks in scene order (LAMMPS atom ids 1..=n).
    pub disks: Vec<DiskInit>,
    /// Out-of-plane depth, m: masses are `density pi r^2 depth`.
    pub depth: f64,
    /// Gravity, m/s^2.
    pub gravity: [f64; 2],
    /// The contact law.
    pub law: Law,
    /// The walls, in scene order.
    pub walls: Vec<PlaneWall>,
    /// Neighbour skin, m.
    pub skin: f64,
    /// LAMMPS steps per coupling step.
    pub substeps: usize,
}

/// LAMMPS's Tsuji coefficient for the coefficient `cor` (`pair_granular.cpp`, `coeff`): the
/// same polynomial, evaluated as LAMMPS does (`square`, `cube`, `powint`).
pub fn tsuji_alpha(cor: f64) -> f64 {
    fn powint(x: f64, n: u32) -> f64 {
        let (mut yy, mut ww, mut n) = (1.0, x, n);
        while n != 0 {
            if n & 1 == 1 {
                yy *= ww;
            }
            n >>= 1;
            ww *= ww;
        }
        yy
    }
    1.2728 - 4.2783 * cor + 11.087 * (cor * cor) - 22.348 * (cor * cor * cor)
        + 27.467 * powint(cor, 4)
        - 18.022 * powint(cor, 5)
        + 4.8218 * powint(cor, 6)
}

/// The `cor` in [0, 1] whose [`tsuji_alpha`] is `alpha` (the polynomial falls monotonically
/// from 1.2728 to 3e-4 there), by bisection to the last bit; `None` outside its range.
pub fn tsuji_cor(alpha: f64) -> Option<f64> {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    if !(alpha <= tsuji_alpha(lo) && alpha >= tsuji_alpha(hi)) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if tsuji_alpha(mid) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // The closer of the two neighbours.
    Some(
        if (tsuji_alpha(lo) - alpha).abs() <= (tsuji_alpha(hi) - alpha).abs() {
            lo
        } else {
            hi
        },
    )
}

fn refuse(field: &str, reason: impl Into<String>) -> FieldError {
    FieldError::new(field, reason)
}

/// The contact law of `config` in LAMMPS's terms, or the field that has no exact equivalent.
pub fn law(config: &SceneConfig) -> Result<Law, FieldError> {
    let c = &config.contact;
    if c.law == LawKind::Hertz {
        return Err(refuse(
            "dem.contact.law",
            "lammps-dem maps the linear law only: LAMMPS's hertz/material with Tsuji damping \
             has our form, but against the beam's boundary particles its R* would be the \
             pair's, not the disk's (see docs/lammps-dem.md); use law = \"linear\" or \
             dem-solver",
        ));
    }
    if c.tangential_damping != 0.0 {
        return Err(refuse(
            "dem.contact.tangential_damping",
            "LAMMPS keeps the tangential dashpot while a contact slides (and shortens the \
             spring by it), ours switches it off: identical only at 0",
        ));
    }
    if c.rolling_friction != 0.0 {
        return Err(refuse(
            "dem.contact.rolling_friction",
            "not mapped: LAMMPS's `rolling sds` has a rolling dashpot of one constant, ours \
             scales with each pair's inertia, and its R* against a boundary particle is not \
             the disk's radius; use 0 or dem-solver",
        ));
    }
    let model = config.model().map_err(|e| e.within("dem"))?;
    let dem_solver::contact_law::NormalModel::Linear(lin) = model.normal else {
        unreachable!("a linear law parses to a linear model")
    };
    let damping = match (c.restitution, c.normal_damping_rate) {
        (Some(e), None) if e >= 1.0 => Damping::MassVelocity { gamma_n: 0.0 },
        (Some(e), None) => {
            let alpha = 2.0 * damping_ratio(e);
            let cor = tsuji_cor(alpha).ok_or_else(|| {
                refuse(
                    "dem.contact.restitution",
                    format!(
                        "{e} needs a dashpot 2 zeta sqrt(kn m_eff) with 2 zeta = {alpha:.6}, \
                         outside what LAMMPS's `damping tsuji` gives (3e-4 to 1.2728, \
                         restitution 0.0754 to 0.9995); use a restitution in that range or 1"
                    ),
                )
            })?;
            Damping::Tsuji {
                cor,
                alpha: tsuji_alpha(cor),
            }
        }
        (None, Some(g)) => Damping::MassVelocity { gamma_n: g },
        _ => unreachable!("the parser requires exactly one of restitution and damping rate"),
    };
    Ok(Law {
        kn: lin.kn,
        kt: lin.kt,
        mu: model.friction,
        damping,
    })
}

/// The walls of `config` as `fix wall/gran` planes, given the disks (which side each wall
/// faces), or the wall that has no such equivalent.
pub fn walls(config: &SceneConfig, disks: &[DiskInit]) -> Result<Vec<PlaneWall>, FieldError> {
    let mut out = Vec::new();
    for (k, w) in config.walls.iter().enumerate() {
        let field = format!("dem.walls[{k}]");
        let (axis, at, coord): (char, f64, fn(&DiskInit) -> f64) = if w.from[0] == w.to[0] {
            ('x', w.from[0], |d| d.x)
        } else if w.from[1] == w.to[1] {
            ('y', w.from[1], |d| d.y)
        } else {
            return Err(refuse(
                &field,
                "only vertical and horizontal walls map to `fix wall/gran` planes \
                 (xplane, yplane)",
            ));
        };
        let side = if disks.iter().all(|d| coord(d) > at) {
            Side::Lo
        } else if disks.iter().all(|d| coord(d) < at) {
            Side::Hi
        } else {
            return Err(refuse(
                &field,
                format!(
                    "disk centres lie on both sides of (or on) the wall at {axis} = {at} m; a \
                     `fix wall/gran` plane is one-sided"
                ),
            ));
        };
        let mu = w.friction.unwrap_or(config.contact.friction);
        out.push(PlaneWall { axis, at, side, mu });
    }
    Ok(out)
}

/// Validate the scene's `[dem]` for LAMMPS without building the layer: our parser, then the
/// contact law's mapping. Returns the parsed configuration and the substeps.
pub fn validate(source: &str, table: &toml::Table) -> Result<(SceneConfig, usize), SceneError> {
    let (config, substeps) = dem_solver::coupled_scene::validate_scene_table(source, table)?;
    law(&config).map_err(|e| SceneError::field(source, e))?;
    Ok((config, substeps))
}

/// The whole plan: the scene validated, the layer built (a packing is generated and settled by
/// dem-solver's own code, so both DEMs start from the same disks), the walls mapped.
pub fn plan(source: &str, table: &toml::Table) -> Result<Plan, SceneError> {
    let (config, substeps) = validate(source, table)?;
    let field = |e: FieldError| SceneError::field(source, e);
    let disks = config
        .disks(std::path::Path::new("."))
        .map_err(|e| field(e.within("dem")))?;
    let walls = walls(&config, &disks).map_err(field)?;
    let mean_d = 2.0 * disks.iter().map(|d| d.radius).sum::<f64>() / disks.len().max(1) as f64;
    Ok(Plan {
        law: law(&config).map_err(field)?,
        depth: config.depth,
        gravity: config.gravity,
        skin: config.skin.unwrap_or(0.1 * mean_d),
        walls,
        substeps,
        disks,
    })
}

/// A float as LAMMPS reads it back to the same bits (shortest round trip, exponent form).
fn num(x: f64) -> String {
    format!("{x:e}")
}

impl Plan {
    /// Mass of disk `d`, kg: `density pi r^2 depth`, as dem-solver computes it.
    pub fn mass(&self, d: &DiskInit) -> f64 {
        d.density * std::f64::consts::PI * d.radius * d.radius * self.depth
    }

    /// Total mass of the disks, kg.
    pub fn total_mass(&self) -> f64 {
        self.disks.iter().map(|d| self.mass(d)).sum()
    }

    /// The largest substep accepted: `SAFETY x 2 / omega_max` of the stiffest contact of the
    /// lightest pair, as dem-solver (`omega_max^2 = max(kn, 3 kt) / m_eff`, `m_eff = m / 2`).
    pub fn max_substep(&self) -> f64 {
        let m = self
            .disks
            .iter()
            .map(|d| self.mass(d))
            .fold(f64::INFINITY, f64::min);
        let k = self.law.kn.max(3.0 * self.law.kt);
        dem_solver::integrator::SAFETY * 2.0 / (k / (0.5 * m)).sqrt()
    }

    /// Whether a setup (`run N pre yes`, which initialises every fix again) leaves the walls
    /// as they were. LAMMPS 2022's `fix wall/gran` turns its Tsuji coefficient of restitution
    /// into the damping coefficient in its `init`, in place, so a second init turns the damping
    /// coefficient once more and the walls damp as another restitution (measured: a disk thrown
    /// at a wall with e = 0.5 and a setup at every window rebounds at 0.45, with e = 0.9 at
    /// 0.43; `FixWallGran::init` ends with `normal_coeffs[1] = poly(normal_coeffs[1])`). `pair
    /// granular` does it once, in `pair_coeff`; `damping mass_velocity` has nothing to turn.
    pub fn walls_survive_a_setup(&self) -> bool {
        self.walls.is_empty() || !matches!(self.law.damping, Damping::Tsuji { .. })
    }

    /// The `pair_coeff` model arguments: `hooke kn DAMP tangential linear_history kt 0 mu
    /// damping MODEL`.
    pub fn model_args(&self) -> String {
        self.model_args_with(self.law.mu)
    }

    /// The model arguments with Coulomb coefficient `mu` (a wall's own, for `fix wall/gran`).
    fn model_args_with(&self, mu: f64) -> String {
        let l = &self.law;
        let (damp, model) = match l.damping {
            Damping::Tsuji { cor, .. } => (cor, "tsuji"),
            Damping::MassVelocity { gamma_n } => (gamma_n, "mass_velocity"),
        };
        format!(
            "hooke {} {} tangential linear_history {} 0 {} damping {model}",
            num(l.kn),
            num(damp),
            num(l.kt),
            num(mu)
        )
    }

    /// The input script up to the atoms: units, 2D, the box (`lo`, `hi`: x, y bounds, m).
    pub fn box_commands(&self, lo: [f64; 2], hi: [f64; 2]) -> String {
        let zl = 0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        format!(
            "units si\n\
             dimension 2\n\
             boundary f f p\n\
             atom_style sphere\n\
             atom_modify map array sort 0 0.0\n\
             comm_modify vel yes\n\
             region gleb_box block {} {} {} {} {} {}\n\
             create_box 2 gleb_box\n",
            num(lo[0]),
            num(hi[0]),
            num(lo[1]),
            num(hi[1]),
            num(-zl),
            num(zl)
        )
    }

    /// The input script after the atoms exist: groups, the contact law, gravity, walls (each
    /// followed by the force probe `gleb_wK`, after a first probe `gleb_w`), the integrator, the
    /// boundary callback `gleb_boundary` and the freeze of the boundary particles.
    pub fn model_commands(&self, substep: f64) -> String {
        let mut s = String::new();
        let m = self.model_args();
        s += &format!("group gleb_disks type {DISK_TYPE}\ngroup gleb_bnd type {BOUNDARY_TYPE}\n");
        s += &format!("pair_style granular\npair_coeff * * {m}\n");
        s += &format!("neigh_modify exclude type {BOUNDARY_TYPE} {BOUNDARY_TYPE}\n");
        s += &format!(
            "neighbor {} multi\nneigh_modify delay 0 every 1 check yes\n",
            num(self.skin)
        );
        s += "fix gleb_nve gleb_disks nve/sphere disc\n";
        let g = self.gravity[0].hypot(self.gravity[1]);
        if g > 0.0 {
            s += &format!(
                "fix gleb_gravity gleb_disks gravity {} vector {} {} 0\n",
                num(g),
                num(self.gravity[0] / g),
                num(self.gravity[1] / g)
            );
        }
        if !self.walls.is_empty() {
            s += "fix gleb_w gleb_bnd external pf/callback 1 1\n";
        }
        for (k, w) in self.walls.iter().enumerate() {
            let (lo, hi) = match w.side {
                Side::Lo => (num(w.at), "NULL".to_string()),
                Side::Hi => ("NULL".to_string(), num(w.at)),
            };
            s += &format!(
                "fix gleb_wall{k} gleb_disks wall/gran granular {} {}plane {lo} {hi}\n\
                 fix gleb_w{k} gleb_bnd external pf/callback 1 1\n",
                self.model_args_with(w.mu),
                w.axis
            );
        }
        s += "fix gleb_boundary gleb_bnd external pf/callback 1 1\n";
        s += "fix gleb_freeze gleb_bnd freeze\n";
        s += "fix gleb_2d all enforce2d\n";
        s += &format!(
            "timestep {}\nthermo 0\nthermo_style custom step atoms\n",
            num(substep)
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(contact: &str) -> toml::Table {
        format!(
            "depth = 0.01\n[dem]\nsubsteps = 10\n[dem.contact]\n{contact}\n\
             [[dem.particles]]\nx = 0.0\ny = 0.01\nradius = 0.001\ndensity = 2650.0\n\
             [[dem.walls]]\nfrom = [-0.01, 0.0]\nto = [-0.01, 0.1]\n\
             [[dem.walls]]\nfrom = [0.01, 0.0]\nto = [0.01, 0.1]\n"
        )
        .parse()
        .unwrap()
    }

    #[test]
    fn tsuji_inverse_hits_our_dashpot() {
        for e in [0.1, 0.3, 0.5, 0.8, 0.95, 0.999] {
            let alpha = 2.0 * damping_ratio(e);
            let cor = tsuji_cor(alpha).unwrap();
            // The polynomial's rounding, about 1e-16 absolute (2e-12 relative at e = 0.999).
            let err = (tsuji_alpha(cor) - alpha).abs();
            assert!(err < 2e-15, "e = {e}: alpha {alpha} off by {err:e}");
        }
        assert!(tsuji_cor(2.0 * damping_ratio(0.05)).is_none());
        assert!(tsuji_cor(2.0 * damping_ratio(0.9999)).is_none());
    }

    #[test]
    fn linear_law_maps_and_script_names_it() {
        let t = scene(
            "law = \"linear\"\nnormal_stiffness = 2.0e4\nrestitution = 0.5\nfriction = 0.5\n\
             tangential_stiffness_ratio = 0.2857",
        );
        let p = plan("s.toml", &t).unwrap();
        assert_eq!(p.law.kn, 2.0e4);
        assert_eq!(p.law.kt, 0.2857 * 2.0e4);
        let Damping::Tsuji { alpha, .. } = p.law.damping else {
            panic!("restitution maps to tsuji")
        };
        assert!((alpha - 2.0 * damping_ratio(0.5)).abs() < 1e-14);
        assert_eq!(
            p.walls,
            vec![
                PlaneWall {
                    axis: 'x',
                    at: -0.01,
                    side: Side::Lo,
                    mu: 0.5
                },
                PlaneWall {
                    axis: 'x',
                    at: 0.01,
                    side: Side::Hi,
                    mu: 0.5
                }
            ]
        );
        let m = p.mass(&p.disks[0]);
        assert!((m - 2650.0 * std::f64::consts::PI * 1e-6 * 0.01).abs() < 1e-18);
        let s = p.model_commands(1e-5);
        assert!(s.contains("xplane -1e-2 NULL"), "{s}");
        assert!(s.contains("xplane NULL 1e-2"), "{s}");
        assert!(s.contains("damping tsuji"), "{s}");
        // The numbers round-trip.
        let cor: f64 = p
            .model_args()
            .split_whitespace()
            .nth(2)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(tsuji_alpha(cor), alpha);
    }

    /// `fix wall/gran` takes its own model arguments: a wall's `friction` is its `mu` there, the
    /// pair keeps the contact's; a wall without the key takes the contact's.
    #[test]
    fn a_walls_own_friction_goes_to_its_wall_gran_line() {
        let mut t =
            scene("law = \"linear\"\nnormal_stiffness = 2.0e4\nrestitution = 0.5\nfriction = 0.5");
        t["dem"]["walls"][1]
            .as_table_mut()
            .unwrap()
            .insert("friction".into(), 0.2.into());
        let p = plan("s.toml", &t).unwrap();
        assert_eq!((p.walls[0].mu, p.walls[1].mu), (0.5, 0.2));
        let s = p.model_commands(1e-5);
        let line = |k: usize| {
            s.lines()
                .find(|l| l.starts_with(&format!("fix gleb_wall{k} ")))
                .unwrap()
                .to_string()
        };
        assert!(line(0).contains(" 0 5e-1 damping tsuji xplane"), "{s}");
        assert!(line(1).contains(" 0 2e-1 damping tsuji xplane"), "{s}");
        assert!(s.contains(&format!("pair_coeff * * {}\n", p.model_args())));
        assert!(
            p.model_args().contains(" 0 5e-1 damping"),
            "{}",
            p.model_args()
        );
    }

    #[test]
    fn unmapped_fields_are_named() {
        let cases = [
            (
                "law = \"hertz\"\nyoungs_modulus = 1e7\npoisson_ratio = 0.3\nrestitution = 0.5",
                "dem.contact.law",
            ),
            (
                "law = \"linear\"\nnormal_stiffness = 1e4\nrestitution = 0.5\nrolling_friction = 0.1",
                "dem.contact.rolling_friction",
            ),
            (
                "law = \"linear\"\nnormal_stiffness = 1e4\nrestitution = 0.5\ntangential_damping = 0.1",
                "dem.contact.tangential_damping",
            ),
            (
                "law = \"linear\"\nnormal_stiffness = 1e4\nrestitution = 0.02",
                "dem.contact.restitution",
            ),
        ];
        for (contact, field) in cases {
            let e = validate("s.toml", &scene(contact)).unwrap_err().to_string();
            assert!(e.contains(field), "{contact}: {e}");
        }
        // Our own parser's errors pass through with their names.
        let e = validate(
            "s.toml",
            &scene("law = \"linear\"\nnormal_stiffness = -1.0\nrestitution = 0.5"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("dem.contact.normal_stiffness"), "{e}");
    }

    #[test]
    fn slanted_or_straddled_walls_are_refused() {
        let mut t = scene("law = \"linear\"\nnormal_stiffness = 1e4\nrestitution = 0.5");
        t["dem"]["walls"][0]["to"] = toml::Value::Array(vec![0.0.into(), 0.1.into()]);
        let e = plan("s.toml", &t).unwrap_err().to_string();
        assert!(e.contains("dem.walls[0]") && e.contains("vertical"), "{e}");
        let mut t = scene("law = \"linear\"\nnormal_stiffness = 1e4\nrestitution = 0.5");
        t["dem"]["walls"][1]["from"] = toml::Value::Array(vec![0.0.into(), 0.0.into()]);
        t["dem"]["walls"][1]["to"] = toml::Value::Array(vec![0.0.into(), 0.1.into()]);
        let e = plan("s.toml", &t).unwrap_err().to_string();
        assert!(
            e.contains("dem.walls[1]") && e.contains("both sides"),
            "{e}"
        );
    }

    /// Walls with `restitution` (Tsuji) would change at a setup; with `normal_damping_rate` or
    /// restitution 1 (`mass_velocity`), or without walls, they would not.
    #[test]
    fn only_walls_with_tsuji_damping_refuse_a_setup() {
        let law = "law = \"linear\"\nnormal_stiffness = 2.0e4\nfriction = 0.5\n";
        let with = |damping: &str| plan("s.toml", &scene(&format!("{law}{damping}"))).unwrap();
        assert!(!with("restitution = 0.5").walls_survive_a_setup());
        assert!(with("restitution = 1.0").walls_survive_a_setup());
        assert!(with("normal_damping_rate = 100.0").walls_survive_a_setup());
        let mut t = scene(&format!("{law}restitution = 0.5"));
        t["dem"].as_table_mut().unwrap().remove("walls");
        assert!(plan("s.toml", &t).unwrap().walls_survive_a_setup());
    }
}
