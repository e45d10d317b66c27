//! Cross-crate test support for gleb.
//!
//! [`conformance`] is the suite any beam-side participant must pass, written once against the
//! coordinator's view of a participant (a [`interface::Client`] over any link), so it runs the
//! same on an in-process solver and on a solver process behind iceoryx2.

pub mod conformance;
pub mod process;

use std::path::PathBuf;

/// A fresh, empty temporary folder for a test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gleb-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A time series read back from `timeseries.csv`.
pub struct Series {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

impl Series {
    /// Read `dir/timeseries.csv`.
    pub fn read(dir: &std::path::Path) -> Series {
        let text = std::fs::read_to_string(dir.join("timeseries.csv")).expect("timeseries.csv");
        let mut lines = text.lines();
        let columns = lines
            .next()
            .expect("header")
            .split(',')
            .map(String::from)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
            .collect();
        Series { columns, rows }
    }

    /// The values of column `name`.
    pub fn col(&self, name: &str) -> Vec<f64> {
        let i = self
            .columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns));
        self.rows.iter().map(|r| r[i]).collect()
    }
}

/// Run `scene` (a file or built-in name, with the overrides `sets`) into `out`, restarting
/// from a checkpoint folder if given, and return its summary.
pub fn run_scene(
    scene: &str,
    mode: coordinator::Mode,
    out: &std::path::Path,
    sets: &[impl AsRef<str>],
    restart: Option<PathBuf>,
) -> serde_json::Value {
    let sets: Vec<String> = sets.iter().map(|s| s.as_ref().to_string()).collect();
    let scene = coordinator::Scene::load(scene, &sets).expect("scene");
    let opts = coordinator::RunOptions {
        mode,
        out: out.to_path_buf(),
        progress: false,
        restart,
    };
    coordinator::run(&scene, &opts).expect("run");
    // The study's figures, as `coordinator run` adds them.
    coordinator::post::finish(&scene, out).expect("post processing")
}

/// Check that a restart continues bit for bit: `duration` of `scene` in one monolithic run
/// (`rows` rows), against its first half run coupled with a checkpoint at the end, and the
/// second half restarted from that checkpoint in `restart_mode`. `sets` apply to every run.
pub fn check_restart(
    name: &str,
    scene: &str,
    sets: &[&str],
    duration: f64,
    rows: usize,
    restart_mode: coordinator::Mode,
) {
    use coordinator::Mode;
    let with = |extra: &[String]| -> Vec<String> {
        sets.iter()
            .map(|s| s.to_string())
            .chain(extra.iter().cloned())
            .collect()
    };
    let half = duration / 2.0;
    let full = temp_dir(&format!("{name}-full"));
    run_scene(
        scene,
        Mode::Monolithic,
        &full,
        &with(&[format!("duration={duration}")]),
        None,
    );
    let first = temp_dir(&format!("{name}-half"));
    let checkpointed = [
        format!("duration={half}"),
        format!("output.checkpoint_interval={}", half / 2.0),
    ];
    run_scene(scene, Mode::Coupled, &first, &with(&checkpointed), None);
    let resumed = temp_dir(&format!("{name}-resumed"));
    run_scene(
        scene,
        restart_mode,
        &resumed,
        &with(&[format!("duration={duration}")]),
        Some(first.join("checkpoint")),
    );
    let a = Series::read(&full);
    let b = Series::read(&resumed);
    assert_eq!(a.rows.len(), rows, "{name}: rows of the uninterrupted run");
    assert_eq!(b.rows.len(), rows / 2, "{name}: rows of the restarted run");
    for (ra, rb) in a.rows[rows / 2..].iter().zip(&b.rows) {
        let bits = |r: &[f64]| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(ra),
            bits(rb),
            "{name}: restart diverged at step {}",
            ra[0]
        );
    }
}

/// Least-squares slope of `y` on `x` over `points` `(x, y)`.
pub fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    sxy / sxx
}
