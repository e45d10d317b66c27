//! The time-series sections of the report: deflection, spectrum, force against deflection,
//! energy and the walls' share of the weight.

use super::*;

/// The time-series parts: histories, spectrum and fit, energy, force-deflection, wall share.
pub(super) fn series_sections(
    page: &mut Page,
    series: &Table,
    summary: Option<&serde_json::Value>,
) -> Result<(), ReportError> {
    if series.malformed > 0 {
        page.notes.push(format!(
            "`timeseries.csv`: {} row(s) cut short were left out",
            series.malformed
        ));
    }
    let Some(t) = series.numbers("t") else {
        page.notes.push("`timeseries.csv` has no `t` column".into());
        return Ok(());
    };
    if t.len() < 2 {
        page.notes.push(format!(
            "`timeseries.csv` has {} row(s): too few for histories",
            t.len()
        ));
        return Ok(());
    }
    let mut derived = Vec::new();
    match series.numbers("beam.w_mid") {
        Some(w) => {
            let study = Phases::read(&page.dir);
            deflection_plots(page, &t, &w, &study, series, summary, &mut derived)?;
            if study.bends(series) {
                force_deflection(page, &t, &w, &study, series, summary, &mut derived)?;
            }
        }
        None => page
            .notes
            .push("no `beam.w_mid` column: no deflection history or spectrum".into()),
    }
    energy_plot(page, &t, series)?;
    wall_share(page, &t, series, summary, &mut derived)?;
    if !derived.is_empty() {
        page.section("Derived from the time series");
        page.table(["quantity", "value"], &derived);
    }
    Ok(())
}

/// Whether `beam.load` varies: without a `[study]`, a varying load means a quasi-static push-up
/// and a constant one a free vibration.
pub(super) fn is_loaded(series: &Table) -> bool {
    series.numbers("beam.load").is_some_and(|load| {
        let finite = load.iter().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        hi > lo
    })
}

/// The phases of the run's `[study]` (the one [`Study`] of `scene.toml`), which decide which
/// rows each analysis uses: a free vibration is fitted only after the release, a bending record is
/// measured from the settled state. Without a study the record's load decides.
#[derive(Debug, Clone, Default)]
pub(super) struct Phases {
    kind: Option<&'static str>,
    settle_time: Option<f64>,
    release_time: Option<f64>,
}

impl Phases {
    fn read(dir: &Path) -> Phases {
        let study: Option<Study> = std::fs::read_to_string(dir.join("scene.toml"))
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .and_then(|t| interface::scene::sub_table("scene.toml", &t, "study").ok())
            .flatten();
        Phases {
            kind: study.as_ref().map(Study::name),
            settle_time: study.as_ref().map(Study::settle_time),
            release_time: match study {
                Some(Study::FreeVibration { release_time, .. }) => Some(release_time),
                _ => None,
            },
        }
    }

    fn vibrates(&self, series: &Table) -> bool {
        match self.kind {
            Some(kind) => kind == "free-vibration",
            None => !is_loaded(series),
        }
    }

    fn bends(&self, series: &Table) -> bool {
        match self.kind {
            Some(kind) => kind == "bending",
            None => is_loaded(series),
        }
    }

    /// Phase boundaries as markers on a time axis.
    fn markers(&self) -> Vec<Marker> {
        let mut m = Vec::new();
        if let Some(t) = self.settle_time {
            m.push(Marker {
                x: t,
                label: format!("settled, {} s", short(t)),
            });
        }
        if let Some(t) = self.release_time {
            m.push(Marker {
                x: t,
                label: format!("released, {} s", short(t)),
            });
        }
        m
    }

    /// The first row of the free vibration: two rows after the release, since the load drops
    /// within one step and the row at the release still carries it.
    fn free_start(&self, t: &[f64]) -> usize {
        let Some(release) = self.release_time else {
            return 0;
        };
        t.iter()
            .position(|&x| x > release)
            .map_or(t.len(), |i| (i + 2).min(t.len()))
    }
}

pub(super) fn deflection_plots(
    page: &mut Page,
    t: &[f64],
    w: &[f64],
    study: &Phases,
    series: &Table,
    summary: Option<&serde_json::Value>,
    derived: &mut Vec<(String, String)>,
) -> Result<(), ReportError> {
    let mm: Vec<f64> = w.iter().map(|v| v * 1e3).collect();
    page.section("Midspan deflection");
    let history = LinePlot {
        title: "Midspan deflection".into(),
        x_label: "time t (s)".into(),
        y_label: "midspan deflection w (mm)".into(),
        series: vec![Series::new("w_mid", t, &mm)],
        markers: study.markers(),
    };
    let files = plot::line_plot(&history, &page.plot_stem("w_mid"))?;
    page.image("Midspan deflection against time", &files);

    if study.kind == Some("bending") {
        return Ok(()); // a quasi-static push has no spectrum worth showing
    }
    let vibrates = study.vibrates(series);
    let start = if vibrates { study.free_start(t) } else { 0 };
    let (t, w) = (&t[start..], &w[start..]);
    let n = signal::uniform_prefix(t);
    if n < 16 {
        let after = if start > 0 { " after the release" } else { "" };
        page.notes.push(format!(
            "only {n} uniformly spaced rows{after}: no spectrum or fit of w_mid"
        ));
        return Ok(());
    }
    let (t, w) = (&t[..n], &w[..n]);
    let spectrum = signal::spectrum(w, t[1] - t[0], 8);
    let peak = signal::peak(&spectrum, None);
    let predicted = scene_figure(summary, "mass_loaded_frequency_hz");
    let bare = scene_figure(summary, "bare_beam_frequency_hz");
    let fit = vibrates.then(|| signal::fit_damped_sine(t, w));
    let window = if start > 0 {
        format!("from t = {} s (after the release)", short(t[0]))
    } else {
        "over the whole record".to_string()
    };
    spectrum_plot(
        page,
        &spectrum,
        peak,
        (predicted, bare),
        fit.as_ref().and_then(|f| f.as_ref().ok()),
        &window,
    )?;
    derived.push(("rows of w_mid analysed".into(), format!("{n}, {window}")));
    if let Some(p) = peak {
        derived.push(("spectral peak of w_mid (Hz)".into(), number(p.frequency_hz)));
    }
    match fit {
        Some(Ok(fit)) => vibration_figures(&fit, predicted, derived),
        Some(Err(e)) => page.notes.push(format!("no damped-sine fit of w_mid: {e}")),
        None => {}
    }
    Ok(())
}

pub(super) fn vibration_figures(
    fit: &DampedSine,
    predicted: Option<f64>,
    derived: &mut Vec<(String, String)>,
) {
    derived.push((
        "fitted damped frequency (Hz)".into(),
        number(fit.frequency_hz),
    ));
    derived.push((
        "fitted natural frequency (Hz)".into(),
        number(fit.natural_frequency_hz),
    ));
    derived.push(("fitted damping ratio".into(), number(fit.damping_ratio)));
    derived.push(("fitted amplitude (m)".into(), number(fit.amplitude)));
    derived.push((
        "fitted equilibrium deflection (m)".into(),
        number(fit.offset),
    ));
    derived.push(("fit rms residual (m)".into(), number(fit.rms_residual)));
    if let Some(f) = predicted {
        derived.push((
            "fitted / mass-loaded prediction".into(),
            number(fit.natural_frequency_hz / f),
        ));
    }
}

pub(super) fn spectrum_plot(
    page: &mut Page,
    spectrum: &signal::Spectrum,
    peak: Option<signal::Peak>,
    (predicted, bare): (Option<f64>, Option<f64>),
    fit: Option<&DampedSine>,
    window: &str,
) -> Result<(), ReportError> {
    let mut markers = Vec::new();
    if let Some(f) = predicted {
        markers.push(Marker {
            x: f,
            label: format!("mass-loaded beam {} Hz", short(f)),
        });
    }
    if let Some(f) = bare {
        markers.push(Marker {
            x: f,
            label: format!("bare beam {} Hz", short(f)),
        });
    }
    if let Some(fit) = fit {
        markers.push(Marker {
            x: fit.frequency_hz,
            label: format!("damped-sine fit {} Hz", short(fit.frequency_hz)),
        });
    }
    // Show the band around what matters, not every bin up to the Nyquist frequency.
    let focus = markers
        .iter()
        .map(|m| m.x)
        .chain(peak.map(|p| p.frequency_hz))
        .fold(0.0, f64::max);
    let top = if focus > 0.0 {
        1.5 * focus
    } else {
        f64::INFINITY
    };
    let caption = format!("Amplitude spectrum of w_mid {window} (mean removed, Hann window)");
    let files = band_plot(page, spectrum, (0.0, top), &markers, "w_mid_spectrum")?;
    page.image(&caption, &files);
    // The prediction and the measurement differ by a few per cent: a close-up tells them apart.
    if let Some(p) = peak {
        let band = (0.8 * p.frequency_hz, 1.2 * p.frequency_hz);
        let near: Vec<Marker> = markers
            .iter()
            .filter(|m| m.x >= band.0 && m.x <= band.1)
            .cloned()
            .collect();
        if !near.is_empty() {
            let files = band_plot(page, spectrum, band, &near, "w_mid_spectrum_zoom")?;
            page.image("Close-up of the spectrum within 20 % of its peak", &files);
        }
    }
    Ok(())
}

/// The spectrum between `lo` and `hi` Hz, amplitude in mm.
pub(super) fn band_plot(
    page: &Page,
    spectrum: &signal::Spectrum,
    (lo, hi): (f64, f64),
    markers: &[Marker],
    name: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let (f, a): (Vec<f64>, Vec<f64>) = spectrum
        .frequency_hz
        .iter()
        .zip(&spectrum.amplitude)
        .filter(|(f, _)| **f >= lo && **f <= hi)
        .map(|(f, a)| (*f, a * 1e3))
        .unzip();
    let plot = LinePlot {
        title: "Spectrum of the midspan deflection".into(),
        x_label: "frequency f (Hz)".into(),
        y_label: "amplitude (mm)".into(),
        series: vec![Series::new("w_mid", &f, &a)],
        markers: markers.to_vec(),
    };
    Ok(plot::line_plot(&plot, &page.plot_stem(name))?)
}

/// The push-up record: rows after the settling, deflection gained since the settled state (the
/// mean over the last fifth of the settling), so the stiffness is the layer-on-beam response to
/// the push alone.
pub(super) fn push_up(
    t: &[f64],
    w: &[f64],
    load: &[f64],
    study: &Phases,
) -> (Vec<f64>, Vec<f64>, f64) {
    let Some(settle) = study.settle_time else {
        return (w.to_vec(), load.to_vec(), 0.0);
    };
    let settled: Vec<f64> = t
        .iter()
        .zip(w)
        .filter(|(ti, wi)| **ti >= 0.8 * settle && **ti <= settle && wi.is_finite())
        .map(|(_, wi)| *wi)
        .collect();
    let reference = if settled.is_empty() {
        0.0
    } else {
        settled.iter().sum::<f64>() / settled.len() as f64
    };
    let (dw, p) = t
        .iter()
        .zip(w.iter().zip(load))
        .filter(|(ti, _)| **ti > settle)
        .map(|(_, (wi, li))| (wi - reference, *li))
        .unzip();
    (dw, p, reference)
}

pub(super) fn force_deflection(
    page: &mut Page,
    t: &[f64],
    w_mid: &[f64],
    study: &Phases,
    series: &Table,
    summary: Option<&serde_json::Value>,
    derived: &mut Vec<(String, String)>,
) -> Result<(), ReportError> {
    let Some(load) = series.numbers("beam.load") else {
        page.notes
            .push("no `beam.load` column: no force-deflection curve".into());
        return Ok(());
    };
    let (w, load, reference) = push_up(t, w_mid, &load, study);
    if w.len() < 2 {
        page.notes
            .push("the run ended before the push-up: no force-deflection curve".into());
        return Ok(());
    }
    let w = w.as_slice();
    if reference != 0.0 {
        derived.push(("settled midspan deflection (m)".into(), number(reference)));
    }
    let mm: Vec<f64> = w.iter().map(|v| v * 1e3).collect();
    let mut curves = vec![Series::new("layer on beam", &mm, &load)];
    let fit = signal::stiffness_fit(w, &load);
    let (lo, hi) = w
        .iter()
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    if let Some(f) = fit {
        curves.push(Series::new(
            format!("line fit {} N/m", number(f.slope)),
            &[lo * 1e3, hi * 1e3],
            &[f.intercept + f.slope * lo, f.intercept + f.slope * hi],
        ));
    }
    if let Some(k) = scene_figure(summary, "bare_beam_stiffness_n_per_m") {
        curves.push(Series::new(
            format!("bare beam {} N/m", number(k)),
            &[lo * 1e3, hi * 1e3],
            &[k * lo, k * hi],
        ));
        if let Some(fit) = fit {
            derived.push(("stiffness / bare beam".into(), number(fit.slope / k)));
        }
    }
    if let Some(cycle) = signal::load_cycle(w, &load) {
        derived.push((
            "loading secant stiffness (N/m)".into(),
            number(cycle.loading_secant),
        ));
        if cycle.unloading_secant.is_finite() {
            derived.push((
                "unloading secant stiffness (N/m)".into(),
                number(cycle.unloading_secant),
            ));
        }
        derived.push((
            "net work of the load over the record (J)".into(),
            number(cycle.net_work),
        ));
    }
    if let Some(LinearFit {
        slope, r_squared, ..
    }) = fit
    {
        derived.push((
            "bending stiffness, line fit of load vs w_mid (N/m)".into(),
            number(slope),
        ));
        derived.push(("r^2 of that fit".into(), number(r_squared)));
    }
    page.section("Force against deflection");
    let x_label = if reference != 0.0 {
        "midspan deflection since the settled state w - w_settled (mm)"
    } else {
        "midspan deflection w (mm)"
    };
    let plot = LinePlot {
        title: "Push-up force against midspan deflection".into(),
        x_label: x_label.into(),
        y_label: "applied force F (N)".into(),
        series: curves,
        markers: Vec::new(),
    };
    let files = plot::line_plot(&plot, &page.plot_stem("force_deflection"))?;
    page.image("Applied push-up force against midspan deflection", &files);
    Ok(())
}

/// The energy terms of both sides, one plot per side (nine curves in one plot hide each other):
/// every `beam.*` and `dem.*` column named `*_energy`, `*_work` or `*_dissipation`.
pub(super) fn energy_plot(page: &mut Page, t: &[f64], series: &Table) -> Result<(), ReportError> {
    let terms = |side: &str| -> Vec<Series> {
        series
            .columns
            .iter()
            .filter_map(|c| c.strip_prefix(side).map(|name| (c, name)))
            .filter(|(_, name)| {
                ["_energy", "_work", "_dissipation"]
                    .iter()
                    .any(|s| name.ends_with(s))
            })
            .filter_map(|(c, name)| series.numbers(c).map(|v| Series::new(name, t, &v)))
            .collect()
    };
    let sides = [
        ("beam.", "the beam", "energy_beam"),
        ("dem.", "the granular layer", "energy_dem"),
    ];
    let mut drawn = false;
    for (prefix, who, stem) in sides {
        let curves = terms(prefix);
        if curves.is_empty() {
            page.notes
                .push(format!("no `{prefix}*_energy` or `{prefix}*_work` columns"));
            continue;
        }
        if !drawn {
            page.section("Energy");
            drawn = true;
        }
        let plot = LinePlot {
            title: format!("Energy terms of {who}"),
            x_label: "time t (s)".into(),
            y_label: "energy (J)".into(),
            series: curves,
            markers: Vec::new(),
        };
        let files = plot::line_plot(&plot, &page.plot_stem(stem))?;
        page.image(&format!("Energy terms of {who} against time"), &files);
    }
    Ok(())
}

/// The share of the layer's weight the side walls carry: their upward support
/// `-sum_i F_wall i,y` (the columns hold the forces the disks exert on the walls) over the weight
/// `m g` when it is known, else over the support by walls and beam together, the beam's being
/// `-dI/dt` of the impulse handed to it. Arching moves weight from the beam to the walls.
pub fn wall_force_fraction(t: &[f64], series: &Table, weight: Option<f64>) -> Option<Vec<f64>> {
    let walls: Vec<Vec<f64>> = (0..)
        .map_while(|i| series.numbers(&format!("dem.wall{i}_fy")))
        .collect();
    if walls.is_empty() {
        return None;
    }
    let support = |k: usize| -walls.iter().map(|w| w[k]).sum::<f64>();
    if let Some(weight) = weight.filter(|w| *w > 0.0) {
        return Some((0..t.len()).map(|k| support(k) / weight).collect());
    }
    let beam = signal::rate(t, &series.numbers("impulse_to_beam_y")?);
    Some(
        (0..t.len())
            .map(|k| {
                let total = support(k) - beam[k];
                if total.abs() > 0.0 {
                    support(k) / total
                } else {
                    f64::NAN
                }
            })
            .collect(),
    )
}

/// The layer's weight, N: its mass from the study's or the DEM's figures, gravity from the scene.
pub(super) fn layer_weight(dir: &Path, summary: Option<&serde_json::Value>) -> Option<f64> {
    let mass = scene_figure(summary, "layer_mass_kg").or_else(|| {
        summary?
            .pointer("/figures/dem/total_mass")
            .and_then(|v| v.as_f64())
    })?;
    let g = std::fs::read_to_string(dir.join("scene.toml"))
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("gravity")?.as_array()?.get(1)?.as_float())
        .unwrap_or(-9.81);
    Some(mass * g.abs())
}

pub(super) fn wall_share(
    page: &mut Page,
    t: &[f64],
    series: &Table,
    summary: Option<&serde_json::Value>,
    derived: &mut Vec<(String, String)>,
) -> Result<(), ReportError> {
    let weight = layer_weight(&page.dir, summary);
    let Some(fraction) = wall_force_fraction(t, series, weight) else {
        page.notes.push(
            "no `dem.wall<i>_fy` columns (or, without the layer's weight, no \
             `impulse_to_beam_y`): no wall force fraction"
                .into(),
        );
        return Ok(());
    };
    let tail: Vec<f64> = fraction[fraction.len() / 2..]
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    if !tail.is_empty() {
        derived.push((
            "wall force fraction, mean over the second half".into(),
            number(tail.iter().sum::<f64>() / tail.len() as f64),
        ));
    }
    let (name, caption) = match weight {
        Some(w) => (
            "walls / weight".to_string(),
            format!(
                "Upward force of the side walls over the layer's weight ({} N)",
                number(w)
            ),
        ),
        None => (
            "walls / (walls + beam)".to_string(),
            "Upward force of the side walls over that of walls and beam (weight unknown)".into(),
        ),
    };
    page.section("Load carried by the walls");
    let plot = LinePlot {
        title: "Share of the layer's weight carried by the side walls".into(),
        x_label: "time t (s)".into(),
        y_label: "wall force fraction (-)".into(),
        series: vec![Series::new(name, t, &fraction)],
        markers: Vec::new(),
    };
    let files = plot::line_plot(&plot, &page.plot_stem("wall_force_fraction"))?;
    page.image(&caption, &files);
    Ok(())
}

/// The forced-vibration study's response curves (`resonance.csv`): the compliance (amplitude
/// over drive force, so the sweeps compare) and the phase lag against frequency, one curve per
/// drive amplitude, with the mass-loaded prediction marked.
pub(super) fn resonance_section(
    page: &mut Page,
    summary: Option<&serde_json::Value>,
) -> Result<(), ReportError> {
    let Some(steps) = crate::post::resonance::read_csv(&page.dir) else {
        return Ok(());
    };
    let sweeps = steps.iter().map(|s| s.sweep + 1).max().unwrap_or(0);
    let (mut compliance, mut lag) = (Vec::new(), Vec::new());
    for k in 0..sweeps {
        let mine: Vec<_> = steps.iter().filter(|s| s.sweep == k).collect();
        let f: Vec<f64> = mine.iter().map(|s| s.frequency_hz).collect();
        let c: Vec<f64> = mine
            .iter()
            .map(|s| s.amplitude_m / s.force.abs() * 1e3)
            .collect();
        let l: Vec<f64> = mine.iter().map(|s| s.phase_lag_rad.to_degrees()).collect();
        let name = format!("F = {} N", short(mine[0].force));
        compliance.push(Series::new(name.clone(), &f, &c));
        lag.push(Series::new(name, &f, &l));
    }
    let markers: Vec<Marker> = scene_figure(summary, "mass_loaded_frequency_hz")
        .map(|x| Marker {
            x,
            label: format!("mass-loaded {} Hz", short(x)),
        })
        .into_iter()
        .collect();
    let plots = [
        LinePlot {
            title: "Steady response at midspan per unit drive force".into(),
            x_label: "drive frequency (Hz)".into(),
            y_label: "amplitude / force (mm/N)".into(),
            series: compliance,
            markers: markers.clone(),
        },
        LinePlot {
            title: "Lag of the midspan displacement behind the force".into(),
            x_label: "drive frequency (Hz)".into(),
            y_label: "phase lag (degrees)".into(),
            series: lag,
            markers,
        },
    ];
    page.section("Resonance curves");
    let files = plot::stacked_plot(&plots, &page.plot_stem("resonance"))?;
    page.image(
        "Forced response against drive frequency, one curve per drive amplitude (resonance.csv holds the values and their errors)",
        &files,
    );
    Ok(())
}

/// The arch measure over the run (`arches.csv`): the arch index with its error band, and the
/// walls' horizontal thrust.
pub(super) fn arches_section(page: &mut Page) -> Result<(), ReportError> {
    let Ok(table) = Table::read(&page.dir.join("arches.csv")) else {
        return Ok(());
    };
    let (Some(t), Some(a), Some(e), Some(thrust)) = (
        table.numbers("t"),
        table.numbers("arch_index"),
        table.numbers("arch_index_error"),
        table.numbers("wall_thrust_n"),
    ) else {
        return Ok(());
    };
    let up: Vec<f64> = a.iter().zip(&e).map(|(a, e)| a + e).collect();
    let down: Vec<f64> = a.iter().zip(&e).map(|(a, e)| a - e).collect();
    let mn: Vec<f64> = thrust.iter().map(|f| f * 1e3).collect();
    let plots = [
        LinePlot {
            title: "Arch index of the strong force network (+ vault onto the walls, - onto the beam's middle)".into(),
            x_label: "time t (s)".into(),
            y_label: "arch index".into(),
            series: vec![
                Series::new("arch index", &t, &a),
                Series::new("+ 1 standard error", &t, &up),
                Series::new("- 1 standard error", &t, &down),
            ],
            markers: Vec::new(),
        },
        LinePlot {
            title: "Horizontal thrust on the side walls (mean over walls)".into(),
            x_label: "time t (s)".into(),
            y_label: "thrust (mN)".into(),
            series: vec![Series::new("wall thrust", &t, &mn)],
            markers: Vec::new(),
        },
    ];
    page.section("Arches");
    let files = plot::stacked_plot(&plots, &page.plot_stem("arches"))?;
    page.image(
        "The arch measure per frame (arches.csv; docs/report.md, \"Arches\")",
        &files,
    );
    arches_over_the_load_cycle(page, &t, &a, &e)?;
    Ok(())
}

/// The value of column `y` at the row of `series` nearest each of `at` (the rows' `t`).
fn nearest_rows(series: &Table, y: &str, at: &[f64]) -> Option<Vec<f64>> {
    let (t, v) = (series.numbers("t")?, series.numbers(y)?);
    if t.is_empty() {
        return None;
    }
    Some(
        at.iter()
            .map(|&x| {
                let i = t.partition_point(|&ti| ti < x).min(t.len() - 1);
                let j = if i > 0 && (t[i - 1] - x).abs() < (t[i] - x).abs() {
                    i - 1
                } else {
                    i
                };
                v[j]
            })
            .collect(),
    )
}

/// A push-up's arch index against its load, frame by frame in time order (the loop over the
/// load cycle: rising load, then falling), with its one-standard-error band, after the settling.
fn arches_over_the_load_cycle(
    page: &mut Page,
    t: &[f64],
    a: &[f64],
    e: &[f64],
) -> Result<(), ReportError> {
    let phases = Phases::read(&page.dir);
    let Ok(series) = Table::read(&page.dir.join("timeseries.csv")) else {
        return Ok(());
    };
    if !phases.bends(&series) {
        return Ok(());
    }
    let Some(load) = nearest_rows(&series, "beam.load", t) else {
        return Ok(());
    };
    let settle = phases.settle_time.unwrap_or(f64::NEG_INFINITY);
    // From the last frame of the settling on, so the loop starts at the settled state.
    let first = t.iter().rposition(|&ti| ti <= settle).unwrap_or(0);
    let keep = |v: &[f64]| v[first..].to_vec();
    let (t, a, e, p) = (keep(t), keep(a), keep(e), keep(&load));
    if t.len() < 2 {
        return Ok(());
    }
    let turn = p
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
        .map_or(0, |(i, _)| i);
    let up: Vec<f64> = a.iter().zip(&e).map(|(a, e)| a + e).collect();
    let down: Vec<f64> = a.iter().zip(&e).map(|(a, e)| a - e).collect();
    let plot = LinePlot {
        title: "Arch index over the push-up's load cycle (after the settling)".into(),
        x_label: "push-up load (N)".into(),
        y_label: "arch index".into(),
        series: vec![
            Series::new("loading", &p[..=turn], &a[..=turn]),
            Series::new("unloading", &p[turn..], &a[turn..]),
            Series::new("+ 1 standard error", &p, &up),
            Series::new("- 1 standard error", &p, &down),
        ],
        markers: Vec::new(),
    };
    let files = plot::line_plot(&plot, &page.plot_stem("arches_load_cycle"))?;
    page.image(
        &format!(
            "Arch index against the push-up load, {} frames from t = {} s (negative: the arches \
             lean on the beam's middle)",
            t.len(),
            number(t[0])
        ),
        &files,
    );
    Ok(())
}
