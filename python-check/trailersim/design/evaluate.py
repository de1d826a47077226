"""Evaluation of a design: a batch of scenario runs and the figures taken from them (spec §10).

A :class:`Plan` says which runs make up an evaluation: the 0–60 ramp, the manoeuvres, the 5 %
grade, the drive cycles and the lateral critical speed, each loaded and unloaded (mode 4,
PI + feed-forward), plus the car alone once (the 0–60 reference). :meth:`Evaluator.batches`
turns a design into jobs (one batch per load: a task of the executor), :func:`run_batch`
runs a batch with the on-disk cache (:mod:`.cache`), and :meth:`Evaluator.assemble` turns the
runs' figures into the design's figures. An evaluation whose scenario or command does not
exist yet (the drive cycles of issue 10, the stability command of issue 11) is skipped with
a message saying so, never guessed.
"""

from __future__ import annotations

import functools
import inspect
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .. import scenario as S
from ..system import load_system
from . import model as M
from .cache import EVAL_VERSION, Cache, content_key

MPH60 = 26.8224                   # m/s, spec §6
MANOEUVRES = ("straight", "simple_turn", "zigzag",
              "straight_highway", "simple_turn_highway", "zigzag_highway")
CYCLE_CITY, CYCLE_HWY = "udds", "hwfet"
CITY_SHARE = 0.55                 # EPA combined city/highway weighting 55/45 (spec §10)
LOAD_NAMES = ("loaded", "unloaded")
ENGINES = ("fmpy", "native")

# what each kind of run records (every step): only what its figures use. A cycle's figures
# (distance, battery energy, SOC, hitch force, trace miss) need 5 of the 17 signals of
# cycles.RECORD (the energy budget's terms are not sizing figures); the figures are the
# same to the bit as from the full record (tests/test_sizing_study.py)
RECORD = {"accel": ["car.vx", "hitch.F_axial"], "manoeuvre": ["hitch.F_axial"],
          "grade": ["hitch.F_axial"], "car": ["car.vx"],
          "cycle": ["car.x", "car.vx", "hitch.F_axial", "motor.E_elec", "motor.soc"]}


class EvaluationError(RuntimeError):
    pass


@dataclass(frozen=True)
class Plan:
    """Which runs evaluate a design. ``stop_cap`` caps every run's stop time (quick studies
    and tests; None = each scenario's own); ``step`` = communication step (None: the system's
    1 ms)."""

    accel: tuple = ("accel_0_60",)
    manoeuvres: tuple = MANOEUVRES
    grade: tuple = ("grade",)
    cycles: tuple = (CYCLE_CITY, CYCLE_HWY)
    loads: tuple = LOAD_NAMES
    critical_speed: bool = True
    payload: float = M.PAYLOAD0
    stop_cap: float | None = None
    step: float | None = None
    engine: str = "fmpy"
    # the trailer's service brake of spec §8.3 (hitch.brake): off, as the paper's trailer;
    # on, the stops of the drive cycles no longer load the hitch (≈ 1.1 kN → tens of N)
    brake: bool = False

    def payload_of(self, load: str) -> float:
        return self.payload if load == "loaded" else 0.0

    def as_dict(self) -> dict:
        return asdict(self)

    def replace(self, **kw) -> "Plan":
        d = asdict(self)
        d.update(kw)
        return Plan(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


PLANS = {
    "full": Plan(),
    # no cycles: the quick study of the CLI and the report (≈ 230 s simulated per design)
    "standard": Plan(cycles=()),
    # a reduced set for tests and smoke runs: the ramp to 60 mph and one manoeuvre, loaded
    "quick": Plan(manoeuvres=("zigzag",), grade=(), cycles=(), loads=("loaded",),
                  critical_speed=False, stop_cap=14.0),
}


# ------------------------------------------------------------------------------ availability

@functools.lru_cache(maxsize=None)
def _guids() -> dict:
    """Each FMU's GUID and the SHA-256 of its archive: the GUID follows the variable table,
    not the equations' code, so a rebuilt FMU with other physics keeps it; fmu-pack's
    archives are reproducible, so their hash changes exactly when the FMU does."""
    import hashlib

    out = {}
    for c in load_system().components.values():
        out[c.name] = {"guid": c.info.guid,
                       "sha256": hashlib.sha256(Path(c.info.path).read_bytes()).hexdigest()}
    return out


def engine_problem(engine: str) -> str | None:
    """None when ``engine`` can run; else why not (one line)."""
    if engine == "fmpy":
        return None
    if engine not in ENGINES:
        return f"--engine {engine!r}: expected one of {', '.join(ENGINES)}"
    if "engine" not in inspect.signature(S.run).parameters:
        return (f"engine {engine!r} is not available yet: trailersim.run has no engine argument "
                f"(the native master, issue 9); use --engine fmpy")
    try:
        from .. import native
        native.binary()
    except ImportError:
        return f"engine {engine!r}: trailersim.native is missing (issue 9)"
    except Exception as e:           # NativeError: not built
        return f"engine {engine!r}: {e}"
    return None


def scenario_problem(name: str) -> str | None:
    if name in S.list_scenarios():
        return None
    what = ("a drive cycle of issue 10" if name in (CYCLE_CITY, CYCLE_HWY) else "a scenario")
    return f"scenario {name!r} ({what}) does not exist yet: its figures are not evaluated"


def _stability_module():
    try:
        from .. import stability          # issue 11: trailersim stability (spec §9)
    except ImportError:
        return None
    return stability


@functools.lru_cache(maxsize=None)
def stability_fingerprint() -> str:
    """What the critical speed depends on besides the parameters: the analysis' binary."""
    import hashlib

    return hashlib.sha256(_stability_module().binary().read_bytes()).hexdigest()


def stability_problem() -> str | None:
    if _stability_module() is None:
        return ("the lateral critical speed is not evaluated: trailersim.stability (the stability "
                "analysis, issue 11) is not there")
    return None


# ------------------------------------------------------------------------------ one run

def _run_kwargs(job: dict) -> dict:
    kw = dict(mode=job["mode"], overrides=dict(job["overrides"]), components=job["components"],
              step=job["step"], record=job["record"], progress=False, stop_time=job["stop_time"])
    if job["engine"] != "fmpy":
        kw["engine"] = job["engine"]
    return kw


_BANDS: dict = {}       # scenario -> (t, v_ref(t), band high, band low, diff(t), its sum)


def _trace_miss(scenario: str, t: np.ndarray, v: np.ndarray) -> dict:
    """:func:`trailersim.cycles.trace_miss`, the same operations on the same arrays, with the
    trace's side kept per worker process: v_ref(t) and the EPA band depend only on the cycle
    and the time grid, which every run of a cycle shares (their window extrema were ≈ 0.65 s
    CPU of a design's 1.1 s of Python)."""
    from .. import cycles      # issue 10's module: present whenever a cycle scenario is

    b = _BANDS.get(scenario)
    if b is None or not np.array_equal(b[0], t):
        trace = S.scenario_trace(S.load_scenario(scenario))
        vmax, vmin = cycles._window_extrema(trace.time, trace.speed, t, cycles.EPA_TIME_TOL)
        dt = np.diff(t)
        b = _BANDS[scenario] = (t.copy(), trace.v_ref(t), vmax + cycles.EPA_SPEED_TOL,
                                vmin - cycles.EPA_SPEED_TOL, dt, np.sum(dt))
    _, vref, hi, lo, dt, sum_dt = b
    e = v - vref
    out = (v > hi) | (v < lo)
    share = float(np.sum(out[1:] * dt) / sum_dt) if len(dt) else 0.0
    return {"max_err": float(np.max(np.abs(e))), "rms_err": float(np.sqrt(np.mean(e ** 2))),
            "share_outside": share}


def _cycle_figures(res, job: dict) -> dict:
    """The sizing's figures of a run on a drive cycle, each by the formula of
    :func:`trailersim.cycles.cycle_metrics` (spec §8.4), from :data:`RECORD` ``["cycle"]``."""
    from .. import cycles

    t, x, v = res.time, res["car.x"], res["car.vx"]
    dist = float(x[-1] - x[0])
    soc = res["motor.soc"]
    soc0, soc_end = float(soc[0]), float(soc[-1])
    e = res["motor.E_elec"]
    miss = _trace_miss(job["scenario"], t, v)
    return {"distance": dist, "battery_J": float(e[-1] - e[0]), "soc_end": soc_end,
            "range_m": cycles.extrapolated_range(dist, soc0, soc_end),
            "max_abs_F": float(np.max(np.abs(res["hitch.F_axial"]))),
            "trace_max_err": miss["max_err"], "trace_rms_err": miss["rms_err"],
            "trace_share_outside": miss["share_outside"]}


def _stability_figures(job: dict) -> dict:
    st = _stability_module()
    try:
        out = st.analyse(mode=job["mode"], overrides=job["overrides"])
    except st.StabilityError as e:
        raise EvaluationError(f"stability analysis: {e}") from None
    v = out.get("critical_speed")        # m/s; null: stable over the whole scan
    top = (out.get("speed_range") or [None, math.inf])[1]
    return {"critical_speed": math.inf if v is None else float(v), "scan_max": float(top)}


def implausible(overrides: dict) -> dict:
    """``{name: (value, low, high, unit)}`` of the overrides outside their parameter's declared
    plausible range (the InputWarning of a run; the study reports each parameter once, with
    its worst value, instead of every run warning about it)."""
    from ..parameters import plausible_ranges

    ranges = plausible_ranges()
    sys_ = load_system()
    out = {}
    for k, v in overrides.items():
        r = ranges.get(k)
        if r is not None and not isinstance(v, bool) and not (r[0] <= float(v) <= r[1]):
            out[k] = (float(v), r[0], r[1], sys_.variable(k).unit or "1")
    return out


def _run_quiet(job: dict):
    """``S.run`` without the InputWarnings about the job's own overrides (the study reports
    those once per parameter, :func:`implausible`); any other warning passes as it is."""
    import warnings

    from ..errors import InputWarning, arg_name

    own = tuple(f"{arg_name('overrides')} {k}=" for k in job["overrides"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InputWarning)
        res = S.run(job["scenario"], **_run_kwargs(job))
    for w in caught:
        if not (issubclass(w.category, InputWarning) and str(w.message).startswith(own)):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return res


def _cpu() -> tuple[float, float]:
    """CPU seconds of this process and of its finished children (the native master's)."""
    t = os.times()
    return t.user + t.system, t.children_user + t.children_system


def run_job(job: dict) -> dict:
    """Run one job (no cache) and return its figures (SI units), with what it cost: wall
    ``wall_job``, CPU of this process ``cpu_python`` and of the child processes ``cpu_children``
    (bench_sizing.py's breakdown; CPU, so another process' load does not count)."""
    t0, c0 = time.perf_counter(), _cpu()
    f = _run_job(job)
    c1 = _cpu()
    f.update(wall_job=time.perf_counter() - t0, cpu_python=c1[0] - c0[0], cpu_children=c1[1] - c0[1])
    return f


def _run_job(job: dict) -> dict:
    t0 = time.perf_counter()
    if job["kind"] == "stability":
        f = _stability_figures(job)
        f["wall"] = time.perf_counter() - t0
        return f
    res = _run_quiet(job)
    f: dict = {"t_end": float(res.time[-1]), "steps": int(res.steps), "wall": res.wall_time,
               "nan": sorted(res.has_nan())}
    if "loop_cpu" in res.meta:       # the native master: its loop's CPU time, its process' wall
        f["loop_cpu"], f["wall_process"] = res.meta["loop_cpu"], res.meta["wall_process"]
    if job["kind"] == "cycle":
        f.update(_cycle_figures(res, job))
        return f
    if "car.vx" in res:
        f["t_0_60"] = res.first_crossing("car.vx", MPH60)
    if "hitch.F_axial" in res:
        F = np.abs(res["hitch.F_axial"])
        f["max_abs_F"] = float(np.max(F))
        if job["kind"] == "accel":
            reach = f.get("t_0_60")
            sel = res.time <= (reach if reach is not None else res.time[-1])
            f["max_abs_F_to_60"] = float(np.max(F[sel]))
    return f


def run_batch(jobs: list[dict], cache_root: str | None) -> dict:
    """Run a batch of jobs through the cache: ``{key: {"figures": …, "computed": bool}}``.
    Each finished run is stored at once, so a batch killed midway keeps what it finished."""
    cache = Cache(cache_root)
    out = {}
    for job in jobs:
        key = job["key"]
        hit = cache.get(key)
        if hit is not None:
            out[key] = {"figures": hit, "computed": False}
            continue
        fig = run_job(job)
        cache.put(key, fig)
        out[key] = {"figures": fig, "computed": True}
    return out


# ------------------------------------------------------------------------------ a design

@dataclass
class Evaluation:
    design: M.Design
    derived: dict
    figures: dict
    runs: dict = field(default_factory=dict)       # job name -> figures
    skipped: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"design": self.design.as_dict(), "derived": self.derived, "figures": self.figures,
                "runs": self.runs, "skipped": self.skipped}


class Evaluator:
    """Jobs and figures of designs under a :class:`Plan`."""

    def __init__(self, plan: Plan = PLANS["full"], cache_dir=None):
        problem = engine_problem(plan.engine)
        if problem:
            raise EvaluationError(problem)
        self.plan = plan
        self.cache_dir = None if cache_dir is None else str(cache_dir)
        self.skipped: list[str] = []
        avail = []
        for name in (*plan.accel, *plan.manoeuvres, *plan.grade, *plan.cycles):
            p = scenario_problem(name)
            if p:
                self.skipped.append(p)
            else:
                avail.append(name)
        self.available = set(avail)
        self.stability = plan.critical_speed and stability_problem() is None
        if plan.critical_speed and not self.stability:
            self.skipped.append(stability_problem())

    # --- jobs
    def _job(self, kind: str, scenario: str | None, load: str | None, overrides: dict,
             components=None) -> dict:
        sc = S.load_scenario(scenario) if scenario else None
        stop = None
        if sc is not None and self.plan.stop_cap is not None:
            own = S.stop_time_of(sc) if hasattr(S, "stop_time_of") else float(sc.get("stop_time", 10.0))
            stop = min(own, self.plan.stop_cap)
        job = {"kind": kind, "scenario": scenario, "load": load, "mode": 4,
               "overrides": overrides, "components": components, "stop_time": stop,
               "step": self.plan.step, "engine": self.plan.engine,
               "record": RECORD.get(kind)}
        ident = {k: v for k, v in job.items() if k not in ("load",)}
        ident.update({"scenario_spec": sc, "guids": _guids(), "version": EVAL_VERSION})
        if kind == "stability":
            ident["analysis"] = stability_fingerprint()
        job["key"] = content_key(ident)
        job["name"] = f"{scenario or kind}/{load}" if load else (scenario or kind)
        return job

    def reference_jobs(self) -> list[dict]:
        """The car alone on the 0–60 ramp (design-independent)."""
        return [self._job("car", a, None, {}, components=["car"]) for a in self.plan.accel
                if a in self.available]

    def batches(self, d: M.Design) -> list[list[dict]]:
        """One batch per load: the design's runs with that payload."""
        out = []
        for load in self.plan.loads:
            ov_lin = M.parameters(d, self.plan.payload_of(load))
            # the brake acts only on a braking demand: not part of the linearisation at speed
            ov = {**ov_lin, "hitch.brake": True} if self.plan.brake else ov_lin
            b = [self._job("accel", s, load, ov) for s in self.plan.accel if s in self.available]
            b += [self._job("manoeuvre", s, load, ov) for s in self.plan.manoeuvres if s in self.available]
            b += [self._job("grade", s, load, ov) for s in self.plan.grade if s in self.available]
            b += [self._job("cycle", s, load, ov) for s in self.plan.cycles if s in self.available]
            if self.stability:
                b.append(self._job("stability", None, load, ov_lin))
            out.append(b)
        return out

    def jobs(self, d: M.Design) -> list[dict]:
        return [j for b in self.batches(d) for j in b]

    # --- figures
    def reference(self, results: dict) -> dict:
        """The car alone's 0–60 time from the reference jobs' results."""
        jobs = self.reference_jobs()
        if not jobs:
            return {"t_car": None}
        return {"t_car": results[jobs[0]["key"]]["figures"].get("t_0_60")}

    def assemble(self, d: M.Design, results: dict, jobs: list[dict] | None = None) -> Evaluation:
        """The design's figures from ``{key: {"figures": …}}`` (every job of the design;
        ``jobs``: the ones that were run, so that a scenario file edited meanwhile does not
        change the keys looked up)."""
        runs = {j["name"]: results[j["key"]]["figures"] for j in (jobs or self.jobs(d))}
        f: dict = {"t_0_60": {}, "max_abs_F": {}, "soc_100km": {}, "range_km": {},
                   "trace_share_outside": {}, "critical_speed": {}}
        for name, r in runs.items():
            if "max_abs_F" in r:
                f["max_abs_F"][name] = r["max_abs_F"]
        for load in self.plan.loads:
            for a in self.plan.accel:
                r = runs.get(f"{a}/{load}")
                if r is not None:
                    f["t_0_60"][load] = r.get("t_0_60")
                    f.setdefault("max_abs_F_to_60", {})[load] = r.get("max_abs_F_to_60")
                    f.setdefault("t_end_accel", {})[load] = r.get("t_end")
            city, hwy = runs.get(f"{CYCLE_CITY}/{load}"), runs.get(f"{CYCLE_HWY}/{load}")
            if city and hwy:
                e_mix = (CITY_SHARE * city["battery_J"] / city["distance"]
                         + (1 - CITY_SHARE) * hwy["battery_J"] / hwy["distance"])   # J/m
                soc0 = float(load_system().start_parameters()["motor.soc0"])
                f.setdefault("e_mix_J_per_m", {})[load] = e_mix
                f["soc0"] = soc0
                f["soc_100km"][load] = soc0 - 1e5 * e_mix / d.E_bat
                f["range_km"][load] = (soc0 * d.E_bat / e_mix / 1e3) if e_mix > 0 else math.inf
                f["trace_share_outside"][load] = max(city["trace_share_outside"],
                                                     hwy["trace_share_outside"])
            st = runs.get(f"stability/{load}")
            if st is not None:
                f["critical_speed"][load] = st["critical_speed"]
        F = f["max_abs_F"]
        f["max_abs_F_all"] = max(F.values()) if F else None
        f["worst_run"] = max(F, key=F.get) if F else None
        f["nan_runs"] = sorted(n for n, r in runs.items() if r.get("nan"))
        return Evaluation(d, M.derived(d, self.plan.payload), f, runs, list(self.skipped))
