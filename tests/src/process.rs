//! What a run leaves behind: its child processes and its shared-memory files.

/// Every live (non-zombie) process: its pid, its parent's pid and its command line (arguments
/// separated by NUL), read from `/proc`.
fn live_processes() -> Vec<(u32, u32, String)> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return found;
    };
    for entry in entries.flatten() {
        let Ok(p) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else {
            continue;
        };
        // The command name in parentheses may hold spaces: parse after the last ')'.
        let after = stat.rsplit_once(')').map_or("", |(_, r)| r).to_string();
        let mut fields = after.split_whitespace();
        let state = fields.next().unwrap_or("");
        let ppid: u32 = fields.next().and_then(|s| s.parse().ok()).unwrap_or(0);
        if state != "Z" {
            let cmd = std::fs::read_to_string(format!("/proc/{p}/cmdline")).unwrap_or_default();
            found.push((p, ppid, cmd));
        }
    }
    found
}

/// The live children of process `pid`, with their command lines.
pub fn children_of(pid: u32) -> Vec<(u32, String)> {
    live_processes()
        .into_iter()
        .filter(|(_, ppid, _)| *ppid == pid)
        .map(|(p, _, cmd)| (p, cmd))
        .collect()
}

/// Whether a command line (NUL-separated) runs `solver`: its executable is named so, or it is
/// the coordinator serving the built-in participant of that kind.
pub fn runs(cmdline: &str, solver: &str) -> bool {
    let suffix = format!("/{solver}");
    cmdline
        .split('\0')
        .any(|a| a == solver || a.ends_with(&suffix))
}

/// Shared-memory files of the runs started by the coordinator process `pid` (each run's
/// iceoryx2 prefix begins with `gleb_<pid>_`): in `/dev/shm` and under iceoryx2's root
/// directory `/tmp/iceoryx2` (its node and service descriptions).
pub fn shm_files(pid: u32) -> Vec<String> {
    fn collect(dir: &std::path::Path, tag: &str, found: &mut Vec<String>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(tag) {
                found.push(e.path().display().to_string());
            } else if e.path().is_dir() {
                collect(&e.path(), tag, found);
            }
        }
    }
    let tag = format!("gleb_{pid}_");
    let mut found = Vec::new();
    collect(std::path::Path::new("/dev/shm"), &tag, &mut found);
    collect(std::path::Path::new("/tmp/iceoryx2"), &tag, &mut found);
    found
}

/// Poll `done` every 20 ms until it holds or `within` has passed; whether it held.
pub fn eventually(within: std::time::Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = std::time::Instant::now();
    loop {
        if done() {
            return true;
        }
        if start.elapsed() > within {
            return false;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Live processes whose command line names `out` as an argument: the participants of the run
/// into that folder (they get `--out DIR`), found even if they outlived the coordinator and
/// were adopted by another parent.
pub fn processes_of_run(out: &std::path::Path) -> Vec<(u32, String)> {
    let out = out.to_string_lossy();
    live_processes()
        .into_iter()
        .filter(|(_, _, cmd)| cmd.split('\0').any(|a| a == out))
        .map(|(p, _, cmd)| (p, cmd))
        .collect()
}
