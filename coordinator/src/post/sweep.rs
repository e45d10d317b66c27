//! Parameter sweeps: the cartesian product of scene overrides, each case a separate
//! `coordinator run`, a few at a time, then one table of what each case found.
//!
//! Cases run as child processes rather than threads so that they are exactly the runs a user
//! would start by hand (same executable, same output folder), and so that a case that crashes
//! or hangs takes no other case down.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::post::plot::{self, FrontPoint, SpeedErrorFront};

/// Why a sweep did not complete.
#[derive(Debug)]
pub enum SweepError {
    /// The sweep is ill-formed (no values for a parameter, zero jobs, ...).
    Invalid(String),
    /// The `coordinator` executable was not found.
    NoExecutable(String),
    /// The output folder could not be written.
    Io(String),
    /// Some cases failed; the table at `table` lists them with their error.
    CasesFailed {
        /// The table, written anyway.
        table: PathBuf,
        /// The failed cases' names.
        failed: Vec<String>,
    },
}

impl std::fmt::Display for SweepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SweepError::Invalid(m) => write!(f, "sweep: {m}"),
            SweepError::NoExecutable(m) => write!(f, "sweep: {m}"),
            SweepError::Io(m) => write!(f, "sweep: {m}"),
            SweepError::CasesFailed { table, failed } => write!(
                f,
                "sweep: {} case(s) failed ({}); see {}",
                failed.len(),
                failed.join(", "),
                table.display()
            ),
        }
    }
}

impl std::error::Error for SweepError {}

fn io(what: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::Io(format!("{}: {e}", what.display()))
}

/// One point of the product: its folder name and its `(key, value)` assignments.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Folder name under the sweep's output folder.
    pub name: String,
    /// The swept parameters' values as given (TOML, or a bare word taken as a string), in the
    /// order the parameters were given.
    pub values: Vec<(String, String)>,
}

/// A value as TOML: kept if it already is TOML (`1e-4`, `"parallel"`, `[1, 2]`), quoted as a
/// string otherwise, so `coupling.scheme=parallel` works on the command line without shell-quoted
/// quotes.
pub fn as_toml_value(value: &str) -> String {
    let v = value.trim();
    if format!("v = {v}").parse::<toml::Table>().is_ok() {
        v.to_string()
    } else {
        format!("\"{}\"", v.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

pub(crate) fn folder_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "=.-+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A value as tables and folder names show it: without the quotes of a TOML string.
fn display(value: &str) -> &str {
    value.trim_matches('"')
}

/// Parse a command-line parameter `key=v1,v2,...` into its key and values. Commas inside
/// brackets or quotes belong to the value, so `beam.load=[0, 1],[0, 2]` gives two arrays.
pub fn parse_param(spec: &str) -> Result<(String, Vec<String>), SweepError> {
    let (key, list) = spec.split_once('=').ok_or_else(|| {
        SweepError::Invalid(format!("`{spec}`: a parameter looks like key=v1,v2"))
    })?;
    let key = key.trim();
    if key.is_empty() {
        return Err(SweepError::Invalid(format!("`{spec}`: empty key")));
    }
    let mut values = Vec::new();
    let (mut depth, mut quoted, mut current) = (0i32, false, String::new());
    for c in list.chars() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                values.push(std::mem::take(&mut current).trim().to_string());
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    values.push(current.trim().to_string());
    if values.iter().any(String::is_empty) {
        return Err(SweepError::Invalid(format!("`{spec}`: an empty value")));
    }
    Ok((key.to_string(), values))
}

/// The cartesian product of the parameters' values, the last parameter varying fastest.
pub fn cases(params: &[(String, Vec<String>)]) -> Vec<Case> {
    let mut product: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (key, values) in params {
        product = product
            .into_iter()
            .flat_map(|prefix| {
                values.iter().map(move |v| {
                    let mut next = prefix.clone();
                    next.push((key.clone(), v.trim().to_string()));
                    next
                })
            })
            .collect();
    }
    product
        .into_iter()
        .enumerate()
        .map(|(i, values)| {
            let label: Vec<String> = values
                .iter()
                .map(|(k, v)| format!("{k}={}", display(v)))
                .collect();
            Case {
                name: folder_safe(&format!("case{i:03}_{}", label.join("_"))),
                values,
            }
        })
        .collect()
}

/// How a case ended.
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    pub(crate) case: Case,
    /// `None` on success, else what went wrong.
    pub(crate) error: Option<String>,
    /// Its `summary.json`, if it wrote one (a run the guard stopped has one too).
    pub(crate) summary: Option<serde_json::Value>,
}

/// The `coordinator` executable: this program if it is the coordinator, else the one beside it
/// (what [`sweep`] runs unless told otherwise).
pub fn coordinator_executable() -> Result<PathBuf, SweepError> {
    if let Ok(exe) = std::env::current_exe()
        && exe.file_stem().is_some_and(|s| s == "coordinator")
    {
        return Ok(exe);
    }
    crate::launch::find_executable("coordinator").map_err(SweepError::NoExecutable)
}

/// How the cases of a sweep run.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// Cases at once.
    pub jobs: usize,
    /// `coupled` or `monolithic`.
    pub mode: String,
    /// A case still running after this long is interrupted (as by Ctrl-C, so it stops its
    /// participants and leaves its output so far) and reported as timed out.
    pub case_timeout: Option<Duration>,
}

/// How long an interrupted case may take to stop before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(10);

/// Run every case of `params` as `EXE run SCENE --quiet --mode MODE --out OUT/<case> --set ...`
/// (the `base_sets` first, then the case's values), `opts.jobs` at once; then write
/// `OUT/sweep.csv` and `OUT/sweep.md` and return the path of `sweep.md`. A case's console output
/// is kept in `OUT/<case>/run.log`.
///
/// With more than one job the cases share the machine, so their coupled runs are not pinned to
/// CPUs (`coupling.placement = "off"`, unless the sweep sets it): every case would otherwise
/// claim the same CPUs.
pub fn sweep(
    exe: &Path,
    scene: &str,
    params: &[(String, Vec<String>)],
    base_sets: &[String],
    out: &Path,
    opts: &SweepOptions,
) -> Result<PathBuf, SweepError> {
    let jobs = opts.jobs;
    let base_sets = &shared_sets(base_sets, params, jobs)[..];
    if jobs == 0 {
        return Err(SweepError::Invalid("jobs must be at least 1".into()));
    }
    if let Some((key, _)) = params.iter().find(|(_, v)| v.is_empty()) {
        return Err(SweepError::Invalid(format!(
            "parameter `{key}` has no values"
        )));
    }
    std::fs::create_dir_all(out).map_err(io(out))?;
    let outcomes = run_cases(exe, scene, base_sets, out, opts, cases(params), |_, _| {});
    let table = write_tables(out, params, &outcomes)?;
    let failed: Vec<String> = outcomes
        .iter()
        .filter(|o| o.error.is_some())
        .map(|o| o.case.name.clone())
        .collect();
    if failed.is_empty() {
        Ok(table)
    } else {
        Err(SweepError::CasesFailed { table, failed })
    }
}

/// Run `all` cases of `scene` (each with `base_sets` first), `opts.jobs` at once, each into
/// `out/<case>`; `done(finished, total)` is called after each. Returns the outcomes in the
/// order of `all`.
pub(crate) fn run_cases(
    exe: &Path,
    scene: &str,
    base_sets: &[String],
    out: &Path,
    opts: &SweepOptions,
    all: Vec<Case>,
    done: impl Fn(usize, usize) + Sync,
) -> Vec<Outcome> {
    let total = all.len();
    let queue = Mutex::new(all.into_iter().enumerate());
    let results = Mutex::new(Vec::with_capacity(total));
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.min(total) {
            s.spawn(|| {
                loop {
                    let next = queue.lock().map(|mut q| q.next()).ok().flatten();
                    let Some((i, case)) = next else { break };
                    let outcome = run_case(exe, scene, base_sets, out, opts, case);
                    if let Ok(mut r) = results.lock() {
                        r.push((i, outcome));
                        done(r.len(), total);
                    }
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, o)| o).collect()
}

fn run_case(
    exe: &Path,
    scene: &str,
    base_sets: &[String],
    out: &Path,
    opts: &SweepOptions,
    case: Case,
) -> Outcome {
    let dir = out.join(&case.name);
    let mut command = Command::new(exe);
    command
        .envs(dem_solver::settle_cache::child_env())
        // The case stops if this study is killed (`launch::watch_study`).
        .env(crate::launch::STUDY_PID_ENV, std::process::id().to_string())
        .args(["run", scene, "--quiet", "--mode", &opts.mode, "--out"])
        .arg(&dir);
    let assignments = base_sets.iter().cloned().chain(
        case.values
            .iter()
            .map(|(k, v)| format!("{k}={}", as_toml_value(v))),
    );
    for set in assignments {
        command.arg("--set").arg(set);
    }
    let error = match run_logged(&mut command, &dir, opts.case_timeout) {
        Ok(Ended::Status(status)) if status.success() => None,
        Ok(Ended::Status(status)) => Some(format!(
            "{}: {}",
            crate::launch::describe(status),
            last_line(&dir.join("run.log"))
        )),
        Ok(Ended::TimedOut(after)) => Some(format!("timed out after {after:?}; stopped")),
        Err(e) => Some(format!("cannot run {}: {e}", exe.display())),
    };
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let error = error.or_else(|| summary.is_none().then(|| "no summary.json".to_string()));
    Outcome {
        case,
        error,
        summary,
    }
}

/// The overrides every case gets: `base_sets`, preceded by `coupling.placement = "off"` when
/// cases run side by side and neither the overrides nor the parameters say otherwise.
pub(crate) fn shared_sets(
    base_sets: &[String],
    params: &[(String, Vec<String>)],
    jobs: usize,
) -> Vec<String> {
    let names_placement = |key: &str| key.trim() == "coupling.placement";
    let placed = base_sets
        .iter()
        .any(|s| s.split_once('=').is_some_and(|(k, _)| names_placement(k)))
        || params.iter().any(|(k, _)| names_placement(k));
    let mut sets = Vec::with_capacity(base_sets.len() + 1);
    if jobs > 1 && !placed {
        sets.push("coupling.placement=\"off\"".to_string());
    }
    sets.extend_from_slice(base_sets);
    sets
}

/// How a case's process ended.
enum Ended {
    Status(std::process::ExitStatus),
    TimedOut(Duration),
}

/// Run `command` with its output in `dir/run.log`; past `timeout`, interrupt it (SIGINT, which
/// a coordinator answers by stopping its participants and cleaning up), then kill it if it
/// has not stopped within [`STOP_GRACE`].
fn run_logged(
    command: &mut Command,
    dir: &Path,
    timeout: Option<Duration>,
) -> std::io::Result<Ended> {
    std::fs::create_dir_all(dir)?;
    let log = std::fs::File::create(dir.join("run.log"))?;
    // In the sweep's process group: a Ctrl-C at the terminal stops every case as it would a
    // single run.
    let mut child = command
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .spawn()?;
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(Ended::Status(status));
        }
        if let Some(limit) = timeout
            && start.elapsed() > limit
        {
            interrupt(&child);
            let stop = Instant::now();
            while child.try_wait()?.is_none() {
                if stop.elapsed() > STOP_GRACE {
                    let _ = child.kill();
                    child.wait()?;
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            return Ok(Ended::TimedOut(limit));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn interrupt(child: &std::process::Child) {
    let pid = rustix::process::Pid::from_child(child);
    let _ = rustix::process::kill_process(pid, rustix::process::Signal::INT);
}

/// The last non-empty line of a log (a failed run's error message).
fn last_line(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .to_string()
}

/// The numeric entries of `figures.scene`, the scene's own figures of merit.
fn scene_figures(summary: &serde_json::Value) -> Vec<(String, f64)> {
    summary
        .pointer("/figures/scene")
        .and_then(|v| v.as_object())
        .map(|m| {
            m.iter()
                .filter_map(|(k, v)| v.as_f64().map(|x| (k.clone(), x)))
                .collect()
        })
        .unwrap_or_default()
}

fn get(summary: Option<&serde_json::Value>, key: &str) -> Option<f64> {
    summary?.get(key)?.as_f64()
}

/// Simulated seconds per wall-clock second: what a faster coupling buys.
fn throughput(summary: Option<&serde_json::Value>) -> Option<f64> {
    let wall = get(summary, "wall_time_s")?;
    (wall > 0.0).then(|| get(summary, "duration_s").map(|d| d / wall))?
}

fn cell(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x}"))
}

/// Write `sweep.csv` (every value in full precision) and `sweep.md` (the same table for reading),
/// plus a speed-against-error plot for each figure whose name says it is an error.
fn write_tables(
    out: &Path,
    params: &[(String, Vec<String>)],
    outcomes: &[Outcome],
) -> Result<PathBuf, SweepError> {
    let figures: BTreeSet<String> = outcomes
        .iter()
        .filter_map(|o| o.summary.as_ref())
        .flat_map(|s| scene_figures(s).into_iter().map(|(k, _)| k))
        .collect();
    let mut header: Vec<String> = vec!["case".into()];
    header.extend(params.iter().map(|(k, _)| k.clone()));
    header.extend(["status", "wall_time_s", "throughput"].map(String::from));
    header.extend(figures.iter().map(|f| format!("figures.scene.{f}")));
    let rows: Vec<Vec<String>> = outcomes.iter().map(|o| row(o, &figures)).collect();

    let csv_path = out.join("sweep.csv");
    let mut csv = header.join(",") + "\n";
    for r in &rows {
        let cells: Vec<String> = r.iter().map(|c| c.replace(',', ";")).collect();
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    std::fs::write(&csv_path, csv).map_err(io(&csv_path))?;

    let md_path = out.join("sweep.md");
    let mut md = format!(
        "# Sweep\n\n{} case(s); throughput is simulated seconds per wall-clock second. Every \
         case's output folder is beside this file; the machine-readable table is `sweep.csv`.\n\n",
        outcomes.len()
    );
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    for r in &rows {
        let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(md, "| {} |", cells.join(" | "));
    }
    for figure in figures.iter().filter(|f| f.contains("error")) {
        let stem = out
            .join("plots")
            .join(format!("front_{}", folder_safe(figure)));
        let files =
            error_front(figure, outcomes, &stem).map_err(|e| SweepError::Io(e.to_string()))?;
        if let Some(png) = files
            .iter()
            .find(|p| p.extension().is_some_and(|e| e == "png"))
        {
            let rel = png.strip_prefix(out).unwrap_or(png).display().to_string();
            let _ = write!(md, "\n![throughput against {figure}]({rel})\n");
        }
    }
    std::fs::write(&md_path, md).map_err(io(&md_path))?;
    Ok(md_path)
}

fn row(o: &Outcome, figures: &BTreeSet<String>) -> Vec<String> {
    let s = o.summary.as_ref();
    let mut r = vec![o.case.name.clone()];
    r.extend(o.case.values.iter().map(|(_, v)| display(v).to_string()));
    r.push(
        o.error
            .clone()
            .map_or_else(|| "ok".into(), |e| format!("failed: {e}")),
    );
    r.push(cell(get(s, "wall_time_s")));
    r.push(cell(throughput(s)));
    let mine = s.map(scene_figures).unwrap_or_default();
    r.extend(
        figures
            .iter()
            .map(|f| cell(mine.iter().find(|(k, _)| k == f).map(|(_, v)| *v))),
    );
    r
}

fn error_front(
    figure: &str,
    outcomes: &[Outcome],
    stem: &Path,
) -> Result<Vec<PathBuf>, plot::PlotError> {
    let points = outcomes
        .iter()
        .filter_map(|o| {
            let s = o.summary.as_ref()?;
            let error = scene_figures(s)
                .into_iter()
                .find(|(k, _)| k == figure)?
                .1
                .abs();
            let label: Vec<&str> = o.case.values.iter().map(|(_, v)| display(v)).collect();
            Some(FrontPoint {
                label: label.join(", "),
                error,
                throughput: throughput(Some(s))?,
            })
        })
        .collect();
    plot::speed_error_front(
        &SpeedErrorFront {
            title: format!("Throughput against {figure}"),
            x_label: figure.to_string(),
            y_label: "simulated s per wall s".into(),
            points,
            tolerance: None,
            marked: Vec::new(),
        },
        stem,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_product_varies_the_last_parameter_fastest() {
        let p = vec![
            ("a".to_string(), vec!["1".to_string(), "2".to_string()]),
            (
                "b.c".to_string(),
                vec!["x".to_string(), "\"y z\"".to_string()],
            ),
        ];
        let c = cases(&p);
        assert_eq!(c.len(), 4);
        assert_eq!(
            c[1].values,
            vec![("a".into(), "1".into()), ("b.c".into(), "\"y z\"".into())]
        );
        assert_eq!(c[1].name, "case001_a=1_b.c=y_z");
    }

    #[test]
    fn a_parameter_splits_at_top_level_commas_only() {
        let (k, v) = parse_param("beam.load=[0, 1],[0, 2], \"a,b\"").unwrap();
        assert_eq!(k, "beam.load");
        assert_eq!(v, vec!["[0, 1]", "[0, 2]", "\"a,b\""]);
        assert!(parse_param("coupling.dt").is_err());
        assert!(parse_param("coupling.dt=1e-4,").is_err());
    }

    #[test]
    fn side_by_side_cases_are_not_pinned_unless_asked() {
        let off = "coupling.placement=\"off\"".to_string();
        let base = vec!["duration=0.1".to_string()];
        assert_eq!(
            shared_sets(&base, &[], 2),
            vec![off.clone(), base[0].clone()]
        );
        assert_eq!(shared_sets(&base, &[], 1), base);
        let asked = vec!["coupling.placement=\"auto\"".to_string()];
        assert_eq!(shared_sets(&asked, &[], 2), asked);
        let swept = vec![("coupling.placement".to_string(), vec!["auto".into()])];
        assert_eq!(shared_sets(&base, &swept, 2), base);
    }

    #[test]
    fn bare_words_become_toml_strings() {
        assert_eq!(as_toml_value("parallel"), "\"parallel\"");
        assert_eq!(as_toml_value("1e-4"), "1e-4");
        assert_eq!(as_toml_value("\"parallel\""), "\"parallel\"");
        assert_eq!(as_toml_value("[1, 2]"), "[1, 2]");
    }
}
