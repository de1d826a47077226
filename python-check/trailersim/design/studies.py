"""Sizing studies (spec §10): sweeps (full grid, Latin hypercube), constrained optimisation
(scipy's COBYQA, SLSQP, trust-constr: the fmincon analogue; differential evolution: global)
and the Pareto front of added mass against 0–60 time; saved as one JSON a report reads.

The optimisers work in the unit cube of the chosen variables (u = (x − lo)/(hi − lo)): the
objective, the added mass, is an analytic function of the design; the constraints' margins
come from the runs. A design seen before is never evaluated again (memo, then disk cache).
"""

from __future__ import annotations

import datetime as _dt
import itertools
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from . import model as M
from . import problem as P
from .evaluate import Evaluator, Plan, implausible

STUDY_VERSION = 1


class Study:
    """Designs evaluated under one plan and one set of targets, with their history."""

    def __init__(self, evaluator: Evaluator, executor, targets: P.Targets = P.Targets(),
                 variables=M.VARIABLES, bounds: dict | None = None, base: M.Design = M.PAPER):
        self.ev, self.ex, self.tg = evaluator, executor, targets
        self.variables = tuple(variables)
        bad = [v for v in self.variables if v not in M.VARIABLES]
        if bad:
            raise ValueError(f"unknown design variable(s) {bad}; have {', '.join(M.VARIABLES)}")
        self.bounds = {k: tuple(map(float, (bounds or {}).get(k, M.BOUNDS[k]))) for k in self.variables}
        for k, (lo, hi) in self.bounds.items():
            if not (0 < lo < hi):
                raise ValueError(f"bounds of {k}: expected 0 < lo < hi, got {lo}, {hi}")
        self.base = base
        self.memo: dict[tuple, dict] = {}
        self.history: list[dict] = []       # every design evaluated, in order
        self.t_car = None
        self.computed_runs = 0
        self.cached_runs = 0
        self.implausible: dict[str, dict] = {}   # parameter -> its worst value outside the plausible range

    # --- evaluation
    def _ref(self):
        if self.t_car is None:
            res = self.ex.run([self.ev.reference_jobs()], self.ev.cache_dir, label="car alone")
            self._count(res)
            self.t_car = self.ev.reference(res)["t_car"]
        return self.t_car

    def _count(self, res):
        for r in res.values():
            if r["computed"]:
                self.computed_runs += 1
            else:
                self.cached_runs += 1

    def evaluate(self, designs: list[M.Design], tag: str = "", label: str = "designs") -> list[dict]:
        """Records ``{"design", "objective", "margins", "feasible", "figures", …}`` in order."""
        t_car = self._ref()
        new = []
        for d in designs:
            k = tuple(M.to_vector(d))
            if k not in self.memo and k not in {tuple(M.to_vector(x)) for x in new}:
                new.append(d)
        if new:
            per = [self.ev.batches(d) for d in new]
            batches = [b for bs in per for b in bs]
            res = self.ex.run(batches, self.ev.cache_dir, label=f"{label} ({len(new)})")
            self._count(res)
            for d, bs in zip(new, per):
                self._note_implausible(d, bs)
                e = self.ev.assemble(d, res, jobs=[j for b in bs for j in b])
                m = P.margins(e, t_car, self.tg)
                rec = {"design": d.as_dict(), "objective": P.objective(e), "margins": m,
                       "feasible": P.feasible(m), "figures": e.figures, "derived": _slim(e.derived),
                       "skipped": e.skipped, "tag": tag, "n": len(self.history)}
                self.memo[tuple(M.to_vector(d))] = rec
                self.history.append(rec)
        return [self.memo[tuple(M.to_vector(d))] for d in designs]

    def _note_implausible(self, d: M.Design, batches):
        """Each parameter outside its plausible range once per study: the worst value (the
        farthest outside, in widths of the range) and how many designs had one."""
        seen = set()
        for b in batches:
            for name, (v, lo, hi, unit) in (implausible(b[0]["overrides"]) if b else {}).items():
                out = (v - hi if v > hi else lo - v) / max(hi - lo, 1e-300)
                cur = self.implausible.get(name)
                if cur is None:
                    cur = self.implausible[name] = {"low": lo, "high": hi, "unit": unit, "designs": 0,
                                                    "worst": v, "by": -1.0, "design": d.as_dict()}
                if name not in seen:
                    cur["designs"] += 1
                    seen.add(name)
                if out > cur["by"]:
                    cur.update(worst=v, by=out, design=d.as_dict())

    def implausible_notes(self) -> list[str]:
        """One line per parameter that left its plausible range in this study."""
        out = []
        for name, c in sorted(self.implausible.items()):
            u = "" if c["unit"] == "1" else f" {c['unit']}"
            out.append(f"{name} outside its plausible range [{c['low']:g}, {c['high']:g}]{u} in "
                       f"{c['designs']} design(s), worst {c['worst']:.4g}{u} (at "
                       + ", ".join(f"{k} {M.fmt_quantity(c['design'][k], M.UNITS[k])}" for k in self.variables)
                       + "); the runs went on")
        return out

    # --- coordinates
    def design_at(self, u) -> M.Design:
        x = {k: lo + float(ui) * (hi - lo) for ui, (k, (lo, hi)) in zip(u, self.bounds.items())}
        return self.base.replace(**x)

    def u_of(self, d: M.Design) -> np.ndarray:
        return np.array([(getattr(d, k) - lo) / (hi - lo) for k, (lo, hi) in self.bounds.items()])

    # --- sweeps
    def grid(self, levels: int | dict) -> list[dict]:
        axes = []
        for k in self.variables:
            n = levels.get(k, 3) if isinstance(levels, dict) else int(levels)
            axes.append(np.linspace(0.0, 1.0, max(n, 1)) if n > 1 else np.array([0.5]))
        pts = [self.design_at(u) for u in itertools.product(*axes)]
        return self.evaluate(pts, tag="grid", label="grid")

    def lhs(self, n: int, seed: int = 1) -> list[dict]:
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(self.variables), seed=seed).random(n)
        return self.evaluate([self.design_at(x) for x in u], tag="lhs", label="Latin hypercube")

    # --- optimisation
    def _margin_vector(self, rec) -> np.ndarray:
        return np.array([c["margin"] for c in rec["margins"].values()], dtype=float)

    def _names(self, rec) -> list[str]:
        return list(rec["margins"])

    def _jacobian(self, u, fd_step: float, tag: str) -> np.ndarray:
        """d margins / d u by forward differences (a step back where a forward one leaves the
        box), the k + 1 designs evaluated together (in parallel); rows: constraints."""
        k = len(self.variables)
        u = np.clip(np.asarray(u, float), 0, 1)
        pts = [u] + [u + (fd_step if u[i] + fd_step <= 1 else -fd_step) * np.eye(k)[i] for i in range(k)]
        recs = self.evaluate([self.design_at(p) for p in pts], tag=tag)
        g0 = self._margin_vector(recs[0])
        return np.array([(self._margin_vector(r) - g0) / (pts[i + 1][i] - u[i])
                         for i, r in enumerate(recs[1:])]).T

    def _mass(self, u) -> float:
        """The objective in the optimisers' units: added mass [t] at the cube point u."""
        return M.masses(self.design_at(u), self.ev.plan.payload)["empty"] / 1000.0

    def _mass_jac(self, u) -> np.ndarray:
        h, k = 1e-6, len(self.variables)
        return np.array([(self._mass(u + h * np.eye(k)[i]) - self._mass(u)) / h for i in range(k)])

    def optimise(self, method: str = "slsqp", x0: M.Design | None = None, maxiter: int = 60,
                 seed: int = 1, popsize: int = 6, fd_step: float = 0.02, polish: bool = True) -> dict:
        from scipy.optimize import NonlinearConstraint, differential_evolution, minimize

        if x0 is None:     # warm start: the best feasible design seen (a sweep's), else the base
            seen = self.best()
            x0 = M.Design(**seen["design"]) if seen else self.base
        u0 = np.clip(self.u_of(x0), 0.0, 1.0)
        mass, mass_jac = self._mass, self._mass_jac
        start = len(self.history)

        def cons(u):
            return self._margin_vector(self.evaluate([self.design_at(np.clip(u, 0, 1))], tag=method)[0])

        def cons_jac(u):
            return self._jacobian(u, fd_step, method + " gradient")

        names = self._names(self.evaluate([self.design_at(u0)], tag="start")[0])
        n_c = len(names)
        t0 = time.perf_counter()
        box = [(0.0, 1.0)] * len(self.variables)
        if method == "de":
            nlc = NonlinearConstraint(cons, np.zeros(n_c), np.full(n_c, np.inf))
            r = differential_evolution(mass, box, constraints=(nlc,), maxiter=maxiter, popsize=popsize,
                                       seed=seed, polish=False, init="latinhypercube", x0=u0, tol=1e-3)
        elif method == "slsqp":
            r = minimize(mass, u0, jac=mass_jac, method="SLSQP", bounds=box,
                         constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                         options={"maxiter": maxiter, "ftol": 1e-4})
        elif method == "trust-constr":
            nlc = NonlinearConstraint(cons, np.zeros(n_c), np.full(n_c, np.inf), jac=cons_jac)
            r = minimize(mass, u0, jac=mass_jac, method="trust-constr", bounds=box, constraints=[nlc],
                         options={"maxiter": maxiter, "gtol": 1e-4, "xtol": 1e-4})
        elif method == "cobyqa":
            nlc = NonlinearConstraint(cons, np.zeros(n_c), np.full(n_c, np.inf))
            r = minimize(mass, u0, method="COBYQA", bounds=box, constraints=[nlc],
                         options={"maxfev": maxiter, "initial_tr_radius": 0.25, "final_tr_radius": 1e-3})
        else:
            raise ValueError(f"--method {method!r}: expected cobyqa, slsqp, trust-constr or de")
        n_opt = len(self.history) - start
        # the optimiser's own margins at r.x (from the memo) before the polish adds designs
        x_rec = self.evaluate([self.design_at(np.clip(r.x, 0, 1))], tag=method)[0]
        pol = self.polish(r.x, fd_step=fd_step) if polish else None
        wall = time.perf_counter() - t0
        best = self.best(self.history[start:])
        sens = None
        lam = getattr(r, "multipliers", None)
        if method == "slsqp" and getattr(r, "success", False) and lam is not None and len(lam) == n_c:
            # only at a converged point: an iteration-limited SQP's multipliers mean nothing
            # first order: the margins are normalised by their targets, so tightening a target
            # by 10 % moves its margin by 0.1; the objective is in tonnes
            sens = {n: 100.0 * float(v) for n, v in zip(names, lam)}
        return {"method": method, "success": bool(getattr(r, "success", False)),
                "sensitivity_kg_per_10pct": sens,
                "message": str(getattr(r, "message", "")), "nfev": len(self.history) - start,
                "nfev_optimiser": n_opt, "x": x_rec["design"], "x_feasible": x_rec["feasible"],
                "x_objective": x_rec["objective"], "polish": pol, "best": best, "wall": wall}

    def polish(self, u, fd_step: float = 0.02, delta: float = 1e-4, tries: int = 6,
               radius: float = 0.05) -> dict:
        """Back a converged optimiser's point off the constraints it still violates.

        An SQP converges to its tolerance, so its last point can miss a binding target by a
        few 1e-5 (SOC 0.19999 against 0.2), and the strict check then rejects it. A back-off
        inside the optimiser (margin − δ) breaks its line search, the hitch-force margin being
        a max over runs; so the polish comes after: from u, with the Jacobian of the margins
        there (the optimiser's last gradient, in the memo), the linear programme

            min  ∇m·du   s.t.  g + J·du ≥ b,  0 ≤ u + du ≤ 1,  |du| ≤ radius

        with b = δ for a violated margin and min(g, δ) for a met one (kept, and never made
        worse than it is where it is within δ of its limit: a margin no variable moves, the
        paper's box volume at 0, stays feasible), gives the cheapest step in added mass that
        puts every violated margin δ inside its limit to first order; the design there is
        evaluated (all its runs), and while it still misses a constraint the step is taken
        again from the new point with that constraint's δ four times larger (a chord step: the
        same J). The targets are never changed and the result is judged by the same strict
        check. Returns what it did."""
        from scipy.optimize import linprog

        k = len(self.variables)
        u = np.clip(np.asarray(u, float), 0, 1)
        rec = self.evaluate([self.design_at(u)], tag="polish")[0]
        names = self._names(rec)
        out = {"from": rec["design"], "from_objective": rec["objective"],
               "violated": {n: c["margin"] for n, c in rec["margins"].items() if c["margin"] < 0},
               "delta": delta, "steps": [], "design": None}
        if rec["feasible"]:
            out.update(design=rec["design"], objective=rec["objective"],
                       message="the optimiser's point meets every constraint: no polish")
            return out
        J = self._jacobian(u, fd_step, "polish gradient")
        c = self._mass_jac(u)
        deltas = np.full(len(names), float(delta))
        uk, gk = u, self._margin_vector(rec)
        for _ in range(tries):
            target = np.where(gk < 0, deltas, np.minimum(gk, deltas))
            # du = p − q, p, q ≥ 0; a tiny |du| cost picks the shortest of equal-mass steps
            cost = np.concatenate([c, -c]) + 1e-9
            A = -np.hstack([J, -J])                      # −J·du ≤ g − target
            lo = np.maximum(-uk, -radius)
            hi = np.minimum(1 - uk, radius)
            bounds = [(0, max(h, 0)) for h in hi] + [(0, max(-lo_, 0)) for lo_ in lo]
            lp = linprog(cost, A_ub=A, b_ub=gk - target, bounds=bounds, method="highs")
            if not lp.success:
                out["message"] = (f"no step within {radius:g} of the cube puts every margin {delta:g} "
                                  f"inside to first order ({lp.message})")
                break
            du = lp.x[:k] - lp.x[k:]
            un = np.clip(uk + du, 0, 1)
            r = self.evaluate([self.design_at(un)], tag="polish")[0]
            out["steps"].append({"design": r["design"], "objective": r["objective"],
                                 "feasible": r["feasible"],
                                 "margins": {n: v["margin"] for n, v in r["margins"].items()}})
            if r["feasible"]:
                moved = {v: (out["from"][v], r["design"][v]) for v in self.variables
                         if r["design"][v] != out["from"][v]}
                out.update(design=r["design"], objective=r["objective"],
                           message=f"{len(out['steps'])} step(s): " + ", ".join(
                               f"{v} {M.fmt_quantity(a, M.UNITS[v])} -> {M.fmt_quantity(b, M.UNITS[v])} "
                               f"({100 * (b - a) / a:+.2g} %)" for v, (a, b) in moved.items())
                           + f"; added mass {rec['objective']:.2f} -> {r['objective']:.2f} kg")
                return out
            gn = self._margin_vector(r)
            deltas = np.where(gn < 0, 4 * deltas, deltas)
            uk, gk = un, gn
        else:
            out["message"] = f"{tries} steps and still a constraint missed"
        return out

    # --- results
    def best(self, recs=None) -> dict | None:
        ok = [r for r in (self.history if recs is None else recs) if r["feasible"]]
        return min(ok, key=lambda r: r["objective"]) if ok else None

    def pareto(self, recs=None) -> list[dict]:
        return pareto_front(self.history if recs is None else recs)

    def convergence(self) -> list[dict]:
        out, best = [], math.inf
        for r in self.history:
            if r["feasible"]:
                best = min(best, r["objective"])
            out.append({"n": r["n"], "tag": r["tag"], "objective": r["objective"],
                        "feasible": r["feasible"], "best_feasible": best if math.isfinite(best) else None})
        return out

    def summary(self, extra: dict | None = None) -> dict:
        return {"version": STUDY_VERSION, "date": _dt.datetime.now().strftime("%Y-%m-%d %H:%M"),
                "plan": self.ev.plan.as_dict(), "targets": self.tg.as_dict(),
                "variables": list(self.variables), "bounds": self.bounds, "t_car": self.t_car,
                "executor": self.ex.name, "skipped": list(self.ev.skipped),
                "runs": {"computed": self.computed_runs, "cached": self.cached_runs},
                "implausible": self.implausible,
                "paper": self.memo.get(tuple(M.to_vector(M.PAPER))),
                "best": self.best(), "pareto": self.pareto(), "convergence": self.convergence(),
                "history": self.history, **(extra or {})}


def pareto_front(recs) -> list[dict]:
    """Non-dominated (added mass ↓, 0–60 time ↓) among the designs meeting every constraint
    except the 0–60 one (that is the second objective); a design seen twice counts once."""
    pts, seen = [], set()
    for r in recs:
        m = {k: v for k, v in r["margins"].items() if k != "0-60"}
        key = tuple(sorted(r["design"].items()))
        if "0-60" in r["margins"] and P.feasible(m) and key not in seen:
            seen.add(key)
            pts.append(r)
    pts.sort(key=lambda r: (r["objective"], r["margins"]["0-60"]["value"]))
    front, best_t = [], math.inf
    for r in pts:
        t = r["margins"]["0-60"]["value"]
        if t < best_t:
            front.append(r)
            best_t = t
    return front


def _slim(derived: dict) -> dict:
    return {k: v for k, v in derived.items()}


def save(summary: dict, path) -> Path:
    """Write atomically (temp name + rename): an earlier study file stays until this one is
    complete."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    from .cache import _plain

    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".json", dir=path.parent)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(_plain(summary), f, indent=1, sort_keys=True)
    os.replace(tmp, path)
    return path


def load(path) -> dict:
    from .cache import _revive

    return _revive(json.loads(Path(path).read_text(encoding="utf-8")))


def make_plan(name: str, **kw) -> Plan:
    from .evaluate import PLANS

    if name not in PLANS:
        raise ValueError(f"--plan {name!r}: expected one of {', '.join(PLANS)}")
    return PLANS[name].replace(**{k: v for k, v in kw.items() if v is not None})
