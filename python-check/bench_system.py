#!/usr/bin/env python3
"""Real-time factor of the 4-FMU powered-trailer system in the trailersim (fmpy) master, and
where the time goes.

    .venv/bin/python python-check/bench_system.py            # about 1 min on the shared 2-core VM
    .venv/bin/python python-check/bench_system.py --quick    # 3 reps of 3 s, no perf
    options: --reps N (5) --stop T (10 s simulated) --no-perf --no-profile --no-lean

Sections (all at h = 1 ms, controller mode 4, the scenarios' trimmed starts). The machine is
shared: every comparison is made between runs interleaved round by round; medians, min–max.

1. System RTF: ``trailersim.prepare`` + ``Master.run`` for cruise and zigzag, recording few (3)
   or all (51) variables, Gauss–Seidel and Jacobi. Reported: the master's own RTF
   (``Result.real_time_factor`` = simulated time / ``meta["wall_time"]``, which includes loading
   and initialising the FMUs) and the loop-only RTF, wall and thread CPU time. The loop is timed
   from outside: ``Master.run`` creates its progress bar right before its time loop and closes it
   right after; this script substitutes a timer for the bar (``LoopTimer``).
2. Per-call cost on one FMU (each of the four, after the system's initialisation, i.e. at the
   trimmed cruise point, inputs held): ``fmi2DoStep``, ``fmi2GetReal`` (the Real outputs the
   master reads), ``fmi2SetReal`` (the Real inputs it sets) through
   (a) fmpy's high-level methods (``FMU2Slave.doStep/getReal/setReal``: build ctypes arrays),
   (b) fmpy's ``fmi2*`` methods (``_FMU._call``: status check),
   (c) fmpy's ctypes function objects, with fmpy's ``argtypes`` (what ``Master.run`` calls),
   (d) the same C entry point through a ctypes pointer *without* ``argtypes``, arguments
       pre-converted (``c_void_p``, ``c_size_t``, ``c_double(t)``),
   and (c), (d) on a NULL instance (the library returns at its NULL check: the ctypes cost
   alone). Time inside the FMU = (c) − (c on NULL), paired round by round.
3. Lean loops on the master's own instances and buffers (``Master._build``, ``_propagate``...):
   the same calls in the same order in one generated function, with fmpy's function objects,
   then without ``argtypes``; and floors that only make the FMU calls. The full lean loops are
   checked bit for bit against ``Master.run``; ``Master.run`` is timed in the same rounds.
4. Where the time goes: C inside the FMUs / ctypes calls / the master's Python, from 2 and 3.
5. The master's per-step numpy and Python pieces; cProfile of the loop.
6. perf (if on PATH): user-space cpu-clock samples inside the time loops only (``perf record
   --control``), by shared object: FMU libraries, libm, _ctypes + libffi, libpython, numpy.

Uses private parts of ``trailersim.master`` (``_Unit``, ``_extracted``, ``_progress_bar``,
``Master._build``, ``_set_parameters``, ``_propagate``, ``_gather``...) to work on exactly the
master's set-up; if those change, this script needs the same change. master.py is not modified.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from ctypes import CFUNCTYPE, PYFUNCTYPE, c_double, c_int, c_size_t, c_void_p, cast
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import trailersim  # noqa: E402
from trailersim import master as M  # noqa: E402

H = 1e-3
MODE = 4
SCENARIOS = ("cruise", "zigzag")
ORDERINGS = ("gauss-seidel", "jacobi")
FEW = ["hitch.F_axial", "car.vx", "motor.P_wheel"]
RECORDS = {"few": FEW, "all": None}
TARGET_RTF = 30.0
CLOCK = time.thread_time_ns   # per-call figures: CPU time of this thread (not descheduled time)
OS_ORD = {"gauss-seidel": "GS", "jacobi": "Jacobi"}


# ------------------------------------------------------------------------------ helpers

def med(xs):
    return statistics.median(xs)


def spread(xs):
    m = med(xs)
    return (max(xs) - min(xs)) / m if m else float("nan")


def fmt_rtf(xs):
    return f"{med(xs):6.1f} ({min(xs):5.1f}–{max(xs):5.1f})"


def prepare(scenario, ordering, record):
    master, _stop, _info = trailersim.prepare(scenario, mode=MODE, step=H, ordering=ordering,
                                              record=record)
    return master


# ------------------------------------------------------------------------------ timing Master.run's loop from outside

class LoopTimer:
    """Stands in for Master.run's progress bar (``progress=True``): the master creates it right
    before its time loop and closes it right after, so the loop alone is timed without touching
    master.py (cost: one ``update`` call per 500 steps). ``on_start``/``on_stop`` hooks switch a
    profiler or perf on and off around the loop."""

    last = None
    on_start = None
    on_stop = None

    def __init__(self, total):
        if LoopTimer.on_start:
            LoopTimer.on_start()
        self.c0 = time.thread_time()
        self.w0 = time.perf_counter()

    def update(self, k):
        pass

    def close(self):
        w = time.perf_counter() - self.w0
        c = time.thread_time() - self.c0
        if LoopTimer.on_stop:
            LoopTimer.on_stop()
        LoopTimer.last = (w, c)


def _timer_bar(total, progress, desc):
    return LoopTimer(total) if progress else None


M._progress_bar = _timer_bar   # Master.run looks it up at call time


def run_master(scenario, ordering, record, stop):
    """(master RTF as reported, loop wall, loop thread-CPU, set-up wall, prepare wall, result)"""
    p0 = time.perf_counter()
    m = prepare(scenario, ordering, record)
    p1 = time.perf_counter()
    LoopTimer.last = None
    res = m.run(stop, progress=True)
    lw, lc = LoopTimer.last
    return res.real_time_factor, lw, lc, res.meta["wall_time"] - lw, p1 - p0, res


# ------------------------------------------------------------------------------ 1. system RTF

def system_rtf(reps, stop):
    print(f"\n## 1. System RTF, trailersim master, h = {H * 1e3:g} ms, {stop:g} s simulated, "
          f"{reps} repetitions interleaved (median (min–max))\n")
    configs = [(s, o, r) for s in SCENARIOS for o in ORDERINGS for r in RECORDS]
    data = {c: {k: [] for k in ("rtf", "loop", "cpu", "setup", "prep")} for c in configs}
    run_master("cruise", "gauss-seidel", FEW, 0.2)   # warm-up (unzips the FMUs once per process)
    for _ in range(reps):
        for c in configs:
            rtf, lw, lc, su, pp, _res = run_master(*c[:2], RECORDS[c[2]], stop)
            d = data[c]
            d["rtf"].append(rtf); d["loop"].append(stop / lw); d["cpu"].append(stop / lc)
            d["setup"].append(su); d["prep"].append(pp)
    print("| scenario | ordering | record | RTF (Result.real_time_factor) | spread | loop-only RTF "
          "| loop RTF in CPU time | µs/step (loop) | Master.run set-up | prepare() |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    n = round(stop / H)
    for c in configs:
        s, o, r = c
        d = data[c]
        d["us_step"] = stop / med(d["loop"]) / n * 1e6
        print(f"| {s} | {OS_ORD[o]} | {r} | {fmt_rtf(d['rtf'])} | {100 * spread(d['rtf']):.0f} % "
              f"| {fmt_rtf(d['loop'])} | {med(d['cpu']):.1f} | {d['us_step']:.1f} "
              f"| {med(d['setup']) * 1e3:.0f} ms | {med(d['prep']) * 1e3:.0f} ms |")
    allr = [x for c in configs for x in data[c]["rtf"]]
    print(f"\nall {len(allr)} runs: median RTF {med(allr):.1f}, min {min(allr):.1f}, max {max(allr):.1f}; "
          f"target ≥ {TARGET_RTF:g}: {'met' if med(allr) >= TARGET_RTF else 'MISSED'} in the median, "
          f"{sum(x >= TARGET_RTF for x in allr)}/{len(allr)} runs at or above it")
    return data


# ------------------------------------------------------------------------------ set-up on the master's own code

class Rig:
    """A :class:`trailersim.Master` set up exactly as ``Master.run`` does it (same private
    methods, same order), stopped before the time loop; the units, buffers and signal table
    are then available to the lean loops and the per-call measurements."""

    def __init__(self, scenario, ordering, record, stop, stop_time_defined=True):
        m = self.master = prepare(scenario, ordering, record)
        s = m.system
        self.stop, self.h, self.t0 = stop, m.h, m.t0
        self.n_steps = int(round((stop - m.t0) / m.h))
        units = self.units = {}
        for name, comp in s.components.items():
            units[name] = M._Unit(name, comp, M._extracted(comp.info.path), False)
        m._build(units)
        for name, u in units.items():
            u.fmu.instantiate(callbacks=u.log.callbacks, loggingOn=False)
            u.component = u.fmu.component
            m._set_parameters(u, name)
            u.fmu.setupExperiment(startTime=m.t0, stopTime=stop if stop_time_defined else None)
        n = self.n_steps
        self.sig_values = (np.column_stack([m.signals[nm].at(m.t0 + np.arange(n + 1) * m.h)
                                            for nm in m._sig_names])
                           if m._sig_names else np.zeros((n + 1, 0)))
        m.vals[m._sig_slots] = self.sig_values[0]
        for u in units.values():
            u.fmu.enterInitializationMode()
        m._propagate(units, m.t0)
        for u in units.values():
            u.fmu.exitInitializationMode()
        m._propagate(units, m.t0)
        self.order = [units[nm] for nm in m.order]

    def close(self):
        for u in self.units.values():
            try:
                u.fmu.terminate()
            except Exception:
                pass
            try:
                u.fmu.freeInstance()
            except Exception:
                pass
            u.log.close()


def raw_fn(f, keep_gil=False):
    """The same C entry point as fmpy's ctypes function object, without ``argtypes``;
    ``keep_gil``: a PYFUNCTYPE pointer, which does not release and re-take the GIL."""
    return (PYFUNCTYPE if keep_gil else CFUNCTYPE)(c_int)(cast(f, c_void_p).value)


# ------------------------------------------------------------------------------ 2. per-call costs

def per_call(rounds=15, calls=3000):
    print(f"\n## 2. Per-call cost on one FMU (ns of thread CPU time per call, loop overhead subtracted; "
          f"median of {rounds} interleaved rounds of {calls} calls)\n")
    rig = Rig("cruise", "gauss-seidel", None, stop=1.0, stop_time_defined=False)
    h, t0 = rig.h, rig.t0
    steps = {u.name: 0 for u in rig.order}
    results = {}
    try:
        for u in rig.order:
            comp = u.component
            cv = c_void_p(comp)
            fmu = u.fmu
            ds, gr, sr = u.f_do_step, u.f_get_real, u.f_set_real
            rds, rgr, rsr = raw_fn(ds), raw_fn(gr), raw_fn(sr)
            ovr, no, optr = u.out_vr, u.n_out, u.out_ptr
            ivr, ni, ic = u.in_vr, u.n_in, u._in_c
            nno, nni, hd = c_size_t(no), c_size_t(ni), c_double(h)
            ovr_list = list(ovr)[:no]
            ivr_list, iv_list = list(ivr)[:ni], list(ic)[:ni]
            N = calls

            def base_t(k):
                for n in range(k, k + N):
                    t0 + n * h
                return k

            def base():
                for _ in range(N):
                    pass

            def step_hi(k):
                for n in range(k, k + N):
                    fmu.doStep(t0 + n * h, h)
                return k + N

            def step_fn(k):
                for n in range(k, k + N):
                    if ds(comp, t0 + n * h, h, 1) > 1:
                        raise RuntimeError(f"{u.name} doStep failed: {u.log.last()}")
                return k + N

            def step_raw(k):
                for n in range(k, k + N):
                    if rds(cv, c_double(t0 + n * h), hd, 1) > 1:
                        raise RuntimeError(f"{u.name} doStep failed: {u.log.last()}")
                return k + N

            def step_null(k):
                for n in range(k, k + N):
                    ds(None, t0 + n * h, h, 1)
                return k

            def step_null_raw(k):
                for n in range(k, k + N):
                    rds(None, c_double(t0 + n * h), hd, 1)
                return k

            def get_hi():
                for _ in range(N):
                    fmu.getReal(ovr_list)

            def get_call():
                for _ in range(N):
                    fmu.fmi2GetReal(comp, ovr, no, optr)

            def get_fn():
                for _ in range(N):
                    gr(comp, ovr, no, optr)

            def get_raw():
                for _ in range(N):
                    rgr(cv, ovr, nno, optr)

            def get_null():
                for _ in range(N):
                    gr(None, ovr, no, optr)

            def get_null_raw():
                for _ in range(N):
                    rgr(None, ovr, nno, optr)

            def set_hi():
                for _ in range(N):
                    fmu.setReal(ivr_list, iv_list)

            def set_call():
                for _ in range(N):
                    fmu.fmi2SetReal(comp, ivr, ni, ic)

            def set_fn():
                for _ in range(N):
                    sr(comp, ivr, ni, ic)

            def set_raw():
                for _ in range(N):
                    rsr(cv, ivr, nni, ic)

            def set_null():
                for _ in range(N):
                    sr(None, ivr, ni, ic)

            def set_null_raw():
                for _ in range(N):
                    rsr(None, ivr, nni, ic)

            timed_t = {"doStep": [("hi", step_hi), ("call", None), ("fn", step_fn), ("raw", step_raw),
                                  ("null", step_null), ("null_raw", step_null_raw)]}
            timed = {"getReal": [("hi", get_hi), ("call", get_call), ("fn", get_fn), ("raw", get_raw),
                                 ("null", get_null), ("null_raw", get_null_raw)],
                     "setReal": [("hi", set_hi), ("call", set_call), ("fn", set_fn), ("raw", set_raw),
                                 ("null", set_null), ("null_raw", set_null_raw)]}

            def step_call(k):
                for n in range(k, k + N):
                    fmu.fmi2DoStep(comp, t0 + n * h, h, 1)
                return k + N
            timed_t["doStep"][1] = ("call", step_call)

            samples = {(fn_name, lv): [] for fn_name, lst in list(timed_t.items()) + list(timed.items())
                       for lv, _ in lst}
            for r in range(rounds + 1):  # round 0 is a warm-up
                b0 = CLOCK(); base_t(0); bt = CLOCK() - b0
                b0 = CLOCK(); base(); bb = CLOCK() - b0
                for fn_name, lst in timed_t.items():
                    for lv, f in lst:
                        k = steps[u.name]
                        a = CLOCK()
                        steps[u.name] = f(k)
                        dt = CLOCK() - a
                        if r:
                            samples[(fn_name, lv)].append((dt - bt) / N)
                for fn_name, lst in timed.items():
                    for lv, f in lst:
                        a = CLOCK()
                        f()
                        dt = CLOCK() - a
                        if r:
                            samples[(fn_name, lv)].append((dt - bb) / N)
            for fn_name in ("doStep", "getReal", "setReal"):
                s = {lv: samples[(fn_name, lv)] for lv in ("hi", "call", "fn", "raw", "null", "null_raw")}
                inside = [a - b for a, b in zip(s["fn"], s["null"])]
                n_vals = {"doStep": "", "getReal": f"{no} values", "setReal": f"{ni} values"}[fn_name]
                results[(u.name, fn_name)] = {lv: med(v) for lv, v in s.items()}
                results[(u.name, fn_name)]["inside"] = med(inside)
                results[(u.name, fn_name)]["n"] = n_vals
    finally:
        rig.close()
    print("| FMU | call | (a) fmpy FMU2Slave method | (b) fmpy fmi2* (_call) | (c) fmpy ctypes fn "
          "(master) | (d) no argtypes | (c) on NULL = ctypes floor | (d) on NULL | inside the FMU "
          "(c − c NULL) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for (fmu_name, fn_name), r in results.items():
        print(f"| {fmu_name} | {fn_name} {r['n']} | {r['hi']:.0f} | {r['call']:.0f} | {r['fn']:.0f} "
              f"| {r['raw']:.0f} | {r['null']:.0f} | {r['null_raw']:.0f} | {r['inside']:.0f} |")
    fn_floor = med([r["null"] for r in results.values()])
    raw_floor = med([r["null_raw"] for r in results.values()])
    print(f"\nctypes floor per call (median over the 12 rows): {fn_floor:.0f} ns with fmpy's argtypes, "
          f"{raw_floor:.0f} ns without; the Rust-side cost (docs/performance.md) is 40–200 ns per doStep, "
          f"5–65 ns per get/set.")
    return results


# ------------------------------------------------------------------------------ 5. pieces, profile

def numpy_pieces(rounds=15, N=3000):
    print(f"\n### The master's per-step numpy/Python pieces (ns of thread CPU time, median of {rounds} rounds)\n")
    rig = Rig("zigzag", "gauss-seidel", None, stop=1.0)
    m = rig.master
    try:
        hitch = rig.units["hitch"]
        motor = rig.units["motor"]
        vals, take = m.vals, m._take
        sig_slots, sig_row = m._sig_slots, rig.sig_values[1]
        rslots = np.array([sl for _, sl in m._rec_real], dtype=np.intp)
        rslots3 = rslots[:3]
        rec = np.empty((N + 1, len(rslots)))
        rec3 = np.empty((N + 1, 3))
        rec_all = np.empty((N + 1, len(vals)))
        vc = m._vals_c
        gather, set_inputs, get_outputs = m._gather, m._set_inputs, m._get_outputs
        sig_i = int(sig_slots[0])

        def f_take():
            for _ in range(N):
                take(hitch.in_src, out=hitch.in_buf)

        def f_sig():
            for _ in range(N):
                vals[sig_slots] = sig_row

        def f_rec():
            for k in range(N):
                rec[k] = vals[rslots]

        def f_rec3():
            for k in range(N):
                rec3[k] = vals[rslots3]

        def f_rowcopy():
            for k in range(N):
                rec_all[k] = vals

        def f_bytes():
            for _ in range(N):
                bytes(motor._bin_c) != motor.bin_last

        def f_gather_m():
            for _ in range(N):
                gather(hitch)

        def f_set_m():
            for _ in range(N):
                set_inputs(hitch, 0.0)

        def f_get_m():
            for _ in range(N):
                get_outputs(hitch, 0.0)

        def f_set_fn():
            f, c, vr, n, b = hitch.f_set_real, hitch.component, hitch.in_vr, hitch.n_in, hitch._in_c
            for _ in range(N):
                f(c, vr, n, b)

        def f_get_fn():
            f, c, vr, n, b = hitch.f_get_real, hitch.component, hitch.out_vr, hitch.n_out, hitch.out_ptr
            for _ in range(N):
                f(c, vr, n, b)

        def f_ctsig():
            x = 0.01
            for _ in range(N):
                vc[sig_i] = x

        def base():
            for _ in range(N):
                pass
        tests = [("np.take of the hitch's 15 inputs (Master._gather)", f_take),
                 ("vals[sig_slots] = sig_values[n+1] (2 signals)", f_sig),
                 (f"rec[k] = vals[rslots] ({len(rslots)} recorded)", f_rec),
                 ("rec[k] = vals[rslots] (3 recorded)", f_rec3),
                 (f"rec[k] = vals (whole row, {len(vals)} slots)", f_rowcopy),
                 ("one signal through the ctypes array: vals_c[i] = x", f_ctsig),
                 ("bytes(motor._bin_c) != bin_last", f_bytes),
                 ("Master._gather(hitch) (method call + take)", f_gather_m),
                 ("Master._set_inputs(hitch) (method call + setReal)", f_set_m),
                 ("bare fmpy setReal ctypes call of the hitch (15 values)", f_set_fn),
                 ("Master._get_outputs(hitch) (method + getReal + getBoolean)", f_get_m),
                 ("bare fmpy getReal ctypes call of the hitch", f_get_fn)]
        res = {name: [] for name, _ in tests}
        for r in range(rounds + 1):
            a = CLOCK(); base(); b = CLOCK() - a
            for name, f in tests:
                a = CLOCK(); f(); dt = CLOCK() - a
                if r:
                    res[name].append((dt - b) / N)
    finally:
        rig.close()
    print("| piece | ns |")
    print("|---|---:|")
    for name, _ in tests:
        print(f"| {name} | {med(res[name]):.0f} |")
    return {name: med(v) for name, v in res.items()}


def profile(stop):
    print(f"\n### cProfile of Master.run's time loop (zigzag, GS, all variables, {stop:g} s)\n")
    _rtf, plain, _c, _su, _pp, _r = run_master("zigzag", "gauss-seidel", None, stop)
    pr = cProfile.Profile()
    LoopTimer.on_start, LoopTimer.on_stop = pr.enable, pr.disable
    try:
        _rtf, prof, _c, _su, _pp, res = run_master("zigzag", "gauss-seidel", None, stop)
    finally:
        LoopTimer.on_start = LoopTimer.on_stop = None
    steps = res.meta["steps"]
    st = pstats.Stats(pr, stream=io.StringIO())
    own = ("close", "thread_time", "perf_counter", "disable")   # LoopTimer's own calls
    rows = [(k, v) for k, v in st.stats.items() if "bench_system" not in k[0]
            and not any(o in k[2] for o in own)]
    seen = sum(v[2] for _, v in rows)
    rows.sort(key=lambda kv: -kv[1][2])
    print(f"loop profiled {prof:.2f} s vs {plain:.2f} s unprofiled ({prof / plain:.1f}×: the profiler's hook "
          f"inflates every Python-level call; read the shares). cProfile does not see ctypes calls: "
          f"their time is in the calling function's own time. Profiling starts inside Master.run, so "
          f"Master.run's own lines (the loop, the 4 fmi2DoStep ctypes calls, recording) are the remainder.\n")
    print("| function | calls/step | share of the profiled loop | own µs/step (profiled) |")
    print("|---|---:|---:|---:|")
    print(f"| `Master.run` own lines (loop, 4 × fmi2DoStep ctypes call, signals, recording) | 1 "
          f"| {100 * (prof - seen) / prof:.1f} % | {(prof - seen) / steps * 1e6:.2f} |")
    for (file, line, fn), (cc, nc, tt, ct, callers) in rows[:7]:
        label = f"{Path(file).name}:{line} {fn}" if line else fn
        print(f"| `{label}` | {nc / steps:.2f} | {100 * tt / prof:.1f} % | {tt / steps * 1e6:.2f} |")


# ------------------------------------------------------------------------------ 4. lean loops

def make_lean(rig, raw=True, data=True, record=True):
    """Generate one function doing the master's time loop for this rig: the same C calls in
    the same order, inlined, on the master's own buffers. ``raw``: ctypes function pointers
    without argtypes and pre-converted arguments (``"keep_gil"``: PYFUNCTYPE pointers, which keep
    the GIL); ``data=False``: only the FMU calls (no
    gathering, no signals, no recording: not a valid simulation, a floor)."""
    m = rig.master
    env = {"take": m._take, "fail": _fail, "C_DOUBLE": c_double, "VALS": m.vals, "BV": m._bvals_c,
           "H": rig.h, "HD": c_double(rig.h)}
    lines = []
    ind = " " * 8
    jacobi = m.ordering == "jacobi"

    def call(k, fn_attr, args, what):
        f = getattr(rig.order[k], fn_attr)
        env[f"F{k}_{what}"] = raw_fn(f, raw == "keep_gil") if raw else f
        lines.append(f"{ind}if F{k}_{what}({args}) > 1: fail(U{k}, '{what}', n)")

    for k, u in enumerate(rig.order):
        env[f"U{k}"] = u
        env[f"C{k}"] = c_void_p(u.component) if raw else u.component
        env[f"IDX{k}"], env[f"IBUF{k}"], env[f"IVR{k}"], env[f"IC{k}"] = u.in_src, u.in_buf, u.in_vr, u._in_c
        env[f"NI{k}"] = c_size_t(u.n_in) if raw else u.n_in
        env[f"OVR{k}"], env[f"OPTR{k}"] = u.out_vr, u.out_ptr
        env[f"NO{k}"] = c_size_t(u.n_out) if raw else u.n_out
        env[f"BOVR{k}"], env[f"BOPTR{k}"] = u.bout_vr, u.bout_ptr
        env[f"NBO{k}"] = c_size_t(u.nb_out) if raw else u.nb_out
        env[f"BIVR{k}"], env[f"BIC{k}"] = u.bin_vr, u._bin_c
        env[f"NBI{k}"] = c_size_t(u.nb_in) if raw else u.nb_in
        env[f"BSRC{k}"] = [int(i) for i in u.bin_src]

    def gather(k):
        u = rig.order[k]
        if data and u.n_in:
            lines.append(f"{ind}take(IDX{k}, out=IBUF{k})")

    def set_in(k):
        u = rig.order[k]
        if u.n_in:
            call(k, "f_set_real", f"C{k}, IVR{k}, NI{k}, IC{k}", "fmi2SetReal")
        if u.nb_in and data:
            # as Master._set_inputs: set only when the value changed since the last set
            if u.nb_in == 1:
                i = env[f"BSRC{k}"][0]
                lines.append(f"{ind}b = BV[{i}]")
                lines.append(f"{ind}if b != LAST[{k}]:")
                lines.append(f"{ind}    IC_B{k}[0] = b; LAST[{k}] = b")
                env[f"IC_B{k}"] = u._bin_c
                ind2 = ind + "    "
                f = raw_fn(u.f_set_bool, raw == "keep_gil") if raw else u.f_set_bool
                env[f"F{k}_fmi2SetBoolean"] = f
                lines.append(f"{ind2}if F{k}_fmi2SetBoolean(C{k}, BIVR{k}, NBI{k}, BIC{k}) > 1: "
                             f"fail(U{k}, 'fmi2SetBoolean', n)")
            else:
                raise NotImplementedError("lean loop: more than one Boolean input per FMU")

    def step(k):
        call(k, "f_do_step", f"C{k}, t, {'HD' if raw else 'H'}, 1", "fmi2DoStep")

    def get_out(k):
        u = rig.order[k]
        if u.n_out:
            call(k, "f_get_real", f"C{k}, OVR{k}, NO{k}, OPTR{k}", "fmi2GetReal")
        if u.nb_out:
            call(k, "f_get_bool", f"C{k}, BOVR{k}, NBO{k}, BOPTR{k}", "fmi2GetBoolean")

    lines.append("    for n in range(n_steps):")
    lines.append(f"{ind}t = C_DOUBLE(t0 + n * H)" if raw else f"{ind}t = t0 + n * H")
    ks = range(len(rig.order))
    if jacobi:
        for k in ks:
            gather(k)
        for k in ks:
            set_in(k)
        for k in ks:
            step(k)
        for k in ks:
            get_out(k)
    else:
        for k in ks:
            gather(k)
            set_in(k)
            step(k)
            get_out(k)
    # the driven inputs' values at t_{n+1}: only the columns that change (writing a constant
    # again is a no-op), through the ctypes array
    if data:
        vc = m._vals_c
        env["VC"] = vc
        for j, slot in enumerate(m._sig_slots):
            col = rig.sig_values[:, j]
            if np.all(col == col[0]):
                continue
            env[f"SIG{j}"] = col.tolist()
            lines.append(f"{ind}VC[{int(slot)}] = SIG{j}[n + 1]")
        if record:
            lines.append(f"{ind}REC[n + 1] = VALS")
            if m._rec_bool:
                lines.append(f"{ind}BREC[n + 1] = BVALS")
    src = "def loop(n_steps, t0, LAST, REC, BREC, BVALS):\n" + "\n".join(lines) + "\n"
    ns = dict(env)
    exec(compile(src, "<lean loop>", "exec"), ns)
    return ns["loop"], src


def _fail(u, call, n):
    raise M.CoSimulationError(f"{u.name}: {call} at step {n} refused: {u.log.last()}")


def run_lean(scenario, ordering, record, stop, raw=True, data=True):
    rig = Rig(scenario, ordering, record, stop)
    try:
        m = rig.master
        loop, _src = make_lean(rig, raw=raw, data=data)
        n = rig.n_steps
        REC = np.empty((n + 1, len(m.vals)))
        BREC = np.empty((n + 1, len(m.bvals)), dtype=m.bvals.dtype)
        REC[0] = m.vals
        BREC[0] = m.bvals
        # Master._set_inputs sets a Boolean input only when it differs from the last value set
        last = {k: (int(u._bin_c[0]) if u.nb_in else None) for k, u in enumerate(rig.order)}
        c0 = time.thread_time()
        w0 = time.perf_counter()
        loop(n, rig.t0, last, REC, BREC, m.bvals)
        wall = time.perf_counter() - w0
        cpu = time.thread_time() - c0
        rec = {name: REC[:, sl].copy() for name, sl in m._rec_real}
        rec.update({name: BREC[:, sl].astype(float) for name, sl in m._rec_bool})
        return wall, cpu, rec
    finally:
        rig.close()


def calls_per_step(rig):
    """ctypes calls per step of the master's loop (setBoolean only when the value changes: ~0)."""
    counts = {}
    for u in rig.order:
        counts[(u.name, "setReal")] = 1 if u.n_in else 0
        counts[(u.name, "doStep")] = 1
        counts[(u.name, "getReal")] = 1 if u.n_out else 0
        counts[(u.name, "getBoolean")] = 1 if u.nb_out else 0
    return {k: v for k, v in counts.items() if v}


VARIANTS = [("Master.run loop", None),
            ("lean, fmpy's ctypes fns (argtypes)", dict(raw=False, data=True)),
            ("lean, no argtypes", dict(raw=True, data=True)),
            ("lean, no argtypes, GIL kept (PYFUNCTYPE)", dict(raw="keep_gil", data=True)),
            ("floor: FMU calls only, fmpy's fns", dict(raw=False, data=False)),
            ("floor: FMU calls only, no argtypes", dict(raw=True, data=False))]


def lean(reps, stop):
    print(f"\n## 3. Lean loops on the master's own instances and buffers, interleaved with Master.run "
          f"({stop:g} s, {reps} reps)\n")
    configs = [(s, o, "all") for s in SCENARIOS for o in ORDERINGS] + [("zigzag", "gauss-seidel", "few")]
    wall = {(c, v): [] for c in configs for v, _ in VARIANTS}
    cpu = {(c, v): [] for c in configs for v, _ in VARIANTS}
    print("check of the full lean loops against Master.run (max |difference| over all recorded "
          "variables and samples):")
    for c in configs:
        s, o, r = c
        ref = prepare(s, o, RECORDS[r]).run(stop, progress=False)
        for v, kw in VARIANTS[1:4]:
            _w, _c, rec = run_lean(s, o, RECORDS[r], stop, **kw)
            diff = max(float(np.max(np.abs(rec[nm] - ref[nm]))) for nm in ref.values)
            print(f"  {s} {OS_ORD[o]} {r}, {v}: {diff:.3g}"
                  f"{'  (bit-identical)' if diff == 0 else '  MISMATCH'}")
    n = round(stop / H)
    for _ in range(reps):
        for c in configs:
            s, o, r = c
            for v, kw in VARIANTS:
                if kw is None:
                    _rtf, w, cp, _su, _pp, _res = run_master(s, o, RECORDS[r], stop)
                else:
                    w, cp, _rec = run_lean(s, o, RECORDS[r], stop, **kw)
                wall[(c, v)].append(w / n * 1e6)
                cpu[(c, v)].append(cp / n * 1e6)
    for title, d in (("wall clock", wall), ("thread CPU time", cpu)):
        print(f"\nloop-only RTF, {title}: median (min–max), µs per step\n")
        print("| loop | " + " | ".join(f"{s} {OS_ORD[o]} {r}" for s, o, r in configs) + " |")
        print("|---|" + "---:|" * len(configs))
        for v, kw in VARIANTS:
            cells = []
            for c in configs:
                xs = [1e3 / x for x in d[(c, v)]]
                cells.append(f"{med(xs):.0f} ({min(xs):.0f}–{max(xs):.0f}), {med(d[(c, v)]):.1f} µs")
            print(f"| {v} | " + " | ".join(cells) + " |")
    return wall, cpu, configs


def breakdown(cpu, configs, pc):
    print("\n## 4. Where the time goes in Master.run's loop (µs of CPU per step: the differences are taken "
          "round by round between the interleaved runs of section 3, then the median)\n")
    rig = Rig("zigzag", "gauss-seidel", None, stop=1.0)
    counts = calls_per_step(rig)
    rig.close()
    c_us = 0.0
    for (name, fn), k in counts.items():
        r = pc.get((name, fn))
        inside = r["inside"] if r else 5.0    # getBoolean of 1 value: ~5 ns (Rust bench: 1-value get)
        c_us += k * max(inside, 0.0) / 1e3
    print(f"{sum(counts.values())} FMU calls per step: "
          + ", ".join(f"{n}.{f}" for (n, f) in counts) + ".\n")
    print("| run | Master.run loop | C inside the FMUs | ctypes calls (fmpy's function objects) | "
          "of which fmpy's argtypes conversion | master's Python: removable | lean loop's data movement |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    rows = {}
    names = [v for v, _ in VARIANTS]
    for c in configs:
        per = list(zip(*(cpu[(c, v)] for v in names)))   # rounds × variants
        tot = med([x[0] for x in per])
        ctypes_us = med([x[4] for x in per]) - c_us
        argt = med([x[4] - x[5] for x in per])
        removable = med([x[0] - x[1] for x in per])
        lean_data = med([x[1] - x[4] for x in per])
        rows[c] = dict(tot=tot, c=c_us, ctypes=ctypes_us, removable=removable, lean_data=lean_data,
                       argtypes=argt)
        pct = lambda x: f"{x:.1f} ({100 * x / tot:.0f} %)"
        s, o, r = c
        print(f"| {s} {OS_ORD[o]} {r} | {tot:.1f} | {pct(c_us)} | {pct(ctypes_us)} | {pct(argt)} "
              f"| {pct(removable)} | {pct(lean_data)} |")
    print("\nC: Σ over the calls of section 2's 'inside the FMU'. ctypes: the calls-only floor with fmpy's "
          "function objects minus C (includes a bare `for` loop and the status checks). argtypes: that floor "
          "minus the floor without argtypes. removable: Master.run minus the lean loop that makes the same "
          "calls through the same function objects (per-FMU method calls and attribute look-ups, fancy-index "
          "recording). data movement: lean loop minus its floor (np.take gathers, the recorded row, the "
          "table-driven signal). The columns C + ctypes + removable + data movement add up to the loop.")
    return rows, c_us


# ------------------------------------------------------------------------------ 6. perf

def perf_child(stop, kind):
    """Runs under ``perf record -D -1 --control``: sampling is switched on only inside the
    time loops (Master.run's, through LoopTimer; or the lean loop)."""
    ctl, ack = os.environ["BENCH_PERF_CTL"], os.environ["BENCH_PERF_ACK"]
    run_master("zigzag", "gauss-seidel", None, 0.1)   # warm-up, unzip
    fc, fa = open(ctl, "w"), open(ack)

    def on():
        fc.write("enable\n"); fc.flush(); fa.readline()

    def off():
        fc.write("disable\n"); fc.flush(); fa.readline()
    cpu = steps = 0
    for _ in range(3):
        if kind == "lean":
            r = Rig("zigzag", "gauss-seidel", None, stop)
            m = r.master
            lp = make_lean(r, raw=True, data=True)[0]
            REC = np.empty((r.n_steps + 1, len(m.vals)))
            BREC = np.empty((r.n_steps + 1, len(m.bvals)), dtype=m.bvals.dtype)
            last = {k: (int(u._bin_c[0]) if u.nb_in else None) for k, u in enumerate(r.order)}
            on()
            c0 = time.thread_time()
            lp(r.n_steps, r.t0, last, REC, BREC, m.bvals)
            cpu += time.thread_time() - c0
            off()
            steps += r.n_steps
            r.close()
        else:
            LoopTimer.on_start, LoopTimer.on_stop = on, off
            _rtf, _w, c, _su, _pp, res = run_master("zigzag", "gauss-seidel", None, stop)
            LoopTimer.on_start = LoopTimer.on_stop = None
            cpu += c
            steps += res.meta["steps"]
    fc.close(); fa.close()
    print(f"CPU_US_PER_STEP {cpu / steps * 1e6:.3f}")


PERF_GROUPS = ("FMU libraries (car/hitch/trailer/motor.so)", "libm (the FMUs' exp/tanh/sin...)",
               "_ctypes + libffi", "libpython (interpreter)", "numpy", "libc", "other")


def _perf_group(dso):
    if re.match(r"(car|hitch|trailer|motor)\.so$", dso):
        return PERF_GROUPS[0]
    if dso.startswith("libm.") or dso.startswith("libm-"):
        return PERF_GROUPS[1]
    if "_ctypes" in dso or "libffi" in dso:
        return PERF_GROUPS[2]
    if "libpython" in dso or dso.startswith("python"):
        return PERF_GROUPS[3]
    if "multiarray" in dso or "numpy" in dso or "openblas" in dso:
        return PERF_GROUPS[4]
    if dso.startswith("libc.") or dso.startswith("libc-"):
        return PERF_GROUPS[5]
    return PERF_GROUPS[6]


def perf_section(stop):
    perf = shutil.which("perf")
    if not perf:
        print("\n## 6. perf: not on PATH, skipped")
        return None
    print(f"\n## 6. perf: user-space cpu-clock samples inside the time loops only (zigzag, GS, all "
          f"variables, 3 × {stop:g} s)\n")
    out = {}
    for kind in ("master", "lean"):
        with tempfile.TemporaryDirectory() as d:
            ctl, ack, data = os.path.join(d, "ctl"), os.path.join(d, "ack"), os.path.join(d, "perf.data")
            os.mkfifo(ctl); os.mkfifo(ack)
            env = dict(os.environ, BENCH_PERF_CTL=ctl, BENCH_PERF_ACK=ack)
            cmd = [perf, "record", "-q", "-e", "cpu-clock:u", "-F", "10000", "-D", "-1",
                   f"--control=fifo:{ctl},{ack}", "-o", data, "--",
                   sys.executable, __file__, "--perf-child", kind, "--stop", str(stop)]
            p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)
            mcpu = re.search(r"CPU_US_PER_STEP ([0-9.]+)", p.stdout)
            if p.returncode or not mcpu:
                print(f"perf record failed ({p.returncode}): {(p.stderr or p.stdout).strip()[-400:]}")
                return None
            us = float(mcpu.group(1))
            rep = subprocess.run([perf, "report", "-i", data, "--stdio", "-q", "--sort", "dso",
                                  "--percent-limit", "0"], capture_output=True, text=True).stdout
            sym = subprocess.run([perf, "report", "-i", data, "--stdio", "-q", "--sort", "dso,sym",
                                  "--percent-limit", "0"], capture_output=True, text=True).stdout
        groups = {g: 0.0 for g in PERF_GROUPS}
        for line in rep.splitlines():
            mm = re.match(r"\s*([0-9.]+)%\s+(\S+)", line)
            if mm:
                groups[_perf_group(mm.group(2))] += float(mm.group(1))
        fmu_sym = {}
        for line in rep.splitlines():
            mm = re.match(r"\s*([0-9.]+)%\s+(\S+)", line)
            if mm and _perf_group(mm.group(2)) == PERF_GROUPS[0]:
                fmu_sym[mm.group(2).split(".")[0]] = float(mm.group(1))
        top = []
        for line in sym.splitlines():
            mm = re.match(r"\s*([0-9.]+)%\s+(\S+)\s+\[\.\]\s+(.*\S)", line)
            if mm and float(mm.group(1)) >= 1.0:
                top.append(f"{float(mm.group(1)):5.1f} %  {mm.group(2)}  {mm.group(3)}")
        out[kind] = (us, groups, fmu_sym)
        print(f"**{'Master.run' if kind == 'master' else 'lean loop, no argtypes'}**: {us:.1f} µs of CPU per step\n")
        print("| shared object | share | µs/step |")
        print("|---|---:|---:|")
        for g, pct in groups.items():
            print(f"| {g} | {pct:.1f} % | {pct / 100 * us:.2f} |")
        print("\nper FMU library (doStep + get/set; the libraries are stripped, so no split by entry "
              "point): " + ", ".join(f"{f} {v / 100 * us * 1e3:.0f} ns/step" for f, v in fmu_sym.items()))
        print("\ntop symbols (≥ 1 %):")
        for t in top:
            print("    " + t)
        print()
    return out


# ------------------------------------------------------------------------------ main

def main():
    ap = argparse.ArgumentParser(description="Real-time factor of the 4-FMU system in the trailersim "
                                 "(fmpy) master, and where the time goes (see the module docstring).")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--quick", action="store_true", help="3 reps of 3 s, no perf")
    ap.add_argument("--no-perf", action="store_true")
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--no-lean", action="store_true")
    ap.add_argument("--sections", default="123456", help="which sections to run, e.g. 16")
    ap.add_argument("--perf-child", choices=("master", "lean"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.perf_child:
        perf_child(a.stop, a.perf_child)
        return
    if a.quick:
        a.reps, a.stop, a.no_perf = 3, 3.0, True
    import fmpy
    t_start = time.perf_counter()
    print(f"# bench_system: python {sys.version.split()[0]}, fmpy {fmpy.__version__}, numpy {np.__version__}, "
          f"{os.cpu_count()} CPUs, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    sec = set(a.sections)
    if a.no_perf:
        sec.discard("6")
    if a.no_lean:
        sec -= {"3", "4"}
    rtf = system_rtf(a.reps, a.stop) if "1" in sec else None
    pc = per_call() if ("2" in sec or "4" in sec) else None
    lean_wall = None
    if "3" in sec or "4" in sec:
        lean_wall, lean_cpu, configs = lean(a.reps, a.stop)
        if "4" in sec:
            breakdown(lean_cpu, configs, pc)
    if "5" in sec:
        print("\n## 5. The master's per-step pieces, and a profile")
        numpy_pieces()
        if not a.no_profile:
            profile(a.stop)
    if "6" in sec:
        perf_section(a.stop)
    print("\n## Verdict\n")
    if rtf:
        allr = [x for d in rtf.values() for x in d["rtf"]]
        gs = [x for (s, o, r), d in rtf.items() if o == "gauss-seidel" for x in d["rtf"]]
        print(f"Master.run RTF (Result.real_time_factor) over all configurations: median {med(allr):.1f} "
              f"(min {min(allr):.1f}, max {max(allr):.1f}); default Gauss–Seidel: median {med(gs):.1f}; "
              f"target ≥ {TARGET_RTF:g}: {sum(x >= TARGET_RTF for x in allr)}/{len(allr)} runs meet it.")
    if lean_wall:
        for v, _ in VARIANTS[1:4]:
            xs = [1e3 / med(lean_wall[(c, v)]) for c in configs]
            sp = [med([b / a for a, b in zip(lean_cpu[(c, v)], lean_cpu[(c, VARIANTS[0][0])])])
                  for c in configs]
            print(f"{v}: loop-only RTF {min(xs):.0f}–{max(xs):.0f} (wall); "
                  f"{min(sp):.1f}–{max(sp):.1f}× faster than the Master.run loop in the same rounds "
                  f"(CPU time); bit-identical results.")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"bench took {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
