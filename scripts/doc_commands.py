#!/usr/bin/env python3
"""Every command the docs show is run: here, or by CI elsewhere, or it is listed as too long.

The docs are README.md, docs/*.md and benches/README.md. A shell block is a fenced block marked
sh, bash, shell or console; each of its lines is one command (a trailing backslash continues it,
`#` starts a comment). A command in ELSEWHERE is run by another step of CI, and the file named
there must contain the line that runs it; a command in TOO_LONG is not run by CI, for the reason
given; a script in COMPOSED is not a step of CI, but each command in it is. Every other
command runs here, from the repository root under bash, one after the other,
and must exit 0, or the status a trailing `# expect exit N` names, within TIMEOUT_S. A python
block whose first line is `# <path>` must be an excerpt of that file (a `...` line skips lines);
every other python block runs as a script under .venv/bin/python, unless PYTHON_NOT_RUN names
its first line with the reason. Every relative link must lead to a file.

    python3 scripts/doc_commands.py          # from scripts/test.sh, after pytest

The release build and fmus/ must be made (scripts/test.sh does both first); the commands write
only under out/ and fmus/, as the docs say.
"""

import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md")), REPO / "benches" / "README.md"]
SHELL = {"sh", "bash", "shell", "console"}
TIMEOUT_S = 300

# command: (the file of CI that runs it, the line there that does)
PYTEST = ("scripts/test.sh", ".venv/bin/python -m pytest tests/python -q")
ELSEWHERE = {
    "bash scripts/test.sh": ("scripts/test.sh", "python3 scripts/doc_commands.py"),
    ".venv/bin/python -m pytest tests/python/test_dropjump_fmpy.py -q": PYTEST,
    ".venv/bin/python -m pytest tests/python/test_win64.py -q": PYTEST,
    ".venv/bin/python -m pytest tests/python/test_aarch64_linux.py -q": PYTEST,
    ".venv/bin/python -m pytest tests/python/test_macos.py -q": PYTEST,
    "cargo run --release -q --example fuzz_calls -- --seconds 60":
        ("scripts/test.sh", 'cargo run --release -q --example fuzz_calls -- --seconds "${FUZZ_SECONDS:-60}"'),
    "bash scripts/memcheck.sh 10000 1000000":
        ("scripts/test.sh", 'bash scripts/memcheck.sh "${MEMCHECK_CYCLES:-10000}" "${MEMCHECK_STEPS:-1000000}"'),
}
# A script that is not itself a step of CI: each of its commands must be a line of
# scripts/test.sh or a command run here (its arguments "$@" aside).
COMPOSED = {"bash scripts/main.sh": "scripts/main.sh"}

TOO_LONG = {
    "bash scripts/bench.sh": "the criterion benchmarks: minutes, and timings need a quiet machine",
    "bash scripts/bench_peers.sh": "OpenSim, MuJoCo and scipy in their own venv: about 3 min, "
                                   "more with the installs",
    ".venv/bin/python benches/dask_sensitivity.py": "a timing (430 drop jumps on 1 and 2 workers, "
                                                    "about 25 s) that needs a quiet machine; "
                                                    "test_dask_study.py checks the study",
    "FUZZ_SECONDS=600 bash scripts/test.sh": "every test with 10 min of fuzzing",
    ".venv/bin/python benches/optimal_control.py": "a timing of the full collocation solve "
                                                    "(2-20 s for each Jacobian) that needs a quiet "
                                                    "machine; test_optimal_control.py checks "
                                                    "the study at N = 12",
}

PYTHON_NOT_RUN = {
    "from OMSimulator import SSP": "OMSimulator does not install on this machine",
}

EXPECT = re.compile(r"#\s*expect exit (\d+)\s*$")


def normalized(command):
    """The command without comments and with uniform spacing, to compare with the lists."""
    return shlex.join(shlex.split(command, comments=True))


def blocks(path):
    """(first line number, info string, [lines]) of every fenced block of a Markdown file."""
    found, current = [], None
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        fence = re.match(r"^\s*```\s*(\S*)", line)
        if current is None and fence:
            current = (number + 1, fence.group(1).lower(), [])
        elif current is not None and fence:
            found.append(current)
            current = None
        elif current is not None:
            current[2].append(line)
    if current is not None:
        sys.exit(f"{path.relative_to(REPO)}:{current[0] - 1}: a fenced block is not closed")
    return found


def commands(first, lines):
    """(line number, command) of a shell block, continuation lines joined."""
    out, pending, start = [], "", first
    for number, line in enumerate(lines, start=first):
        if not pending:
            start = number
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        command = (pending + line).strip()
        pending = ""
        if command and not command.startswith("#"):
            out.append((start, command))
    return out


def check_excerpt(where, lines):
    """A python block headed `# <path>` must be that file's lines, in order, `...` for a gap."""
    source = (REPO / lines[0][1:].strip()).read_text(encoding="utf-8").splitlines()
    segments, segment = [], []
    for line in lines[1:] + ["..."]:
        if line.strip() == "...":
            segments.append(segment)
            segment = []
        else:
            segment.append(line)
    at = 0
    for segment in filter(None, segments):
        starts = [i for i in range(at, len(source) - len(segment) + 1)
                  if source[i:i + len(segment)] == segment]
        if not starts:
            return f"{where}: not an excerpt of {lines[0][1:].strip()}: {segment[0]!r} ..."
        at = starts[0] + len(segment)
    return None


def label(command):
    return "python block" if "\n" in command else command


def main():
    failures, to_run, seen, composed = [], [], set(), []
    for path in DOCS:
        for target in re.findall(r"\]\(([^)#:\s]+)[^)]*\)", path.read_text(encoding="utf-8")):
            if not (path.parent / target).exists():
                failures.append(f"{path.relative_to(REPO)}: the link {target} leads nowhere")
        for first, info, lines in blocks(path):
            where = f"{path.relative_to(REPO)}:{first}"
            if info == "python" and lines and re.match(r"^# \S+\.py$", lines[0]) \
                    and (REPO / lines[0][2:]).is_file():
                problem = check_excerpt(where, lines)
                if problem:
                    failures.append(problem)
                else:
                    print(f"excerpt   {where}: {lines[0][2:]}")
            elif info == "python" and lines:
                if lines[0].strip() in PYTHON_NOT_RUN:
                    print(f"not run   {where}: python block ({PYTHON_NOT_RUN[lines[0].strip()]})")
                else:
                    to_run.append((where, ".venv/bin/python - <<'DOC_PYTHON'\n"
                                   + "\n".join(lines) + "\nDOC_PYTHON"))
            if info not in SHELL:
                continue
            for number, command in commands(first, lines):
                key = normalized(command)
                seen.add(key)
                where = f"{path.relative_to(REPO)}:{number}"
                if key in ELSEWHERE:
                    script, line = ELSEWHERE[key]
                    if line not in (REPO / script).read_text(encoding="utf-8").splitlines():
                        failures.append(f"{where}: {command!r} is said to run in {script}, "
                                        f"which has no line {line!r}")
                    else:
                        print(f"elsewhere {where}: {key}  ({script})")
                elif key in COMPOSED:
                    composed.append((where, key))
                elif key in TOO_LONG:
                    print(f"too long  {where}: {key}  ({TOO_LONG[key]})")
                else:
                    to_run.append((where, command))
    ran = {normalized(command) for _, command in to_run if "\n" not in command}
    test_sh = {normalized(line) for _, line in commands(1, (REPO / "scripts/test.sh")
                                                            .read_text(encoding="utf-8").splitlines())}
    for where, key in composed:
        script = COMPOSED[key]
        lines = (REPO / script).read_text(encoding="utf-8").splitlines()
        for number, line in commands(1, lines):
            step = normalized(line.replace('"$@"', ""))
            if not (step in test_sh or step in ran or re.match(r"^(set|cd) ", step)):
                failures.append(f"{where}: {script}:{number} runs {step!r}, which neither "
                                f"scripts/test.sh nor a doc command runs")
        print(f"composed  {where}: {key}  (each of its commands runs in CI)")
    for key in sorted((set(ELSEWHERE) | set(TOO_LONG) | set(COMPOSED)) - seen):
        failures.append(f"listed but in no doc (drop it from the list): {key!r}")

    started = time.monotonic()
    for where, command in to_run:
        expected = int(EXPECT.search(command).group(1)) if EXPECT.search(command) else 0
        t0 = time.monotonic()
        try:
            run = subprocess.run(["bash", "-c", command], cwd=REPO, capture_output=True,
                                 text=True, timeout=TIMEOUT_S)
            status = run.returncode
        except subprocess.TimeoutExpired:
            failures.append(f"{where}: {command!r} did not finish in {TIMEOUT_S} s")
            continue
        seconds = time.monotonic() - t0
        if status != expected:
            tail = "\n    ".join((run.stdout + run.stderr).strip().splitlines()[-15:])
            failures.append(f"{where}: {command!r} exited {status}, not {expected}:\n    {tail}")
            print(f"FAILED    {where}: {label(command)} ({seconds:.1f} s)")
        else:
            print(f"ran       {where}: {label(command)} ({seconds:.1f} s)")
    print(f"doc_commands: ran {len(to_run)} commands in {time.monotonic() - started:.0f} s")
    for failure in failures:
        print(f"doc_commands: {failure}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
