#!/usr/bin/env bash
# The checks on the nightly toolchain (issue 21), run by scripts/test.sh when nightly and
# cargo-fuzz are installed (scripts/setup.sh):
#   1. each cargo-fuzz target of fuzz/ for NIGHTLY_FUZZ_SECONDS (30) under AddressSanitizer,
#      starting from its committed corpus and regressions (new inputs go to a scratch folder);
#   2. Miri over the in-process tests that do not load the shared library (MIRI_TESTS);
#   3. ThreadSanitizer over the many-instances and concurrent-call tests.
#   NIGHTLY_FUZZ_SECONDS=600 bash scripts/nightly_checks.sh     # longer fuzzing
#   NIGHTLY_ONLY=miri bash scripts/nightly_checks.sh             # one of fuzz, miri, tsan
set -euo pipefail
cd "$(dirname "$0")/.."
only=${NIGHTLY_ONLY:-all}
secs=${NIGHTLY_FUZZ_SECONDS:-30}
stamp() { echo "nightly_checks: $1 ($(date -u +%T))"; }

if [ "$only" = all ] || [ "$only" = fuzz ]; then
  (cd fuzz && cargo +nightly fuzz build -O -s address >/dev/null 2>&1 \
    || cargo +nightly fuzz build -O -s address)
  for t in fmi2_cs fmi2_me fmi3_cs fmi3_me fmu_state; do
    case $t in fmi2_*) dict=fmi2 ;; fmi3_*) dict=fmi3 ;; *) dict=fmu_state ;; esac
    scratch=$(mktemp -d)
    mkdir -p "fuzz/artifacts/$t"
    stamp "fuzzing $t for ${secs}s"
    # The committed inputs first (each must pass), then new ones into the scratch folder.
    log=fuzz/artifacts/$t/last-run.log
    regressions=(); [ -d "fuzz/regressions/$t" ] && regressions=("regressions/$t")
    if ! (cd fuzz && cargo +nightly fuzz run -O -s address "$t" "$scratch" "corpus/$t" \
      "${regressions[@]}" -- -max_total_time="$secs" -dict="dict/$dict.dict" \
      -rss_limit_mb=4096 -artifact_prefix="artifacts/$t/" -print_final_stats=1) >"$log" 2>&1; then
      tail -n 40 "$log"
      echo "nightly_checks: $t found a failure: see fuzz/artifacts/$t/" >&2
      exit 1
    fi
    grep -E '^#[0-9]+[[:space:]]+DONE|^stat::number_of_executed_units' "$log" || true
    rm -rf "$scratch"
  done
fi

# Miri: the test support's own tests and the in-process tests of the layer and the ABI that
# run without the shared library, child processes or files, and in minutes: the registries,
# stale handles and states, both loggers calling back into their own instance, a state call's
# logger calling state functions, the refusals after a discard, model-exchange states.
# (tests/fmu_state.rs and tests/fmi3_state.rs pass their first minutes but take more than 10
# each.) Floats are made deterministic: the tests compare bits, and Miri otherwise perturbs
# transcendental functions on purpose.
MIRI_TESTS=${MIRI_TESTS:-"miri_abi after_discard unusual_call_sequences model_exchange_states"}
if [ "$only" = all ] || [ "$only" = miri ]; then
  stamp "Miri: dropjump-testkit and tests/${MIRI_TESTS// /, tests/}"
  # Permissive provenance: component handles are integers the ABI turns into pointers.
  export MIRIFLAGS="${MIRIFLAGS:--Zmiri-permissive-provenance -Zmiri-deterministic-floats}"
  cargo +nightly miri test -q -p dropjump-testkit --lib
  cargo +nightly miri test -q -p dropjump-fmu $(printf -- '--test %s ' $MIRI_TESTS)
  # The ABI test again under tree borrows.
  MIRIFLAGS="$MIRIFLAGS -Zmiri-tree-borrows" cargo +nightly miri test -q -p dropjump-fmu --test miri_abi
fi

# ThreadSanitizer: a standard library built with it too (-Zbuild-std), its own target folder.
# The library's thread tests, built as dropjump-testkit's (its Cargo.toml says why): about
# 2 min cold instead of 9 with the library's dev-dependencies.
if [ "$only" = all ] || [ "$only" = tsan ]; then
  stamp "ThreadSanitizer: many_instances, fmi3_many_instances, concurrent_calls, thread_states"
  RUSTFLAGS="-Zsanitizer=thread" TSAN_OPTIONS="halt_on_error=1" \
    cargo +nightly test -q -Zbuild-std --target x86_64-unknown-linux-gnu \
    --target-dir target/tsan --release -p dropjump-testkit \
    --test tsan_many_instances --test tsan_fmi3_many_instances \
    --test tsan_concurrent_calls --test tsan_thread_states
fi
stamp done
