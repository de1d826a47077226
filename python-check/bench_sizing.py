"""Throughput of a sizing study: full designs per minute, per engine (spec §10, issue 12).

    .venv/bin/python python-check/bench_sizing.py                     # plan full, both engines
    .venv/bin/python python-check/bench_sizing.py --engines native --designs 4 --repeat 5
    .venv/bin/python python-check/bench_sizing.py --plan standard --fmpy-repeat 3

Each repetition evaluates ``--designs`` distinct designs (drive ratings spread over 60–180 kW,
nothing cached: every run is computed) on a Dask LocalCluster of ``--workers`` processes and
times the whole batch; the engines' repetitions are interleaved (native, fmpy, native, …) so
that a change in the machine's load hits both, and the script prints the median designs per
minute, the simulated seconds per design and the aggregate real-time factor. A design is the
plan's runs, loaded and unloaded, with the service brake of the full default problem
(``--no-brake``: without); the critical speed is left out (it is not a co-simulation). For the
native master it also prints where a design's time goes: the co-simulation loop's CPU (the
native master's own ``loop_cpu``), the rest of the master's processes (start, FMU loading,
recording, the result file) and the Python around them (scenario resolution, figures), and
the ceiling the loop alone sets. An engine that is not available is reported as such. Speed
is measured here, never asserted in a test.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

from trailersim.design import evaluate as E  # noqa: E402
from trailersim.design import model as M  # noqa: E402
from trailersim.design.execute import make_executor  # noqa: E402


def one_rep(ex, ev, engine: str, n: int, k: int) -> dict:
    # distinct designs every repetition and engine (nothing cached anyway: a fresh cache dir)
    off = k * 2 + (engine == "fmpy")
    designs = [M.PAPER.replace(P_max=float(p) + off) for p in np.linspace(60e3, 180e3, n)]
    batches = [b for d in designs for b in ev.batches(d)]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        res = ex.run(batches, tmp)
    wall = time.perf_counter() - t0
    figs = [r["figures"] for r in res.values()]
    per = lambda key: sum(f.get(key, 0.0) for f in figs) / n
    return {"rate": n / wall * 60.0, "wall": wall, "sim": per("t_end"), "loop_cpu": per("loop_cpu"),
            "children": per("cpu_children"), "python": per("cpu_python"), "runs": len(figs) / n}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engines", default="native,fmpy")
    ap.add_argument("--plan", default="full", choices=sorted(E.PLANS))
    ap.add_argument("--designs", type=int, default=4, help="designs per repetition (default 4)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions per engine (default 3)")
    ap.add_argument("--fmpy-repeat", type=int, default=1,
                    help="repetitions of the fmpy master (default 1: a full fmpy design costs ≈ 15 min of a core)")
    ap.add_argument("--fmpy-designs", type=int, default=2, help="designs per fmpy repetition (default 2)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-brake", action="store_true")
    a = ap.parse_args(argv)
    engines = [e.strip() for e in a.engines.split(",") if e.strip()]
    reps = {e: (a.fmpy_repeat if e == "fmpy" else a.repeat) for e in engines}
    nd = {e: (a.fmpy_designs if e == "fmpy" else a.designs) for e in engines}
    out: dict = {}
    evs = {}
    for e in engines:
        problem = E.engine_problem(e)
        if problem:
            out[e] = problem
            continue
        evs[e] = E.Evaluator(E.PLANS[a.plan].replace(engine=e, critical_speed=False, brake=not a.no_brake))
        out[e] = []
    with make_executor(None, a.workers, progress=False) as ex:
        for ev in evs.values():
            ex.run([ev.reference_jobs()], None)          # warm the workers (imports, FMUs)
        for k in range(max(reps.values(), default=0)):
            for e, ev in evs.items():
                if k >= reps[e]:
                    continue
                r = one_rep(ex, ev, e, nd[e], k)
                out[e].append(r)
                print(f"  {e} rep {k + 1}: {nd[e]} designs in {r['wall']:.1f} s wall = {r['rate']:.2f} designs/min, "
                      f"{r['sim']:.0f} s simulated per design", flush=True)
    print(f"\nplan {a.plan} ({'with' if not a.no_brake else 'without'} the service brake, no critical speed), "
          f"{a.workers} workers, repetitions interleaved:")
    rates = {}
    for e, rs in out.items():
        if isinstance(rs, str):
            print(f"  {e:7s} not measured: {rs}")
            continue
        def med(key, rs=rs):
            return statistics.median(r[key] for r in rs)

        rates[e] = med("rate")
        print(f"  {e:7s} median {rates[e]:.2f} designs/min over {len(rs)} repetition(s) of {nd[e]} designs "
              f"({min(r['rate'] for r in rs):.2f}–{max(r['rate'] for r in rs):.2f}), {med('runs'):.0f} runs and "
              f"{med('sim'):.0f} s simulated per design, aggregate {rates[e] * med('sim') / 60:.0f}x real time")
        slot = a.workers * 60.0 / rates[e]           # worker-seconds per design
        child, py = med("children"), med("python")
        cpu = child + py
        line = f"          per design: {slot:.2f} s of worker time, {cpu:.2f} s CPU in the jobs"
        if e == "native":
            loop = med("loop_cpu")
            line += (f": co-simulation loop {loop:.2f} s, the rest of the native master's processes (start, "
                     f"FMU loading, recording, result file) {child - loop:.2f} s, Python {py:.2f} s")
        print(line + f"; the rest ({slot - cpu:.2f} s) Dask, and waiting for a core another process held")
        print(f"          on {a.workers} free cores that CPU makes {a.workers * 60.0 / cpu:.1f} designs/min"
              + (f"; the loop alone caps it at {a.workers * 60.0 / loop:.1f}" if e == "native" else ""))
        for s in evs[e].skipped:
            print(f"          (not in the plan: {s})")
    if "fmpy" in rates and "native" in rates:
        print(f"  native / fmpy: {rates['native'] / rates['fmpy']:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
