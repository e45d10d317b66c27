//! Set-up says how far it is: building and settling a packing reports on stderr (its start, at
//! most once a second while it settles, its end), in both modes, and nothing with `--quiet`.

use std::process::Command;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/scenes/small-layer.toml"
);

#[test]
fn building_and_settling_a_packing_reports_its_progress_on_stderr() {
    let exe = coordinator::launch::find_executable("coordinator").unwrap();
    for mode in ["coupled", "monolithic"] {
        for quiet in [false, true] {
            let out = std::env::temp_dir().join(format!(
                "gleb-progress-{}-{mode}-{quiet}",
                std::process::id()
            ));
            let mut c = Command::new(&exe);
            // Settle afresh: the settling's progress is what is checked.
            c.env("GLEB_PACKING_CACHE", "off");
            c.args([
                "run",
                SCENE,
                "--mode",
                mode,
                "--set",
                "duration=0.0015",
                "--out",
            ])
            .arg(&out);
            if quiet {
                c.arg("--quiet");
            }
            let o = c.output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "{mode}: {err}");
            let lines = [
                "dem: placed 60 disks",
                "dem: settling 60 disks (at most",
                "dem: settled 60 disks at t = ",
            ];
            for l in lines {
                assert_eq!(
                    err.contains(l),
                    !quiet,
                    "{mode}, quiet {quiet}: `{l}` in\n{err}"
                );
            }
            let _ = std::fs::remove_dir_all(&out);
        }
    }
}
