//! The time series: rows, time grids, and each column against the tolerance tube around A.

use std::path::Path;

use super::show::time;
use super::{
    Column, CompareError, Options, Point, Rows, Tolerance, Unmatched, Verdict, unreadable,
};
use crate::post::table::Table;

pub(super) fn read_series(dir: &Path) -> Result<Table, CompareError> {
    let path = dir.join("timeseries.csv");
    let table = Table::read(&path).map_err(|e| unreadable(path.clone(), e))?;
    if table.columns.is_empty() {
        return Err(unreadable(path, "empty: no header"));
    }
    let Some(t) = table.numbers("t") else {
        return Err(unreadable(path, "no `t` column"));
    };
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(unreadable(path, format!("row {i}: `t` is not a number")));
    }
    if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(unreadable(
            path,
            format!("row {}: `t` goes back in time", i + 1),
        ));
    }
    Ok(table)
}

pub(super) fn tube_dt(ta: &[f64], tol: Tolerance) -> f64 {
    match (ta.first(), ta.last()) {
        (Some(t0), Some(t1)) => tol.rel() * (t1 - t0),
        _ => 0.0,
    }
}

fn span(t: &[f64]) -> Option<(f64, f64)> {
    Some((*t.first()?, *t.last()?))
}

/// Row counts, cut-short rows and the time grids; returns the rows and both `t` columns.
pub(super) fn compare_rows(
    a: &Table,
    b: &Table,
    tol: Tolerance,
    finished: (bool, bool),
    problems: &mut Vec<String>,
) -> (Rows, Vec<f64>, Vec<f64>) {
    let ga = a.numbers("t").unwrap_or_default();
    let gb = b.numbers("t").unwrap_or_default();
    let (wa, wb) = (
        a.words("t").unwrap_or_default(),
        b.words("t").unwrap_or_default(),
    );
    let mismatch = wa
        .iter()
        .zip(&wb)
        .position(|(x, y)| x != y)
        .map(|i| (i, ga[i], gb[i]));
    let rows = Rows {
        a: ga.len(),
        b: gb.len(),
        a_span: span(&ga),
        b_span: span(&gb),
        cut_short: (a.malformed, b.malformed),
        first_time_mismatch: mismatch,
    };
    let end = |s: Option<(f64, f64)>| s.map_or(f64::NEG_INFINITY, |s| s.1);
    let (ea, eb) = (end(rows.a_span), end(rows.b_span));
    let show = |e: f64| {
        if e.is_finite() {
            format!("t = {}", time(e))
        } else {
            "no rows".into()
        }
    };
    if ea != eb {
        // The one that ends first stopped early if it wrote no summary (a run writes it last),
        // else it finished a shorter run.
        let (short, n, e, long, m, f, done) = if eb < ea {
            ("B", rows.b, eb, "A", rows.a, ea, finished.1)
        } else {
            ("A", rows.a, ea, "B", rows.b, eb, finished.0)
        };
        let how = if done {
            "ends earlier"
        } else {
            "stopped early"
        };
        problems.push(format!(
            "{short} {how}: {n} rows to {} against {long}'s {m} rows to {}",
            show(e),
            show(f)
        ));
    } else if rows.a != rows.b {
        problems.push(format!(
            "A has {} rows and B {} over the same span: rows at different times",
            rows.a, rows.b
        ));
    }
    for (side, n) in [("A", a.malformed), ("B", b.malformed)] {
        if n > 0 {
            problems.push(format!(
                "{side}'s timeseries.csv has {n} row(s) cut short (the run stopped while \
                 writing), left out"
            ));
        }
    }
    if let Some((i, x, y)) = mismatch {
        let dt = tube_dt(&ga, tol);
        let off = ga.iter().zip(&gb).any(|(x, y)| (x - y).abs() > dt);
        if tol.exact() || off {
            problems.push(format!(
                "rows at different times from row {i} on (A t = {}, B t = {}); B is compared \
                 with A interpolated at B's times",
                time(x),
                time(y)
            ));
        }
    }
    (rows, ga, gb)
}

/// Range maximum and minimum in O(1) after an O(n log n) build (the tube's sweep in time).
struct RangeExtrema {
    max: Vec<Vec<f64>>,
    min: Vec<Vec<f64>>,
}

impl RangeExtrema {
    fn new(v: &[f64]) -> RangeExtrema {
        let (mut max, mut min) = (vec![v.to_vec()], vec![v.to_vec()]);
        let mut w = 1;
        while 2 * w <= v.len() {
            let (pm, pn) = (max.last().unwrap(), min.last().unwrap());
            let m = (0..=v.len() - 2 * w)
                .map(|i| pm[i].max(pm[i + w]))
                .collect();
            let n = (0..=v.len() - 2 * w)
                .map(|i| pn[i].min(pn[i + w]))
                .collect();
            max.push(m);
            min.push(n);
            w *= 2;
        }
        RangeExtrema { max, min }
    }

    /// `(min, max)` over `lo..hi` (non-empty).
    fn get(&self, lo: usize, hi: usize) -> (f64, f64) {
        let k = (hi - lo).ilog2() as usize;
        let w = 1 << k;
        (
            self.min[k][lo].min(self.min[k][hi - w]),
            self.max[k][lo].max(self.max[k][hi - w]),
        )
    }
}

/// A's value at `t`, exact at its own rows, linear between them; `None` outside its span.
pub(super) fn value_at(ta: &[f64], va: &[f64], t: f64) -> Option<f64> {
    let i = ta.partition_point(|x| *x < t);
    if i < ta.len() && ta[i] == t {
        return Some(va[i]);
    }
    if i == 0 || i == ta.len() {
        return None;
    }
    let s = (t - ta[i - 1]) / (ta[i] - ta[i - 1]);
    Some(va[i - 1] + s * (va[i] - va[i - 1]))
}

/// The tolerance tube around one column of A: its curve swept by a rectangle `2 dt` wide in
/// time and `2 dy` high in value.
pub(super) struct Tube<'a> {
    t: &'a [f64],
    v: &'a [f64],
    ext: RangeExtrema,
    dt: f64,
    dy: f64,
}

impl<'a> Tube<'a> {
    pub(super) fn new(t: &'a [f64], v: &'a [f64], tol: Tolerance) -> Tube<'a> {
        let (lo, range) = range_of(v);
        // A NaN in A is nobody's extreme.
        let finite: Vec<f64> = v.iter().map(|x| if x.is_nan() { lo } else { *x }).collect();
        Tube {
            t,
            v,
            ext: RangeExtrema::new(&finite),
            dt: tube_dt(t, tol),
            dy: tol.abs() + tol.rel() * range,
        }
    }

    /// The tube's lower and upper bound at `t`: A's extremes over `[t - dt, t + dt]`, widened
    /// by `dy`.
    pub(super) fn at(&self, t: f64) -> (f64, f64) {
        let (lo, hi) = (t - self.dt, t + self.dt);
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        let i = self.t.partition_point(|x| *x < lo);
        let j = self.t.partition_point(|x| *x <= hi);
        if i < j {
            (min, max) = self.ext.get(i, j);
        }
        for end in [lo, hi] {
            if let Some(v) = value_at(self.t, self.v, end) {
                (min, max) = (min.min(v), max.max(v));
            }
        }
        (min - self.dy, max + self.dy)
    }
}

/// The smallest and largest finite value; the range the tube's value width is relative to
/// (the magnitude for a constant column).
fn range_of(v: &[f64]) -> (f64, f64) {
    let (lo, hi) = v
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let range = if hi > lo {
        hi - lo
    } else if lo.is_finite() {
        lo.abs()
    } else {
        0.0
    };
    (lo, range)
}

fn compare_column(
    name: &str,
    a: &Table,
    b: &Table,
    ga: &[f64],
    gb: &[f64],
    tol: Tolerance,
) -> Column {
    let (va, vb) = (a.numbers(name).unwrap(), b.numbers(name).unwrap());
    let (wa, wb) = (a.words(name).unwrap(), b.words(name).unwrap());
    let (wta, wtb) = (a.words("t").unwrap(), b.words("t").unwrap());
    // Same time and same text in the same row: the same bits.
    let same = |row: usize| row < wa.len() && wta[row] == wtb[row] && wa[row] == wb[row];
    let tube = Tube::new(ga, &va, tol);
    let mut col = Column {
        name: name.to_string(),
        verdict: Verdict::Identical,
        max_abs: 0.0,
        max_rel: 0.0,
        first_out: None,
        rows_out: 0,
        rows_compared: 0,
    };
    let mut all_same = true;
    for (row, (&t, &y)) in gb.iter().zip(&vb).enumerate() {
        let Some(x) = value_at(ga, &va, t) else {
            continue;
        };
        col.rows_compared += 1;
        if same(row) {
            continue;
        }
        all_same = false;
        let d = (y - x).abs();
        if d.is_finite() {
            col.max_abs = col.max_abs.max(d);
            col.max_rel = col
                .max_rel
                .max(if x != 0.0 { d / x.abs() } else { f64::INFINITY });
        }
        let out = if tol.exact() {
            true
        } else if !(x.is_finite() && y.is_finite()) {
            !(x == y || (x.is_nan() && y.is_nan()))
        } else {
            let (l, u) = tube.at(t);
            !(l <= y && y <= u)
        };
        if out {
            col.rows_out += 1;
            col.first_out.get_or_insert(Point { row, t, a: x, b: y });
        }
    }
    col.verdict = if all_same {
        Verdict::Identical
    } else if col.rows_out == 0 {
        Verdict::Within
    } else {
        Verdict::Outside
    };
    col
}

pub(super) fn compare_columns(
    a: &Table,
    b: &Table,
    ga: &[f64],
    gb: &[f64],
    opts: &Options,
    problems: &mut Vec<String>,
) -> (Vec<Column>, Vec<Unmatched>) {
    let wanted = |c: &String| opts.series.is_empty() || opts.series.contains(c);
    let in_a: Vec<&String> = a.columns.iter().filter(|c| wanted(c)).collect();
    let in_b: Vec<&String> = b.columns.iter().filter(|c| wanted(c)).collect();
    for s in &opts.series {
        if !a.columns.contains(s) && !b.columns.contains(s) {
            problems.push(format!("--series {s}: no such column in A or B"));
        }
    }
    let mut only_a: Vec<&String> = in_a.iter().copied().filter(|c| !in_b.contains(c)).collect();
    let mut only_b: Vec<&String> = in_b.iter().copied().filter(|c| !in_a.contains(c)).collect();
    let mut unmatched = Vec::new();
    // A column on each side with the same text in every row is the same column renamed.
    only_a.retain(|ca| {
        let wa = a.words(ca);
        match only_b.iter().position(|cb| b.words(cb) == wa) {
            Some(k) => {
                unmatched.push(Unmatched::Renamed {
                    a: (*ca).clone(),
                    b: only_b.remove(k).clone(),
                });
                false
            }
            None => true,
        }
    });
    unmatched.extend(
        only_a
            .into_iter()
            .map(|n| Unmatched::MissingInB { name: n.clone() }),
    );
    unmatched.extend(
        only_b
            .into_iter()
            .map(|n| Unmatched::ExtraInB { name: n.clone() }),
    );
    for u in &unmatched {
        problems.push(match u {
            Unmatched::MissingInB { name } => format!("column `{name}` is in A, not in B"),
            Unmatched::ExtraInB { name } => format!("column `{name}` is in B, not in A"),
            Unmatched::Renamed { a, b } => {
                format!("column `{a}` of A is called `{b}` in B (same values)")
            }
        });
    }
    let columns: Vec<Column> = in_a
        .iter()
        .filter(|c| in_b.contains(c))
        .map(|c| compare_column(c, a, b, ga, gb, opts.tolerance))
        .collect();
    let out: Vec<&str> = columns
        .iter()
        .filter(|c| c.verdict == Verdict::Outside)
        .map(|c| c.name.as_str())
        .collect();
    if !out.is_empty() {
        let what = if opts.tolerance.exact() {
            "differ"
        } else {
            "leave the tolerance tube"
        };
        problems.push(format!(
            "{} column(s) {what}: {}",
            out.len(),
            out.join(", ")
        ));
    }
    (columns, unmatched)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_extrema_agree_with_a_scan() {
        let v: Vec<f64> = (0..37).map(|i| ((i * 7919) % 23) as f64 - 11.0).collect();
        let ext = RangeExtrema::new(&v);
        for lo in 0..v.len() {
            for hi in lo + 1..=v.len() {
                let s = &v[lo..hi];
                let scan = (
                    s.iter().copied().fold(f64::INFINITY, f64::min),
                    s.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                );
                assert_eq!(ext.get(lo, hi), scan, "{lo}..{hi}");
            }
        }
    }

    #[test]
    fn a_step_a_little_late_is_inside_the_tube_and_a_late_one_is_not() {
        // A unit step at t = 0.5 on 0..1 s, sampled every 10 ms; the tube at 2 % is 20 ms wide
        // in time either side and 0.02 in value.
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
        let step =
            |at: f64| -> Vec<f64> { t.iter().map(|x| if *x >= at { 1.0 } else { 0.0 }).collect() };
        let a = step(0.5);
        let tol = Tolerance {
            rel: Some(0.02),
            abs: None,
        };
        let tube = Tube::new(&t, &a, tol);
        let inside = |b: &[f64]| {
            t.iter().zip(b).all(|(x, y)| {
                let (l, u) = tube.at(*x);
                l <= *y && *y <= u
            })
        };
        assert!(
            inside(&step(0.51)),
            "10 ms late: in the tube (pointwise it is off by 1)"
        );
        assert!(inside(&step(0.52)), "20 ms late: on its edge");
        assert!(!inside(&step(0.54)), "40 ms late: out");
        let lifted: Vec<f64> = a.iter().map(|y| y + 0.019).collect();
        assert!(inside(&lifted), "0.019 up: in");
        let lifted: Vec<f64> = a.iter().map(|y| y + 0.021).collect();
        assert!(!inside(&lifted), "0.021 up: out");
    }
}
