"""Fixtures for the MusculotendonUnit and FootShank FMU tests.

Run from the repository root, after `cargo run --release -- package`:

    python -m pytest tests/python

The figures the tests measure (differences to the reference, between step sizes) are printed
by the tests and collected in a "measured" section at the end of the run.
"""

from dataclasses import dataclass
from pathlib import Path

import fmpy
import pytest

from leg_master import Leg
from master import MTU

REPO = Path(__file__).resolve().parents[2]
FMU_PATH = REPO / "fmus" / "MusculotendonUnit.fmu"
FOOT_SHANK_PATH = REPO / "fmus" / "FootShank.fmu"
SSP_PATH = REPO / "fmus" / "DropJump.ssp"

_MEASURED = []


@dataclass(frozen=True)
class ExtractedFMU:
    path: Path
    unzipdir: str
    model_description: object


@pytest.fixture(scope="session")
def fmu_path():
    if not FMU_PATH.is_file():
        pytest.fail(f"{FMU_PATH} does not exist: build it with `cargo run --release -- package` "
                    f"in {REPO}", pytrace=False)
    return FMU_PATH


@pytest.fixture(scope="session")
def fmu(fmu_path, tmp_path_factory):
    unzipdir = fmpy.extract(str(fmu_path), unzipdir=str(tmp_path_factory.mktemp("fmu")))
    return ExtractedFMU(fmu_path, unzipdir, fmpy.read_model_description(unzipdir))


@pytest.fixture
def new_mtu(fmu):
    """Makes MTU instances and frees them after the test."""
    made = []

    def make(**kwargs):
        made.append(MTU(fmu, **kwargs))
        return made[-1]

    yield make
    for mtu in made:
        mtu.free()


# --- FootShank.fmu


@pytest.fixture(scope="session")
def footshank_path():
    if not FOOT_SHANK_PATH.is_file():
        pytest.fail(f"{FOOT_SHANK_PATH} does not exist: build it with `cargo run --release -- "
                    f"package` in {REPO}", pytrace=False)
    return FOOT_SHANK_PATH


@pytest.fixture(scope="session")
def footshank(footshank_path, tmp_path_factory):
    unzipdir = fmpy.extract(str(footshank_path), unzipdir=str(tmp_path_factory.mktemp("leg")))
    return ExtractedFMU(footshank_path, unzipdir, fmpy.read_model_description(unzipdir))


@pytest.fixture
def new_leg(footshank):
    """Makes Leg (FootShank) instances and frees them after the test."""
    made = []

    def make(**kwargs):
        made.append(Leg(footshank, **kwargs))
        return made[-1]

    yield make
    for leg in made:
        leg.free()


# --- DropJump.ssp


@pytest.fixture(scope="session")
def ssp_path():
    if not SSP_PATH.is_file():
        pytest.fail(f"{SSP_PATH} does not exist: build it with `cargo run --release -- package` "
                    f"in {REPO}", pytrace=False)
    return SSP_PATH


@pytest.fixture
def measured(request):
    """Records a figure worth quoting: printed now and listed again at the end of the run."""

    def record(text):
        print(text)
        _MEASURED.append(f"{request.node.name}: {text}")

    return record


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "initialization_rule: the MT unit starts at the equilibrium of the first real l_MT it is "
        "given, whether the master sets it in initialization mode or only after exit "
        "(test_master_initialization.py)")


def pytest_terminal_summary(terminalreporter):
    if _MEASURED:
        terminalreporter.section("measured")
        for line in _MEASURED:
            terminalreporter.write_line(line)


# --- FMUs of "another vendor": pythonfmu exports of the Python reference models


VENDOR_DIR = Path(__file__).resolve().parent / "vendor"


@pytest.fixture(scope="session")
def vendor_fmus(tmp_path_factory):
    """{"leg": ExtractedFMU, "muscle": ExtractedFMU}: FootShankPy.fmu and MusculotendonUnitPy.fmu,
    built with pythonfmu from tests/python/vendor/*.py and the reference models they import."""
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("vendor")
    here = Path(__file__).resolve().parent
    built = {}
    for key, script, model in (("leg", "FootShankPy.py", "leg_reference.py"),
                               ("muscle", "MusculotendonUnitPy.py", "mtu_reference.py")):
        path = FmuBuilder.build_FMU(VENDOR_DIR / script, dest=out, project_files=[here / model])
        unzipdir = fmpy.extract(str(path), unzipdir=str(tmp_path_factory.mktemp(key)))
        built[key] = ExtractedFMU(Path(path), unzipdir, fmpy.read_model_description(unzipdir))
    return built
