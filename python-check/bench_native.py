#!/usr/bin/env python3
"""The native master (cosim) beside Ecos, libcosim and the fmpy master, on the same SSP.

    make bench-system                                    # builds what it needs, then this
    .venv/bin/python python-check/bench_native.py        # --reps 3 --stop 60 --batch 8
    options: --reps N  --stop T  --batch N (runs per batch)  --batch-stop T  --no-callgrind
             --sections 123

All at h = 1 ms on the cruise scenario exported as an SSP (``trailersim ssp --scenario
cruise``: the system's wiring, mode 4, the trimmed start at 24.587 m/s, ``car.v_ref`` bound as
the input's start value, so no engine spends time on a table FMU), 60 s simulated by default.
The machine is shared: the engines run interleaved round by round, medians and min–max
reported.

1. Speed, per round: native recording nothing, native recording 10 signals (both Jacobi,
   like the engines; and Gauss–Seidel), Ecos and libcosim recording nothing (one
   ``step(n)`` call: the engine's own speed), the fmpy master (trailersim's ``Master``,
   recording 3 signals). Reported: the time loop's wall time as each engine measures it, its
   CPU time (native: the loop thread's CPU; the others: the child's or this process's CPU,
   which includes loading), the real-time factors, ratios to native.
2. Batch throughput: ``trailersim.native.run_batch`` of N cruise runs on 1 thread and on 2,
   interleaved: runs per second and the ratio.
3. Instructions per system step (callgrind, independent of the load): ``cosim run`` of the
   archive for T and 2T, the difference over the extra steps; the part inside the four FMU
   libraries, beside the sum of the four FMUs' set + doStep + get cycles of
   docs/performance.md, "Fewer instructions, second round" (1131 + 1360 + 2009 + 2587 = 7087).
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from trailersim import native, prepare  # noqa: E402
from trailersim.ssp import engines  # noqa: E402
from trailersim.ssp.export import export  # noqa: E402

# set + doStep + get per FMU, the `ir ... cycle` route of docs/performance.md
CYCLES = {"motor": 1131, "hitch": 1360, "car": 2009, "trailer": 2587}
RECORD10 = ["car.x", "car.y", "car.psi", "car.vx", "trailer.psi", "trailer.vx",
            "hitch.F_axial", "hitch.phi", "motor.tau_wheel", "hitch.tau_cmd"]


def child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def med(xs):
    return statistics.median(xs), min(xs), max(xs)


def run_native(ssp, stop, record, ordering="jacobi"):
    c0 = child_cpu()
    r = native.run_file(ssp, stop_time=stop, ordering=ordering, record=record)
    return {"loop_wall": r.meta["loop_wall"], "loop_cpu": r.meta["loop_cpu"],
            "proc_cpu": child_cpu() - c0}


def run_engine(engine, ssp, stop):
    c0 = child_cpu()
    r = engines.run(engine, ssp, [], stop_time=stop)
    cpu = child_cpu() - c0
    return {"loop_wall": r.meta["wall_time"], "loop_cpu": None, "proc_cpu": cpu}


def run_fmpy(stop):
    m, _, _ = prepare("cruise", mode=4, ordering="jacobi",
                      record=["car.x", "hitch.F_axial", "motor.tau_wheel"])
    c0 = time.process_time()
    r = m.run(stop, progress=False)
    return {"loop_wall": r.meta["wall_time"], "loop_cpu": None, "proc_cpu": time.process_time() - c0}


def section_speed(a, ssp):
    cases = {
        "native, record nothing": lambda: run_native(ssp, a.stop, []),
        "native, record 10": lambda: run_native(ssp, a.stop, RECORD10),
        "native GS, record nothing": lambda: run_native(ssp, a.stop, [], "gauss-seidel"),
        "ecos": lambda: run_engine("ecos", ssp, a.stop),
        "libcosim": lambda: run_engine("libcosim", ssp, a.stop),
        "fmpy master (trailersim)": lambda: run_fmpy(a.stop),
    }
    for name in ("ecos", "libcosim"):
        why = engines.availability(name)
        if why:
            print(f"  {name}: not available ({why})")
            cases.pop(name)
    got = {k: [] for k in cases}
    for rnd in range(a.reps):
        for k, f in cases.items():
            got[k].append(f())
        print(f"  round {rnd + 1}/{a.reps} done", flush=True)
    base = statistics.median(x["loop_wall"] for x in got["native, record nothing"])
    base_cpu = statistics.median(x["loop_cpu"] for x in got["native, record nothing"])
    print(f"\n1. {a.stop:g} s simulated at h = 1 ms, {ssp.name}, {a.reps} interleaved rounds "
          "(median [min–max])")
    print(f"{'engine':28s} {'loop wall [s]':>24s} {'RTF wall':>9s} {'loop CPU [s]':>13s} "
          f"{'RTF CPU':>8s} {'process CPU [s]':>16s} {'wall / native':>14s}")
    for k, xs in got.items():
        w = med([x["loop_wall"] for x in xs])
        cpu = [x["loop_cpu"] for x in xs if x["loop_cpu"] is not None]
        c = statistics.median(cpu) if cpu else None
        p = statistics.median(x["proc_cpu"] for x in xs)
        print(f"{k:28s} {w[0]:9.4f} [{w[1]:.4f}–{w[2]:.4f}] {a.stop / w[0]:8.0f}× "
              f"{(f'{c:13.4f}' if c is not None else '            –')} "
              f"{(f'{a.stop / c:7.0f}×' if c else '       –')} {p:16.3f} {w[0] / base:13.1f}×")
    print(f"native CPU real-time factor, recording nothing: {a.stop / base_cpu:.0f}× "
          f"(target ≥ 1000×)")
    for k in ("ecos", "libcosim", "fmpy master (trailersim)"):
        if k in got:
            r = statistics.median(x["loop_wall"] for x in got[k]) / base
            print(f"native is {r:.1f}× faster than {k} in wall time of the loop"
                  + (" (target ≥ 5×)" if k == "ecos" else ""))


def section_batch(a):
    """``cosim batch`` of the same descriptions on 1 and 2 threads (resolved once in Python,
    so that only the native batch is timed: its process, unzip and runs)."""
    descs = [native.describe_run("cruise", mode=4, stop_time=a.batch_stop,
                                 overrides={"trailer.m": 1000.0 + 50 * i}) for i in range(a.batch)]
    for d in descs:
        d["record"] = None      # what the metrics need, as run_batch does
    text = native._dumps(descs)
    got = {1: [], 2: []}
    cpu = {1: [], 2: []}
    for _ in range(a.reps):
        for jobs in (1, 2):
            c0 = child_cpu()
            t0 = time.perf_counter()
            out = native._call(["batch", "-", "--no-progress", "--jobs", str(jobs)], text, None)
            got[jobs].append(time.perf_counter() - t0)
            cpu[jobs].append(child_cpu() - c0)
            assert out.count('"ok":true') == a.batch, out[:500]
    print(f"\n2. cosim batch of {a.batch} cruise runs × {a.batch_stop:g} s (h = 1 ms), {a.reps} "
          "interleaved rounds, wall time of the batch process")
    for jobs, xs in got.items():
        m = med(xs)
        print(f"  {jobs} thread(s): {m[0]:.3f} s [{m[1]:.3f}–{m[2]:.3f}] = "
              f"{a.batch / m[0]:.1f} runs/s = {a.batch * a.batch_stop / m[0]:.0f} simulated s "
              f"per s; process CPU {statistics.median(cpu[jobs]):.3f} s")
    print(f"  throughput 2 threads / 1 thread: {statistics.median(got[1]) / statistics.median(got[2]):.2f}× "
          f"(target ≥ 1.8×; load average now {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores: "
          "other processes take the second core too)")


def callgrind(ssp, stop, out):
    """(total, inside the FMU libraries, the master's own) instructions of one run.

    callgrind_annotate shows a function name once, under one of the objects that define it
    (the four FMUs and cosim share names such as ``fmi2SetReal`` or allocator internals), and
    which one can change between runs; so the master is counted by its own code's names
    (``cosim::``), libm/libc by their objects, and the FMUs are the rest."""
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
           str(native.binary()), "run", str(ssp), "--stop", str(stop), "--record", "",
           "--ordering", "jacobi", "--no-progress"]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    ann = subprocess.run(["callgrind_annotate", "--threshold=100", str(out)], check=True,
                         capture_output=True, text=True).stdout
    total = system = own = 0
    for line in ann.splitlines():
        m = re.match(r"\s*([\d,]+)\s+(?:\([^)]*\)\s+)?(.*)", line)
        if not m:
            continue
        n = int(m.group(1).replace(",", ""))
        if "PROGRAM TOTALS" in line:
            total = n
        elif re.search(r"\[/\S*/lib(?:m|c)\.so[.\d]*\]\s*$", m.group(2)):
            system += n
        elif "???:cosim::" in m.group(2) or "cosim/src/" in m.group(2):
            own += n
    return total, total - system - own, own


def section_callgrind(a, ssp):
    if not shutil.which("valgrind"):
        print("\n3. callgrind: valgrind is not installed (apt-get install valgrind)")
        return
    t1, t2 = 0.5, 1.0
    with tempfile.TemporaryDirectory() as tmp:
        a1, f1, o1 = callgrind(ssp, t1, Path(tmp) / "cg1")
        a2, f2, o2 = callgrind(ssp, t2, Path(tmp) / "cg2")
    steps = int(round((t2 - t1) / 1e-3))
    per, per_fmu, per_own = (a2 - a1) / steps, (f2 - f1) / steps, (o2 - o1) / steps
    s = sum(CYCLES.values())
    print(f"\n3. instructions per system step (callgrind, {ssp.name}, Jacobi, nothing recorded; "
          f"runs of {t1:g} s and {t2:g} s, difference over {steps} steps)")
    print(f"  whole process: {per:.0f} instructions per system step")
    print(f"  inside the four FMU libraries: {per_fmu:.0f}; libm/libc (called by the FMUs and "
          f"the master): {per - per_fmu - per_own:.0f}; the master (cosim itself): {per_own:.0f} "
          f"({100 * per_own / per:.1f} %)")
    print(f"  the sum of the four FMUs' set + doStep + get cycles (docs/performance.md, from "
          f"their benches): {s}; the whole system step is {per / s:.2f}× that")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--stop", type=float, default=60.0)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--batch-stop", type=float, default=60.0)
    ap.add_argument("--sections", default="123")
    ap.add_argument("--no-callgrind", action="store_true")
    a = ap.parse_args(argv)
    tmp = tempfile.TemporaryDirectory()
    ssp = export(Path(tmp.name) / "cruise.ssp", scenario="cruise", mode=4, stop_time=a.stop)
    print(f"cosim: {native.binary()}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if "1" in a.sections:
        section_speed(a, ssp)
    if "2" in a.sections:
        section_batch(a)
    if "3" in a.sections and not a.no_callgrind:
        section_callgrind(a, ssp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
