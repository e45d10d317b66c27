//! The settled-packing cache: a run from the cache is bit-identical to one that settles afresh,
//! in process and in a participant process, and `--no-cache` bypasses it.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gleb-packing-cache-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(cache: &Path, out: &Path, extra: &[&str]) {
    let output = Command::new(env!("CARGO_BIN_EXE_coordinator"))
        .env("GLEB_PACKING_CACHE", cache)
        .args(["run", "gleb-settle", "--quiet", "--out"])
        .arg(out)
        // The first 0.02 s on the settled layer: what depends on the packing, briefly.
        .args(["--set", "duration=0.02", "--set", "study.settle_time=0.02"])
        .args(extra)
        .output()
        .expect("the coordinator runs");
    assert!(
        output.status.success(),
        "{extra:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn entries(cache: &Path) -> Vec<(PathBuf, SystemTime)> {
    let mut v: Vec<_> = std::fs::read_dir(cache)
        .map(|d| {
            d.flatten()
                .map(|e| (e.path(), e.metadata().unwrap().modified().unwrap()))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn runs_from_the_cache_are_bit_identical_to_a_fresh_settle() {
    let cache = temp("cache");
    let out = temp("out");
    run(&cache, &out.join("first"), &["--mode", "monolithic"]);
    let stored = entries(&cache);
    assert_eq!(stored.len(), 1, "one settled layer stored: {stored:?}");

    run(&cache, &out.join("cached"), &["--mode", "monolithic"]);
    run(&cache, &out.join("coupled"), &["--mode", "coupled"]);
    run(
        &cache,
        &out.join("fresh"),
        &["--mode", "monolithic", "--no-cache"],
    );
    assert_eq!(
        entries(&cache),
        stored,
        "hits and --no-cache leave the entry alone"
    );

    let series = |name: &str| std::fs::read(out.join(name).join("timeseries.csv")).unwrap();
    let first = series("first");
    for other in ["cached", "coupled", "fresh"] {
        assert!(first == series(other), "{other} differs from the first run");
    }

    // A damaged entry is settled afresh and replaced; the run is the same.
    std::fs::write(&stored[0].0, "not json").unwrap();
    run(&cache, &out.join("repaired"), &["--mode", "monolithic"]);
    assert!(first == series("repaired"));
    let text = std::fs::read_to_string(&stored[0].0).unwrap();
    assert!(
        text.starts_with("{\"format\":\"gleb-dem-settled\""),
        "{}",
        &text[..40]
    );
    let _ = std::fs::remove_dir_all(&cache);
    let _ = std::fs::remove_dir_all(&out);
}
