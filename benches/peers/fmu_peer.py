"""This project's MusculotendonUnit on the peers tasks: from Rust through the C ABI of the rlib
(examples/peer_tasks.rs) and the packaged fmus/MusculotendonUnit.fmu through fmpy, and the
bare floor the FMU's step is read against (`peer_tasks --floor`: one explicit Euler step of
the same equations per communication step, in plain Rust, no FMI, no error control).

Both set l_MT, its rate (fmi2SetRealInputDerivatives) and the activation at every
communication point and read F_MT after every fmi2DoStep. The reference is the same FMU at
h = 1e-5 s with its inner tolerance at 1e-12. A timed fmpy run is FMU2Slave (which loads the
library) through freeInstance (which unloads it), with every call made from Python.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tasks  # noqa: E402

RUST = tasks.ROOT / "target" / "release" / "examples" / "peer_tasks"
FMU = tasks.ROOT / "fmus" / "MusculotendonUnit.fmu"
REFERENCE = (1e-5, 1e-12)
RUST_RUNS = [(1e-4, 1e-8), (2e-4, 1e-8), (5e-4, 1e-8), (1e-3, 1e-8), (1e-4, 1e-6)]
FMPY_RUNS = [(1e-4, 1e-8), (1e-3, 1e-8)]
FLOOR = "bare floor: the same equations, explicit Euler, plain Rust"


def rust(task, h, tol, repeat, floor=False):
    kind = "floor" if floor else "rust"
    trace = tasks.WORK / "traces" / f"{kind}_{task.name}_{h:g}_{tol:g}.csv"
    done = subprocess.run([str(RUST), str(tasks.WORK / f"{task.name}.csv"), "--step", f"{h:g}",
                           "--tolerance", f"{tol:g}", "--repeat", str(repeat), "--out",
                           str(trace)] + (["--floor"] if floor else []),
                          capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip() or f"exit {done.returncode}")
    return json.loads(done.stdout), np.loadtxt(trace, delimiter=",", skiprows=1)[:, 1]


def timed_row(row, task, h, tol, reference, floor=False):
    """`row` with the Rust runner's timing and error on `task`, or its failure."""
    try:
        timing, force = rust(task, h, tol, repeat=9 if task.duration < 1 else 5, floor=floor)
        row.update(steps=timing["steps"], wall_median_s=timing["median_s"],
                   wall_min_s=timing["min_s"], repeats=timing["repeats"],
                   error=tasks.relative_error(force, reference))
    except Exception as e:
        row["failure"] = f"{type(e).__name__}: {e}"
    return row


def fmpy_runner(task, h, tol):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    description = read_model_description(str(FMU))
    unzipped = extract(str(FMU))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    n = int(round(task.duration / h))
    times = np.arange(n + 1) * h
    length = task.length(times).tolist()
    rate = task.rate(times).tolist()
    activation = task.activation(times).tolist()
    force = np.empty(n + 1)
    inputs, l_vr, f_vr = [vr["l_MT"], vr["activation"]], [vr["l_MT"]], [vr["F_MT"]]

    def run():
        fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                        modelIdentifier=description.coSimulation.modelIdentifier,
                        instanceName="peers")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["tolerance"]], [tol])
        fmu.setReal(inputs, [length[0], activation[0]])
        fmu.setRealInputDerivatives(l_vr, [1], [rate[0]])
        fmu.exitInitializationMode()
        force[0] = fmu.getReal(f_vr)[0]
        for k in range(n):
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            force[k + 1] = fmu.getReal(f_vr)[0]
            fmu.setReal(inputs, [length[k + 1], activation[k + 1]])
            fmu.setRealInputDerivatives(l_vr, [1], [rate[k + 1]])
        fmu.terminate()
        fmu.freeInstance()

    return run, times, force


def main():
    (tasks.WORK / "traces").mkdir(parents=True, exist_ok=True)
    out = []
    for name in sys.argv[2:] or tasks.TASKS:
        task = tasks.Task(name)
        reference = None
        row = {"contender": "MusculotendonUnit, Rust via C ABI", "task": name,
               "method": "fmi2DoStep", "setting": f"h = {REFERENCE[0]:g} s, tol {REFERENCE[1]:g}",
               "reference": True}
        try:
            _, reference = rust(task, *REFERENCE, repeat=1)
            row["error"] = 0.0
        except Exception as e:
            row["failure"] = f"{type(e).__name__}: {e}"
        out.append(row)
        for h, tol in RUST_RUNS:
            out.append(timed_row({"contender": "MusculotendonUnit, Rust via C ABI", "task": name,
                                  "method": "fmi2DoStep", "setting": f"h = {h:g} s, tol {tol:g}"},
                                 task, h, tol, reference))
        # The bare floor: the same equations, one explicit Euler step each, no FMI.
        out.append(timed_row({"contender": FLOOR, "task": name, "method": "explicit Euler",
                              "setting": "h = 0.0001 s"}, task, 1e-4, 1e-8, reference, floor=True))
        for h, tol in FMPY_RUNS:
            row = {"contender": "MusculotendonUnit, fmpy 0.3.32", "task": name,
                   "method": "fmi2DoStep", "setting": f"h = {h:g} s, tol {tol:g}"}
            try:
                run, times, force = fmpy_runner(task, h, tol)
                median, fastest, repeats = tasks.timed(run, budget=2.0)
                row.update(steps=len(times) - 1, wall_median_s=median, wall_min_s=fastest,
                           repeats=repeats, error=tasks.relative_error(
                               tasks.on_grid(times, force, task.grid()), reference))
            except Exception as e:
                row["failure"] = f"{type(e).__name__}: {e}"
            out.append(row)
        for row in out:
            if row["task"] == name:
                print(json.dumps(row), flush=True)
    Path(sys.argv[1]).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
