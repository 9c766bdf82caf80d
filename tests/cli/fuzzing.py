"""Fuzzing the command line: damaged input files generated with Hypothesis, run in-process.

Used by ``tests/cli/test_fuzz.py`` (a CI-sized run) and ``benchmarks/fuzz.py`` (a long run).

A case is a few files written into a fresh folder (a scenario, maybe a path file, a trajectory
CSV, a cup catalogue, a sweep file) and one command line of ``polypus`` over them. The files start
from valid documents (built-in scenarios, the built-in path and catalogue, a sampled trajectory)
and are damaged twice: in their data (a value replaced by one of the wrong type, NaN, inf, a huge
or a tiny number, a key removed, an unknown key added, a list emptied or repeated, a table
replaced by a number) and, sometimes, in their text (truncated, bytes inserted or flipped, binary
noise, non-UTF-8). The oracle (:func:`check`): exit status 0, 2 or 3; never a traceback; an
error is one line (every line on stderr is an ``error:`` or a ``warning:``); a JSON answer holds
no NaN; within a per-case wall-clock limit. Exit status 1 is a bug in polypus: the command line
maps an unexpected exception to "internal error, a bug in polypus".

Sweeps are run in-process by a test-only command (:func:`sweep_local`: ``load_sweep`` and
``solve_batch`` on the first cases, under the command line's error mapping) rather than on a
Dask cluster thousands of times; a row that records an internal error is a failure too.
"""

from __future__ import annotations

import csv
import datetime as dt
import io
import json
import math
import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import typer
from hypothesis import strategies as st
from typer.testing import CliRunner

from polypus import load_scenario, parse_scenario
from polypus.app.tomlwrite import dumps as toml_text, dumps_value as toml_value
from polypus.cli import app
from polypus.cli.common import guarded
from polypus.defaults import MAX_STEPS
from polypus.files.trajectory_csv import CSV_COLUMNS, read_trajectory_csv
from polypus.geometry.rotations import quaternion_from_matrix
from polypus.mvf.registry import resolve_solver
from polypus.scenario import read_scenario_toml
from polypus.scenario.files import read_path_toml
from polypus.studies.sweep import load_sweep, solve_batch
from polypus.studies.uncertainty import load_uncertain

#: Steps above which a case's time step is coarsened by the harness (unless it is meant to hit the limit).
REASONABLE_STEPS = 400

# ---------------------------------------------------------------------------------------------
# The valid documents that the fuzzer damages
# ---------------------------------------------------------------------------------------------


def _builtin(name: str) -> dict:
    data, _ = read_scenario_toml(name)
    data = dict(data)
    data.pop("paper", None)
    return data


def _trajectory_csv_rows() -> list[list[str]]:
    """A quarter turn about z with a lift, 21 samples over 1 s (header first)."""
    t = np.linspace(0.0, 1.0, 21)
    s = t * t * (3 - 2 * t)                     # smoothstep: rest to rest
    angle = 0.5 * np.pi * s
    R = np.zeros((len(t), 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = (np.cos(angle), -np.sin(angle), np.sin(angle),
                                                                  np.cos(angle), 1.0)
    q = quaternion_from_matrix(R)
    rows = [list(CSV_COLUMNS)]
    for k in range(len(t)):
        rows.append([repr(float(v)) for v in (t[k], 0.0, 0.3 * s[k], 0.0, *q[k])])
    return rows


def _catalogue() -> dict:
    return {"catalogue": {"name": "fuzz", "description": "two cups"},
            "cup": [{"name": "small", "source": "fuzz", "effective_diameter_mm": 25.0, "nominal_diameter_mm": 30.0},
                    {"name": "big", "source": "fuzz", "rated_force_N": 80.0, "rated_vacuum_kPa": -70.0}]}


@dataclass(frozen=True)
class Documents:
    """The valid starting points, read once."""

    scenarios: dict[str, dict]
    path: dict
    trajectory: list[list[str]]
    catalogue: dict

    @classmethod
    def load(cls) -> "Documents":
        box = _builtin("paper-box-T0.6")
        scenarios = {
            "box": box,
            "trapezoid": _builtin("paper-trapezoid-T0.6"),
            "sphere": _builtin("paper-sphere-4L"),
            "prism-path": _builtin("paper-prism-location1"),
            "mesh": {**box, "name": "mesh-cylinder", "body": {"type": "mesh", "file": "cylinder", "mass_kg": 2.0,
                                                               "mesh_unit_mm": 1000.0},
                     "grasp": {"point_mm": [0, 0, 1000], "finger_axis": [1, 0, 0]}},
            "inline-path": {**box, "name": "inline-path", "dt_s": 0.01, "motion": {
                "type": "path", "segments": [
                    {"type": "translation", "vector_mm": [-300, 0, 0], "duration_s": 0.4},
                    {"type": "rotation", "axis": [0, 1, 0], "point_mm": [0, 0, 0], "angle_deg": 90,
                     "duration_s": 0.6, "law": "quintic", "blend_s": 0.1},
                    {"type": "hold", "duration_s": 0.1}]}},
            "trajectory": {**box, "name": "sampled", "dt_s": 0.01, "motion": {"type": "trajectory",
                                                                              "file": "traj.csv"}},
            "path-file": {**box, "name": "path-file", "dt_s": 0.02, "motion": {"type": "path",
                                                                               "source": "path.toml"}},
        }
        path, _ = read_path_toml("paper-warehouse")
        return cls(scenarios, dict(path), _trajectory_csv_rows(), _catalogue())


# ---------------------------------------------------------------------------------------------
# Writing CSV (TOML: polypus.app.tomlwrite, which writes every value the mutations make)
# ---------------------------------------------------------------------------------------------


def csv_text(rows: list[list[str]]) -> str:
    buf = io.StringIO()
    csv.writer(buf).writerows(rows)
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------
# Mutations
# ---------------------------------------------------------------------------------------------

_SPECIAL = [math.nan, math.inf, -math.inf, 0, 0.0, -0.0, -1, -1.0, 1e300, -1e300, 1e10, 1e20, 1e-300, 5e-324,
            1e-12, 2**63 - 1, -(2**63), 1e6, 86_400.0, 86_401.0, 1e5, 100_001.0, True, False, "", "x", "nan",
            "1.0", [], {}, [0, 0, 0], [math.nan, 0, 0], [1e300, 1e300, 1e300], [[1, 2], [3]], {"a": 1},
            dt.datetime(2024, 1, 1, 12, 0), dt.date(2024, 1, 1), "\x00", "é" * 50, "../../../etc/passwd",
            "/dev/zero", "paper-warehouse", "cylinder", "festo-vasb-30"]
_SCALES = [-1.0, 0.0, 1e-9, 1e-3, 0.5, 2.0, 10.0, 1e3, 1e6, 1e9, 1e15, 1e300]
_KEYS = ["typo", "mass", "dt", "extra_field", "type", "segments", "cup", "vary", "set", "file", ""]

evil_values = st.one_of(
    st.sampled_from(_SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.text(max_size=12),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
)


def _paths(node, prefix=()) -> list[tuple]:
    """Every position in a nested document (the root excluded)."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        out.append(prefix + (k,))
        out.extend(_paths(v, prefix + (k,)))
    return out


def _parent(doc, path):
    node = doc
    for k in path[:-1]:
        node = node[k]
    return node


@st.composite
def mutated(draw, doc, max_mutations: int = 4):
    """A deep copy of ``doc`` with 0 to ``max_mutations`` data mutations."""
    doc = _copy(doc)
    for _ in range(draw(st.integers(0, max_mutations))):
        paths = _paths(doc)
        op = draw(st.sampled_from(["replace", "replace", "scale", "scale", "delete", "add", "list"]))
        if op == "add" or not paths:
            target = doc if not paths else _container(doc, draw(st.sampled_from(paths)))
            if isinstance(target, dict):
                target[draw(st.sampled_from(_KEYS))] = _copy(draw(evil_values))
            else:
                target.append(_copy(draw(evil_values)))
            continue
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        value = parent[key]
        if op == "replace":
            parent[key] = _copy(draw(evil_values))
        elif op == "scale":
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                factor = draw(st.sampled_from(_SCALES))
                parent[key] = float(value) * factor if math.isfinite(float(value) * factor) else math.inf
            else:
                parent[key] = _copy(draw(evil_values))
        elif op == "delete":
            del parent[key]
        else:  # a list emptied, cut, or one element repeated (long lists: 10,000 segments, say)
            lst = value if isinstance(value, list) else parent
            if isinstance(lst, list) and lst:
                how = draw(st.sampled_from(["empty", "cut", "repeat"]))
                if how == "empty":
                    lst.clear()
                elif how == "cut":
                    del lst[draw(st.integers(0, len(lst) - 1)):]
                else:
                    lst.extend([_copy(lst[-1])] * draw(st.sampled_from([1, 5, 100, 2000, 20_000])))
            else:
                parent[key] = [value] * draw(st.sampled_from([0, 1, 2, 4]))
    return doc


def _container(doc, path):
    node = _parent(doc, path)[path[-1]]
    return node if isinstance(node, (dict, list)) else _parent(doc, path)


def _copy(doc):
    if isinstance(doc, dict):
        return {k: _copy(v) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_copy(v) for v in doc]
    return doc


@st.composite
def damaged_text(draw, text: str, p_damage: float = 0.2) -> bytes:
    """The UTF-8 bytes of ``text``, damaged with probability about ``p_damage``."""
    data = text.encode("utf-8")
    if draw(st.floats(0, 1)) >= p_damage:
        return data
    how = draw(st.sampled_from(["truncate", "insert", "flip", "binary", "empty", "latin1", "bom", "dupline"]))
    n = len(data)
    if how == "truncate":
        return data[:draw(st.integers(0, max(0, n - 1)))]
    if how == "insert":
        at = draw(st.integers(0, n))
        return data[:at] + draw(st.binary(min_size=1, max_size=16)) + data[at:]
    if how == "flip" and n:
        at = draw(st.integers(0, n - 1))
        return data[:at] + bytes([data[at] ^ draw(st.integers(1, 255))]) + data[at + 1:]
    if how == "binary":
        return draw(st.binary(max_size=256))
    if how == "empty":
        return b""
    if how == "latin1":
        return text.replace("a", "\u00e4").encode("latin-1", errors="replace")
    if how == "bom":
        return b"\xef\xbb\xbf" + data
    lines = data.splitlines(keepends=True)
    if lines:
        k = draw(st.integers(0, len(lines) - 1))
        lines.insert(k, lines[k])
    return b"".join(lines)


@st.composite
def mutated_csv(draw, rows: list[list[str]]) -> list[list[str]]:
    rows = [list(r) for r in rows]
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["cell", "cell", "cell", "drop_col", "drop_row", "dup_row", "header",
                                   "scale_t", "swap_cols", "extra_col"]))
        if op in ("cell", "drop_col") and not rows[0]:
            continue
        if op == "cell" and len(rows) > 1:
            r, c = draw(st.integers(1, len(rows) - 1)), draw(st.integers(0, len(rows[0]) - 1))
            if c < len(rows[r]):
                rows[r][c] = draw(st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "1e-308", "0", "",
                                                   "abc", "1e10", "1,5", "0x10", "1e400", "  3  "]))
        elif op == "drop_col":
            c = draw(st.integers(0, len(rows[0]) - 1))
            rows = [r[:c] + r[c + 1:] for r in rows]
        elif op == "drop_row" and len(rows) > 1:
            del rows[draw(st.integers(1, len(rows) - 1)):]
        elif op == "dup_row" and len(rows) > 1:
            k = draw(st.integers(1, len(rows) - 1))
            rows.insert(k, list(rows[k]))
        elif op == "header":
            rows[0] = draw(st.sampled_from([[], ["t"], [h.upper() for h in rows[0]], rows[0][::-1],
                                            rows[0] + rows[0]]))
        elif op == "scale_t" and len(rows) > 1:
            factor = draw(st.sampled_from([1e-300, 1e-12, 1e-6, 1e3, 1e9, 1e12, 1e300]))
            for r in rows[1:]:
                try:
                    r[0] = repr(float(r[0]) * factor)
                except (ValueError, IndexError):
                    pass
        elif op == "swap_cols":
            rows = [r[1:] + r[:1] for r in rows]
        elif op == "extra_col":
            rows = [r + ["1"] for r in rows]
    return rows


# ---------------------------------------------------------------------------------------------
# Cases
# ---------------------------------------------------------------------------------------------


@dataclass
class FuzzCase:
    """Files to write (name -> bytes) and a command line (``{dir}`` is the case's folder)."""

    files: dict[str, bytes]
    args: list[str]
    kind: str = ""
    notes: list[str] = field(default_factory=list)

    def argv(self, folder: Path) -> list[str]:
        return [a.replace("{dir}", str(folder)) for a in self.args]


COMMANDS = ["solve", "solve", "solve", "size", "fastest", "robust", "worst-case", "search", "sweep-local"]
TARGETS = ["scenario", "scenario", "path", "trajectory", "catalogue", "uncertain", "sweep", "none"]

_DT_CHOICES = ["0.02", "0.05", "0.1", "1e-9", "1e-12", "nan", "inf", "-1", "0", "1e300", "abc"]


@st.composite
def fuzz_cases(draw, docs: Documents) -> FuzzCase:
    """One generated case: which file is damaged (``target``), which command runs on it."""
    target = draw(st.sampled_from(TARGETS))
    command = draw(st.sampled_from(COMMANDS))
    base_name = {"path": "path-file", "trajectory": "trajectory"}.get(target) or draw(
        st.sampled_from(sorted(docs.scenarios)))
    scenario = _copy(docs.scenarios[base_name])
    files: dict[str, bytes] = {}
    if target in ("scenario", "uncertain"):
        scenario = draw(mutated(scenario))
    if target == "uncertain" or command == "worst-case":
        scenario = _with_ranges(draw, scenario, damage=target == "uncertain")
    scenario_text = toml_text(scenario) if isinstance(scenario, dict) else ""
    files["scenario.toml"] = draw(damaged_text(scenario_text, 0.25 if target in ("scenario", "uncertain") else 0))
    path_doc = draw(mutated(docs.path)) if target == "path" else docs.path
    files["path.toml"] = draw(damaged_text(toml_text(path_doc), 0.25 if target == "path" else 0))
    traj = draw(mutated_csv(docs.trajectory)) if target == "trajectory" else docs.trajectory
    files["traj.csv"] = draw(damaged_text(csv_text(traj), 0.2 if target == "trajectory" else 0))
    catalogue_file = None
    if target == "catalogue" or draw(st.booleans()):
        cat = draw(mutated(docs.catalogue)) if target == "catalogue" else docs.catalogue
        if draw(st.booleans()):
            catalogue_file = "cups.toml"
            files[catalogue_file] = draw(damaged_text(toml_text(cat), 0.25 if target == "catalogue" else 0))
        else:
            catalogue_file = "cups.csv"
            files[catalogue_file] = draw(damaged_text(_catalogue_csv(cat), 0.25 if target == "catalogue" else 0))
    if target == "sweep" or command == "sweep-local":
        command = "sweep-local"
        files["sweep.toml"] = draw(damaged_text(toml_text(_sweep(draw, target == "sweep", catalogue_file)),
                                                0.25 if target == "sweep" else 0))
    args = _command_line(draw, command, catalogue_file)
    return FuzzCase(files, args, f"{target}/{command}/{base_name}")


def _catalogue_csv(cat) -> str:
    cups = cat.get("cup") if isinstance(cat, dict) else None
    if not isinstance(cups, list):
        return "name,source\n"
    rows = [c for c in cups if isinstance(c, dict)]
    header = list(dict.fromkeys(k for c in rows for k in c))
    out = [header] + [[toml_value(c[h]).strip('"') if h in c else "" for h in header] for c in rows]
    return csv_text(out)


def _with_ranges(draw, scenario, damage: bool):
    if not isinstance(scenario, dict):
        return scenario
    out = dict(scenario)
    mu = out.get("mu", 0.5)
    if isinstance(mu, (int, float)) and not isinstance(mu, bool):
        out["mu"] = [mu * 0.8, mu]
    body = out.get("body")
    if isinstance(body, dict) and isinstance(body.get("mass_kg"), (int, float)):
        out["body"] = {**body, "mass_kg": [body["mass_kg"], body["mass_kg"] * 1.1]}
    unc = {"com_offset_mm": [[-5, 5], [0, 0], [0, 0]], "com_grid": 2, "refine": False}
    out["uncertainty"] = draw(mutated(unc, 3)) if damage else unc
    return out


def _sweep(draw, damage: bool, catalogue_file):
    spec = {"base": "scenario.toml", "mode": "product", "solver": "auto", "set": {"dt_s": 0.05},
            "vary": {"mu": [0.4, 0.8], "motion.duration_s": {"start": 0.6, "stop": 1.2, "num": 2}}}
    if catalogue_file:
        spec["catalogue"] = catalogue_file
    if draw(st.booleans()):
        spec = {"base": "scenario.toml", "mode": "cases", "cases": [{"mu": 0.3}, {"grasp.point_mm.0": 20.0}]}
    return draw(mutated(spec)) if damage else spec


def _command_line(draw, command: str, catalogue_file) -> list[str]:
    scen = "{dir}/scenario.toml"
    if command == "sweep-local":
        return ["sweep-local", "{dir}/sweep.toml"]
    args = [command, scen]
    if command in ("solve", "size", "fastest", "robust", "worst-case", "search"):
        choice = draw(st.sampled_from(["file"] * 4 + ["coarse"] * 3 + ["junk"]))
        if choice == "coarse":
            args += ["--dt", draw(st.sampled_from(_DT_CHOICES[:3]))]
        elif choice == "junk":
            args += ["--dt", draw(st.sampled_from(_DT_CHOICES[3:]))]
    if command in ("size", "fastest", "robust", "worst-case") and catalogue_file and draw(st.booleans()):
        args += ["--catalogue", "{dir}/" + catalogue_file]
    if command in ("fastest",) or (command in ("robust", "worst-case") and draw(st.booleans())):
        cup = draw(st.sampled_from(["small", "big", "festo-vasb-30", "festo-vasb-40", "nope", ""]))
        args += ["--cup", cup]
    if command in ("size", "fastest", "robust", "worst-case") and draw(st.integers(0, 4)) == 0:
        args += [draw(st.sampled_from(["--vacuum-kpa", "--safety"])),
                 draw(st.sampled_from(["nan", "inf", "-inf", "0", "-101.325", "-200", "1e300", "1", "-50", "2"]))]
    if command in ("size", "fastest", "robust", "worst-case", "search"):
        # The sizing commands' (and the search's) default contact model ("stable", MILPs) takes ~25 s
        # of CPU on the 12-cup sphere at 12 steps: the fuzzing runs them with the paper's rigid model.
        args += ["--contact", "rigid"]
    if command == "robust":
        args += ["--lose", draw(st.sampled_from(["1", "1", "2", "0", "3"]))]
    if command == "search":
        args += ["--candidates", "3"]
    if command == "solve" and draw(st.integers(0, 5)) == 0:
        args += ["--time-scale", draw(st.sampled_from(["0", "-1", "nan", "inf", "1e300", "1e-300", "0.5", "3"]))]
    if command == "solve" and draw(st.integers(0, 5)) == 0:
        args += ["--solver", draw(st.sampled_from(["clarabel", "fast", "auto", "nope"]))]
    if draw(st.integers(0, 3)) == 0:
        args.append("--json")
    return args


# ---------------------------------------------------------------------------------------------
# Keeping cases quick: the harness coarsens the time step of a legitimately long motion
# ---------------------------------------------------------------------------------------------


def coarsen(case: FuzzCase, folder: Path) -> None:
    """Pass ``--dt`` so that a readable case has at most about :data:`REASONABLE_STEPS` steps.

    A case whose step count is beyond ``MAX_STEPS`` is left as it is: polypus must refuse it at
    once. A file the harness cannot read is left as it is too (polypus must say why).
    """
    if case.args[0] == "sweep-local":
        return  # the sweep's [set] dt_s is coarse, and only its first cases are solved
    dt_pos = case.args.index("--dt") + 1 if "--dt" in case.args else None
    total, dt_file = _motion_length(case, folder)
    if total is None or not (math.isfinite(total) and total > 0):
        return
    scale = _time_scale(case)
    if scale is not None:
        total *= max(scale, 1.0) if math.isfinite(scale) else 1.0
    dt_s = dt_file
    if dt_pos is not None:
        try:
            dt_s = float(case.args[dt_pos])
        except ValueError:
            return
    if dt_s is None or not (math.isfinite(dt_s) and dt_s > 0):
        return
    steps = total / dt_s
    if steps <= REASONABLE_STEPS or steps > MAX_STEPS:
        return
    coarse = repr(total / REASONABLE_STEPS)
    case.notes.append(f"dt coarsened from {dt_s:g} to {coarse} s ({total:g} s motion)")
    if dt_pos is None:
        case.args += ["--dt", coarse]
    else:
        case.args[dt_pos] = coarse


def _time_scale(case: FuzzCase) -> float | None:
    if "--time-scale" not in case.args:
        return None
    try:
        return float(case.args[case.args.index("--time-scale") + 1])
    except ValueError:
        return None


def _motion_length(case: FuzzCase, folder: Path) -> tuple[float | None, float | None]:
    try:
        if case.args[0] == "worst-case":
            inputs = load_uncertain(str(folder / "scenario.toml"))
            spec = parse_scenario(inputs.data, "harness")
        else:
            spec = load_scenario(folder / "scenario.toml")
        if spec.motion.type == "trajectory":
            t, _, _ = read_trajectory_csv(spec.motion.file)
            return float(t[-1] - t[0]), spec.dt_s
        return float(spec.motion.total_s), spec.dt_s
    except Exception:  # noqa: BLE001 - the harness only estimates; polypus itself is judged by check()
        return None, None


# ---------------------------------------------------------------------------------------------
# Running and judging a case
# ---------------------------------------------------------------------------------------------


local_app = typer.Typer(add_completion=False)


@local_app.command()
@guarded
def sweep_local(sweep_file: Path, cases: int = 3) -> None:
    """Load a sweep and solve its first cases in-process (what each Dask worker does)."""
    sweep = load_sweep(sweep_file)
    rows = solve_batch(sweep.cases[:cases], resolve_solver(sweep.spec.solver), sweep.cups)
    for row in rows:
        if "internal error" in str(row.get("reason", "")):
            raise RuntimeError(f"case {row['case_index']}: {row['reason']}")
    typer.echo(f"{len(sweep.cases)} cases, {len(rows)} solved")


@local_app.callback()
def _local() -> None:
    """Test-only commands."""


class CaseTimeout(BaseException):
    """A case ran past its hard limit (a BaseException: no ``except Exception`` swallows it)."""


@contextmanager
def hard_limit(seconds: float):
    def expire(signum, frame):
        raise CaseTimeout(f"past the hard limit of {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@dataclass
class Outcome:
    """What a case did: exit status, output, an escaped exception, wall-clock and CPU time [s]."""

    exit_code: int
    stdout: str
    stderr: str
    exception: BaseException | None
    seconds: float
    cpu_seconds: float


runner = CliRunner()


def run_case(case: FuzzCase, folder: Path, hard_limit_s: float = 120.0) -> Outcome:
    """Write the case's files into ``folder`` and run its command in-process."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in case.files.items():
        (folder / name).write_bytes(data)
    coarsen(case, folder)
    argv = case.argv(folder)
    target = local_app if argv[0] == "sweep-local" else app
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        with hard_limit(hard_limit_s):
            result = runner.invoke(target, argv, catch_exceptions=True)
    except CaseTimeout as exc:
        return Outcome(-1, "", str(exc), exc, time.perf_counter() - t0, time.process_time() - c0)
    return Outcome(result.exit_code, result.stdout, result.stderr, result.exception, time.perf_counter() - t0,
                   time.process_time() - c0)


def check(case: FuzzCase, out: Outcome, limit_s: float) -> list[str]:
    """What is wrong with an outcome (empty: nothing).

    ``limit_s`` bounds the CPU time of the case (this process, all threads): on a shared machine
    the wall-clock time depends on the load; a case that hangs is stopped by the hard wall-clock
    limit of :func:`run_case` (exit status -1 here).
    """
    problems = []
    if out.exit_code not in (0, 2, 3):
        problems.append(f"exit status {out.exit_code}")
    if out.exception is not None and not isinstance(out.exception, SystemExit):
        problems.append(f"exception escaped: {type(out.exception).__name__}: {out.exception}")
    text = out.stdout + out.stderr
    if "Traceback" in text:
        problems.append("a traceback in the output")
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    if out.exit_code == 2 and lines and lines[0].startswith("Usage:") and "Invalid value" in out.stderr:
        lines = ["error: (a usage error of the command line, in the framework's own format)"]
    stray = [ln for ln in lines if not ln.startswith(("error:", "warning:"))]
    if stray:
        problems.append(f"stderr lines that are not one-line messages: {stray[:3]}")
    if out.exit_code in (2, 3) and sum(ln.startswith("error:") for ln in lines) != 1:
        problems.append("an error exit without exactly one error line")
    if out.exit_code == 0 and "--json" in case.args:
        try:
            json.loads(out.stdout, parse_constant=_no_constant)
        except ValueError as exc:
            problems.append(f"the JSON answer is not clean JSON: {exc}")
    if out.cpu_seconds > limit_s:
        problems.append(f"took {out.cpu_seconds:.1f} s of CPU time (limit {limit_s:g} s)")
    return problems


def _no_constant(name: str):
    raise ValueError(f"{name} in the JSON output")


def describe(case: FuzzCase, out: Outcome, problems: list[str]) -> str:
    files = {k: v[:600] for k, v in case.files.items()}
    return (f"{case.kind}: {' '.join(case.args)}\nproblems: {problems}\nnotes: {case.notes}\n"
            f"stdout: {out.stdout[-800:]}\nstderr: {out.stderr[-800:]}\nfiles: {files}")
