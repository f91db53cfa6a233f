#!/usr/bin/env bash
# The main job: build both FMUs into fmus/ and run the thesis' drop jump into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release
cargo run --release -- package
cargo run --release -- dropjump --out out "$@"
