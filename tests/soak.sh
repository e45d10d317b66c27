#!/usr/bin/env bash
# Soak test of issue 17 (not in CI; minutes): RUNS short coupled runs, two at a time, a third of
# them SIGKILLed at a random moment (the coordinator or one of its participants, chosen at
# random). Counts hangs (a run not ended after 120 s), orphans (a process of a run alive 2 s
# after its coordinator ended), shared-memory files left (of the coordinator's pid, 2 s after
# the run, and after one more run at the end, whose start sweeps dead runs' files), and killed
# runs whose timeseries.csv is not readable up to its last complete row.
#
#   cargo build --workspace && tests/soak.sh [RUNS=200] [BIN_DIR=target/debug]
#
# Every fifth run uses the real solvers on tests/scenes/small-layer.toml, the others the
# dummies. Exit status 0 when hangs, orphans, files at the end and unreadable outputs are zero. Output folders under target/soak.*.
set -u
runs=${1:-200}
bin=${2:-target/debug}
exe="$bin/coordinator"
[ -x "$exe" ] || { echo "soak: no $exe; cargo build --workspace first" >&2; exit 2; }
root=$(mktemp -d -p target soak.XXXXXX)
results="$root/results"
: >"$results"

one() {
    local i=$1
    local out="$root/run$i" scene sets kill_at victim pid rc killed=none
    if (( i % 5 == 0 )); then
        scene=tests/scenes/small-layer.toml
        sets=(--set duration=0.03)
    else
        scene=dummy-oscillator
        sets=(--set duration=0.4 --set output.checkpoint_interval=0.1 --set output.frame_interval=0.2)
    fi
    timeout --signal=KILL 120 "$exe" run "$scene" --quiet "${sets[@]}" --out "$out" \
        >"$out.stdout" 2>"$out.stderr" &
    local t=$!
    # The coordinator's pid (the child of `timeout`), for the files check, before any kill.
    pid=
    for _ in $(seq 100); do
        pid=$(pgrep -P "$t" | head -1)
        [ -n "$pid" ] && break
        sleep 0.01
    done
    if (( RANDOM % 3 == 0 )); then
        kill_at=$(printf '0.%03d' $(( RANDOM % 1000 )))
        sleep "$kill_at"
        if [ -n "$pid" ]; then
            if (( RANDOM % 2 == 0 )); then
                victim=$pid
                killed="coordinator@${kill_at}s"
            else
                victim=$(pgrep -P "$pid" | shuf -n 1)
                killed="participant@${kill_at}s"
            fi
            [ -n "$victim" ] && kill -9 "$victim" 2>/dev/null || killed=none
        fi
    fi
    wait "$t"
    rc=$?
    local hang=0 orphans=0 files=0 unreadable=0
    # 137 from `timeout` without a kill of ours: it had to kill a hung run.
    if [ "$rc" = 124 ] || { [ "$rc" = 137 ] && [ "$killed" = none ]; }; then hang=1; fi
    sleep 2
    orphans=$(pgrep -f -- "--out $out( |$)" | wc -l)
    if [ -n "${pid:-}" ]; then
        files=$( { ls -d /dev/shm/gleb_"${pid}"_* 2>/dev/null;
                   find /tmp/iceoryx2 -name "gleb_${pid}_*" 2>/dev/null; } | wc -l)
    fi
    if [ -f "$out/timeseries.csv" ]; then
        # Every complete line (a killed run may end in a partial one) has the header's number
        # of fields, all numbers.
        head -n "$(wc -l <"$out/timeseries.csv")" "$out/timeseries.csv" |
            awk -F, 'NR == 1 { n = NF; next }
                     { if (NF != n) bad = 1
                       for (k = 1; k <= NF; k++) if ($k !~ /^[-+0-9.eE]+$|^NaN$|^-?inf$/) bad = 1 }
                     END { exit bad }' || unreadable=1
    fi
    echo "run $i pid=${pid:-none} rc=$rc killed=$killed hang=$hang orphans=$orphans files=$files unreadable=$unreadable" >>"$results"
}

start=$(date +%s)
for (( i = 1; i <= runs; i += 2 )); do
    one "$i" &
    (( i + 1 <= runs )) && one $(( i + 1 )) &
    wait
done
took=$(( $(date +%s) - start ))
# A coordinator killed between creating its files and starting a participant leaves them for
# the next run's sweep (`ipc::remove_dead_runs`): after the last run, what is still there.
"$exe" run dummy-oscillator --quiet --set duration=0.001 --out "$root/sweep" >/dev/null 2>&1
remaining=0
for p in $(awk '{ for (f = 1; f <= NF; f++) if ($f ~ /^pid=[0-9]+$/) print substr($f, 5) }' "$results"); do
    remaining=$(( remaining + $( { ls -d /dev/shm/gleb_"${p}"_* 2>/dev/null;
                                  find /tmp/iceoryx2 -name "gleb_${p}_*" 2>/dev/null; } | wc -l) ))
done
sum() { awk -v k="$1=" '{ for (f = 1; f <= NF; f++) if (index($f, k) == 1) s += substr($f, length(k) + 1) } END { print s + 0 }' "$results"; }
killed=$(grep -vc 'killed=none' "$results")
echo "soak: $runs runs in ${took} s, $killed killed; hangs $(sum hang), orphans $(sum orphans), \
files left 2 s after a run $(sum files), files left at the end $remaining, unreadable outputs \
$(sum unreadable) (details: $results)"
[ "$(sum hang)" = 0 ] && [ "$(sum orphans)" = 0 ] && [ "$remaining" = 0 ] && [ "$(sum unreadable)" = 0 ]
