#!/usr/bin/env bash
# The main job: build both FMUs into fmus/ and run the thesis' drop jump into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release
# dropjump packages fmus/*.fmu and fmus/DropJump.ssp from this build before it runs.
cargo run --release -- dropjump --out out "$@"
