"""Like-for-like comparison of libcosim and ecos with trailersim's master (fmpy).

Sampling conventions (read off the engines' sources, then confirmed by these comparisons):

``libcosim`` (``fixed_step_algorithm``)
    every slave steps ``[t_n, t_n + h]`` with the inputs it holds (in parallel on a thread
    pool), *then* every connection is transferred (get output → set input; the input is
    applied at the next ``fmi2DoStep``). The values observed at ``t_{n+1}`` are the outputs
    read right after the step. That is trailersim's ``ordering="jacobi"`` exactly: inputs
    from the previous communication point, all step, all read; a feed-through output (hitch
    forces, ``phi``, ``delta_t``; trailer ``omega_wheel``; motor ``tau_wheel``; car ``ax``)
    recorded at ``t_{n+1}`` reflects the inputs held over the step, those of ``t_n``.
    Initialisation: as many rounds of "set inputs, read outputs" in Initialization Mode as
    there are slaves, exit, one more transfer.

``ecos`` (``fixed_step_algorithm`` + ``simulation::step``)
    for each instance: set its inputs, step, read its outputs; then all connections
    transfer; then every instance sets its (new) inputs and reads its outputs once more. The
    dynamics are the same Jacobi scheme as libcosim's (the refreshed outputs are not
    transferred: the next step's transfer overwrites them), but what is *observed* at
    ``t_{n+1}`` are outputs re-read after the inputs of ``t_{n+1}`` were set: a feed-through
    output recorded at ``t_{n+1}`` reflects the inputs of ``t_{n+1}``. Initialisation: the
    parameter set is applied in Initialization Mode, as many rounds of set/get + transfer
    as there are instances, exit, read, transfer, set, read.

Configured identically here by :class:`EngineMaster` (trailersim's :class:`Master`,
``ordering="jacobi"``): it passes the engine's clock to ``fmi2DoStep``
(:func:`engine_clock`: libcosim's integer nanoseconds and per-step ``t_{n+1} − t_n``, ecos's
running sum), and for ecos it re-reads after each step's read-out: one transfer from those
outputs (the scenario signals at ``t_{n+1}``), every FMU sets its inputs and is read again for
the record, and the *un-re-read* outputs go to the next step. With both, every output of
every FMU agrees bit for bit (docs/interop.md has the figures of each part alone).
(trailersim's default, Gauss–Seidel car → trailer → hitch → motor, is a different scheme: no
engine here offers it.)

Deviation of a variable: ``max_t |engine − trailersim| / (1 + |trailersim|)`` over the
common samples (libcosim: ``t_1 … t_N``, its observer has no sample before the first step;
ecos: ``t_0 … t_N``); the gate is 1e-9.
"""

from __future__ import annotations

import tempfile
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..master import Master, Result
from ..system import System

TOLERANCE = 1e-9
CONVENTIONS = ("libcosim", "ecos")


def engine_clock(convention: str, t0: float, h: float, n_steps: int) -> np.ndarray:
    """The ``currentCommunicationPoint`` each engine passes to ``fmi2DoStep`` at step n.

    libcosim keeps time as integer nanoseconds: ``t_n = (n·h_ns)/1e9`` (std::chrono's
    conversion to double seconds, correctly rounded), and passes the step size
    ``t_{n+1} − t_n`` of that clock (``to_double_duration``: it varies by ulps from step to
    step); ecos keeps a running sum
    ``t_{n+1} = t_n + h``; trailersim computes ``t0 + n·h``. The three differ in the last
    bits, and the FMUs integrate over ``[t, t + h]`` as given, so like-for-like means the same
    clock too (the hitch spring, k = 2e5 N/m between positions of ~500 m, turns one ulp of
    position, 6e-14 m, into 1e-8 N).
    """
    n = np.arange(n_steps + 1)
    if convention == "libcosim":
        h_ns = int(round(h * 1e9))
        t0_ns = int(round(t0 * 1e9))
        return np.array([float(t0_ns + k * h_ns) / 1e9 for k in n])
    if convention == "ecos":
        out = np.empty(n_steps + 1)
        t = float(t0)
        for k in n:
            out[k] = t
            t = t + h
        return out
    return t0 + n * h


class EngineMaster(Master):
    """trailersim's Jacobi loop configured like an engine (see the module docstring):

    * ``clock``: the communication points the engine passes (:func:`engine_clock`);
    * ``refresh``: after each step's read-out, one transfer (the scenario signals at
      ``t_{n+1}``), every FMU sets its inputs and is read again *for the record*; the next
      step starts from the un-refreshed outputs (ecos's observation).
    """

    def __init__(self, *a, clock: str = "trailersim", refresh: bool = False, **kw):
        super().__init__(*a, **kw)
        if self.ordering != "jacobi":
            raise ValueError("EngineMaster: ordering must be 'jacobi'")
        self.clock = clock
        self.refresh = refresh
        self._after_step = False
        self._refreshing = False
        self._saved = None
        self._last_n = 0
        self._clock = None

    def run(self, stop_time, **kw):
        n_steps = int(round((stop_time - self.t0) / self.h))
        self._clock = engine_clock(self.clock, self.t0, self.h, n_steps + 1)
        return super().run(stop_time, **kw)

    def _build(self, units):
        super()._build(units)
        self._order_units = [units[n] for n in self.order]
        self._n_out = len(self.slot) - len(self._sig_names)
        for u in self._order_units:
            f = u.f_do_step

            def stepped(comp, t, h, flag, _f=f):
                n = int(round((t - self.t0) / self.h))
                self._after_step = True
                self._last_n = n
                t_e = float(self._clock[n])
                # libcosim's step size is t_{n+1} − t_n of its own clock (to_double_duration)
                h_e = float(self._clock[n + 1]) - t_e if self.clock == "libcosim" else h
                return _f(comp, t_e, h_e, flag)

            u.f_do_step = stepped

    def _gather(self, u):
        if self._saved is not None and not self._refreshing:
            vals, bvals = self._saved
            self.vals[:self._n_out] = vals
            self.bvals[:] = bvals
            self._saved = None
        super()._gather(u)

    def _get_outputs(self, u, t):
        Master._get_outputs(u, t)
        if not (self.refresh and self._after_step and u is self._order_units[-1]):
            return
        self._after_step = False
        saved = (self.vals[:self._n_out].copy(), self.bvals.copy())
        sig_now = self.vals[self._sig_slots].copy()
        if self._sig_names:   # the signals at t_{n+1} (trailersim's grid t0 + k·h)
            t_next = self.t0 + (self._last_n + 1) * self.h
            self.vals[self._sig_slots] = [self.signals[n].at(t_next).item() for n in self._sig_names]
        self._refreshing = True
        try:
            for v in self._order_units:      # one transfer from the step's outputs,
                self._gather(v)
            for v in self._order_units:      # then every FMU sets and reads (ecos order)
                self._set_inputs(v, t)
                Master._get_outputs(v, t)
        finally:
            self._refreshing = False
        self.vals[self._sig_slots] = sig_now
        self._saved = saved


def system_outputs(system: System) -> list[str]:
    """Every Real and Boolean output of every component (what the comparison covers)."""
    return [f"{c.name}.{v.name}" for c in system.components.values()
            for v in c.info.variables.values()
            if v.causality == "output" and v.type in ("Real", "Boolean")]


def reference(scenario, convention: str, mode: int | None = 4, overrides: dict | None = None,
              record: list[str] | None = None, stop_time: float | None = None,
              step: float | None = None, system=None, clock: str | None = None) -> Result:
    """trailersim's master configured like the engine (``convention``); ``clock`` overrides
    the convention's clock (``"trailersim"``: trailersim's own ``t0 + n·h``)."""
    from ..scenario import prepare

    if convention not in CONVENTIONS:
        raise ValueError(f"convention {convention!r}: expected one of {CONVENTIONS}")
    master, stop, info = prepare(scenario, mode=mode, overrides=overrides, step=step,
                                 ordering="jacobi", record=record, system=system)
    master = EngineMaster(master.system, parameters=master.parameters, signals=master.signals,
                          step=master.h, ordering="jacobi", order=master.order,
                          record=master.record, clock=clock or convention,
                          refresh=(convention == "ecos"))
    res = master.run(stop if stop_time is None else stop_time, progress=False)
    res.meta.update({"scenario": info["scenario"], "mode": mode, "convention": convention,
                     "trim": info["trim"]})
    return res


@dataclass
class Comparison:
    engine: str
    scenario: str
    mode: int | None
    samples: int
    max_rel: float                                   # over every variable
    worst: str                                       # the variable of max_rel
    per_variable: dict[str, float] = field(default_factory=dict)
    wall: dict[str, float] = field(default_factory=dict)
    engine_result: Result | None = field(default=None, repr=False)
    reference_result: Result | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.max_rel <= TOLERANCE

    def table(self, names=None) -> str:
        names = names or list(self.per_variable)
        rows = [f"| `{n}` | {self.per_variable[n]:.2e} |" for n in names]
        return "| variable | max rel. deviation |\n|---|---|\n" + "\n".join(rows)


def deviations(engine_res: Result, ref: Result, first_sample: int) -> tuple[dict[str, float], int]:
    """Max relative deviation per variable over the engine's samples (aligned on the step)."""
    n = len(engine_res.time)
    idx = np.arange(first_sample, first_sample + n)
    if idx[-1] >= len(ref.time):
        raise ValueError(f"engine has {n} samples from {first_sample}, reference {len(ref.time)}")
    if np.max(np.abs(ref.time[idx] - engine_res.time)) > 1e-9:
        raise ValueError("engine and reference sample different instants")
    out = {}
    for name, y in engine_res.values.items():
        r = ref[name][idx]
        d = np.abs(y - r) / (1.0 + np.abs(r))
        out[name] = float(np.max(d)) if np.all(np.isfinite(d)) else float("inf")
    return out, n


def compare(scenario, engine: str = "libcosim", mode: int | None = 4,
            overrides: dict | None = None, ssp: str | Path | None = None,
            stop_time: float | None = None, record: list[str] | None = None,
            keep: bool = False) -> Comparison:
    """Export the scenario as an SSP (unless ``ssp`` is given), run it in ``engine``, run
    trailersim's master with the engine's convention, and compare every output."""
    from . import engines
    from .export import resolve, write_ssp

    spec = resolve(scenario, mode=mode, overrides=overrides)
    rec = record or system_outputs(spec.system)
    with tempfile.TemporaryDirectory(prefix="trailersim_cmp_") as tmp:
        t0 = _time.perf_counter()
        path = Path(ssp) if ssp else write_ssp(spec, Path(tmp) / f"{spec.name}.ssp")
        t_export = _time.perf_counter() - t0
        er = engines.run(engine, path, rec, stop_time=stop_time)
    ref = reference(scenario, engine, mode=mode, overrides=overrides, record=rec,
                    stop_time=stop_time)
    per, n = deviations(er, ref, er.meta["first_sample"])
    worst = max(per, key=per.get)
    wall = {"export": t_export, f"{engine}_load": er.meta["load_time"],
            f"{engine}_run": er.meta["wall_time"], f"{engine}_process": er.meta["wall_process"],
            "trailersim_run": ref.meta["wall_time"]}
    return Comparison(engine=engine, scenario=ref.meta["scenario"], mode=mode, samples=n,
                      max_rel=per[worst], worst=worst, per_variable=per, wall=wall,
                      engine_result=er if keep else None, reference_result=ref if keep else None)


__all__ = ["EngineMaster", "engine_clock", "reference", "compare", "Comparison", "deviations",
           "system_outputs", "TOLERANCE", "CONVENTIONS"]

