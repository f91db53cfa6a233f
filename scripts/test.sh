#!/usr/bin/env bash
# Every test: formatting and lints, the Rust unit and integration tests of every workspace
# member, then the Python suite against the packaged FMUs, the docs' commands, the fuzzer for
# a fixed budget and the memory check at the full counts (about 1 min).
#   FUZZ_SECONDS=600 bash scripts/test.sh                     # a longer fuzzing budget
#   MEMCHECK_CYCLES=2000 MEMCHECK_STEPS=200000 bash scripts/test.sh   # a quicker memory check
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo fmt --all --check
cargo clippy --workspace --all-targets -q -- -D warnings
cargo build --release
cargo run --release -q -- package
# Includes tests/hostile.rs (one process per case), state replay, many instances, extreme use
# and the replay of the fuzz corpus.
cargo test --release
.venv/bin/python -m pytest tests/python -q
python3 scripts/doc_commands.py
cargo run --release -q --example fuzz_calls -- --seconds "${FUZZ_SECONDS:-60}"
bash scripts/memcheck.sh "${MEMCHECK_CYCLES:-10000}" "${MEMCHECK_STEPS:-1000000}"
# --- Fuzzing, Miri and ThreadSanitizer (issue 21) ---------------------------------------------
# Each cargo-fuzz target for NIGHTLY_FUZZ_SECONDS (30) under AddressSanitizer, the Miri subset,
# the ThreadSanitizer run of the many-instances tests (about 10 min; see fuzz/README.md).
if cargo +nightly --version >/dev/null 2>&1 && command -v cargo-fuzz >/dev/null; then
  bash scripts/nightly_checks.sh
else
  echo "test.sh: no nightly toolchain or cargo-fuzz: fuzz targets, Miri and TSan skipped" >&2
fi
# --- end of issue 21's block -------------------------------------------------------------------
