#!/usr/bin/env bash
# mbrl beside its peers in one session: the criterion bench of this workspace (the Rust
# peers and mbrl, one group per task), then the Python peers of ../shared/peers/python
# and of this folder. Everything goes into one results folder, with the load average.
#
#   benches/peers/run.sh [RESULTS_DIR] [criterion arguments...]
#   benches/peers/run.sh results/quick --warm-up-time 1 --measurement-time 3
#
# RESULTS_DIR defaults to benches/peers/results/<UTC date and time>. Environment:
#   PYTHON            the peers' interpreter        (default ~/.peers-venv/bin/python)
#   PEERS_PY          the shared Python peers       (default <repo>/../shared/peers/python)
#   PYTHON_PEERS      the shared scripts to run     (default "gp_bench.py cem_bench.py
#                     mcts_bench.py anneal_bench.py dyna_bench.py")
#   CARGO_TARGET_DIR  where cargo builds            (default benches/peers/target)
#   SKIP_RUST=1, SKIP_PYTHON=1  leave out one half
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
PYTHON=${PYTHON:-$HOME/.peers-venv/bin/python}
PEERS_PY=${PEERS_PY:-$ROOT/../shared/peers/python}
PYTHON_PEERS=${PYTHON_PEERS:-gp_bench.py cem_bench.py mcts_bench.py anneal_bench.py dyna_bench.py}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$HERE/target}

OUT=${1:-$HERE/results/$(date -u +%Y%m%dT%H%M%SZ)}
[ $# -gt 0 ] && shift
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
LOG="$OUT/run.log"
STATUS=0

say() { echo "[run.sh $(date -u +%H:%M:%S)] $* (load average $(cut -d' ' -f1-3 /proc/loadavg))" | tee -a "$LOG" >&2; }

# The load average every 10 s for the whole run, beside the step markers of run.log.
(
    while :; do
        echo "$(date -u +%H:%M:%S) $(cat /proc/loadavg)"
        sleep 10
    done
) >"$OUT/loadavg.log" &
SAMPLER=$!
trap 'kill "$SAMPLER" 2>/dev/null' EXIT

{
    echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "host: $(uname -srm), $(nproc) cores, $(awk '/MemTotal/ {print $2 " kB"}' /proc/meminfo)"
    echo "mbrl: $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null)$(git -C "$ROOT" diff --quiet 2>/dev/null || echo ' (dirty)')"
    echo "rustc: $(rustc -V)"
    echo "python: $("$PYTHON" -V 2>&1) ($PYTHON)"
    echo "criterion arguments: $*"
} >"$OUT/environment.txt"

if [ "${SKIP_RUST:-0}" != 1 ]; then
    say "building the criterion bench"
    cargo bench --manifest-path "$HERE/Cargo.toml" --bench peers --no-run >"$OUT/build.log" 2>&1 ||
        { say "build failed, see build.log"; exit 1; }
    say "criterion: mbrl and the Rust peers"
    START=$(date +%s)
    # stdout: criterion's figures; stderr: the quality lines (and criterion's warnings).
    cargo bench --manifest-path "$HERE/Cargo.toml" --bench peers -- "$@" \
        >"$OUT/criterion.txt" 2>"$OUT/criterion.stderr"
    STATUS=$?
    say "criterion done (exit $STATUS)"
    grep '^quality' "$OUT/criterion.stderr" >"$OUT/quality.txt"
    # The estimates of this run, and a table of them with the ratio peer / mbrl.
    python3 - "$CARGO_TARGET_DIR/criterion" "$OUT" "$START" <<'EOF'
import json, os, shutil, sys
src, out, start = sys.argv[1], sys.argv[2], float(sys.argv[3])
groups = ["mcts_tictactoe", "mcts_connect4", "anneal_rastrigin", "cmaes_rosenbrock", "gp"]
rows = {}
for g in groups:
    for dirpath, _, files in os.walk(os.path.join(src, g)):
        if os.path.basename(dirpath) != "new" or "estimates.json" not in files:
            continue
        if os.path.getmtime(os.path.join(dirpath, "estimates.json")) < start:
            continue  # an earlier run's
        bench = json.load(open(os.path.join(dirpath, "benchmark.json")))
        est = json.load(open(os.path.join(dirpath, "estimates.json")))
        fid = bench["function_id"] if bench.get("value_str") is None else f'{bench["function_id"]}/{bench["value_str"]}'
        parent, _, side = fid.rpartition("/")
        rows[(g, parent, side)] = (est["median"]["point_estimate"], est["mean"]["point_estimate"])
        dest = os.path.join(out, "criterion", os.path.relpath(os.path.dirname(dirpath), src))
        os.makedirs(dest, exist_ok=True)
        for f in ("estimates.json", "benchmark.json", "sample.json"):
            if f in files:
                shutil.copy(os.path.join(dirpath, f), dest)

def fmt(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("us", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"

lines = ["| group | task | side | median | mean | median / mbrl's |", "| --- | --- | --- | --- | --- | --- |"]
for (g, parent, side), (med, mean) in sorted(rows.items(), key=lambda kv: (groups.index(kv[0][0]), kv[0][1], kv[0][2] != "mbrl", kv[0][2])):
    ours = rows.get((g, parent, "mbrl"))
    ratio = f"{med / ours[0]:.2f} x" if ours else "-"
    lines.append(f"| {g} | {parent or '-'} | {side} | {fmt(med)} | {fmt(mean)} | {ratio} |")
open(os.path.join(out, "summary.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
EOF
fi

if [ "${SKIP_PYTHON:-0}" != 1 ]; then
    mkdir -p "$OUT/python"
    "$PYTHON" "$PEERS_PY/env_info.py" >"$OUT/python/env_info.jsonl" 2>&1
    for script in $PYTHON_PEERS; do
        say "python peer $script"
        (cd "$PEERS_PY" && "$PYTHON" "$script") \
            >"$OUT/python/${script%.py}.jsonl" 2>"$OUT/python/${script%.py}.stderr"
        rc=$?
        say "python peer $script done (exit $rc)"
        [ $rc = 0 ] || STATUS=$rc
    done
    # The Python peers kept in this folder: UCT on connect four, dual_annealing to 1e-8.
    for script in mcts_c4_bench.py dual_annealing_to_target.py; do
        say "python peer benches/peers/$script"
        (cd "$PEERS_PY" && "$PYTHON" "$HERE/$script") \
            >"$OUT/python/${script%.py}.txt" 2>"$OUT/python/${script%.py}.stderr"
        rc=$?
        say "python peer $script done (exit $rc)"
        [ $rc = 0 ] || STATUS=$rc
    done
fi
say "all done: $OUT (exit $STATUS)"
exit "$STATUS"
