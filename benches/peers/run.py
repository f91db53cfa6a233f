"""Runs every contender on both tasks, each in its own process, and writes results.csv,
results.md and speed_accuracy.png in benches/peers/ (see scripts/bench_peers.sh).

A contender that cannot be imported, raises or dies becomes a row saying so; the rest runs.
"""

import csv
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tasks  # noqa: E402

HERE = Path(__file__).resolve().parent
LOGS = tasks.WORK / "logs"
CONTENDERS = [  # (module, the rows' contender names if it fails before writing any, timeout s)
    ("fmu_peer", ["MusculotendonUnit, Rust via C ABI", "MusculotendonUnit, fmpy 0.3.32",
                  "bare floor: the same equations, explicit Euler, plain Rust"], 300),
    ("mujoco_peer", ["MuJoCo muscle (C loop)", "MuJoCo muscle (Python loop)"], 300),
    ("scipy_peer", ["scipy solve_ivp (this model)"], 300),
    ("opensim_peer", ["OpenSim Millard2012EquilibriumMuscle",
                      "OpenSim DeGrooteFregly2016Muscle"], 420),
]
BASELINE = ("MusculotendonUnit, Rust via C ABI", "h = 0.0001 s, tol 1e-08")
FLOOR = "bare floor: the same equations, explicit Euler, plain Rust"
# Issue 23: MuJoCo's C step over this MT unit's, per task.
MUJOCO_TARGET = {"dropjump": 2, "random": 4}
FIELDS = ["task", "contender", "method", "setting", "reference", "steps", "timed_span_s",
          "repeats", "wall_median_s", "wall_min_s", "us_per_step", "sim_s_per_wall_s",
          "project_speedup", "error", "rhs_evaluations", "failure"]


def run_contender(module, names, timeout):
    out = tasks.WORK / f"{module}.json"
    out.unlink(missing_ok=True)
    start = time.perf_counter()
    with open(LOGS / f"{module}.log", "w") as log:
        try:
            done = subprocess.run([sys.executable, str(HERE / f"{module}.py"), str(out)],
                                  stdout=log, stderr=subprocess.STDOUT, timeout=timeout,
                                  cwd=tasks.WORK)  # OpenSim writes opensim.log where it runs
            reason = f"exit status {done.returncode}" if done.returncode else None
        except subprocess.TimeoutExpired:
            reason = f"did not finish in {timeout} s"
    elapsed = time.perf_counter() - start
    if out.exists():
        rows = json.loads(out.read_text())
    else:
        lines = (LOGS / f"{module}.log").read_text().strip().splitlines()
        last = lines[-1] if lines else ""
        rows = [{"contender": n, "task": t, "failure": f"{reason}: {last}"[:300]}
                for n in names for t in tasks.TASKS]
    print(f"{module}: {len(rows)} rows in {elapsed:.0f} s"
          + (f" ({reason})" if reason else ""), flush=True)
    return rows


def derive(rows):
    durations = {name: tasks.Task(name).duration for name in tasks.TASKS}
    speed = {}
    for r in rows:
        if r.get("wall_median_s"):
            span = r.get("timed_span_s") or durations[r["task"]]
            r["sim_s_per_wall_s"] = span / r["wall_median_s"]
            if r.get("steps"):
                r["us_per_step"] = r["wall_median_s"] / r["steps"] * 1e6
            if (r["contender"], r["setting"]) == BASELINE:
                speed[r["task"]] = r["sim_s_per_wall_s"]
    for r in rows:
        if r.get("sim_s_per_wall_s") and r["task"] in speed:
            r["project_speedup"] = speed[r["task"]] / r["sim_s_per_wall_s"]
    return rows


def versions():
    code = ("import importlib, json, sys\nout = {'python': sys.version.split()[0]}\n"
            "for m in ('opensim', 'mujoco', 'scipy', 'numpy', 'fmpy', 'matplotlib'):\n"
            "    try:\n        mod = importlib.import_module(m)\n"
            "        out[m] = getattr(mod, '__version__', None) or mod.GetVersion()\n"
            "    except Exception as e:\n        out[m] = f'not importable: {e}'\n"
            "print(json.dumps(out))")
    found = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                      text=True).stdout)
    found["rustc"] = subprocess.run(["rustc", "--version"], capture_output=True,
                                    text=True).stdout.strip()
    return found


def machine():
    model = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
                  if line.startswith("model name")), platform.processor())
    return f"{model}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}"


def cross_model():
    """Each model's reference force against this project's reference, informative only."""
    refs = {
        "this project's equations in scipy (LSODA 1e-12)": "scipy_{t}_LSODA_1e-12.csv",
        "OpenSim Millard2012EquilibriumMuscle":
            "opensim_Millard2012EquilibriumMuscle_{t}_RungeKuttaMerson_reference.csv",
        "OpenSim DeGrooteFregly2016Muscle":
            "opensim_DeGrooteFregly2016Muscle_{t}_RungeKuttaMerson_reference.csv",
        "MuJoCo muscle (rigid tendon)": "mujoco_{t}_reference.csv",
    }
    out = []
    for t in tasks.TASKS:
        own = tasks.WORK / "traces" / f"rust_{t}_1e-05_1e-12.csv"
        if not own.exists():
            continue
        base = np.loadtxt(own, delimiter=",", skiprows=1)[:, 1]
        out.append((t, "MusculotendonUnit (h = 1e-5 s, tol 1e-12)", float(base.max()),
                    float(base.mean()), 0.0))
        for name, pattern in refs.items():
            path = tasks.WORK / "traces" / pattern.format(t=t)
            if path.exists():
                other = np.loadtxt(path, delimiter=",", skiprows=1)[:, 1]
                out.append((t, name, float(other.max()), float(other.mean()),
                            tasks.relative_error(other, base)))
    return out


def fmt(x, digits=3):
    if x is None or x == "":
        return ""
    if x == float("inf"):
        return "non-finite F (diverged)"
    if not isinstance(x, str) and digits < 3 and x >= 10:  # a speed-up: 164, not 1.6e+02
        return f"{x:.0f}"
    if isinstance(x, str):
        return x
    return f"{x:.{digits}g}"


def row_of(rows, task, contender, setting):
    return next((r for r in rows if r["task"] == task and r["contender"] == contender
                 and r.get("setting") == setting and r.get("wall_median_s")), None)


def short(ratio, target):
    return "" if ratio >= target else f": short by a factor {target / ratio:.1f}"


def targets(rows):
    """The three speed targets, each per task: (text, met)."""
    lines = []
    for t in tasks.TASKS:
        ours = row_of(rows, t, *BASELINE)
        if not ours:
            lines.append((f"{t}: no timing of this project's run", False))
            continue
        millard = row_of(rows, t, "OpenSim Millard2012EquilibriumMuscle", "h = 0.0001 s")
        if millard and millard.get("method") == "RungeKutta2":
            ratio = ours["sim_s_per_wall_s"] / millard["sim_s_per_wall_s"]
            acc = ours["error"] <= millard["error"]
            lines.append((f"{t}: MT step vs OpenSim Millard RungeKutta2 at fixed 1e-4 s: "
                          f"{ratio:.0f}× (target ≥ 50×{short(ratio, 50)}), error {ours['error']:.2g} vs "
                          f"{millard['error']:.2g} ({'equal or better' if acc else 'worse'})",
                          ratio >= 50 and acc))
        else:
            lines.append((f"{t}: OpenSim Millard RungeKutta2 at 1e-4 s not measured (see its "
                          "row)", False))
        mj = row_of(rows, t, "MuJoCo muscle (C loop)", "h = 0.0001 s")
        goal = MUJOCO_TARGET[t]
        if mj:
            ratio = mj["us_per_step"] / ours["us_per_step"]
            lines.append((f"{t}: MT step vs MuJoCo's muscle per step (both from compiled "
                          f"loops, h = 1e-4 s): {ours['us_per_step']:.2f} µs vs "
                          f"{mj['us_per_step']:.2f} µs, {ratio:.1f}× (target ≥ {goal}×{short(ratio, goal)}); "
                          f"error {ours['error']:.2g} vs {mj['error']:.2g} (MuJoCo's rigid-tendon "
                          "muscle has no state to integrate: its error is rounding)",
                          ratio >= goal))
        else:
            lines.append((f"{t}: MuJoCo's C loop not measured (see its row)", False))
        bare = row_of(rows, t, FLOOR, "h = 0.0001 s")
        if bare:
            lines.append((f"{t}: the bare floor (explicit Euler, plain Rust, no FMI) "
                          f"{bare['us_per_step']:.3f} µs a step, error {bare['error']:.2g}: "
                          f"this MT unit's step is {ours['us_per_step'] / bare['us_per_step']:.1f}× it "
                          "(no target: the limit the ratios above are read against)", True))
    sp = row_of(rows, "dropjump", "scipy solve_ivp (this model)", "rtol = atol = 1e-08")
    ours = row_of(rows, "dropjump", *BASELINE)
    if sp and ours and sp["method"] == "RK45":
        ratio = ours["sim_s_per_wall_s"] / sp["sim_s_per_wall_s"]
        lines.append((f"dropjump: Rust vs scipy RK45 (rtol = atol = 1e-8): {ratio:.0f}× "
                      f"(target ≥ 100×{short(ratio, 100)}), error {ours['error']:.2g} vs {sp['error']:.2g}",
                      ratio >= 100))
    return lines


SUMMARY = [  # (contender, setting, label)
    ("MusculotendonUnit, Rust via C ABI", "h = 0.0001 s, tol 1e-08",
     "**this MT unit**, Rust through the C ABI, h = 1e-4 s"),
    ("MusculotendonUnit, fmpy 0.3.32", "h = 0.0001 s, tol 1e-08",
     "the same FMU through fmpy (a Python loop), h = 1e-4 s"),
    ("OpenSim Millard2012EquilibriumMuscle", "h = 0.0001 s", "OpenSim Millard, RungeKutta2 fixed 1e-4 s"),
    ("OpenSim Millard2012EquilibriumMuscle", "accuracy 1e-06", "OpenSim Millard, RungeKuttaMerson 1e-6"),
    ("OpenSim DeGrooteFregly2016Muscle", "h = 0.0001 s", "OpenSim DeGroote–Fregly, RungeKutta2 fixed 1e-4 s"),
    ("OpenSim DeGrooteFregly2016Muscle", "accuracy 1e-06", "OpenSim DeGroote–Fregly, RungeKuttaMerson 1e-6"),
    ("MuJoCo muscle (C loop)", "h = 0.0001 s", "MuJoCo muscle (rigid tendon), mj_step from C, 1e-4 s"),
    ("MuJoCo muscle (Python loop)", "h = 0.0001 s", "MuJoCo muscle (rigid tendon), mj_step from Python, 1e-4 s"),
    ("scipy solve_ivp (this model)", "rtol = atol = 1e-08", "this model in scipy, RK45 1e-8"),
    (FLOOR, "h = 0.0001 s", "the bare floor: the same equations, explicit Euler in plain Rust, 1e-4 s"),
]


SETUP = """
Every contender gets F_iso = 7000 N, l_Mopt = 0.08 m, l_T0 = 0.22 m, pennation 0, the task's
length, its rate and the activation (no activation dynamics anywhere), and starts from its
own isometric equilibrium at t = 0. Details in each module's docstring.

- **This MT unit** (`examples/peer_tasks.rs`): the rlib's exported C functions, as a master
  calls them; each step `fmi2DoStep`, `fmi2GetReal` (F_MT), `fmi2SetReal` (l_MT, activation),
  `fmi2SetRealInputDerivatives` (the length's rate). A timed run is instantiation to
  `fmi2FreeInstance`. **fmpy**: the packaged `fmus/MusculotendonUnit.fmu`, the same calls
  from Python (`FMU2Slave`, which loads and unloads the library each run).
- **OpenSim 4.6** (`opensim_peer.py`): a slider joint whose coordinate is the MT length,
  prescribed as a SimmSpline through the task's samples; the muscle's path runs from ground
  to the slider's body. Millard2012EquilibriumMuscle and DeGrooteFregly2016Muscle (explicit
  tendon compliance) with elastic tendons whose strain at F_iso is set to 3 % as in this
  project's tendon (OpenSim's default 4.9 %); all other curves and properties are OpenSim's
  defaults (Millard: fibre damping 0.1, which sets the active force-length minimum to 0,
  v_max 10 l_opt/s, minimum activation 0.01). `ignore_activation_dynamics` makes the
  activation the control of a PrescribedController (piecewise constant; each switch 1 ns
  late, so the value at the switch time is the one before, as at the FMU's communication
  point). Start: `equilibrateMuscles`. Fixed steps via `setIntegratorFixedStepSize` (the
  Manager offers no RungeKutta4: RungeKutta2, RungeKutta3, ExplicitEuler), adaptive via
  `setIntegratorAccuracy` with steps ≤ 1 ms. A timed run is `Manager.initialize` and one
  `integrate`, states not recorded.
- **MuJoCo 4.0.1** (`mujoco_peer.py`, `mujoco_tasks.c`): a slide joint equal to the MT
  length, a fixed tendon on it and a `general` actuator with MuJoCo's muscle gain and bias,
  `dyntype="none"` (the control is the activation). **Rigid tendon**: lengthrange =
  l_T0 + (0.75, 1.05) · l_Mopt, so the fibre length is (l_MT − l_T0) / l_Mopt; vmax = 2
  l_Mopt/s (this model's fastest shortening), MuJoCo's own curves otherwise (lmin 0.5, lmax
  1.6, fpmax 1.3, fvmax 1.2); contacts and constraints (there are none) disabled. Each step
  sets qpos, qvel and ctrl and calls `mj_step`, from C (compiled against the wheel's
  libmujoco; a timed run is `mj_resetData` and the steps) or from Python.
- **scipy** (`scipy_peer.py`): `tests/python/mtu_reference.py`, the independent Python model
  the FMU is tested against, integrated by `solve_ivp`, restarted at each activation switch;
  on the random task steps ≤ 1 ms (longer trial stages leave the model's domain there).
"""


def summary(rows):
    """The README's table: one line per contender at its usual setting, both tasks."""
    out = ["| contender | drop jump: sim. s / wall s | × | error | random 10 s: sim. s / wall s "
           "| × | error |", "|---|---:|---:|---:|---:|---:|---:|"]
    for contender, setting, label in SUMMARY:
        cells = []
        for t in tasks.TASKS:
            r = next((r for r in rows if r["task"] == t and r["contender"] == contender
                      and r.get("setting") == setting), None)
            if r is None:
                cells += ["", "", ""]
            elif r.get("failure"):
                cells += ["failed", "", r["failure"][:80]]
            else:
                cells += [fmt(r.get("sim_s_per_wall_s")), fmt(r.get("project_speedup"), 2),
                          fmt(r.get("error"), 2)]
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return out


def instructions(command, functions, steps):
    """Callgrind's inclusive instructions per step of each named function, or None."""
    out = tasks.WORK / "callgrind.out"
    try:
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        *command], capture_output=True, timeout=120, check=True)
        text = subprocess.run(["callgrind_annotate", "--inclusive=yes", str(out)],
                              capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    found = {}
    for line in text.splitlines():
        parts = line.split()
        for name in functions:
            if len(parts) >= 3 and parts[-2].endswith(f":{name}") and name not in found:
                found[name] = int(parts[0].replace(",", "")) / steps
    return found


def where_time_goes():
    """Instructions per step of this project's loop and MuJoCo's, on the drop jump."""
    task = str(tasks.WORK / "dropjump.csv")
    ours = instructions([str(tasks.ROOT / "target/release/examples/peer_tasks"), task,
                         "--step", "1e-4", "--repeat", "1"],
                        ["fmi2DoStep", "fmi2SetReal", "fmi2GetReal",
                         "fmi2SetRealInputDerivatives"], 2200)
    theirs = instructions([str(tasks.WORK / "mujoco_tasks"), str(tasks.WORK / "muscle.xml"),
                           task, "--step", "1e-4", "--repeat", "1"],
                          ["mj_step", "mj_fwdPosition", "mj_fwdVelocity", "mj_fwdActuation",
                           "mj_fwdAcceleration", "mj_EulerSkip"], 2201)
    if not ours or not theirs:
        return ["(valgrind not available: no instruction counts)"]
    return [
        "Instructions per step on the drop jump at h = 1e-4 s (callgrind, inclusive): this "
        "project's loop " + ", ".join(f"{k} {v:.0f}" for k, v in ours.items())
        + f" (total {sum(ours.values()):.0f}); MuJoCo " + ", ".join(
            f"{k} {v:.0f}" for k, v in theirs.items()) + " (mj_step includes the others)."]


def markdown(rows, info, cross, run_seconds, notes):
    out = [
        "# The MT unit beside its peers: results",
        "",
        f"Measured {info['date']} by `scripts/bench_peers.sh` in one run of {run_seconds:.0f} s "
        f"on {info['machine']} (shared with other work: each time is the median of the "
        "stated repeats, and a neighbour's load moves it by tens of per cent; the load average "
        f"was {info['load_start']} at the start and {info['load_end']} at the end).",
        "",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in info["versions"].items()) + ".",
        "",
        "Tasks (`benches/peers/tasks.py`): **dropjump** — the coupled drop jump's l_MT(t) "
        "(0.22 s, from `out/dropjump.csv`) at activation 1; **random** — 10 s of a smooth random "
        "length (six sines, seed 14, within 5 mm of 0.3028 m) with the activation stepping "
        "between 1 and 0.2 (14 switches). Every contender gets the same length (cubic Hermite "
        "through samples every 1e-4 s), its rate and the activation.",
        "",
        "**Error** = max |F(t_k) − F_ref(t_k)| / max |F_ref| over t_k = 0, 1 ms, 2 ms, …, "
        "where F_ref is *the same model* on the same task at a tight setting (this project: "
        "h = 1e-5 s, inner tolerance 1e-12; OpenSim: RungeKuttaMerson at accuracy 1e-10, or "
        "1e-9 where that fails, as the table says; "
        "scipy: LSODA at rtol = atol = 1e-12; MuJoCo: mj_forward at each t_k). The models "
        "differ, so this measures how well each one solves its own equations; how far apart "
        "the models are is the separate table below, not an error. **×** = how many times "
        "faster this project's MT unit (Rust through the C ABI, h = 1e-4 s, tolerance 1e-8) "
        "runs the same task. OpenSim's and scipy's 10 s runs are timed on their first 1 s "
        "(`timed span`; 3+ repeats), their error on one whole run.",
        "",
    ]
    out += ["## Summary (the README's table)", ""] + summary(rows) + [""]
    out += ["## The contenders", ""] + SETUP.strip().splitlines() + [""]
    for t in tasks.TASKS:
        out += [f"## {t}", "",
                "| contender | method | setting | steps | timed span [s] | wall [ms] | µs/step "
                "| simulated s per wall s | × | error | repeats |",
                "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in rows:
            if r["task"] != t:
                continue
            if r.get("failure"):
                out.append(f"| {r['contender']} | {r.get('method', '')} | {r.get('setting', '')}"
                           f" | | | | | | | failed: {r['failure']} | |")
                continue
            if r.get("reference"):
                out.append(f"| {r['contender']} | {r['method']} | {r['setting']} | | | | | | | "
                           "reference | |")
                continue
            wall = r.get("wall_median_s")
            out.append(
                f"| {r['contender']} | {r['method']} | {r['setting']} | {r.get('steps') or ''} | "
                f"{fmt(r.get('timed_span_s'))} | {fmt(wall * 1e3 if wall else None)} | "
                f"{fmt(r.get('us_per_step'))} | {fmt(r.get('sim_s_per_wall_s'))} | "
                f"{fmt(r.get('project_speedup'), 2)} | {fmt(r.get('error'), 2)} | "
                f"{r.get('repeats', '')} |")
        out.append("")
    out += ["## The models side by side (informative, not an error)", "",
            "Each model's reference run against this project's reference on the same task: "
            "different curves, tendons and (MuJoCo) a rigid tendon give different forces.", "",
            "| task | model | peak F [N] | mean F [N] | max \\|F − F_this\\| / max F_this |",
            "|---|---|---:|---:|---:|"]
    for t, name, peak, mean, diff in cross:
        out.append(f"| {t} | {name} | {peak:.0f} | {mean:.0f} | {diff:.2g} |")
    out += ["", "## Targets", ""]
    for text, met in targets(rows):
        out.append(f"- {'met' if met else '**missed**'}: {text}")
    out += ["", "## Where the time goes", ""] + notes
    notes_file = HERE / "NOTES.md"
    if notes_file.exists():
        out += [""] + notes_file.read_text().strip().splitlines()
    out.append("")
    return "\n".join(out)


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tasks.TASKS), figsize=(13, 5.5))
    names = sorted({r["contender"] for r in rows})
    style = {n: (m, f"C{i}") for i, (n, m) in enumerate(zip(names, "os^vD<>ph*"))}
    short_method = {"RungeKutta2": "RK2 ", "RungeKutta3": "RK3 ", "ExplicitEuler": "Euler ",
                    "RungeKuttaMerson": "RKM ", "CPodes": "CPodes ", "RK45": "RK45 ",
                    "LSODA": "LSODA "}
    floor = 1e-16
    for ax, t in zip(axes, tasks.TASKS):
        for name, (marker, color) in style.items():
            pts = [(max(r["error"], floor), r["sim_s_per_wall_s"],
                    short_method.get(r.get("method"), "") + r["setting"]) for r in rows
                   if r["task"] == t and r["contender"] == name and r.get("sim_s_per_wall_s")
                   and r.get("error") is not None and np.isfinite(r["error"])]
            if not pts:
                continue
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], marker=marker, color=color,
                       label=name)
            for x, y, label in pts:
                ax.annotate(label.replace("rtol = atol = ", "").replace("accuracy ", "")
                            .replace(", tol 1e-08", "").replace(" s", ""), (x, y), fontsize=6,
                            xytext=(3, 3), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("error against the model's own reference (max |ΔF| / max F; "
                      "1e-16 = rounding)", fontsize=8)
        ax.set_ylabel("simulated seconds per wall second")
        ax.set_title(f"{t} task")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def write(rows, info, notes, run_seconds):
    with open(HERE / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    try:
        plot(rows, HERE / "speed_accuracy.png")
    except Exception as e:
        print(f"no figure: {type(e).__name__}: {e}")
    (HERE / "results.md").write_text(markdown(rows, info, cross_model(), run_seconds, notes))


def main():
    if sys.argv[1:] == ["--render"]:  # the last run's tables and figure again, not measured anew
        saved = json.loads((tasks.WORK / "run.json").read_text())
        write(saved["rows"], saved["info"], saved["notes"], saved["run_seconds"])
        return
    start = time.perf_counter()
    LOGS.mkdir(parents=True, exist_ok=True)
    (tasks.WORK / "traces").mkdir(parents=True, exist_ok=True)
    info = {"date": datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), "machine": machine(),
            "versions": versions(),
            "load_start": " ".join(open("/proc/loadavg").read().split()[:3])}
    rows = []
    for module, names, timeout in CONTENDERS:
        rows += run_contender(module, names, timeout)
    rows = derive(rows)
    info["load_end"] = " ".join(open("/proc/loadavg").read().split()[:3])
    notes = where_time_goes()
    run_seconds = time.perf_counter() - start + float(os.environ.get("BENCH_PEERS_SETUP_S", 0))
    (tasks.WORK / "run.json").write_text(json.dumps(
        {"rows": rows, "info": info, "notes": notes, "run_seconds": run_seconds}))
    write(rows, info, notes, run_seconds)
    print(f"wrote {HERE / 'results.csv'}, results.md, speed_accuracy.png "
          f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
