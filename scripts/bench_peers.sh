#!/usr/bin/env bash
# The MT unit beside OpenSim, MuJoCo and scipy on the same two prescribed-length tasks, in one
# run: makes its own pinned venv (target/peers-venv, from
# benches/peers/requirements.txt), builds the Rust task runner and the MuJoCo C loop, makes
# out/dropjump.csv if missing, runs every contender and writes benches/peers/results.csv,
# results.md and speed_accuracy.png. About 4 min on the project's shared 2-core machine
# (with the venv and the Rust build already there; first time: pip and cargo add minutes).
#   PEERS_PYTHON=python3.11 bash scripts/bench_peers.sh
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
VENV=target/peers-venv
if [ ! -x "$VENV/bin/python" ]; then
    "${PEERS_PYTHON:-python3}" -m venv "$VENV"
fi
# A peer that fails to install is left out here and becomes a "failed" row in the results.
"$VENV/bin/python" -m pip install -q -r benches/peers/requirements.txt \
    || grep -v '^#' benches/peers/requirements.txt | grep . | while read -r pin; do
        "$VENV/bin/python" -m pip install -q "$pin" || echo "bench_peers: $pin did not install" >&2
    done

cargo build --release --example peer_tasks
[ -f out/dropjump.csv ] || cargo run --release -- dropjump --out out
[ -f fmus/MusculotendonUnit.fmu ] || cargo run --release -- package
"$VENV/bin/python" benches/peers/tasks.py

MUJOCO=$("$VENV/bin/python" -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))' 2>/dev/null) || true
if [ -n "$MUJOCO" ]; then
    cc -O2 -o target/peers/mujoco_tasks benches/peers/mujoco_tasks.c -I"$MUJOCO/include" \
        "$MUJOCO"/libmujoco.so.* -Wl,-rpath,"$MUJOCO" -lm \
        || echo "bench_peers: the MuJoCo C loop did not build" >&2
fi

BENCH_PEERS_SETUP_S=$(( $(date +%s) - start )) "$VENV/bin/python" benches/peers/run.py
echo "bench_peers: $(( $(date +%s) - start )) s in all"
