//! The comparison shown: the table for the terminal and the overlay plots.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::series::{Tube, value_at};
use super::{Column, Comparison, MAX_PLOTS, Verdict};
use crate::post::plot::{self, LinePlot, Series};
use crate::post::table::Table;

fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// An overlay of A and B and a plot of `B - A` with the tube's value half-width, for each
/// column that is not identical, in `B/compare/` (emptied first, so no stale plot remains).
pub(super) fn overlay_plots(
    c: &Comparison,
    a: &Table,
    b: &Table,
    ga: &[f64],
    gb: &[f64],
) -> Result<Vec<PathBuf>, plot::PlotError> {
    let dir = c.b.join("compare");
    let _ = std::fs::remove_dir_all(&dir);
    let mut differing: Vec<&Column> = c
        .columns
        .iter()
        .filter(|col| col.verdict != Verdict::Identical)
        .collect();
    // Furthest out first: most rows out of the tube, then largest difference.
    differing.sort_by(|x, y| {
        y.rows_out
            .cmp(&x.rows_out)
            .then(y.max_abs.total_cmp(&x.max_abs))
    });
    let mut files = Vec::new();
    for col in differing.into_iter().take(MAX_PLOTS) {
        let (va, vb) = (a.numbers(&col.name).unwrap(), b.numbers(&col.name).unwrap());
        let tube = Tube::new(ga, &va, c.tolerance);
        let (mut t_d, mut d, mut lower, mut upper) = (vec![], vec![], vec![], vec![]);
        for (&t, &y) in gb.iter().zip(&vb) {
            if let Some(x) = value_at(ga, &va, t) {
                let (l, u) = tube.at(t);
                t_d.push(t);
                d.push(y - x);
                lower.push(l - x);
                upper.push(u - x);
            }
        }
        let mut diff = vec![Series::new("B - A", &t_d, &d)];
        if c.tube.is_some() {
            diff.push(Series::new("tube's upper bound - A", &t_d, &upper));
            diff.push(Series::new("tube's lower bound - A", &t_d, &lower));
        }
        let panels = [
            LinePlot {
                title: format!("{}: A and B", col.name),
                x_label: "time (s)".into(),
                y_label: col.name.clone(),
                series: vec![Series::new("A", ga, &va), Series::new("B", gb, &vb)],
                markers: Vec::new(),
            },
            LinePlot {
                title: format!("{}: B - A", col.name),
                x_label: "time (s)".into(),
                y_label: "difference".into(),
                series: diff,
                markers: Vec::new(),
            },
        ];
        files.extend(plot::stacked_plot(
            &panels,
            &dir.join(file_stem(&col.name)),
        )?);
    }
    Ok(files)
}

/// A time as the eye reads it: to the nanosecond, trailing zeros dropped.
pub(super) fn time(t: f64) -> String {
    let s = format!("{t:.9}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A JSON figure with six significant digits if it is a number.
fn figure(v: &Option<String>) -> String {
    match v.as_deref().map(|x| (x, x.parse::<f64>())) {
        None => "(absent)".into(),
        Some((_, Ok(x))) if x.fract() != 0.0 => format!("{x:.6e}"),
        Some((x, _)) => x.to_string(),
    }
}

fn g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        v.to_string()
    } else {
        format!("{v:.3e}")
    }
}

/// The comparison as a table for the terminal.
pub fn render(c: &Comparison) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "A (reference): {}\nB:             {}",
        c.a.display(),
        c.b.display()
    );
    let _ = match c.tube {
        None => writeln!(s, "tolerance:     none: identical to the bit"),
        Some((dt, rel, abs)) => writeln!(
            s,
            "tolerance:     tube of +-{} s in time, +-({} + {} x range of A) in value; \
             figures |B-A| <= {} + {} |A|",
            g(dt),
            g(abs),
            g(rel),
            g(abs),
            g(rel)
        ),
    };
    if c.scene.is_empty() {
        let _ = writeln!(s, "\nscene.toml:    identical ({} keys)", c.scene_keys);
    } else {
        let _ = writeln!(
            s,
            "\nscene.toml:    {} key(s) differ (shown, not judged)",
            c.scene.len()
        );
        let w = c.scene.iter().map(|d| d.key.len()).max().unwrap_or(0);
        for d in &c.scene {
            let side = |v: &Option<String>| v.clone().unwrap_or_else(|| "(absent)".into());
            let _ = writeln!(s, "  {:w$}  {}  ->  {}", d.key, side(&d.a), side(&d.b));
        }
    }
    let r = &c.rows;
    let span = |x: Option<(f64, f64)>| {
        x.map_or("no rows".into(), |(a, b)| {
            format!("t = {} .. {} s", time(a), time(b))
        })
    };
    let rows = if r.a == r.b && r.a_span == r.b_span {
        format!("{} rows in both, {}", r.a, span(r.a_span))
    } else {
        format!(
            "A {} rows, {}; B {} rows, {}",
            r.a,
            span(r.a_span),
            r.b,
            span(r.b_span)
        )
    };
    let _ = writeln!(
        s,
        "\ntimeseries.csv: {rows}; {} column(s) in both",
        c.columns.len()
    );
    let same: Vec<&str> = c
        .columns
        .iter()
        .filter(|x| x.verdict == Verdict::Identical)
        .map(|x| x.name.as_str())
        .collect();
    let rest: Vec<&Column> = c
        .columns
        .iter()
        .filter(|x| x.verdict != Verdict::Identical)
        .collect();
    if !rest.is_empty() {
        let w = rest.iter().map(|x| x.name.len()).max().unwrap_or(0).max(6);
        let _ = writeln!(
            s,
            "  {:w$}  {:8}  {:>10}  {:>10}  {:>9}  first out",
            "column", "verdict", "max |B-A|", "max rel", "rows out"
        );
        for x in rest {
            let verdict = match x.verdict {
                Verdict::Within => "within",
                _ if c.tube.is_none() => "DIFFERS",
                _ => "OUTSIDE",
            };
            let first = x.first_out.map_or("-".into(), |p| {
                format!("row {}, t = {} s: B-A = {}", p.row, time(p.t), g(p.b - p.a))
            });
            let out = format!("{}/{}", x.rows_out, x.rows_compared);
            let _ = writeln!(
                s,
                "  {:w$}  {verdict:8}  {:>10}  {:>10}  {out:>9}  {first}",
                x.name,
                g(x.max_abs),
                g(x.max_rel)
            );
        }
    }
    if !same.is_empty() {
        if same.len() == c.columns.len() {
            let _ = writeln!(s, "  all {} columns identical to the bit", same.len());
        } else {
            let _ = writeln!(
                s,
                "  {} column(s) identical to the bit: {}",
                same.len(),
                same.join(", ")
            );
        }
    }
    if c.figures.is_empty() {
        let _ = writeln!(
            s,
            "\nsummary.json:  {} figure(s), all identical",
            c.figures_compared
        );
    } else {
        let _ = writeln!(
            s,
            "\nsummary.json:  {} figure(s), {} not identical",
            c.figures_compared,
            c.figures.len()
        );
        let w = c.figures.iter().map(|f| f.key.len()).max().unwrap_or(0);
        for f in &c.figures {
            let v = match f.verdict {
                Verdict::Within => "within",
                _ if c.tube.is_none() => "DIFFERS",
                _ => "OUTSIDE",
            };
            let rel = match (f.a.as_deref(), f.b.as_deref()) {
                (Some(a), Some(b)) => match (a.parse::<f64>(), b.parse::<f64>()) {
                    (Ok(a), Ok(b)) if a != 0.0 => format!("  (rel {})", g((b - a).abs() / a.abs())),
                    _ => String::new(),
                },
                _ => String::new(),
            };
            let (a, b) = (figure(&f.a), figure(&f.b));
            let _ = writeln!(s, "  {:w$}  {v:8}  {a:>13}  ->  {b:>13}{rel}", f.key);
        }
    }
    if !c.plots.is_empty() {
        let _ = writeln!(
            s,
            "\nplots:         {} ({} file(s))",
            c.b.join("compare").display(),
            c.plots.len()
        );
    }
    let verdict = if c.identical() {
        "IDENTICAL".to_string()
    } else if c.passes() {
        "WITHIN TOLERANCE".to_string()
    } else {
        format!("DIFFERENT\n  {}", c.problems.join("\n  "))
    };
    let _ = writeln!(s, "\nverdict:       {verdict}");
    s
}
