"""aarch64 Linux beside linux64: every FMU (and so the SSP) carries binaries/aarch64-linux/<id>.so,
the current aarch64-unknown-linux-gnu build; it is a position-independent AArch64 ELF library
that exports exactly what the linux64 library exports and needs nothing but glibc and libgcc_s;
and the drop jump run through the two aarch64 libraries by the win64 test's C master, built with
aarch64-linux-gnu-gcc and run under qemu-user, matches the same master's native linux64 run to
1e-9° in every angle.

qemu-aarch64 is called directly with `-L /usr/aarch64-linux-gnu` (Debian's libc6-arm64-cross:
the dynamic loader, glibc, libgcc_s), so no binfmt registration is needed. The master is
compiled with -ffp-contract=off on both sides: GCC may fuse a*b+c into one fused multiply-add on
AArch64 by default (x86-64 without -mfma has no such instruction), which could make the
master's own interpolation round differently (here it did not: with contraction too every row
was equal), and the comparison is of the libraries; Rust never contracts.

`bash scripts/setup.sh` installs what this needs (gcc-aarch64-linux-gnu, libc6-dev-arm64-cross,
qemu-user, the Rust target aarch64-unknown-linux-gnu). Nothing here is skipped: a missing tool
fails the test, so CI fails without aarch64 Linux.
"""

import re
import struct
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from conftest import FMU_PATH, FMU3_PATH, FOOT_SHANK_PATH, FOOT_SHANK3_PATH, REPO, SSP_PATH, packaged_fmus
from test_win64 import (ANGLES, MASTER_SOURCE, STANDARD_FUNCTIONS, TOLERANCE_DEG,
                        master_arguments, need_tool, parse)

AARCH64_BUILD = REPO / "target" / "aarch64-unknown-linux-gnu" / "release" / "libdropjump_fmu.so"
LINUX64_BUILD = REPO / "target" / "release" / "libdropjump_fmu.so"
CROSS_GCC = "aarch64-linux-gnu-gcc"
QEMU = "qemu-aarch64"
SYSROOT = Path("/usr/aarch64-linux-gnu")
QEMU_TIMEOUT_S = 300

# ELF (System V gABI): e_machine of AArch64 and x86-64, e_type of a shared object.
EM_AARCH64, EM_X86_64, ET_DYN = 183, 62, 3
# What the library may need at run time: glibc and GCC's unwinder, which every glibc system has.
SYSTEM_LIBRARIES = {"libc.so.6", "libm.so.6", "libgcc_s.so.1", "libpthread.so.0", "libdl.so.2",
                    "ld-linux-aarch64.so.1"}


def packed(path, platform):
    """The bytes of binaries/<platform>/<modelIdentifier>.so in the FMU at path."""
    identifier = Path(path).stem
    with zipfile.ZipFile(path) as z:
        return z.read(f"binaries/{platform}/{identifier}.so")


def test_every_fmu_carries_the_current_aarch64_linux_build(tmp_path):
    for path in (FMU_PATH, FOOT_SHANK_PATH, FMU3_PATH, FOOT_SHANK3_PATH, SSP_PATH):
        assert path.is_file(), f"{path}: run `cargo run --release -- package`"
    archives = packaged_fmus(tmp_path)
    assert len(archives) == 6
    for label, (path, _) in archives.items():
        with zipfile.ZipFile(path) as z:
            folders = {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")}
        assert "aarch64-linux" in folders, f"{label} carries {sorted(folders)}"
        assert packed(path, "aarch64-linux") == AARCH64_BUILD.read_bytes(), \
            f"{label}: aarch64-linux is not the current build"


def elf_header(data):
    """(class, byte order, e_type, e_machine) of an ELF file, from its first 20 bytes."""
    assert data[:4] == b"\x7fELF", "not an ELF file"
    e_type, e_machine = struct.unpack_from("<HH", data, 16)
    return data[4], data[5], e_type, e_machine


def dynamic_exports(library):
    """Names of the defined symbols in the dynamic symbol table (what dlsym finds)."""
    out = subprocess.run([need_tool("nm"), "-D", "--defined-only", str(library)], check=True,
                         capture_output=True, text=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def test_library_is_aarch64_elf_exporting_exactly_what_linux64_exports(measured):
    data = AARCH64_BUILD.read_bytes()
    # 64-bit, little-endian, a shared object (position-independent), for AArch64.
    assert elf_header(data) == (2, 1, ET_DYN, EM_AARCH64)
    assert elf_header(LINUX64_BUILD.read_bytes())[3] == EM_X86_64
    exports = dynamic_exports(AARCH64_BUILD)
    assert exports == dynamic_exports(LINUX64_BUILD)
    assert exports == STANDARD_FUNCTIONS, f"beyond FMI: {exports - STANDARD_FUNCTIONS}, " \
        f"missing: {STANDARD_FUNCTIONS - exports}"
    readelf = need_tool("aarch64-linux-gnu-readelf")
    dynamic = subprocess.run([readelf, "-d", str(AARCH64_BUILD)], check=True,
                             capture_output=True, text=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dynamic))
    assert needed and needed <= SYSTEM_LIBRARIES, f"needs {needed - SYSTEM_LIBRARIES}"
    assert "TEXTREL" not in dynamic, "text relocations: not position-independent code"
    sections = subprocess.run([readelf, "-S", "-W", str(AARCH64_BUILD)], check=True,
                              capture_output=True, text=True).stdout
    assert ".symtab" not in sections, "not stripped"
    versions = subprocess.run([readelf, "-V", "-W", str(AARCH64_BUILD)], check=True,
                              capture_output=True, text=True).stdout
    glibc = sorted({tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_([\d.]+)", versions)})
    measured(f"aarch64-linux library: {len(data)} bytes, {len(exports)} exports, needs "
             f"{', '.join(sorted(needed))}; newest glibc symbol version "
             f"{'.'.join(map(str, glibc[-1]))}")


def build_masters(tmp_path):
    """(linux64 executable, aarch64 executable) of the C master, both without contraction."""
    native = tmp_path / "dropjump_master"
    arm = tmp_path / "dropjump_master.aarch64"
    flags = ["-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off"]
    subprocess.run([need_tool("gcc"), *flags, "-o", str(native), str(MASTER_SOURCE), "-ldl"],
                   check=True)
    subprocess.run([need_tool(CROSS_GCC), *flags, "-o", str(arm), str(MASTER_SOURCE), "-ldl"],
                   check=True)
    assert elf_header(arm.read_bytes())[3] == EM_AARCH64
    return native, arm


def test_drop_jump_under_qemu_matches_linux64_to_1e_9_degrees(tmp_path, measured):
    step, steps = 1e-4, 2200
    native_master, arm_master = build_masters(tmp_path)
    qemu = need_tool(QEMU)
    assert (SYSROOT / "lib" / "ld-linux-aarch64.so.1").exists(), \
        f"{SYSROOT} has no AArch64 glibc: run `bash scripts/setup.sh` (libc6-arm64-cross)"
    leg_md = fmpy.read_model_description(str(FOOT_SHANK_PATH))
    muscle_md = fmpy.read_model_description(str(FMU_PATH))

    runs = {}
    for platform in ("linux64", "aarch64-linux"):
        folder = tmp_path / platform
        folder.mkdir()
        for fmu in (FOOT_SHANK_PATH, FMU_PATH):
            (folder / f"{fmu.stem}.so").write_bytes(packed(fmu, platform))
        arguments = master_arguments(folder / "FootShank.so", folder / "MusculotendonUnit.so",
                                     leg_md, muscle_md, step, steps)
        command = [str(native_master)] if platform == "linux64" else \
            [qemu, "-L", str(SYSROOT), str(arm_master)]
        run = subprocess.run([*command, *arguments], capture_output=True, text=True,
                             timeout=QEMU_TIMEOUT_S)
        assert run.returncode == 0, f"{platform}: {run.stderr}"
        runs[platform] = parse(run.stdout)

    linux, arm = runs["linux64"], runs["aarch64-linux"]
    assert linux.shape == arm.shape == (steps + 1, 2 + len(ANGLES))
    assert np.array_equal(linux[:, 0], arm[:, 0])
    angles = slice(1, 1 + len(ANGLES))
    difference = np.abs(np.degrees(linux[:, angles] - arm[:, angles]))
    force = np.abs(linux[:, -1] - arm[:, -1])
    identical = int(np.all(linux == arm, axis=1).sum())
    measured(f"aarch64-linux under qemu vs linux64, {steps} steps of {step:g} s: largest "
             f"|Δ angle| = {difference.max():.3g}° "
             f"({', '.join(f'{n} {d:.3g}°' for n, d in zip(ANGLES, difference.max(axis=0)))}), "
             f"largest |Δ F_MT| = {force.max():.3g} N; identical rows: {identical} of {steps + 1}")
    assert difference.max() <= TOLERANCE_DEG
    # The run is the drop jump of the thesis (Figure 18: lowest 7.8°/-9.7° near 0.085 s).
    foot = np.degrees(arm[:, 1 + ANGLES.index("footAngle")])
    ankle = np.degrees(arm[:, 1 + ANGLES.index("ankleAngle")])
    low = int(np.argmin(foot))
    assert arm[low, 0] == pytest.approx(0.0852, abs=1e-4)
    assert (round(foot[low], 2), round(ankle[low], 2)) == (7.76, -9.70)
    assert (round(foot[-1], 2), round(ankle[-1], 2)) == (19.71, 5.93)
