"""win64 beside linux64: every FMU (and so the SSP) carries binaries/win64/<id>.dll, built from the
same sources as its linux64 library; the DLL exports every FMI 2.0 co-simulation function under
its plain name and imports only DLLs that every Windows 10 and later has; and the drop jump run
through the two DLLs by a Windows master under wine matches the same master's run through the
two .so files natively to 1e-9° in every angle.

The master is tests/win64/dropjump_master.c (the Rust master's recipe, plain C), compiled with gcc
for Linux and with x86_64-w64-mingw32-gcc for Windows. Wine runs in its own prefix,
target/wine-prefix, with WINEDEBUG=-all and a timeout. Wine 8 lacks bcryptprimitives.dll, from
which Rust's standard library imports ProcessPrng (every Windows 10+ has it), so that prefix gets a
test-only stand-in built from tests/win64/bcryptprimitives.c; it is never packed into an FMU.

`bash scripts/setup.sh` installs what this needs (gcc-mingw-w64-x86-64, wine64, the Rust target
x86_64-pc-windows-gnu). Nothing here is skipped: a missing tool fails the test, so CI fails
without win64.
"""

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from conftest import FMU_PATH, FOOT_SHANK_PATH, REPO, SSP_PATH, packaged_fmus

MINGW_GCC = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"
WIN64_BUILD = REPO / "target" / "x86_64-pc-windows-gnu" / "release" / "dropjump_fmu.dll"
LINUX64_BUILD = REPO / "target" / "release" / "libdropjump_fmu.so"
MASTER_SOURCE = REPO / "tests" / "win64" / "dropjump_master.c"
STAND_IN_SOURCE = REPO / "tests" / "win64" / "bcryptprimitives.c"
WINE_PREFIX = REPO / "target" / "wine-prefix"
WINE_TIMEOUT_S = 120

# FMI 2.0 §2.1 and §4.2: every function a co-simulation FMU exports.
FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
# FMI 2.0 §3.2: the functions a model-exchange FMU exports besides the common ones.
FMI2_ME_FUNCTIONS = {
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates",
    "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
}
# FMI 3.0 §2.3, §3.2, §4.2, §5.2 (fmi3FunctionTypes.h): every function of the standard.
FMI3_FUNCTIONS = set("""
    fmi3GetVersion fmi3SetDebugLogging fmi3InstantiateModelExchange fmi3InstantiateCoSimulation
    fmi3InstantiateScheduledExecution fmi3FreeInstance fmi3EnterInitializationMode
    fmi3ExitInitializationMode fmi3EnterEventMode fmi3Terminate fmi3Reset
    fmi3GetFloat32 fmi3GetFloat64 fmi3GetInt8 fmi3GetUInt8 fmi3GetInt16 fmi3GetUInt16
    fmi3GetInt32 fmi3GetUInt32 fmi3GetInt64 fmi3GetUInt64 fmi3GetBoolean fmi3GetString
    fmi3GetBinary fmi3GetClock fmi3SetFloat32 fmi3SetFloat64 fmi3SetInt8 fmi3SetUInt8
    fmi3SetInt16 fmi3SetUInt16 fmi3SetInt32 fmi3SetUInt32 fmi3SetInt64 fmi3SetUInt64
    fmi3SetBoolean fmi3SetString fmi3SetBinary fmi3SetClock
    fmi3GetNumberOfVariableDependencies fmi3GetVariableDependencies
    fmi3GetFMUState fmi3SetFMUState fmi3FreeFMUState fmi3SerializedFMUStateSize
    fmi3SerializeFMUState fmi3DeserializeFMUState fmi3GetDirectionalDerivative
    fmi3GetAdjointDerivative fmi3EnterConfigurationMode fmi3ExitConfigurationMode
    fmi3GetIntervalDecimal fmi3GetIntervalFraction fmi3GetShiftDecimal fmi3GetShiftFraction
    fmi3SetIntervalDecimal fmi3SetIntervalFraction fmi3SetShiftDecimal fmi3SetShiftFraction
    fmi3EvaluateDiscreteStates fmi3UpdateDiscreteStates fmi3EnterContinuousTimeMode
    fmi3CompletedIntegratorStep fmi3SetTime fmi3SetContinuousStates
    fmi3GetContinuousStateDerivatives fmi3GetEventIndicators fmi3GetContinuousStates
    fmi3GetNominalsOfContinuousStates fmi3GetNumberOfEventIndicators
    fmi3GetNumberOfContinuousStates fmi3EnterStepMode fmi3GetOutputDerivatives fmi3DoStep
    fmi3ActivateModelPartition
""".split())
STANDARD_FUNCTIONS = FMI2_CS_FUNCTIONS | FMI2_ME_FUNCTIONS | FMI3_FUNCTIONS

# DLLs of Windows itself, present on every Windows 10 and later (api-ms-win-core-* are its API
# sets). A runtime of the compiler (libgcc_s, libwinpthread, libstdc++) would have to ship
# beside the DLL, and no master looks for it there.
WINDOWS_DLLS = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll",
                "advapi32.dll", "bcrypt.dll", "bcryptprimitives.dll"}
COMPILER_RUNTIMES = ("libgcc", "libwinpthread", "libstdc++")

# Columns the master prints after t: leg outputs (rad), then the muscle's F_MT.
ANGLES = ("theta1", "theta2", "footAngle", "ankleAngle")
TOLERANCE_DEG = 1e-9


def need_tool(name):
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is not installed: run `bash scripts/setup.sh`", pytrace=False)
    return path


def wine():
    for candidate in ("wine64", "wine", "/usr/lib/wine/wine64"):
        path = shutil.which(candidate)
        if path:
            return path
    pytest.fail("wine64 is not installed: run `bash scripts/setup.sh`", pytrace=False)


def binaries(path):
    """{platform: bytes} of binaries/<platform>/<modelIdentifier>.<ext> in the FMU at path."""
    identifier = fmpy.read_model_description(str(path)).coSimulation.modelIdentifier
    found = {}
    with zipfile.ZipFile(path) as z:
        for platform, ext in (("linux64", "so"), ("win64", "dll")):
            name = f"binaries/{platform}/{identifier}.{ext}"
            if name in z.namelist():
                found[platform] = z.read(name)
    return found


def test_every_fmu_carries_the_current_linux64_and_win64_builds(tmp_path):
    for path in (FMU_PATH, FOOT_SHANK_PATH, SSP_PATH):
        assert path.is_file(), f"{path}: run `cargo run --release -- package`"
    archives = {label: path for label, (path, fmi) in packaged_fmus(tmp_path).items() if fmi == 2}
    assert len(archives) == 4
    for label, path in archives.items():
        found = binaries(path)
        assert set(found) == {"linux64", "win64"}, f"{label} carries {sorted(found)}"
        assert found["win64"] == WIN64_BUILD.read_bytes(), f"{label}: win64 is not the current build"
        assert found["linux64"] == LINUX64_BUILD.read_bytes(), \
            f"{label}: linux64 is not the current build"


def objdump(dll):
    return subprocess.run([need_tool(MINGW_OBJDUMP), "-p", str(dll)], check=True,
                          capture_output=True, text=True).stdout


def test_dll_exports_every_fmi_function_and_imports_only_windows_dlls(measured):
    text = objdump(WIN64_BUILD)
    exports = set(re.findall(r"^\s*\[\s*\d+\]\s+(\w+)\s*$", text, re.M))
    assert STANDARD_FUNCTIONS <= exports, f"missing exports: {STANDARD_FUNCTIONS - exports}"
    assert exports == STANDARD_FUNCTIONS, \
        f"exports beyond FMI 2.0 and 3.0: {exports - STANDARD_FUNCTIONS}"
    imports = [name.lower() for name in re.findall(r"DLL Name: (\S+)", text)]
    assert "kernel32.dll" in imports
    for name in imports:
        assert not name.startswith(COMPILER_RUNTIMES), f"the DLL needs the compiler runtime {name}"
        assert name in WINDOWS_DLLS or name.startswith("api-ms-win-core-"), \
            f"the DLL imports {name}, which is not a DLL of Windows 10"
    measured(f"win64 DLL: {len(exports)} exports, imports {', '.join(sorted(imports))}")


def build_masters(tmp_path):
    """(linux executable, windows executable) of the C master."""
    linux = tmp_path / "dropjump_master"
    windows = tmp_path / "dropjump_master.exe"
    flags = ["-O2", "-Wall", "-Wextra", "-Werror"]
    subprocess.run([need_tool("gcc"), *flags, "-o", str(linux), str(MASTER_SOURCE), "-ldl"],
                   check=True)
    # Standard C printf (17 digits exact), and no compiler runtime DLL beside the master.
    subprocess.run([need_tool(MINGW_GCC), *flags, "-D__USE_MINGW_ANSI_STDIO=1", "-static",
                    "-o", str(windows), str(MASTER_SOURCE)], check=True)
    return linux, windows


def wine_environment():
    """The environment of this test's own wine prefix, made on first use, with the stand-in
    bcryptprimitives.dll in its system32."""
    env = dict(os.environ, WINEPREFIX=str(WINE_PREFIX), WINEDEBUG="-all", WINEDLLOVERRIDES="")
    env.pop("DISPLAY", None)
    system32 = WINE_PREFIX / "drive_c" / "windows" / "system32"
    if not system32.is_dir():
        subprocess.run([wine(), "wineboot", "-i"], env=env, check=True, timeout=300,
                       capture_output=True)
    assert system32.is_dir(), f"wineboot did not make {system32}"
    stand_in = system32 / "bcryptprimitives.dll"
    subprocess.run([need_tool(MINGW_GCC), "-O2", "-Wall", "-Werror", "-shared", "-o",
                    str(stand_in), str(STAND_IN_SOURCE)], check=True)
    return env


def master_arguments(leg_lib, muscle_lib, leg_md, muscle_md, step, steps):
    leg = {v.name: v.valueReference for v in leg_md.modelVariables}
    muscle = {v.name: v.valueReference for v in muscle_md.modelVariables}
    values = [leg_lib, leg_md.guid, muscle_lib, muscle_md.guid, repr(step), str(steps),
              leg["l_MT"], leg["v_MT"], leg["F_MT"], muscle["l_MT"], muscle["F_MT"],
              *(leg[name] for name in ANGLES)]
    return [str(v) for v in values]


def parse(stdout):
    rows = np.array([[float(x) for x in line.split()] for line in stdout.splitlines()])
    assert rows.shape[1] == 2 + len(ANGLES)
    return rows


def test_drop_jump_under_wine_matches_linux64_to_1e_9_degrees(tmp_path, measured):
    step, steps = 1e-4, 2200
    linux_master, windows_master = build_masters(tmp_path)
    leg_md = fmpy.read_model_description(str(FOOT_SHANK_PATH))
    muscle_md = fmpy.read_model_description(str(FMU_PATH))

    linux_dir, windows_dir = tmp_path / "linux64", tmp_path / "win64"
    for d in (linux_dir, windows_dir):
        d.mkdir()
    for fmu in (FOOT_SHANK_PATH, FMU_PATH):
        found = binaries(fmu)
        identifier = fmu.stem
        (linux_dir / f"{identifier}.so").write_bytes(found["linux64"])
        (windows_dir / f"{identifier}.dll").write_bytes(found["win64"])
    shutil.copy(windows_master, windows_dir)

    native = subprocess.run(
        [str(linux_master), *master_arguments(linux_dir / "FootShank.so",
                                              linux_dir / "MusculotendonUnit.so",
                                              leg_md, muscle_md, step, steps)],
        check=True, capture_output=True, text=True, timeout=60)
    env = wine_environment()
    try:
        # Plain file names: Windows looks for the DLLs in the master's own folder first.
        emulated = subprocess.run(
            [wine(), "dropjump_master.exe",
             *master_arguments("FootShank.dll", "MusculotendonUnit.dll", leg_md, muscle_md,
                               step, steps)],
            cwd=windows_dir, env=env, capture_output=True, text=True, timeout=WINE_TIMEOUT_S)
    finally:
        wineserver = Path(wine()).with_name("wineserver")
        if wineserver.exists():
            subprocess.run([str(wineserver), "-k"], env=env, timeout=30)
    assert emulated.returncode == 0, f"under wine: {emulated.stderr}"

    linux, windows = parse(native.stdout), parse(emulated.stdout)
    assert linux.shape == windows.shape == (steps + 1, 2 + len(ANGLES))
    assert np.array_equal(linux[:, 0], windows[:, 0])
    angles = slice(1, 1 + len(ANGLES))
    difference = np.abs(np.degrees(linux[:, angles] - windows[:, angles]))
    force = np.abs(linux[:, -1] - windows[:, -1])
    foot = np.degrees(linux[:, 1 + ANGLES.index("footAngle")])
    low = int(np.argmin(foot))
    measured(f"win64 under wine vs linux64, {steps} steps of {step:g} s: largest |Δ angle| = "
             f"{difference.max():.3g}° ({', '.join(f'{n} {d:.3g}°' for n, d in zip(ANGLES, difference.max(axis=0)))}), "
             f"largest |Δ F_MT| = {force.max():.3g} N; identical rows: "
             f"{int(np.all(linux == windows, axis=1).sum())} of {steps + 1}")
    assert difference.max() <= TOLERANCE_DEG
    # The run is the drop jump of the thesis (Figure 18: lowest 7.8°/-9.7° near 0.085 s).
    ankle = np.degrees(linux[:, 1 + ANGLES.index("ankleAngle")])
    assert linux[low, 0] == pytest.approx(0.0852, abs=1e-4)
    assert (round(foot[low], 2), round(ankle[low], 2)) == (7.76, -9.70)
    assert (round(foot[-1], 2), round(ankle[-1], 2)) == (19.71, 5.93)
