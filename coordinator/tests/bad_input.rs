//! Bad input is refused before anything starts: a bad scene is exit status 2 in both modes with
//! the file, the field and the reason; a scene too large for the machine or the cap is refused
//! at once naming the field; and a fuzz run over mutated copies of the default scene finds no
//! panic, no refusal without a field, no slow validation.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use coordinator::Scene;
use coordinator::registry::{self, Role};

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/scenes/small-layer.toml"
);

/// A fresh, empty temporary folder for a test.
fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("gleb-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn coordinator(args: &[&str], out: &Path) -> (Option<i32>, String, Duration) {
    let exe = coordinator::launch::find_executable("coordinator").unwrap();
    let start = Instant::now();
    let o = Command::new(exe)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        start.elapsed(),
    )
}

#[test]
fn a_bad_scene_is_exit_2_before_anything_starts_in_both_modes() {
    let cases = [
        ("beam.elements=0", "field `beam.elements`", "must lie in"),
        (
            "study={kind=\"settle\",settle_time=[1,2]}",
            "field `study.settle_time`",
            "invalid type: sequence, expected f64",
        ),
        (
            "dem.contact.friction=-1",
            "field `dem.contact.friction`",
            "non-negative",
        ),
        ("coupling.dt=nan", "field `coupling.dt`", "positive"),
    ];
    for (set, field, reason) in cases {
        for mode in ["coupled", "monolithic"] {
            let out = temp_dir("bad-scene-run").join("out");
            let (code, err, _) = coordinator(
                &["run", SCENE, "--quiet", "--mode", mode, "--set", set],
                &out,
            );
            assert_eq!(code, Some(2), "{set}, {mode}: {err}");
            assert!(
                err.contains("small-layer.toml") && err.contains(field) && err.contains(reason),
                "{set}, {mode}: {err}"
            );
            // Refused before the output folder (and so any participant) existed.
            assert!(!out.exists(), "{set}, {mode}: the run started");
        }
    }
}

#[test]
fn a_scene_too_large_is_refused_at_once_naming_the_field() {
    let out = temp_dir("too-large").join("out");
    // 8.3 million disks: more memory than any machine here has; --allow-large does not pass it.
    for extra in [&[][..], &["--allow-large"][..]] {
        let mut args = vec![
            "run",
            "gleb-free-vibration",
            "--quiet",
            "--set",
            "dem.packing.layers=100000",
        ];
        args.extend(extra);
        let (code, err, took) = coordinator(&args, &out);
        assert_eq!(code, Some(2), "{err}");
        assert!(took < Duration::from_secs(1), "refused after {took:?}");
        assert!(
            err.contains("field `dem.packing.layers`")
                && err.contains("8300000 disks")
                && err.contains("MB"),
            "{err}"
        );
    }
    // 332000 disks fit the memory but pass the cap of 200000: refused unless --allow-large.
    let scene = Scene::load("gleb-free-vibration", &["dem.packing.layers=4000".into()]).unwrap();
    let e = coordinator::estimate::check_size(&scene);
    if coordinator::estimate::available_memory().is_some_and(|m| m > 2e9) {
        let e = e.unwrap_err().to_string();
        assert!(
            e.contains("field `dem.packing.layers`") && e.contains("exceed the cap"),
            "{e}"
        );
    }
    let text = coordinator::check::report(&Scene::load("gleb-free-vibration", &[]).unwrap());
    assert!(text.unwrap().contains("estimate: 498 disks"));
}

/// SplitMix64: a reproducible stream of cases without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[(self.next() % v.len() as u64) as usize]
    }
}

/// Every key path of `table` that leads to a value (tables inside arrays are entered too).
fn paths(prefix: &[String], v: &toml::Value, out: &mut Vec<Vec<String>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let mut p = prefix.to_vec();
                p.push(k.clone());
                out.push(p.clone());
                paths(&p, v, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                let mut p = prefix.to_vec();
                p.push(format!("#{i}"));
                paths(&p, v, out);
            }
        }
        _ => {}
    }
}

/// Apply `f` to the parent of `path` in `root` and the last step's key (nothing if an earlier
/// mutation removed the path).
fn at_parent(root: &mut toml::Value, path: &[String], f: impl FnOnce(&mut toml::Value, &str)) {
    let mut v = root;
    for step in &path[..path.len() - 1] {
        let next = match step.strip_prefix('#') {
            Some(i) => v
                .as_array_mut()
                .and_then(|a| a.get_mut(i.parse::<usize>().unwrap())),
            None => v.get_mut(step.as_str()),
        };
        let Some(next) = next else { return };
        v = next;
    }
    f(v, &path[path.len() - 1]);
}

#[test]
fn fuzz_the_scene_validation_with_mutated_default_scenes() {
    let base = Scene::load("gleb-free-vibration", &[]).unwrap();
    let root = toml::Value::Table(base.table.clone());
    let mut all = Vec::new();
    paths(&[], &root, &mut all);
    let values: Vec<toml::Value> = vec![
        toml::Value::Float(f64::NAN),
        toml::Value::Float(f64::INFINITY),
        toml::Value::Float(1e308),
        toml::Value::Float(-1e308),
        toml::Value::Float(1e-320),
        toml::Value::Float(2f64.powi(63)),
        toml::Value::Integer(i64::MAX),
        toml::Value::Integer(i64::MIN),
        toml::Value::Integer(0),
        toml::Value::Integer(-1),
        toml::Value::String("x".repeat(100_000)),
        toml::Value::String(String::new()),
        toml::Value::Boolean(true),
        toml::Value::Array(vec![toml::Value::Float(1.0), toml::Value::Float(2.0)]),
        toml::Value::Array(vec![]),
        toml::Value::Table(toml::Table::new()),
    ];
    let cases: u64 = std::env::var("GLEB_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(400);
    let mut rng = Rng(17);
    let (mut refused, mut accepted, mut slowest) = (0, 0, Duration::ZERO);
    for case in 0..cases {
        let mut v = root.clone();
        let mutations = 1 + rng.next() % 3;
        let mut what = Vec::new();
        for _ in 0..mutations {
            let path = rng.pick(&all).clone();
            let kind = rng.next() % 4;
            let value = rng.pick(&values).clone();
            let mut applied = false;
            at_parent(&mut v, &path, |parent, key| {
                let Some(t) = parent.as_table_mut() else {
                    return;
                };
                let Some(old) = t.remove(key) else { return };
                match kind {
                    0 => {}
                    1 => {
                        t.insert(format!("{key}x"), old);
                    }
                    _ => {
                        t.insert(key.to_string(), value.clone());
                    }
                }
                applied = true;
            });
            if applied {
                what.push(format!("{} {kind}", path.join(".")));
            }
        }
        let start = Instant::now();
        let table = v.as_table().unwrap().clone();
        let verdict = std::panic::catch_unwind(|| {
            let scene = Scene::from_table("fuzz.toml", table)?;
            for role in [Role::Beam, Role::Dem] {
                registry::validate(role, &scene)?;
            }
            coordinator::estimate::check_size(&scene).map(|_| ())
        });
        let took = start.elapsed();
        slowest = slowest.max(took);
        match verdict {
            Err(_) => panic!("case {case} ({what:?}): validation panicked"),
            Ok(Ok(())) => accepted += 1,
            Ok(Err(e)) => {
                refused += 1;
                let e = e.to_string();
                assert!(
                    e.contains("fuzz.toml") && e.contains("field `"),
                    "case {case} ({what:?}): a refusal without a field: {e}"
                );
            }
        }
        assert!(
            took < Duration::from_secs(2),
            "case {case} ({what:?}): validation took {took:?}"
        );
    }
    eprintln!(
        "scene fuzz: {cases} cases, {refused} refused (each naming a field), {accepted} \
         accepted, 0 panics, slowest {slowest:?}"
    );
}
