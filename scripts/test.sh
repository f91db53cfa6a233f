#!/usr/bin/env bash
# Every test: Rust unit and integration tests, then the Python suite against the packaged FMUs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release
cargo run --release -q -- package
cargo test --release
.venv/bin/python -m pytest tests/python -q
