#!/usr/bin/env bash
# Installs what the build and the tests need on a fresh Debian machine with Rust and Python:
# libclang (bindgen in fmi-sys), the DejaVu font (figure text), libatomic (libcosimpy's libcosimc),
# the win64 toolchain (Rust's x86_64-pc-windows-gnu target and mingw-w64's linker), wine64 (the
# Windows run of the drop jump in tests/python/test_win64.py), the aarch64 Linux toolchain
# (Rust's target, Debian's cross gcc and glibc) and qemu-user (its run in test_aarch64_linux.py),
# the macOS toolchain (Rust's two apple-darwin targets, LLVM's ld64.lld from lld; zig, whose
# libSystem stub it links against, comes with the venv) and llvm (llvm-objdump, test_macos.py),
# a Python venv with pinned packages.
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
# bindgen needs libclang and clang's own headers (stddef.h), both in libclang-dev.
[ -n "$(ls /usr/lib/llvm-*/lib/libclang*.so* 2>/dev/null)" ] \
  && [ -n "$(ls /usr/lib/llvm-*/lib/clang/*/include/stddef.h 2>/dev/null)" ] || need+=(libclang-dev)
# Debian's own python3 makes venvs only with python3-venv (ensurepip).
python3 -c 'import ensurepip' 2>/dev/null || need+=(python3-venv)
[ -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || need+=(fonts-dejavu-core)
/sbin/ldconfig -p 2>/dev/null | grep -q 'libatomic\.so\.1 ' || need+=(libatomic1)
# The win64 tools without their recommendations (wine's would add 32-bit wine, fonts, ...).
bare=()
command -v x86_64-w64-mingw32-gcc >/dev/null || bare+=(gcc-mingw-w64-x86-64)
# Debian's wine64 has no /usr/bin/wine64 without the wine package; its loader is here.
command -v wine64 >/dev/null || [ -x /usr/lib/wine/wine64 ] || bare+=(wine64)
# aarch64 Linux: the cross linker, the AArch64 glibc it links against and qemu runs with.
command -v aarch64-linux-gnu-gcc >/dev/null || bare+=(gcc-aarch64-linux-gnu)
[ -f /usr/aarch64-linux-gnu/lib/libc.so ] || bare+=(libc6-dev-arm64-cross)
command -v qemu-aarch64 >/dev/null || bare+=(qemu-user)
# macOS: Debian installs ld64.lld with LLVM's major version (ld64.lld-14).
[ -n "$(compgen -c ld64.lld)" ] || bare+=(lld)
command -v llvm-objdump >/dev/null || bare+=(llvm)
if [ $((${#need[@]} + ${#bare[@]})) -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  [ ${#need[@]} -eq 0 ] || DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
  [ ${#bare[@]} -eq 0 ] || DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${bare[@]}" >/dev/null
fi
# rustfmt and clippy, which scripts/test.sh runs first.
cargo fmt --version >/dev/null 2>&1 && cargo clippy --version >/dev/null 2>&1 \
  || rustup component add rustfmt clippy
# The standard library of each cross build (the linkers are above).
for target in x86_64-pc-windows-gnu aarch64-unknown-linux-gnu x86_64-apple-darwin aarch64-apple-darwin; do
  libdir=$(rustc --print target-libdir --target "$target" 2>/dev/null || true)
  ls "$libdir"/libstd-* >/dev/null 2>&1 || rustup target add "$target"
done
if [ ! -x .venv/bin/python ] || ! cmp -s tests/python/requirements.txt .venv/requirements.txt; then
  rm -rf .venv  # a venv left half-made by a failed run is made anew
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
  cp tests/python/requirements.txt .venv/requirements.txt
fi
# --- Fuzzing, Miri and ThreadSanitizer (issue 21; scripts/nightly_checks.sh) -----------------
# The nightly toolchain with miri and rust-src (Miri's and -Zbuild-std's standard library), and
# cargo-fuzz from crates.io. Where nightly cannot be installed, say so: test.sh then skips
# those checks and says so too.
if ! rustup run nightly rustc --version >/dev/null 2>&1; then
  rustup toolchain install nightly --profile minimal -c miri,rust-src >/dev/null 2>&1 \
    || echo "setup.sh: the nightly toolchain cannot be installed here" >&2
fi
if rustup run nightly rustc --version >/dev/null 2>&1; then
  installed=$(rustup component list --toolchain nightly --installed)
  for c in miri rust-src; do
    grep -q "^$c" <<<"$installed" || rustup component add --toolchain nightly "$c"
  done
  command -v cargo-fuzz >/dev/null || cargo +nightly install -q cargo-fuzz --locked --version 0.13.2
fi
# --- end of issue 21's block -------------------------------------------------------------------
