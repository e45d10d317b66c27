//! A folder of sweeps (`DIR/<sweep>/sweep.csv`, each written by `coordinator sweep`): one page
//! that sets their cases side by side. Cases that differ only in a parameter whose name ends in
//! `seed` (the packing) are one point: the mean over them with its standard error (standard
//! deviation over the packings / sqrt n), so every point carries its scatter between packings.

use super::*;

/// The figures drawn, grouped into one image each, when any case has them: the bending study's
/// stiffness against its arches, and the free vibration's frequency.
/// A drawn figure: its name in `figures.scene`, its axis label, its reference line.
type Drawn = (&'static str, &'static str, Option<f64>);

/// An image: its file stem, its title, its panels.
type Image = (&'static str, &'static str, &'static [Drawn]);

const IMAGES: [Image; 2] = [
    (
        "collection_bending",
        "Push-up: stiffness against the bare beam, and the arches (mean over packings +- 1 s.e.)",
        &[
            ("stiffness_ratio", "stiffness / bare beam", Some(1.0)),
            ("arch_reversal", "arch reversal (peak - settled)", Some(0.0)),
            ("arch_index_peak", "arch index at the peak", Some(0.0)),
        ],
    ),
    (
        "collection_free",
        "Free vibration: first frequency against the mass-loaded beam (mean over packings +- 1 s.e.)",
        &[
            ("frequency_ratio", "f1 / mass-loaded", Some(1.0)),
            ("layer_mass_kg", "layer mass (kg)", None),
        ],
    ),
];

/// The figures tabulated (besides those drawn).
const TABLED: [&str; 13] = [
    "stiffness_ratio",
    "bending_stiffness_r_squared",
    "unloading_stiffness_n_per_m",
    "bare_beam_stiffness_n_per_m",
    "damping_ratio",
    "arch_index_settled",
    "arch_index_peak",
    "arch_reversal",
    "wall_thrust_peak_n",
    "peak_deflection_m",
    "frequency_ratio",
    "first_frequency_hz",
    "layer_mass_kg",
];

/// The axis label of an image's headline figure.
fn figures_label(figures: &[Drawn]) -> &'static str {
    figures.first().map_or("", |f| f.1)
}

/// Whether `dir` holds sweeps rather than a run: some subfolder has a `sweep.csv`.
pub fn is_collection(dir: &Path) -> bool {
    !sweep_folders(dir).is_empty()
}

fn sweep_folders(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("sweep.csv").is_file())
        .collect();
    out.sort();
    out
}

/// One point of the page: the cases of a sweep that differ only in their packing.
#[derive(Debug, Clone)]
pub struct Group {
    /// The sweep's folder name.
    pub sweep: String,
    /// The non-seed parameters' values, `key=value`.
    pub values: Vec<String>,
    /// The cases' folders (status `ok` only), in the sweep's order.
    pub cases: Vec<PathBuf>,
    /// Per tabulated figure, the cases' values.
    pub figures: BTreeMap<String, Vec<f64>>,
}

/// Mean and standard error of the mean (NaN with fewer than two values).
pub fn mean_and_error(values: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, f64::NAN);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Labels for the values of one parameter: short values whole; long ones (a whole load table)
/// by what sets them apart, the part between their common beginning and end, widened to whole
/// `key=value` items (`...fy=0.25...`).
pub fn short_values(values: &[&str]) -> Vec<String> {
    let trimmed: Vec<&str> = values.iter().map(|v| v.trim_matches('"')).collect();
    let mut distinct: Vec<&str> = trimmed.clone();
    distinct.sort_unstable();
    distinct.dedup();
    let long = trimmed.iter().any(|v| v.chars().count() > 24);
    if !long {
        return trimmed.iter().map(|v| v.to_string()).collect();
    }
    if distinct.len() < 2 {
        return trimmed
            .iter()
            .map(|v| format!("{}...", v.chars().take(21).collect::<String>()))
            .collect();
    }
    let first = distinct[0].as_bytes();
    let prefix = distinct
        .iter()
        .map(|v| v.bytes().zip(first).take_while(|(a, b)| a == *b).count())
        .min()
        .unwrap_or(0);
    let suffix = distinct
        .iter()
        .map(|v| {
            v.bytes()
                .rev()
                .zip(first.iter().rev())
                .take_while(|(a, b)| a == *b)
                .count()
        })
        .min()
        .unwrap_or(0);
    let separator = |c: u8| b";,{}[] ".contains(&c);
    trimmed
        .iter()
        .map(|v| {
            let b = v.as_bytes();
            let mut start = prefix.min(b.len());
            while start > 0 && !separator(b[start - 1]) {
                start -= 1;
            }
            let mut end = b.len().saturating_sub(suffix).max(start);
            while end < b.len() && !separator(b[end]) {
                end += 1;
            }
            format!("...{}...", String::from_utf8_lossy(&b[start..end]))
        })
        .collect()
}

/// The groups of one sweep folder, from its `sweep.csv` (parameters are the columns between
/// `case` and `status`).
pub fn groups_of(sweep: &Path) -> Vec<Group> {
    let Ok(table) = Table::read(&sweep.join("sweep.csv")) else {
        return Vec::new();
    };
    let Some(status_col) = table.columns.iter().position(|c| c == "status") else {
        return Vec::new();
    };
    let params: Vec<(usize, &str)> = (1..status_col)
        .map(|i| (i, table.columns[i].as_str()))
        .filter(|(_, k)| !k.ends_with("seed"))
        .collect();
    let name = sweep
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let labels: Vec<Vec<String>> = params
        .iter()
        .map(|(i, k)| {
            let key = k.rsplit('.').next().unwrap_or(k);
            let column: Vec<&str> = table.rows.iter().map(|r| r[*i].as_str()).collect();
            short_values(&column)
                .into_iter()
                .map(|v| format!("{key}={v}"))
                .collect()
        })
        .collect();
    let mut groups: Vec<Group> = Vec::new();
    let mut keys: Vec<Vec<&str>> = Vec::new();
    for (r, row) in table.rows.iter().enumerate() {
        if row[status_col] != "ok" {
            continue;
        }
        // Grouped by the whole values, labelled by the short ones.
        let key: Vec<&str> = params.iter().map(|(i, _)| row[*i].as_str()).collect();
        let values: Vec<String> = labels.iter().map(|l| l[r].clone()).collect();
        let at = match keys.iter().position(|k| *k == key) {
            Some(at) => at,
            None => {
                keys.push(key);
                groups.push(Group {
                    sweep: name.clone(),
                    values: values.clone(),
                    cases: Vec::new(),
                    figures: BTreeMap::new(),
                });
                groups.len() - 1
            }
        };
        let g = &mut groups[at];
        g.cases.push(sweep.join(&row[0]));
        for f in TABLED
            .iter()
            .chain(IMAGES.iter().flat_map(|i| i.2.iter().map(|p| &p.0)))
        {
            let col = format!("figures.scene.{f}");
            if let Some(i) = table.columns.iter().position(|c| *c == col)
                && let Ok(v) = row[i].parse::<f64>()
            {
                let list = g.figures.entry(f.to_string()).or_default();
                if list.len() < g.cases.len() {
                    list.push(v);
                }
            }
        }
    }
    groups
}

/// What a case's scene says about the knobs of the bending-resistance study.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Layer {
    rows: Option<f64>,
    /// Mean grain diameter, m.
    diameter: Option<f64>,
    rolling: Option<f64>,
    /// The contact's Coulomb coefficient.
    friction: Option<f64>,
    /// Normal contact stiffness, N/m.
    stiffness: Option<f64>,
    /// The side walls' Coulomb coefficient: their mean own `friction`, else the contact's.
    wall_friction: Option<f64>,
    /// The first point load's peak, N (the push-up).
    push: Option<f64>,
}

/// How a layer reads one knob.
type ReadKnob = fn(&Layer) -> Option<f64>;

/// The knobs, in the table's and the grid's order: a label with its unit, how a layer reads
/// it, and the scale the figure shows it at.
const KNOBS: [(&str, ReadKnob, f64); 7] = [
    ("rows", |l| l.rows, 1.0),
    ("grain d (mm)", |l| l.diameter, 1e3),
    ("rolling", |l| l.rolling, 1.0),
    ("friction", |l| l.friction, 1.0),
    ("wall friction", |l| l.wall_friction, 1.0),
    ("log10 kn (N/m)", |l| l.stiffness.map(f64::log10), 1.0),
    ("push-up (N)", |l| l.push, 1.0),
];

/// The layer of `case` (its `scene.toml`).
fn layer_of(case: &Path) -> Layer {
    let table: Option<toml::Table> = std::fs::read_to_string(case.join("scene.toml"))
        .ok()
        .and_then(|t| t.parse().ok());
    let dem = table.as_ref().and_then(|t| t.get("dem"));
    let num = |v: Option<&toml::Value>| {
        v.and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
    };
    let packing = dem.and_then(|d| d.get("packing"));
    let contact = dem.and_then(|d| d.get("contact"));
    let diameter = packing.and_then(|p| {
        if let Some(r) = num(p.get("radius")) {
            return Some(2.0 * r);
        }
        let r = p.get("radius_range")?.as_array()?;
        Some(num(r.first())? + num(r.get(1))?)
    });
    let friction = num(contact.and_then(|c| c.get("friction")));
    let walls = dem
        .and_then(|d| d.get("walls"))
        .and_then(|w| w.as_array())
        .map_or(&[][..], |w| &w[..]);
    let wall_friction = (!walls.is_empty())
        .then(|| {
            let own: Option<Vec<f64>> = walls
                .iter()
                .map(|w| num(w.get("friction")).or(friction))
                .collect();
            own.map(|v| v.iter().sum::<f64>() / v.len() as f64)
        })
        .flatten();
    let push = table
        .as_ref()
        .and_then(|t| t.get("beam")?.get("loads")?.as_array()?.first()?.get("fy"))
        .and_then(|v| num(Some(v)));
    Layer {
        rows: num(packing.and_then(|p| p.get("layers"))),
        diameter,
        rolling: num(contact.and_then(|c| c.get("rolling_friction"))),
        friction,
        stiffness: num(contact.and_then(|c| c.get("normal_stiffness"))),
        wall_friction,
        push,
    }
}

/// The figures against each knob, one knob per column ([`plot::KnobGrid`]): a group enters a
/// knob's column when every other knob is at the baseline, the value most groups share (ties:
/// the smaller), so each column is a one-at-a-time sweep through the baseline; a knob that
/// takes fewer than two values that way has no column. Only groups with the first figure
/// count (a free vibration's sweep is no push-up).
fn knob_columns(groups: &[Group], layers: &[Layer], figures: &[&str]) -> Vec<plot::KnobColumn> {
    let eligible: Vec<usize> = (0..groups.len())
        .filter(|&g| {
            figures
                .first()
                .is_some_and(|f| groups[g].figures.contains_key(*f))
        })
        .collect();
    let values = |knob: usize| -> Vec<Option<f64>> {
        eligible
            .iter()
            .map(|&g| (KNOBS[knob].1)(&layers[g]))
            .collect()
    };
    let baseline: Vec<Option<f64>> = (0..KNOBS.len())
        .map(|knob| {
            let v = values(knob);
            let mut distinct: Vec<f64> = v.iter().flatten().copied().collect();
            distinct.sort_by(f64::total_cmp);
            distinct.dedup();
            distinct
                .into_iter()
                .rev()
                .max_by_key(|d| v.iter().filter(|x| **x == Some(*d)).count())
        })
        .collect();
    (0..KNOBS.len())
        .filter_map(|knob| {
            let (label, read, scale) = KNOBS[knob];
            let members: Vec<usize> = eligible
                .iter()
                .copied()
                .filter(|&g| {
                    read(&layers[g]).is_some()
                        && (0..KNOBS.len())
                            .all(|o| o == knob || (KNOBS[o].1)(&layers[g]) == baseline[o])
                })
                .collect();
            let mut xs: Vec<f64> = members.iter().filter_map(|&g| read(&layers[g])).collect();
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            if xs.len() < 2 {
                return None;
            }
            let points = figures
                .iter()
                .map(|f| {
                    members
                        .iter()
                        .filter_map(|&g| {
                            let (m, e) = mean_and_error(groups[g].figures.get(*f)?);
                            Some((read(&layers[g])? * scale, m, e)).filter(|p| p.1.is_finite())
                        })
                        .collect()
                })
                .collect();
            Some(plot::KnobColumn {
                x_label: label.to_string(),
                points,
            })
        })
        .collect()
}

fn pm(values: Option<&Vec<f64>>, scale: f64) -> String {
    match values {
        None => "-".into(),
        Some(v) => {
            let (m, e) = mean_and_error(v);
            if e.is_finite() {
                format!("{} +- {}", number(m * scale), number(e * scale))
            } else {
                number(m * scale)
            }
        }
    }
}

/// Write `dir/report.md` for a folder of sweeps: a table of every group (its layer, its
/// figures as mean +- standard error over packings), the figures drawn against the group's
/// number, and for each sweep of push-ups the force networks at the push-up's peak of the
/// first packing of each group, stacked on one force scale.
pub fn write_collection(dir: &Path) -> Result<PathBuf, ReportError> {
    let mut page = Page {
        dir: dir.to_path_buf(),
        notes: Vec::new(),
        body: String::new(),
    };
    let sweeps = sweep_folders(dir);
    let groups: Vec<Group> = sweeps.iter().flat_map(|s| groups_of(s)).collect();
    let layers: Vec<Layer> = groups
        .iter()
        .map(|g| g.cases.first().map(|c| layer_of(c)).unwrap_or_default())
        .collect();
    page.section("Cases");
    page.text(&format!(
        "{} sweeps, {} groups of cases that differ only in the packing (seed). Each figure is \
         the mean over the group's packings +- its standard error (standard deviation / sqrt n; \
         `n` the packings). `w/d` is the push-up's peak midspan deflection over the mean grain \
         diameter.",
        sweeps.len(),
        groups.len()
    ));
    let mut md = String::from(
        "| # | sweep | parameters | n | rows | grain d (mm) | rolling | friction | wall friction | kn (N/m) | push-up (N) | w/d | \
         stiffness ratio | loading fit r^2 | unloading / bare | arch settled | arch peak | arch reversal | wall thrust peak (mN) | \
         f1 / mass-loaded | f1 (Hz) | damping ratio | layer mass (g) |\n|",
    );
    md.push_str(&"---|".repeat(23));
    md.push('\n');
    for (k, g) in groups.iter().enumerate() {
        let layer = layers[k];
        let d = layer.diameter;
        let opt = |v: Option<f64>| v.map_or("-".to_string(), number);
        let w_over_d = match (g.figures.get("peak_deflection_m"), d) {
            (Some(w), Some(d)) => pm(Some(&w.iter().map(|w| w / d).collect()), 1.0),
            _ => "-".into(),
        };
        // The unloading secant against the bare beam, case by case.
        let unloading: Option<Vec<f64>> = match (
            g.figures.get("unloading_stiffness_n_per_m"),
            g.figures.get("bare_beam_stiffness_n_per_m"),
        ) {
            (Some(u), Some(b)) if u.len() == b.len() => {
                Some(u.iter().zip(b).map(|(u, b)| u / b).collect())
            }
            _ => None,
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            k + 1,
            escape(&g.sweep),
            escape(&g.values.join(", ")),
            g.cases.len(),
            opt(layer.rows),
            opt(d.map(|d| d * 1e3)),
            opt(layer.rolling),
            opt(layer.friction),
            opt(layer.wall_friction),
            opt(layer.stiffness),
            opt(layer.push),
            w_over_d,
            pm(g.figures.get("stiffness_ratio"), 1.0),
            pm(g.figures.get("bending_stiffness_r_squared"), 1.0),
            pm(unloading.as_ref(), 1.0),
            pm(g.figures.get("arch_index_settled"), 1.0),
            pm(g.figures.get("arch_index_peak"), 1.0),
            pm(g.figures.get("arch_reversal"), 1.0),
            pm(g.figures.get("wall_thrust_peak_n"), 1e3),
            pm(g.figures.get("frequency_ratio"), 1.0),
            pm(g.figures.get("first_frequency_hz"), 1.0),
            pm(g.figures.get("damping_ratio"), 1.0),
            pm(g.figures.get("layer_mass_kg"), 1e3),
        );
    }
    page.body.push_str(&md);
    page.body.push('\n');
    for (stem, title, figures) in IMAGES {
        let panels: Vec<plot::BarPanel> = figures
            .iter()
            .filter_map(|(figure, label, reference)| {
                let points: Vec<(usize, f64, f64)> = groups
                    .iter()
                    .enumerate()
                    .filter_map(|(k, g)| {
                        let (m, e) = mean_and_error(g.figures.get(*figure)?);
                        m.is_finite().then_some((k + 1, m, e))
                    })
                    .collect();
                (!points.is_empty()).then(|| plot::BarPanel {
                    y_label: label.to_string(),
                    points,
                    reference: *reference,
                })
            })
            .collect();
        // An image is drawn for the study whose headline figure (its first panel) some group
        // has: a push-up's layer mass alone is no free vibration.
        if panels
            .first()
            .is_none_or(|p| p.y_label != figures_label(figures))
        {
            continue;
        }
        let figure = plot::ErrorBarPlot {
            title: title.to_string(),
            x_label: "group # (the table above)".into(),
            panels,
        };
        let files = plot::error_bar_plot(&figure, &page.plot_stem(stem))?;
        page.image(title, &files);
    }
    let rows = [
        ("stiffness_ratio", "stiffness / bare beam", Some(1.0)),
        ("arch_reversal", "arch reversal (peak - settled)", Some(0.0)),
    ];
    let figures: Vec<&str> = rows.iter().map(|r| r.0).collect();
    let columns = knob_columns(&groups, &layers, &figures);
    if !columns.is_empty() {
        let grid = plot::KnobGrid {
            title: "Push-up: each knob on its own, the others at the baseline (mean over \
                    packings +- 1 s.e.)"
                .into(),
            rows: rows.iter().map(|r| (r.1.to_string(), r.2)).collect(),
            columns,
        };
        let files = plot::knob_grid(&grid, &page.plot_stem("collection_knobs"))?;
        page.text(
            "Each knob on its own: a column per knob that takes two values or more while every \
             other knob is at the baseline (the value most groups share).",
        );
        page.image("Push-up against each knob", &files);
    }
    peak_networks(&mut page, &sweeps, &groups)?;
    let path = dir.join("report.md");
    let mut out = format!("# Report: sweeps in `{}`\n", dir.display());
    if !page.notes.is_empty() {
        out.push_str("\n## Missing or partial data\n\n");
        for n in &page.notes {
            let _ = writeln!(out, "- {n}");
        }
    }
    out.push_str(&page.body);
    std::fs::write(&path, out).map_err(|e| ReportError::Io(format!("{}: {e}", path.display())))?;
    Ok(path)
}

/// The frame of `case` nearest its push-up's peak (`figures.scene.arch_index_peak_time_s`).
fn peak_frame(case: &Path, notes: &mut Vec<String>) -> Option<Frame> {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("summary.json")).ok()?).ok()?;
    let t = scene_figure(Some(&summary), "arch_index_peak_time_s")?;
    let index = frame_index(case).ok()?;
    let &(n, tf) = index
        .iter()
        .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))?;
    Some(read_frame(case, n, tf, notes))
}

fn peak_networks(page: &mut Page, sweeps: &[PathBuf], groups: &[Group]) -> Result<(), ReportError> {
    let mut first = true;
    for sweep in sweeps {
        let name = sweep
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mine: Vec<(usize, &Group)> = groups
            .iter()
            .enumerate()
            .filter(|(_, g)| g.sweep == name)
            .collect();
        let picks = evenly_spaced(mine.len(), MAX_PICTURES);
        let mut notes = Vec::new();
        let pictures: Vec<ForceChains> = picks
            .iter()
            .filter_map(|&i| {
                let (k, g) = mine[i];
                let case = g.cases.first()?;
                let f = peak_frame(case, &mut notes)?;
                let label = if g.values.is_empty() {
                    g.sweep.clone()
                } else {
                    g.values.join(", ")
                };
                let title = format!(
                    "#{} {label}: push-up peak, t = {} s ({})",
                    k + 1,
                    number(f.t),
                    case.file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default()
                );
                Some(f.into_chains(title, 0.0))
            })
            .collect();
        page.notes.extend(notes);
        if pictures.is_empty() {
            continue;
        }
        if first {
            page.section("Force networks at the push-up's peak");
            page.text(
                "Per sweep, the first packing of each group at the frame nearest the push-up's \
                 turning point, one above the other on one force scale.",
            );
            first = false;
        }
        let stack = plot::ChainsStack::on_one_scale(pictures);
        let files = plot::force_chains_stack(
            &stack,
            &page.plot_stem(&format!(
                "peak_networks_{}",
                crate::post::sweep::folder_safe(&name)
            )),
        )?;
        page.image(&format!("{name}: force networks at the peak"), &files);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_labelled_by_what_sets_them_apart() {
        let a = r#"[{kind="point";x=0.1;fy=0.25;time={kind="table";points=[[0.3;0.0]]}}]"#;
        let b = r#"[{kind="point";x=0.1;fy=4.0;time={kind="table";points=[[0.3;0.0]]}}]"#;
        assert_eq!(
            short_values(&[a, b, a]),
            vec!["...fy=0.25...", "...fy=4.0...", "...fy=0.25..."]
        );
        assert_eq!(short_values(&["0.1", "\"x\""]), vec!["0.1", "x"]);
        assert_eq!(short_values(&[a]), vec![r#"[{kind="point";x=0.1;..."#]);
    }

    /// One-at-a-time columns through the baseline: the rows-and-rolling grid's off-axis
    /// group (6 rows with rolling) enters neither column, a free vibration's group none.
    #[test]
    fn each_knob_gets_the_groups_that_leave_the_others_at_the_baseline() {
        let group = |ratio: Option<f64>| Group {
            sweep: "s".into(),
            values: Vec::new(),
            cases: Vec::new(),
            figures: ratio
                .map(|r| ("stiffness_ratio".to_string(), vec![r, r + 0.002]))
                .into_iter()
                .collect(),
        };
        let layer = |rows: f64, rolling: f64| Layer {
            rows: Some(rows),
            rolling: Some(rolling),
            stiffness: Some(2e4),
            ..Layer::default()
        };
        let cases = [
            (layer(20.0, 0.0), Some(1.03)),
            (layer(20.0, 0.0), Some(1.03)),
            (layer(6.0, 0.0), Some(1.0)),
            (layer(12.0, 0.0), Some(1.01)),
            (layer(20.0, 0.3), Some(1.05)),
            (layer(6.0, 0.3), Some(0.9)),
            (layer(6.0, 0.3), None),
            (layer(6.0, 0.3), None),
        ];
        let groups: Vec<Group> = cases.iter().map(|c| group(c.1)).collect();
        let layers: Vec<Layer> = cases.iter().map(|c| c.0).collect();
        let columns = knob_columns(&groups, &layers, &["stiffness_ratio", "arch_reversal"]);
        let labels: Vec<&str> = columns.iter().map(|c| c.x_label.as_str()).collect();
        assert_eq!(labels, ["rows", "rolling"]);
        let xs = |c: &plot::KnobColumn| c.points[0].iter().map(|p| p.0).collect::<Vec<_>>();
        assert_eq!(xs(&columns[0]), [20.0, 20.0, 6.0, 12.0]);
        assert_eq!(xs(&columns[1]), [0.0, 0.0, 0.3]);
        assert!((columns[1].points[0][2].1 - 1.051).abs() < 1e-12);
        assert!(columns.iter().all(|c| c.points[1].is_empty()));
    }

    #[test]
    fn the_error_is_the_standard_error_of_the_mean() {
        let (m, e) = mean_and_error(&[1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!(m, 2.0);
        assert!((e - 1.0 / 3f64.sqrt()).abs() < 1e-15);
        assert!(mean_and_error(&[1.0]).1.is_nan());
    }
}
