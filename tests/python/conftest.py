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


def _built(path):
    """`path`, or the test fails saying how to build it."""
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo run --release -- package` "
                    f"in {REPO}", pytrace=False)
    return path


def _extracted(path, tmp_path_factory, name):
    unzipdir = fmpy.extract(str(path), unzipdir=str(tmp_path_factory.mktemp(name)))
    return ExtractedFMU(path, unzipdir, fmpy.read_model_description(unzipdir))


def _instances(cls, fmu):
    """A factory of `cls` instances of `fmu`, each freed after the test."""
    made = []

    def make(**kwargs):
        made.append(cls(fmu, **kwargs))
        return made[-1]

    yield make
    for instance in made:
        instance.free()


@pytest.fixture(scope="session")
def fmu_path():
    return _built(FMU_PATH)


@pytest.fixture(scope="session")
def fmu(fmu_path, tmp_path_factory):
    return _extracted(fmu_path, tmp_path_factory, "fmu")


@pytest.fixture
def new_mtu(fmu):
    """Makes MTU instances and frees them after the test."""
    yield from _instances(MTU, fmu)


# --- FootShank.fmu


@pytest.fixture(scope="session")
def footshank_path():
    return _built(FOOT_SHANK_PATH)


@pytest.fixture(scope="session")
def footshank(footshank_path, tmp_path_factory):
    return _extracted(footshank_path, tmp_path_factory, "leg")


@pytest.fixture
def new_leg(footshank):
    """Makes Leg (FootShank) instances and frees them after the test."""
    yield from _instances(Leg, footshank)


# --- DropJump.ssp


@pytest.fixture(scope="session")
def ssp_path():
    return _built(SSP_PATH)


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
