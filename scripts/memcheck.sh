#!/usr/bin/env bash
# Memory under long use: CYCLES instantiate/free cycles and STEPS steps of each FMU through the
# C ABI (examples/memcheck.rs), first natively with a VmRSS-growth limit, then under valgrind
# with --leak-check=full: any leak or memory error fails.
#
#   bash scripts/memcheck.sh                 # the full counts: 10000 cycles, 1000000 steps
#   bash scripts/memcheck.sh 2000 200000     # quicker (the full counts take about 1 min under valgrind)
set -euo pipefail
cd "$(dirname "$0")/.."
cycles=${1:-10000}
steps=${2:-1000000}
if ! command -v valgrind >/dev/null; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq valgrind >/dev/null
fi
cargo build --release -q --example memcheck
exe=target/release/examples/memcheck
# VmRSS may not grow after the first tenth of each phase (the full counts, natively, take ~6 s).
"$exe" 10000 1000000 --max-rss-growth-kb 256
valgrind -q --leak-check=full --show-leak-kinds=definite,indirect,possible \
  --errors-for-leak-kinds=definite,indirect,possible --error-exitcode=1 \
  "$exe" "$cycles" "$steps"
echo "memcheck: valgrind found no leak and no memory error in $cycles cycles and $steps steps"
