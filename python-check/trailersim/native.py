"""``engine="native"``: the same runs through the native master (``cosim/``, Rust, rust-fmi).

Scenario resolution and the trim exist once, here in Python (``scenario.prepare``, ``trim.py``):
a prepared :class:`~trailersim.master.Master` is turned into a **run description** — every
FMU (path and GUID), every parameter value to set in the order the Python master sets them,
every connection, every externally driven input as a table in the FMU's unit, the
experiment, what to record — which the native master executes, deciding nothing about the
model (docs/native-master.md says why). The two masters then make the same ``fmi2*`` calls
with the same arguments in the same order, and agree bit for bit.

The native master runs as a child process speaking JSON (``cosim exec`` for one run,
``cosim batch`` for many on all cores); results come back as raw little-endian f64 (exact).

    import trailersim
    r = trailersim.run("zigzag", mode=4, engine="native")          # a Result, as always
    from trailersim import native
    rows = native.run_batch([{"scenario": "cruise", "overrides": {"trailer.m": m}}
                             for m in (800, 1000, 1200)])             # metrics per run

``python -m trailersim.native describe --scenario NAME [--mode M] [--set a.b=v] ...`` prints a
run description (what ``cosim run --scenario NAME`` executes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time as _time
from pathlib import Path

import numpy as np

from .result import Result
from .scenario import ScenarioError, parse_overrides, prepare
from .system import SystemError_, repo_root


class NativeError(RuntimeError):
    """The native master refused the run or an FMU refused a call (its one-line message)."""

    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code


def binary() -> Path:
    """The ``cosim`` executable: ``$COSIM_BIN``, else the workspace's release build, else its
    debug build."""
    env = os.environ.get("COSIM_BIN")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR") or repo_root() / "target")
    for profile in ("release", "debug"):
        p = target / profile / "cosim"
        if p.is_file():
            return p
    raise NativeError("the native master is not built: run `cargo build --release -p cosim` "
                      f"(looked in {target}/release and /debug; or set COSIM_BIN)", 2)


def _value(name: str, v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    x = float(v)
    if not math.isfinite(x):
        raise ScenarioError(f"parameter {name} = {x}: must be a finite number")
    return x


def _table(name: str, what: str, arr) -> list[float]:
    a = np.asarray(arr, dtype=float)
    bad = np.nonzero(~np.isfinite(a))[0]
    if len(bad):
        raise ScenarioError(f"input {name}: table {what} [{int(bad[0])}] is {a[bad[0]]}: every "
                            "entry of an input table must be a finite number")
    return [float(x) for x in a]


def describe(master, stop_time: float, stop_when=None, record_interval=None, metrics=None,
             meta=None, name: str | None = None) -> dict:
    """The run description of a prepared :class:`Master` (``scenario.prepare``'s first value)."""
    s = master.system
    signals = []
    for sname, sig in master.signals.items():
        signals.append({"name": sname,
                        "times": None if sig.times is None else _table(sname, "time", sig.times),
                        "values": _table(sname, "value", sig.values)})
    return {
        "name": name or s.name,
        "components": [{"name": c.name, "fmu": str(Path(c.info.path).resolve()), "guid": c.info.guid}
                       for c in s.components.values()],
        "connections": [[c.source, c.target] for c in s.connections],
        "parameters": [[k, _value(k, v)] for k, v in master.parameters.items()],
        "signals": signals,
        "start_time": float(master.t0),
        "stop_time": float(stop_time),
        "step": float(master.h),
        "ordering": master.ordering,
        "order": list(master.order),
        "record": list(master.record),
        "record_interval": None if record_interval is None else float(record_interval),
        "stop_when": None if stop_when is None else [stop_when[0], float(stop_when[1])],
        "metrics": metrics or {},
        "meta": meta or {},
    }


def _dumps(desc) -> str:
    try:
        return json.dumps(desc, allow_nan=False)
    except ValueError as e:     # a NaN/Inf that the checks above did not name
        raise ScenarioError(f"run description: {e}") from None


def _call(args: list[str], stdin: str, timeout: float | None) -> str:
    p = subprocess.run([str(binary())] + args, input=stdin, capture_output=True, text=True,
                       timeout=timeout)
    if p.returncode != 0:
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        err = next((ln for ln in reversed(lines) if ln.startswith("cosim: ")), lines[-1] if lines
                   else f"exit code {p.returncode}")
        raise NativeError(err.removeprefix("cosim: error: ").removeprefix("cosim: "), p.returncode)
    return p.stdout


def _read_raw(raw: Path, rep: dict) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The time and the columns of ``--raw`` (column-major f64), as views of one array read
    once: no per-column copy (a copy cost 1.8 s CPU of a 17 s full sizing design)."""
    data = np.fromfile(raw, dtype="<f8").reshape(1 + len(rep["names"]), rep["rows"])
    return data[0], {n: data[1 + j] for j, n in enumerate(rep["names"])}


def run_description(desc: dict, timeout: float | None = None) -> Result:
    """Execute one run description natively; the :class:`Result` the Python master returns."""
    with tempfile.TemporaryDirectory(prefix="trailersim_native_") as tmp:
        raw = Path(tmp) / "result.f64"
        wall0 = _time.perf_counter()
        out = _call(["exec", "-", "--raw", str(raw), "--no-progress"], _dumps(desc), timeout)
        wall_process = _time.perf_counter() - wall0
        rep = json.loads(out)
        time, values = _read_raw(raw, rep)
    meta = {"wall_time": rep["total_wall"], "steps": rep["steps"], "step": desc["step"],
            "ordering": rep["ordering"], "order": desc["order"], "start_time": desc["start_time"],
            "stop_time": float(time[-1]), "components": [c["name"] for c in desc["components"]],
            "parameters": dict(desc["parameters"]), "init_passes": rep["init_passes"],
            "stopped_early": rep["stopped_early"], "engine": "native",
            "loop_wall": rep["loop_wall"], "loop_cpu": rep["loop_cpu"],
            "wall_process": wall_process}
    return Result(time=time, values=values, units=dict(zip(rep["names"], rep["units"])),
                  meta=meta)


def run_file(path, stop_time: float | None = None, step: float | None = None,
             ordering: str | None = None, clock: str | None = None, record=None,
             overrides: dict | None = None, timeout: float | None = None) -> Result:
    """``cosim run FILE`` (a system JSON file or an ``.ssp`` archive, read natively) as a
    :class:`Result`; ``clock="libcosim"``/``"ecos"`` passes that engine's communication points."""
    args = ["run", str(path), "--no-progress"]
    for flag, v in (("--stop", stop_time), ("--step", step), ("--ordering", ordering),
                    ("--clock", clock)):
        if v is not None:
            args += [flag, str(v)]
    if record is not None:
        args += ["--record", ",".join(record)]
    for k, v in (overrides or {}).items():
        args += ["--set", f"{k}={v}"]
    with tempfile.TemporaryDirectory(prefix="trailersim_native_") as tmp:
        raw = Path(tmp) / "result.f64"
        rep = json.loads(_call(args + ["--raw", str(raw)], "", timeout))
        time, values = _read_raw(raw, rep)
    meta = {k: rep[k] for k in ("steps", "ordering", "init_passes", "stopped_early", "loop_wall",
                                "loop_cpu", "total_wall", "rtf_cpu")}
    meta.update(wall_time=rep["total_wall"], engine="native", file=str(path))
    return Result(time=time, values=values, units=dict(zip(rep["names"], rep["units"])),
                  meta=meta)


def run_master(master, stop_time: float, stop_when=None, record_interval=None,
               progress=None) -> Result:
    """``Master.run`` natively (``progress`` is ignored: the child has no terminal)."""
    return run_description(describe(master, stop_time, stop_when, record_interval))


_RUN_KEYS = ("stop_time", "stop_when", "record_interval")


def describe_run(scenario, **kw) -> dict:
    """The description of ``trailersim.run(scenario, **kw)`` (the same keywords), with the
    scenario's metrics."""
    run_kw = {k: kw.pop(k) for k in _RUN_KEYS if k in kw}
    master, stop, info = prepare(scenario, **kw)
    if run_kw.get("stop_time") is not None:
        stop = float(run_kw["stop_time"])
    sc = info["scenario_spec"]
    return describe(master, stop, run_kw.get("stop_when"), run_kw.get("record_interval"),
                    metrics=sc.get("metrics", {}),
                    meta={"scenario": info["scenario"], "mode": info["mode"]}, name=info["scenario"])


def run_batch(runs: list[dict], jobs: int | None = None, timeout: float | None = None) -> list[dict]:
    """Many runs in one native process on all cores (``jobs`` threads). Each entry holds the
    keywords of :func:`trailersim.run` (``scenario`` required; ``record`` defaults to what
    the scenario's metrics need). Returns one dict per run, in order: ``metrics``, ``steps``,
    ``loop_cpu``/``loop_wall``/``total_wall`` [s], ``rtf_cpu``, ``thread``; or ``ok: False`` and
    ``error`` (one failed run does not stop the others). Raises :class:`ScenarioError` for a
    run that cannot be resolved."""
    descs = []
    for i, r in enumerate(runs):
        r = dict(r)
        try:
            sc = r.pop("scenario")
        except KeyError:
            raise ScenarioError(f"run_batch: runs[{i}] has no 'scenario'") from None
        d = describe_run(sc, **r)
        if "record" not in r:
            d["record"] = None      # the native batch records what the metrics need
        descs.append(d)
    args = ["batch", "-", "--no-progress"] + (["--jobs", str(int(jobs))] if jobs else [])
    out = _call(args, _dumps(descs), timeout)
    return [json.loads(line) for line in out.splitlines() if line.strip()]


# ------------------------------------------------------------------------------ the CLI

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trailersim.native",
                                 description="Run descriptions for the native master (cosim).")
    sub = ap.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("describe", help="print the run description of a scenario (JSON)")
    d.add_argument("--scenario", required=True)
    d.add_argument("--mode", type=int, default=4)
    d.add_argument("--set", action="append", default=[], metavar="A.B=V")
    d.add_argument("--stop", type=float, default=None, help="stop time [s]")
    d.add_argument("--step", type=float, default=None, help="communication step [s]")
    d.add_argument("--ordering", default=None)
    d.add_argument("--system", default=None, help="system JSON file")
    d.add_argument("--debug", action="store_true")
    a = ap.parse_args(argv)
    try:
        desc = describe_run(a.scenario, mode=a.mode, overrides=parse_overrides(a.set),
                            step=a.step, ordering=a.ordering, system=a.system,
                            stop_time=a.stop)
        text = _dumps(desc)
    except (ScenarioError, SystemError_, ValueError, KeyError, FileNotFoundError) as e:
        if a.debug:
            raise
        print(f"trailersim.native: error: {e}", file=sys.stderr)
        return 2
    sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
