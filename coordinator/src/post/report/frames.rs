//! The frames of a run: reading the particle, contact and beam files, and the force-chain
//! pictures of the report.

use super::*;

/// One frame of the layer: disks, contacts and the beam surface.
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Frame number.
    pub index: u64,
    /// Simulated time, s.
    pub t: f64,
    /// Disks (`frames/dem_particles_NNNNNN.csv`).
    pub disks: Vec<Disk>,
    /// Contacts (`frames/dem_contacts_NNNNNN.csv`).
    pub contacts: Vec<Contact>,
    /// Beam top-surface samples (`frames/beam_NNNNNN.csv`).
    pub beam: Vec<(f64, f64)>,
}

impl Frame {
    /// Its force network as a picture titled `title`, full colour at `force_scale_n` (non-positive:
    /// at this frame's largest force), cut into as many strips as its aspect needs.
    pub fn into_chains(self, title: String, force_scale_n: f64) -> ForceChains {
        ForceChains {
            title,
            disks: self.disks,
            contacts: self.contacts,
            beam: self.beam,
            force_scale_n,
            panels: 0,
        }
    }
}

/// The frames `(number, time)` listed in `DIR/frames/index.csv`.
pub fn frame_index(dir: &Path) -> std::io::Result<Vec<(u64, f64)>> {
    let table = Table::read(&dir.join("frames").join("index.csv"))?;
    let numbers = table.numbers("frame").unwrap_or_default();
    let times = table.numbers("t").unwrap_or_default();
    Ok(numbers
        .into_iter()
        .zip(times)
        .filter(|(n, t)| n.is_finite() && *n >= 0.0 && t.is_finite())
        .map(|(n, t)| (n as u64, t))
        .collect())
}

pub(super) fn frame_file(dir: &Path, stem: &str, index: u64) -> PathBuf {
    dir.join("frames").join(format!("{stem}_{index:06}.csv"))
}

pub(super) fn columns<const N: usize>(table: &Table, names: [&str; N]) -> Option<[Vec<f64>; N]> {
    let mut out: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for (slot, name) in out.iter_mut().zip(names) {
        *slot = table.numbers(name)?;
    }
    Some(out)
}

/// Disks from a `dem_particles` file (`x,y,radius,vx,vy,omega`; only position and radius used).
pub fn parse_particles(table: &Table) -> Option<Vec<Disk>> {
    let [x, y, r] = columns(table, ["x", "y", "radius"])?;
    Some(
        (0..x.len())
            .map(|i| Disk {
                x: x[i],
                y: y[i],
                radius: r[i],
            })
            .filter(|d| d.x.is_finite() && d.y.is_finite() && d.radius > 0.0)
            .collect(),
    )
}

/// Contacts from a `dem_contacts` file (`x1,y1,x2,y2,normal_force,tangential_force,kind`).
pub fn parse_contacts(table: &Table) -> Option<Vec<Contact>> {
    let [x1, y1, x2, y2, f] = columns(table, ["x1", "y1", "x2", "y2", "normal_force"])?;
    let kinds = table.words("kind")?;
    Some(
        (0..x1.len())
            .filter_map(|i| {
                let kind = match kinds[i] {
                    "particle" => ContactKind::Particle,
                    "wall" => ContactKind::Wall,
                    "boundary" => ContactKind::Boundary,
                    _ => return None,
                };
                let c = Contact {
                    from: (x1[i], y1[i]),
                    to: (x2[i], y2[i]),
                    normal_force: f[i],
                    kind,
                };
                [x1[i], y1[i], x2[i], y2[i], f[i]]
                    .iter()
                    .all(|v| v.is_finite())
                    .then_some(c)
            })
            .collect(),
    )
}

/// Beam surface points from a `beam` file (`x,y`).
pub fn parse_beam(table: &Table) -> Option<Vec<(f64, f64)>> {
    let [x, y] = columns(table, ["x", "y"])?;
    Some(
        x.into_iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect(),
    )
}

/// Read frame `index` at time `t`; what is missing or unreadable is added to `notes`.
pub fn read_frame(dir: &Path, index: u64, t: f64, notes: &mut Vec<String>) -> Frame {
    let mut frame = Frame {
        index,
        t,
        ..Frame::default()
    };
    let mut load = |stem: &str, what: &str| -> Option<Table> {
        let path = frame_file(dir, stem, index);
        match Table::read(&path) {
            Ok(t) => Some(t),
            Err(_) => {
                notes.push(format!(
                    "frame {index}: no {what} (`{}`)",
                    relative(dir, &path)
                ));
                None
            }
        }
    };
    let particles = load("dem_particles", "particles");
    let contacts = load("dem_contacts", "contacts");
    let beam = load("beam", "beam surface");
    let mut unreadable =
        |what: &str| notes.push(format!("frame {index}: the {what} file lacks columns"));
    if let Some(t) = particles {
        frame.disks = parse_particles(&t).unwrap_or_else(|| {
            unreadable("particles");
            Vec::new()
        });
    }
    if let Some(t) = contacts {
        frame.contacts = parse_contacts(&t).unwrap_or_else(|| {
            unreadable("contacts");
            Vec::new()
        });
    }
    if let Some(t) = beam {
        frame.beam = parse_beam(&t).unwrap_or_else(|| {
            unreadable("beam surface");
            Vec::new()
        });
    }
    frame
}

pub(super) fn relative(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir).unwrap_or(path).display().to_string()
}

/// Up to `max` of `n` items, evenly spaced and always including the first and the last.
pub fn evenly_spaced(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    match max {
        0 => return Vec::new(),
        1 => return vec![n - 1],
        _ => {}
    }
    let mut picks: Vec<usize> = (0..max)
        .map(|k| ((k * (n - 1)) as f64 / (max - 1) as f64).round() as usize)
        .collect();
    picks.dedup();
    picks
}

pub(super) fn frames_section(page: &mut Page) -> Result<(), ReportError> {
    let index = match frame_index(&page.dir) {
        Ok(i) if !i.is_empty() => i,
        Ok(_) => {
            page.notes
                .push("`frames/index.csv` lists no frames: no force-chain pictures".into());
            return Ok(());
        }
        Err(_) => {
            page.notes
                .push("no `frames/index.csv`: no force-chain pictures".into());
            return Ok(());
        }
    };
    let dir = page.dir.clone();
    let mut notes = Vec::new();
    let frames: Vec<Frame> = evenly_spaced(index.len(), MAX_PICTURES)
        .into_iter()
        .map(|k| read_frame(&dir, index[k].0, index[k].1, &mut notes))
        .filter(|f| !f.disks.is_empty() || !f.contacts.is_empty() || !f.beam.is_empty())
        .collect();
    if frames.is_empty() {
        // One line rather than three per frame: the frames were written in another format.
        page.notes.push(format!(
            "`frames/index.csv` lists {} frame(s) but none of the chosen ones has CSV frame files \
             (`frames/dem_particles_NNNNNN.csv`, `dem_contacts_`, `beam_`): no force-chain \
             pictures",
            index.len()
        ));
        return Ok(());
    }
    page.notes.extend(notes);
    // One scale for all pictures, so line weights compare between frames.
    let scale = frames
        .iter()
        .flat_map(|f| f.contacts.iter().map(|c| c.normal_force.abs()))
        .fold(0.0, f64::max);
    page.section("Force chains");
    page.text(&format!(
        "{} of {} frames. Contacts are drawn centre to centre (to the contact point on a wall or \
         the beam); colour and width grow with the normal force, on one scale for all pictures \
         (full colour at {} N). The beam's top surface is the blue line.",
        frames.len(),
        index.len(),
        number(scale)
    ));
    let mut rows = Vec::new();
    for f in &frames {
        let title = format!("Force chains at t = {} s (frame {})", number(f.t), f.index);
        let picture = f.clone().into_chains(title, scale);
        let files = plot::force_chains(
            &picture,
            &page.plot_stem(&format!("force_chains_{:06}", f.index)),
        )?;
        page.image(&picture.title, &files);
        rows.push((
            format!("frame {} (t = {} s)", f.index, number(f.t)),
            frame_counts(f),
        ));
    }
    page.table(
        [
            "frame",
            "disks; contacts (particle / wall / boundary); largest normal force",
        ],
        &rows,
    );
    Ok(())
}

pub(super) fn frame_counts(f: &Frame) -> String {
    let mut counts = BTreeMap::new();
    for c in &f.contacts {
        *counts.entry(format!("{:?}", c.kind)).or_insert(0usize) += 1;
    }
    let get = |k: &str| counts.get(k).copied().unwrap_or(0);
    let max = f
        .contacts
        .iter()
        .map(|c| c.normal_force.abs())
        .fold(0.0, f64::max);
    format!(
        "{} disks; {} / {} / {}; {} N",
        f.disks.len(),
        get("Particle"),
        get("Wall"),
        get("Boundary"),
        number(max)
    )
}

/// A push-up (`bending` study): the force network of the last frame of the settling above the
/// one nearest the push-up's turning point (`figures.scene.arch_index_peak_time_s`), on one force
/// scale, with both frames' arch index.
pub(super) fn settled_and_peak_section(
    page: &mut Page,
    summary: Option<&serde_json::Value>,
) -> Result<(), ReportError> {
    let Some(peak_t) = scene_figure(summary, "arch_index_peak_time_s") else {
        return Ok(());
    };
    let Some(settle) = std::fs::read_to_string(page.dir.join("scene.toml"))
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("study")?.get("settle_time")?.as_float())
    else {
        return Ok(());
    };
    let Ok(index) = frame_index(&page.dir) else {
        return Ok(());
    };
    let settled = index.iter().rev().find(|f| f.1 <= settle).copied();
    let peak = index
        .iter()
        .min_by(|a, b| (a.1 - peak_t).abs().total_cmp(&(b.1 - peak_t).abs()))
        .copied();
    let (Some(settled), Some(peak)) = (settled, peak) else {
        return Ok(());
    };
    let dir = page.dir.clone();
    let mut notes = Vec::new();
    let arch =
        |key: &str| scene_figure(summary, key).map_or("-".to_string(), |v| format!("{v:+.3}"));
    let pictures: Vec<ForceChains> = [
        (settled, "settled", arch("arch_index_settled")),
        (peak, "push-up peak", arch("arch_index_peak")),
    ]
    .into_iter()
    .map(|((n, t), what, a)| {
        let title = format!("{what}: t = {} s (frame {n}), arch index {a}", number(t));
        read_frame(&dir, n, t, &mut notes).into_chains(title, 0.0)
    })
    .collect();
    page.notes.extend(notes);
    if pictures.iter().all(|p| p.contacts.is_empty()) {
        return Ok(());
    }
    page.section("Settled against the push-up's peak");
    page.text(
        "The strong network's arches of the settled layer (a vault onto the walls if its arch \
         index is positive) against those at the push-up's turning point (negative: leaning on \
         the beam's middle), one above the other on one force scale.",
    );
    let stack = plot::ChainsStack::on_one_scale(pictures);
    let files = plot::force_chains_stack(&stack, &page.plot_stem("settled_vs_peak"))?;
    page.image(
        "Force networks settled (top) and at the push-up's peak (bottom)",
        &files,
    );
    Ok(())
}
