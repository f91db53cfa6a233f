#!/usr/bin/env bash
# Installs what the build and the tests need on a fresh Debian machine with Rust and Python:
# libclang (bindgen in fmi-sys), the DejaVu font (figure text), libatomic (libcosimpy's libcosimc),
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
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
if [ ! -x .venv/bin/python ] || ! cmp -s tests/python/requirements.txt .venv/requirements.txt; then
  rm -rf .venv  # a venv left half-made by a failed run is made anew
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
  cp tests/python/requirements.txt .venv/requirements.txt
fi
