"""``trailersim size`` and ``trailersim sweep`` (spec §10).

    python -m trailersim sweep --lhs 40 --variables P_max,N,E_bat --out out/sizing/sweep.json
    python -m trailersim sweep --grid 5 --variables P_max --plan quick --workers 0
    python -m trailersim size --variables P_max,N,r_w,E_bat --lhs-first 20
    python -m trailersim size --method de --scheduler tcp://head:8786

Exit codes: 0 done (``size``: an optimum that meets every constraint when re-run fresh),
1 a run failed or no feasible design was found, 2 a usage error (the message names the option).
"""

from __future__ import annotations

import argparse
import sys
import traceback

from . import model as M
from . import problem as P

DEFAULT_CACHE = "out/sizing/cache"


class UsageError(ValueError):
    pass


def _common(p: argparse.ArgumentParser):
    g = p.add_argument_group("the evaluation")
    g.add_argument("--plan", default="full", help="run set per design: full (ramps, 6 manoeuvres, "
                   "grade, udds + hwfet, critical speed), standard (no cycles), quick (ramp + zigzag, "
                   "loaded, ≤ 14 s); default full")
    g.add_argument("--engine", default="fmpy", help="master: fmpy (default; trailersim.run's 'python') or native "
                   "(issue 9: cargo build --release -p cosim)")
    g.add_argument("--step", type=float, default=None, help="communication step [s] (default 1e-3)")
    g.add_argument("--stop-cap", type=float, default=None, help="cap every run's stop time [s]")
    g.add_argument("--loads", default=None, help="loaded,unloaded (default: the plan's)")
    g.add_argument("--brake", action="store_true", help="the trailer has the service brake of spec §8.3 "
                   "(hitch.brake on; default off, the paper's trailer)")
    g.add_argument("--payload", type=float, default=None, help=f"loaded payload [kg] (default {M.PAYLOAD0:g})")
    g.add_argument("--variables", default=",".join(M.VARIABLES),
                   help=f"design variables to vary (default all: {','.join(M.VARIABLES)})")
    g.add_argument("--bounds", action="append", default=[], metavar="VAR=LO:HI",
                   help="bounds of a variable in SI units (repeatable), e.g. P_max=40e3:150e3")
    g.add_argument("--base", default=None, metavar="STUDY.json",
                   help="the variables not in --variables at the best design of this study file "
                        "(default: the paper's design), e.g. a sweep around an optimum")
    t = p.add_argument_group("targets (the constraints)")
    d = P.Targets()
    t.add_argument("--within", type=float, default=d.within, help=f"0-60 ≤ car alone + this [s] (default {d.within})")
    t.add_argument("--F-max", dest="F_max", type=float, default=d.F_max, help=f"max |F_axial| in every run [N] (default {d.F_max:g})")
    t.add_argument("--soc-min", type=float, default=d.soc_min, help=f"SOC after --distance of mixed cycles (default {d.soc_min})")
    t.add_argument("--distance", type=float, default=d.distance / 1e3, help="[km] (default 100)")
    t.add_argument("--v-crit", type=float, default=d.v_crit, help=f"lateral critical speed ≥ [m/s] (default {d.v_crit:g})")
    t.add_argument("--volume", type=float, default=d.volume, help=f"payload volume ≥ [m³] (default the paper's {d.volume:.4g})")
    t.add_argument("--no-deck", action="store_true", help="drop the deck-strength rule")
    x = p.add_argument_group("execution")
    x.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler (default: a LocalCluster)")
    x.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes (default: cores; 0 = in this process)")
    x.add_argument("--cache", default=DEFAULT_CACHE, help=f"run cache directory (default {DEFAULT_CACHE})")
    x.add_argument("--no-cache", action="store_true", help="run everything fresh, store nothing")
    x.add_argument("--no-progress", action="store_true")
    x.add_argument("--debug", action="store_true", help="tracebacks on errors")


def add_parsers(sub):
    p = sub.add_parser("sweep", help="evaluate a grid or a Latin hypercube of designs (spec §10)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--grid", type=int, metavar="LEVELS", help="full factorial, LEVELS per variable")
    g.add_argument("--lhs", type=int, metavar="N", help="N Latin-hypercube samples (scipy.stats.qmc)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="out/sizing/sweep.json", help="study file (default out/sizing/sweep.json)")
    _common(p)
    p.set_defaults(fn=cmd_sweep)

    p = sub.add_parser("size", help="minimise the added mass subject to the targets (spec §10)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--method", default="slsqp", help="slsqp (default: fmincon's SQP, forward-difference "
                   "gradients evaluated in parallel), trust-constr, cobyqa (derivative-free), de "
                   "(differential evolution, global)")
    p.add_argument("--lhs-first", type=int, default=0, metavar="N",
                   help="evaluate N Latin-hypercube designs first and start from the best feasible")
    p.add_argument("--maxiter", type=int, default=60, help="iterations (cobyqa: evaluations; de: generations)")
    p.add_argument("--popsize", type=int, default=6, help="de: population per variable")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-polish", action="store_true", help="keep the optimiser's last point as it is "
                   "(default: back it off the constraints it still misses, docs/sizing.md)")
    p.add_argument("--no-verify", action="store_true", help="skip re-running the optimum fresh (no cache)")
    p.add_argument("--out", default="out/sizing/size.json", help="study file (default out/sizing/size.json)")
    _common(p)
    p.set_defaults(fn=cmd_size)


def _parse_bounds(items) -> dict:
    out = {}
    for it in items:
        try:
            k, rng = it.split("=", 1)
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise UsageError(f"--bounds {it!r}: expected VAR=LO:HI, e.g. P_max=40e3:150e3") from None
        if k not in M.VARIABLES:
            raise UsageError(f"--bounds {it!r}: unknown variable {k!r} (have {', '.join(M.VARIABLES)})")
        if not (0 < lo < hi):
            raise UsageError(f"--bounds {it!r}: expected 0 < LO < HI")
        out[k] = (lo, hi)
    return out


def _study(args):
    from .evaluate import EvaluationError, Evaluator
    from .execute import make_executor
    from .studies import Study, make_plan

    variables = [v.strip() for v in args.variables.split(",") if v.strip()]
    bad = [v for v in variables if v not in M.VARIABLES]
    if bad or not variables:
        raise UsageError(f"--variables {args.variables!r}: unknown {bad}; have {', '.join(M.VARIABLES)}")
    bounds = _parse_bounds(args.bounds)
    loads = None
    if args.loads:
        loads = tuple(x.strip() for x in args.loads.split(","))
        if not set(loads) <= {"loaded", "unloaded"}:
            raise UsageError(f"--loads {args.loads!r}: expected loaded and/or unloaded")
    if args.engine == "python":          # trailersim.run's name for the fmpy master
        args.engine = "fmpy"
    if args.engine not in ("fmpy", "native"):
        raise UsageError(f"--engine {args.engine!r}: expected fmpy or native")
    try:
        plan = make_plan(args.plan, engine=args.engine, step=args.step, stop_cap=args.stop_cap,
                         loads=loads, payload=args.payload, brake=args.brake or None)
        ev = Evaluator(plan, cache_dir=None if args.no_cache else args.cache)
    except (ValueError, EvaluationError) as e:
        raise UsageError(str(e)) from None
    tg = P.Targets(within=args.within, F_max=args.F_max, soc_min=args.soc_min,
                   distance=args.distance * 1e3, v_crit=args.v_crit, volume=args.volume,
                   deck=not args.no_deck)
    base = _base(args.base)
    for note in ev.skipped:
        print(f"note: {note}", file=sys.stderr)
    try:
        ex = make_executor(args.scheduler, args.workers, progress=not args.no_progress)
    except (ConnectionError, OSError) as e:
        raise UsageError(str(e)) from None
    return Study(ev, ex, tg, variables=variables, bounds=bounds, base=base)


def _base(path) -> M.Design:
    if path is None:
        return M.PAPER
    from .studies import load

    try:
        best = load(path).get("best")
    except (OSError, ValueError) as e:
        raise UsageError(f"--base {path}: cannot read the study file ({e})") from None
    if not best:
        raise UsageError(f"--base {path}: the study has no design that meets every constraint")
    return M.Design(**best["design"])


def print_record(rec, label: str, out=None):
    out = out or sys.stdout
    if rec is None:
        print(f"{label}: none", file=out)
        return
    d = rec["design"]
    print(f"{label}: added mass {rec['objective']:.1f} kg, "
          f"{'meets every constraint' if rec['feasible'] else 'INFEASIBLE'}", file=out)
    print("  " + ", ".join(f"{k} {M.fmt_quantity(d[k], M.UNITS[k])}" for k in M.VARIABLES), file=out)
    for name, c in rec["margins"].items():
        print(f"  {name:15s} {M.fmt_quantity(c['value'], c['unit']):>12s} {c['sense']} {M.fmt_quantity(c['limit'], c['unit']):>12s}"
              f"  margin {c['margin']:+.3g}" + (f"  ({c['where']})" if c.get("where") else ""), file=out)


def _run(args, body) -> int:
    try:
        study = _study(args)
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        with study.ex:
            try:
                return body(study)
            finally:
                for note in study.implausible_notes():     # once per parameter per study
                    print(f"note: {note}", file=sys.stderr)
    except KeyboardInterrupt:
        print("interrupted: finished runs are in the cache; run the same command again to go on",
              file=sys.stderr)
        return 1
    except Exception as e:          # a run failed: one line, --debug for the traceback
        if args.debug:
            traceback.print_exc()
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1


def cmd_sweep(args) -> int:
    from .studies import save

    if (args.grid or args.lhs or 0) < 1:
        print("error: --grid/--lhs: expected a positive count", file=sys.stderr)
        return 2

    def body(study):
        study.evaluate([M.PAPER], tag="paper")
        recs = study.grid(args.grid) if args.grid else study.lhs(args.lhs, seed=args.seed)
        n_ok = sum(r["feasible"] for r in recs)
        summary = study.summary({"kind": "sweep", "sweep": {"grid": args.grid, "lhs": args.lhs,
                                                            "seed": args.seed, "n": len(recs)}})
        path = save(summary, args.out)
        car = "not reached in the run" if study.t_car is None else f"{study.t_car:.3f} s"
        print(f"sweep: {len(recs)} designs, {n_ok} meet every constraint; car alone 0-60 "
              f"{car}; runs {study.computed_runs} computed, {study.cached_runs} cached; "
              f"{study.ex.name}")
        print_record(summary["paper"], "paper's design")
        print_record(summary["best"], "best feasible")
        print(f"Pareto front (added mass vs 0-60): {len(summary['pareto'])} designs; wrote {path}")
        return 0

    return _run(args, body)


def cmd_size(args) -> int:
    from .evaluate import Evaluator
    from .execute import SerialExecutor
    from .studies import Study, save

    def body(study):
        study.evaluate([M.PAPER], tag="paper")
        if args.lhs_first:
            study.lhs(args.lhs_first, seed=args.seed)
        opt = study.optimise(args.method, maxiter=args.maxiter, seed=args.seed, popsize=args.popsize,
                             polish=not args.no_polish)
        best = opt["best"]
        extra = {"kind": "size", "optimiser": {k: v for k, v in opt.items() if k != "best"}}
        verified = None
        if best is not None and not args.no_verify:
            fresh = Study(Evaluator(study.ev.plan, cache_dir=None), study.ex if args.scheduler or
                          args.workers != 0 else SerialExecutor(), study.tg,
                          variables=study.variables, bounds=study.bounds)
            verified = fresh.evaluate([M.Design(**best["design"])], tag="verify")[0]
            extra["verified"] = verified
        path = save(study.summary(extra), args.out)
        print(f"size ({args.method}): {opt['nfev']} designs evaluated in {opt['wall']:.1f} s, "
              f"{opt['message']}; runs {study.computed_runs} computed, {study.cached_runs} cached; "
              f"{study.ex.name}")
        pol = opt.get("polish")
        if pol and pol.get("steps"):
            print("polish: the optimiser's point missed " + ", ".join(
                f"{n} (margin {m:+.2g})" for n, m in pol["violated"].items()) + "; " + pol["message"])
        print_record(study.memo.get(tuple(M.to_vector(M.PAPER))), "paper's design")
        print_record(best, "optimum")
        if verified is not None:
            print_record(verified, "optimum re-run fresh (no cache)")
        print(f"wrote {path}")
        if best is None:
            print("error: no evaluated design meets every constraint", file=sys.stderr)
            return 1
        return 0 if verified is None or verified["feasible"] else 1

    return _run(args, body)
