"""The report's sizing section (spec §10): it reads saved studies, it runs none.

A sizing study is long (minutes to hours), so ``make run`` does not run one: the section shows
the studies ``trailersim size`` and ``trailersim sweep`` wrote, found as
``$TRAILERSIM_SIZING/{size,sweep}.json`` or ``<report dir>/../sizing/{size,sweep}.json``
(their defaults ``out/sizing/``). Without a study the section is left out.

It shows the optimum against the paper's design (every design variable, the added mass, each
constraint's value and margin), the Pareto front of added mass against the 0–60 time from the
sweep (and every design the optimiser saw), the sensitivity of the optimum to each target
(SLSQP multipliers) and the optimiser's convergence.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..design.model import fmt_quantity as _val
from .sections import Section

FILES = ("size.json", "sweep.json")


def study_dir(out: Path) -> Path:
    env = os.environ.get("TRAILERSIM_SIZING")
    return Path(env) if env else Path(out).resolve().parent / "sizing"


def load_studies(out: Path) -> dict:
    from ..design.studies import load

    d = study_dir(out)
    return {f.split(".")[0]: load(d / f) for f in FILES if (d / f).is_file()}


def comparison_table(paper: dict | None, best: dict | None, verified: dict | None = None) -> str:
    from ..design import model as M
    from .html import esc, table

    cols = [("paper's design", paper), ("optimum", best)]
    if verified is not None:
        cols.append(("optimum re-run fresh", verified))
    cols = [(n, r) for n, r in cols if r is not None]
    rows = [[esc(M.LABELS[k])] + [esc(_val(r["design"][k], M.UNITS[k])) for _, r in cols]
            for k in M.VARIABLES]
    rows.append(["added mass (trailer without payload)"] + [f"{r['objective']:.1f} kg" for _, r in cols])
    rows.append(["total mass, loaded"] + [f"{r['derived']['masses']['total']:.1f} kg" for _, r in cols])
    names = list(dict.fromkeys(n for _, r in cols for n in r["margins"]))
    for n in names:
        cells = []
        for _, r in cols:
            c = r["margins"].get(n)
            cells.append("—" if c is None else
                         f"{esc(_val(c['value'], c['unit']))} {esc(c['sense'])} {esc(_val(c['limit'], c['unit']))} "
                         f"(margin {c['margin']:+.3g})")
        rows.append([esc(n)] + cells)
    rows.append(["meets every constraint"] + [("yes" if r["feasible"] else "<b>no</b>") for _, r in cols])
    return table(["quantity"] + [esc(n) for n, _ in cols], rows, left=1)


def pareto_plot(studies: dict, path: Path) -> Path | None:
    """Added mass against the loaded 0–60 time of every design the studies evaluated, the
    front across them; beside it the same zoomed on the front (an optimum's neighbourhood is
    a few kg and tenths of a second wide)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..design.studies import pareto_front

    pts = [r for s in studies.values() for r in s["history"] if "0-60" in r["margins"]]
    if not pts:
        return None
    fr = pareto_front(r for s in studies.values() for r in s["history"])   # across the studies
    paper = next((s["paper"] for s in studies.values() if s.get("paper")), None)
    limit = next(iter(pts))["margins"]["0-60"]["limit"]
    fig, axes = plt.subplots(1, 2 if fr else 1, figsize=(11 if fr else 7, 4.5), dpi=100, squeeze=False)
    for ax in axes[0]:
        for feas, style in ((False, dict(c="0.7", marker="x", label="violates a constraint other than 0–60")),
                            (True, dict(c="tab:blue", marker="o", label="meets the others"))):
            sel = [r for r in pts if all(c["margin"] >= 0 for k, c in r["margins"].items() if k != "0-60") == feas]
            if sel:
                ax.scatter([r["objective"] for r in sel], [r["margins"]["0-60"]["value"] for r in sel],
                           s=18, **style)
        if fr:
            ax.plot([r["objective"] for r in fr], [r["margins"]["0-60"]["value"] for r in fr], "-o",
                    color="tab:red", ms=5, label="Pareto front")
        ax.axhline(limit, color="k", ls=":", lw=1, label=f"target {limit:.2f} s (car alone + margin)")
        if paper:
            ax.scatter([paper["objective"]], [paper["margins"]["0-60"]["value"]], marker="*",
                       s=160, c="tab:orange", zorder=5, label="paper's design")
        ax.set_xlabel("added mass (trailer without payload) [kg]")
        ax.set_ylabel("0–60 mph time, loaded [s]")
        ax.grid(alpha=0.3)
    h, lab = axes[0][0].get_legend_handles_labels()
    uniq = dict(zip(lab, h))
    axes[0][0].legend(uniq.values(), uniq.keys(), fontsize=8)
    if fr:
        zoom = axes[0][1]
        m = [r["objective"] for r in fr]
        t = [r["margins"]["0-60"]["value"] for r in fr]
        dm = max(max(m) - min(m), 10.0)
        zoom.set_xlim(min(m) - 0.15 * dm, max(m) + 0.15 * dm)
        lo, hi = min(t), max(max(t), limit)
        dt = max(hi - lo, 0.1)
        zoom.set_ylim(lo - 0.15 * dt, hi + 0.15 * dt)
        zoom.set_title("near the front", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def convergence_plot(study: dict, path: Path) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conv = study.get("convergence") or []
    if not conv:
        return None
    fig, ax = plt.subplots(figsize=(7, 3.5), dpi=100)
    n = [c["n"] for c in conv]
    ax.scatter(n, [c["objective"] for c in conv], s=12,
               c=["tab:blue" if c["feasible"] else "0.7" for c in conv], label="design evaluated (grey: infeasible)")
    best = [(c["n"], c["best_feasible"]) for c in conv if c["best_feasible"] is not None]
    if best:
        ax.step([b[0] for b in best], [b[1] for b in best], where="post", color="tab:red",
                label="best feasible so far")
    ax.set_xlabel("design evaluation [count]")
    ax.set_ylabel("added mass [kg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def sensitivity_plot(sens: dict, path: Path) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not sens:
        return None
    names = list(sens)
    fig, ax = plt.subplots(figsize=(7, 0.45 * len(names) + 1.2), dpi=100)
    ax.barh(names, [sens[n] for n in names], color="tab:purple")
    ax.set_xlabel("added mass of the optimum per 10 % tighter target [kg] (SLSQP multipliers)")
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def section(ctx) -> Section | None:
    from .html import esc

    studies = load_studies(ctx.out)
    if not studies:
        return None
    out = Path(ctx.out)
    parts = [f"<p>From the saved studies in <code>{esc(study_dir(out).name)}/</code> "
             f"({', '.join(esc(k + '.json') for k in studies)}); spec §10 states the design model, "
             "docs/model.md §9 its sources. The report does not run a study: "
             "<code>trailersim size</code> / <code>trailersim sweep</code> write these files.</p>"]
    summary = ""
    size, sweep = studies.get("size"), studies.get("sweep")
    main = size or sweep
    p = main.get("plan", {})
    lst = lambda k: esc(", ".join(p.get(k) or []) or "none")
    cap = p.get("stop_cap")
    parts.append(f"<p class='small'>Runs per design and load: {lst('accel')}; manoeuvres {lst('manoeuvres')}; "
                 f"{lst('grade')}; cycles {lst('cycles')}; loads {lst('loads')}; engine "
                 f"{esc(p.get('engine'))}; " + (f"every run cut at {cap:g} s; " if cap else "")
                 + "car alone 0–60 "
                 f"{main['t_car']:.3f} s; executed on {esc(main.get('executor'))}.</p>")
    for note in main.get("skipped", []):
        parts.append(f"<p class='small'>Not evaluated: {esc(note)}</p>")
    best = (size or {}).get("best") or (sweep or {}).get("best")
    from ..design.problem import CONSTRAINTS

    judged = set((main.get("paper") or {}).get("margins", {}))
    left = [c for c in CONSTRAINTS if c not in judged]
    if left:
        parts.append(f"<p class='small'>Constraints this study did not judge (its plan has no run "
                     f"for them): {esc(', '.join(left))}.</p>")
    parts.append(comparison_table(main.get("paper"), best, (size or {}).get("verified")))
    if best is not None:
        summary = (f"Sizing: the lightest design meeting every target adds {best['objective']:.0f} kg "
                   f"(the paper's design: {main['paper']['objective']:.0f} kg, "
                   f"{'feasible' if main['paper']['feasible'] else 'infeasible'}) at "
                   f"P_max {best['design']['P_max'] / 1e3:.1f} kW.")
    img = pareto_plot(studies, out / "sizing_pareto.png")
    if img:
        parts.append(f"<figure><img src='{img.name}' alt='Pareto front'><figcaption>Added mass against the "
                     "loaded 0–60 time of every design evaluated; the front: no other design that meets the "
                     "remaining constraints is both lighter and quicker.</figcaption></figure>")
    if size:
        opt = size.get("optimiser", {})
        parts.append(f"<p>Optimiser: {esc(opt.get('method'))}, {opt.get('nfev')} designs, "
                     f"{esc(opt.get('message'))} ({opt.get('wall', 0):.0f} s wall).</p>")
        pol = opt.get("polish")
        if pol and pol.get("steps"):
            parts.append("<p>Polish (the optimiser's last point missed "
                         + esc(", ".join(f"{n} by {-m:.2g}" for n, m in pol["violated"].items()))
                         + " in normalised margin): " + esc(pol.get("message")) + ".</p>")
        sens = opt.get("sensitivity_kg_per_10pct") if opt.get("success") else None
        if not sens:
            parts.append("<p class='small'>No sensitivity bars: they come from the Lagrange multipliers "
                         "of a converged SLSQP run (this one: " + esc(opt.get("message")) + ").</p>")
        img = sensitivity_plot(sens, out / "sizing_sensitivity.png")
        if img:
            parts.append(f"<figure><img src='{img.name}' alt='sensitivity'><figcaption>Sensitivity of the "
                         "optimum to each target, first order from the SLSQP Lagrange multipliers (0 for a "
                         "constraint that is not active): how many kg the lightest design gains when that "
                         "target is made 10 % stricter.</figcaption></figure>")
        img = convergence_plot(size, out / "sizing_convergence.png")
        if img:
            parts.append(f"<figure><img src='{img.name}' alt='convergence'><figcaption>Every design the "
                         "study evaluated in order, and the best feasible added mass so far.</figcaption></figure>")
    return Section(id="sizing", title="Sizing", html="\n".join(parts), summary=summary)
