"""Hostile callers through fmpy and raw ctypes, one process per case (hostile_cases.py): a
crash (segfault, abort) is that case's failure, not the end of the run.

The cases: every function of a set in every FMI 2.0 state it is forbidden in, NULL arguments,
unknown value references and a wrong GUID, for both FMUs. The exhaustive C-ABI suite is the
Rust one (tests/hostile.rs); this one loads the packaged FMUs as a master does.
"""

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

import hostile_cases

HERE = Path(__file__).resolve().parent
CASES = hostile_cases.cases()


@pytest.fixture(scope="session")
def results(fmu_path, footshank_path):
    """Runs every case in its own process, four at a time; {case: (returncode, stderr)}."""
    def one(case):
        p = subprocess.run([sys.executable, str(HERE / "hostile_cases.py"), case,
                            str(fmu_path), str(footshank_path)],
                           cwd=HERE, capture_output=True, text=True, timeout=120)
        return case, (p.returncode, p.stderr)

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(pool.map(one, CASES))


@pytest.mark.parametrize("case", CASES)
def test_hostile_case_in_its_own_process(results, case):
    code, stderr = results[case]
    if code < 0:
        pytest.fail(f"{case}: the process died of signal {-code}\n{stderr}")
    assert code == 0, f"{case}:\n{stderr[-3000:]}"
