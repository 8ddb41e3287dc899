"""Start-up time of the command line: whole ``laminate`` processes, median of several runs.

Run: ``.venv/bin/python bench/cli.py [RUNS]``. Each command is run RUNS times (default 9) as a
fresh process through the installed ``laminate`` entry point (as a user types it), after one
untimed warm-up run that fills the OS file cache and the bytecode cache; the table gives the
median, the fastest and the slowest wall time and the median CPU time beside the target the issue
sets (issues 13 and 21). The machine is shared, so numbers vary with its load: read the median. The
processes run with Python's bytecode cached, as an installed laminate runs (this machine sets
PYTHONDONTWRITEBYTECODE, which would make every run compile the project's modules again): the
cache goes to a temporary folder (PYTHONPYCACHEPREFIX); ``--no-cache`` measures without it.

Then, for ``laminate --help``, ``laminate check`` and the single-joint simulation, the packages whose modules take the most
import time (``python -X importtime``, each module's own time summed per top-level package), to
show where start-up goes.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from processes import bytecode_env

REPO = Path(__file__).resolve().parents[1]
LAMINATE = Path(sys.executable).parent / "laminate"

WIDTH = 64  # the command column
# (arguments, target median s or None); "{out}" is a fresh temporary folder for the outputs
COMMANDS: tuple[tuple[tuple[str, ...], float | None], ...] = (
    (("--help",), 0.15),
    (("check", "--help"), None),
    (("check", "designs/single_joint.yaml"), 0.4),
    (("check", "designs/manipulator_3dof.yaml"), None),
    # issue 21: a single-joint sine and the 3-DOF's default circle, whole processes
    (("simulate", "designs/single_joint.yaml", "--task", "sine", "--duration", "10", "-o", "{out}", "--force"), 1.5),
    (("simulate", "designs/manipulator_3dof.yaml", "--task", "circle", "-o", "{out}", "--force"), 3.0),
)


def run_once(args: tuple[str, ...], env: dict[str, str]) -> tuple[float, float]:
    """(wall s, CPU s: user + system) of one whole process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([str(LAMINATE), *args], cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   check=False, env={**env, "COLUMNS": "80"})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def heaviest_imports(args: tuple[str, ...], env: dict[str, str], top: int = 10) -> list[tuple[int, str]]:
    """(us, package): import time spent in each top-level package's own modules, most first."""
    code = "import sys; from laminate.app.cli import main; sys.argv = ['laminate', *sys.argv[1:]]; main()"
    res = subprocess.run([sys.executable, "-X", "importtime", "-c", code, *args], cwd=REPO,
                         capture_output=True, text=True, check=False, env=env)
    totals: dict[str, int] = {}
    for line in res.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        own, _, name = line.removeprefix("import time:").split("|")
        if own.strip().isdigit():
            package = name.strip().split(".")[0]
            totals[package] = totals.get(package, 0) + int(own)
    return sorted(((us, name) for name, us in totals.items()), reverse=True)[:top]


def main() -> None:
    numbers = [a for a in sys.argv[1:] if a.isdigit()]
    runs = int(numbers[0]) if numbers else 9
    cached = "--no-cache" not in sys.argv
    with tempfile.TemporaryDirectory() as folder:
        table(runs, bytecode_env(Path(folder) / "pycache" if cached else None), cached, Path(folder) / "out")


def table(runs: int, env: dict[str, str], cached: bool, out: Path) -> None:
    print(f"laminate start-up, whole processes, {runs} runs each after one warm-up ({os.cpu_count()} cores; "
          f"bytecode {'cached' if cached else 'compiled every run'})\n")
    print(f"load average {os.getloadavg()[0]:.1f}; CPU = user + system time of the process\n")
    print(f"{'command':<{WIDTH}} {'median s':>9} {'min s':>6} {'max s':>6} {'CPU s':>6} {'target s':>9}")
    for template, target in COMMANDS:
        args = tuple(a.replace("{out}", str(out)) for a in template)
        run_once(args, env)
        runs_ = [run_once(args, env) for _ in range(runs)]
        wall = [w for w, _ in runs_]
        cpu = statistics.median(c for _, c in runs_)
        median = statistics.median(wall)
        mark = "-" if target is None else f"{target:.2f}" + ("" if median < target else " over")
        name = "laminate " + " ".join(template).replace(" -o {out} --force", "")
        print(f"{name:<{WIDTH}} {median:>9.3f} {min(wall):>6.3f} {max(wall):>6.3f} "
              f"{cpu:>6.3f} {mark:>9}")
    for template in (("--help",), ("check", "designs/single_joint.yaml"), COMMANDS[4][0]):
        args = tuple(a.replace("{out}", str(out)) for a in template)
        print(f"\nwhere `laminate {' '.join(args)}` spends its imports (python -X importtime, own time per "
              "package; importtime itself slows imports down):")
        for us, name in heaviest_imports(args, env):
            print(f"  {name:<24} {us / 1e6:.3f} s")


if __name__ == "__main__":
    main()
