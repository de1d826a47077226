"""Sizing studies (spec §10): the paper's design through the evaluation gives the report's
figures, the run cache recomputes nothing, the optimiser's optimum meets every constraint when
re-run fresh and no feasible sweep point beats it, a Dask worker killed mid-sweep loses no
result, and the CLI's usage errors exit 2 naming the option."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

import trailersim
from trailersim.__main__ import main
from trailersim.design import evaluate as E
from trailersim.design import model as M
from trailersim.design import problem as P
from trailersim.design.cache import Cache
from trailersim.design.execute import DaskExecutor, SerialExecutor
from trailersim.design.studies import Study

# the ramp alone, loaded, long enough for 0–60 in ≤ 12.05 s (the paper's 75 hp)
RAMP = E.PLANS["quick"].replace(manoeuvres=(), stop_cap=12.5)
SMALL = {"variables": ("P_max",), "bounds": {"P_max": (60e3, 180e3)}}
TARGETS = P.Targets(F_max=400.0)   # reachable on the ramp alone (200 N needs > 100 kW)


def test_paper_design_through_the_study_gives_the_report_figures(tmp_path):
    ev = E.Evaluator(E.PLANS["quick"], cache_dir=tmp_path)
    st = Study(ev, SerialExecutor(), P.Targets())
    rec = st.evaluate([M.PAPER])[0]
    f = rec["figures"]
    # README / report: car alone 10.62 s, powered at 75 hp 12.05 s, 812 N up to 60 mph
    assert f"{st.t_car:.2f}" == "10.62"
    assert f"{f['t_0_60']['loaded']:.2f}" == "12.05"
    assert f"{f['max_abs_F_to_60']['loaded']:.0f}" == "812"
    assert rec["objective"] == 1000.0 and not rec["feasible"]
    assert rec["margins"]["0-60"]["limit"] == pytest.approx(st.t_car + 0.5)
    # and bit for bit the same as the plain run of the scenario with no override at all
    r = trailersim.run("accel_0_60", mode=4, stop_time=14.0, record=["car.vx", "hitch.F_axial"],
                       progress=False)
    assert f["t_0_60"]["loaded"] == r.first_crossing("car.vx", E.MPH60)
    assert f["max_abs_F"]["accel_0_60/loaded"] == float(np.max(np.abs(r["hitch.F_axial"])))


def test_cache_recomputes_nothing_and_keys_on_what_matters(tmp_path):
    ev = E.Evaluator(RAMP, cache_dir=tmp_path)
    d = M.PAPER.replace(P_max=90e3)
    st = Study(ev, SerialExecutor(), TARGETS, **SMALL)
    a = st.evaluate([d])[0]
    n = st.computed_runs
    assert n == 2 and len(Cache(tmp_path).keys()) == 2          # car alone + the ramp
    st2 = Study(E.Evaluator(RAMP, cache_dir=tmp_path), SerialExecutor(), TARGETS, **SMALL)
    b = st2.evaluate([d])[0]
    assert st2.computed_runs == 0 and st2.cached_runs == 2 and a["figures"] == b["figures"]
    key = lambda plan, dd: E.Evaluator(plan).jobs(dd)[0]["key"]
    k0 = key(RAMP, d)
    assert key(RAMP, d) == k0
    assert key(RAMP, d.replace(N=4.0 + 1e-12)) != k0                 # design, exactly
    assert key(RAMP.replace(step=5e-4), d) != k0                      # step
    assert key(RAMP.replace(stop_cap=12.0), d) != k0                  # the run itself
    assert key(RAMP.replace(payload=400.0), d) != k0                  # payload → parameters
    assert key(RAMP.replace(brake=True), d) != k0                     # the service brake
    braked = E.Evaluator(RAMP.replace(critical_speed=True, brake=True)).jobs(d)
    assert {j["kind"]: j["overrides"].get("hitch.brake") for j in braked} == \
        {"accel": True, "stability": None}          # the linearisation has no braking demand


def test_optimum_meets_every_constraint_fresh_and_no_sweep_point_beats_it(tmp_path):
    ev = E.Evaluator(RAMP, cache_dir=tmp_path)
    st = Study(ev, SerialExecutor(), TARGETS, **SMALL)
    sweep = st.grid(7)
    opt = st.optimise("slsqp", maxiter=25)          # warm-started from the best grid point
    best = opt["best"]
    assert best is not None and best["feasible"]
    # re-run independently: a new evaluator without cache, fresh runs
    fresh = Study(E.Evaluator(RAMP, cache_dir=None), SerialExecutor(), TARGETS, **SMALL)
    again = fresh.evaluate([M.Design(**best["design"])])[0]
    assert fresh.computed_runs == 2 and again["feasible"]
    assert again["margins"] == best["margins"]
    feasible = [r for r in sweep if r["feasible"]]
    assert feasible, "the sweep has feasible points"
    assert all(best["objective"] <= r["objective"] + 1e-9 for r in feasible)
    # SLSQP's multipliers: the 0-60 and hitch-force targets bind together near 77 kW (either
    # may carry the multiplier) and cost mass; the deck and the volume cost nothing
    sens = opt["sensitivity_kg_per_10pct"]
    assert sens["0-60"] + sens["hitch force"] > 0.1 and min(sens.values()) >= 0
    assert abs(sens["deck"]) < 1e-6 and abs(sens["volume"]) < 1e-6
    # the optimum sits on the 0-60 boundary: 2 kW less breaks it
    below = fresh.evaluate([M.Design(**best["design"]).replace(P_max=best["design"]["P_max"] - 2e3)])[0]
    assert not below["feasible"]


def test_dask_worker_killed_mid_sweep_loses_no_result(tmp_path):
    plan = RAMP.replace(stop_cap=8.0)        # 0–60 not reached: only the bookkeeping counts
    ev = E.Evaluator(plan, cache_dir=tmp_path)
    designs = [M.PAPER.replace(P_max=p) for p in np.linspace(60e3, 180e3, 10)]
    with DaskExecutor(n_workers=2, progress=False) as ex:
        pids = ex.client.run(os.getpid)
        st = Study(ev, ex, TARGETS, **SMALL)
        st.evaluate([M.PAPER])                          # the car-alone reference first
        out = {}
        th = threading.Thread(target=lambda: out.setdefault("recs", st.evaluate(designs)))
        th.start()
        deadline = time.monotonic() + 60
        while len(Cache(tmp_path).keys()) < 4 and time.monotonic() < deadline:
            time.sleep(0.05)
        victim = sorted(pids.values())[0]
        os.kill(victim, signal.SIGKILL)                 # mid-sweep: results are still coming
        th.join(timeout=120)
        assert not th.is_alive()
        assert victim not in ex.client.run(os.getpid).values()
    recs = out["recs"]
    assert [r["design"]["P_max"] for r in recs] == [d.P_max for d in designs]
    assert len({r["design"]["P_max"] for r in st.history}) == len(st.history) == 11
    jobs = {j["key"] for d in [M.PAPER, *designs] for j in ev.jobs(d)} | {j["key"] for j in ev.reference_jobs()}
    assert set(Cache(tmp_path).keys()) == jobs          # every run stored, each once (one file per key)
    assert all(r["figures"]["max_abs_F"] for r in recs)


@pytest.mark.parametrize("argv, needle", [
    (["sweep", "--grid", "2", "--variables", "P_max,Q"], "--variables"),
    (["sweep", "--grid", "2", "--bounds", "P_max=9:1"], "--bounds"),
    (["sweep", "--grid", "2", "--bounds", "X=1:2"], "unknown variable"),
    (["size", "--plan", "tiny"], "--plan"),
    (["size", "--engine", "rust"], "--engine"),
    (["sweep", "--grid", "2", "--base", "no_such_study.json"], "--base"),
])
def test_cli_usage_errors_exit_2_naming_the_option(argv, needle, capsys, tmp_path):
    rc = main(argv + ["--workers", "0", "--cache", str(tmp_path), "--out", str(tmp_path / "s.json")])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "s.json").exists()


def test_cli_sweep_writes_the_study(tmp_path, capsys):
    out = tmp_path / "sweep.json"
    rc = main(["sweep", "--grid", "2", "--variables", "P_max", "--bounds", "P_max=90e3:120e3",
               "--plan", "quick", "--stop-cap", "12.5",
               "--F-max", "400", "--workers", "0", "--no-progress", "--cache", str(tmp_path / "c"),
               "--out", str(out)])
    cap = capsys.readouterr()
    text = cap.out
    assert rc == 0, cap.err
    assert out.is_file() and "2 designs, 2 meet every constraint" in text
    from trailersim.design.studies import load
    s = load(out)
    assert s["kind"] == "sweep" and len(s["history"]) == 3 and s["paper"]["objective"] == 1000.0


def test_cli_notes_an_implausible_parameter_once_with_its_worst_value(tmp_path, capsys):
    rc = main(["sweep", "--grid", "2", "--variables", "P_max,N", "--bounds", "P_max=140e3:150e3",
               "--bounds", "N=7:8", "--plan", "quick", "--stop-cap", "2", "--workers", "0",
               "--no-progress", "--cache", str(tmp_path / "c"), "--out", str(tmp_path / "s.json")])
    err = capsys.readouterr().err
    assert rc == 0, err
    notes = [ln for ln in err.splitlines() if "trailer.J_drive" in ln]
    worst = M.parameters(M.PAPER.replace(P_max=150e3, N=8.0), M.PAYLOAD0)["trailer.J_drive"]
    assert len(notes) == 1 and notes[0].startswith("note: trailer.J_drive outside its plausible range")
    assert "in 4 design(s)" in notes[0] and f"worst {worst:.4g} kg.m2" in notes[0]
    assert "InputWarning" not in err


def test_cli_sweep_around_the_best_design_of_another_study(tmp_path, capsys):
    from trailersim.design.studies import load, save

    base = M.PAPER.replace(N=5.0, r_w=0.2)
    save({"best": {"design": base.as_dict()}}, tmp_path / "opt.json")
    out = tmp_path / "sweep.json"
    rc = main(["sweep", "--grid", "2", "--variables", "P_max", "--bounds", "P_max=90e3:120e3",
               "--base", str(tmp_path / "opt.json"), "--plan", "quick", "--stop-cap", "12.5",
               "--workers", "0", "--no-progress", "--cache", str(tmp_path / "c"), "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    swept = [r["design"] for r in load(out)["history"] if r["tag"] == "grid"]
    assert [d["P_max"] for d in swept] == [90e3, 120e3]
    assert all(d["N"] == 5.0 and d["r_w"] == 0.2 and d["L"] == M.PAPER.L for d in swept)


def test_report_section_reads_the_saved_study(tmp_path, monkeypatch):
    from trailersim.report import sections, sizing

    study_dir = tmp_path / "sizing"
    rc = main(["sweep", "--grid", "3", "--variables", "P_max", "--bounds", "P_max=60e3:120e3",
               "--plan", "quick", "--stop-cap", "12.5", "--F-max", "400", "--workers", "0",
               "--no-progress", "--cache", str(tmp_path / "c"), "--out", str(study_dir / "sweep.json")])
    assert rc == 0
    out = tmp_path / "report"
    out.mkdir()
    ctx = sections.Context(out=out, runs={}, groups=[], quick=True)
    # found beside the report directory (out/report -> out/sizing) ...
    s = sizing.section(ctx)
    assert s is not None and s.id == "sizing"
    assert "1000.0 kg" in s.html and "meets every constraint" in s.html and "12.05 s" in s.html
    assert (out / "sizing_pareto.png").stat().st_size > 10_000
    assert "at P_max 90.0 kW" in s.summary          # the lightest feasible grid point
    # ... or where $TRAILERSIM_SIZING says; nothing there: no section
    monkeypatch.setenv("TRAILERSIM_SIZING", str(tmp_path / "none"))
    assert sizing.section(ctx) is None
    assert "sizing" in sections.SECTION_MODULES


def test_cycles_give_the_soc_after_100_km_of_mixed_driving(tmp_path):
    # both EPA cycles (issue 10), cut at 40 s: the wiring of the SOC figure, not its value
    plan = RAMP.replace(accel=(), cycles=(E.CYCLE_CITY, E.CYCLE_HWY), stop_cap=40.0)
    ev = E.Evaluator(plan, cache_dir=tmp_path)
    st = Study(ev, SerialExecutor(), P.Targets(), **SMALL)
    rec = st.evaluate([M.PAPER])[0]
    f = rec["figures"]
    city, hwy = f["max_abs_F"]["udds/loaded"], f["max_abs_F"]["hwfet/loaded"]
    assert city >= 0 and hwy >= 0
    e = f["e_mix_J_per_m"]["loaded"]
    assert 0 < e < 5e3                                  # J/m: a few kWh per 100 km
    assert f["soc_100km"]["loaded"] == pytest.approx(0.9 - 1e5 * e / M.E_BAT0)
    c = rec["margins"]["SOC"]
    assert c["value"] == pytest.approx(f["soc_100km"]["loaded"]) and c["limit"] == 0.2
    assert f["trace_share_outside"]["loaded"] >= 0.0


def test_critical_speed_of_the_paper_design_is_the_analysis_own(tmp_path):
    from trailersim import stability as ST

    plan = RAMP.replace(accel=(), critical_speed=True, loads=("loaded", "unloaded"))
    ev = E.Evaluator(plan, cache_dir=tmp_path)
    assert not ev.skipped
    rec = Study(ev, SerialExecutor(), P.Targets(), **SMALL).evaluate([M.PAPER])[0]
    own = ST.analyse(mode=4)                      # the FMUs' defaults, no override at all
    assert rec["figures"]["critical_speed"]["loaded"] == own["critical_speed"]   # 52.82 m/s
    c = rec["margins"]["critical speed"]
    # unloaded: stable over the analysis' whole scan (null -> inf), so the loaded case binds
    assert c["value"] == own["critical_speed"] and c["limit"] == 40.0 and c["margin"] > 0


def test_polish_backs_an_infeasible_point_off_the_constraints_it_misses(tmp_path):
    # 75 kW misses both the 0-60 and the hitch-force targets of the 1-D problem (the
    # boundary is near 77 kW): the polish must reach a design that meets every constraint
    # under the same strict check, close to the boundary, without touching the targets
    st = Study(E.Evaluator(RAMP, cache_dir=tmp_path), SerialExecutor(), TARGETS, **SMALL)
    start = M.PAPER.replace(P_max=75e3)
    pol = st.polish(st.u_of(start))
    assert set(pol["violated"]) == {"0-60", "hitch force"}
    assert pol["steps"] and pol["steps"][-1]["feasible"] and pol["design"] is not None
    assert st.tg == TARGETS
    rec = st.memo[tuple(M.to_vector(M.Design(**pol["design"])))]
    assert rec["feasible"] and min(c["margin"] for c in rec["margins"].values()) >= 0
    assert 75e3 < pol["design"]["P_max"] < 79e3 and "P_max 75.00 kW ->" in pol["message"]
    # a point that already meets everything is left as it is, at no cost
    n = len(st.history)
    again = st.polish(st.u_of(M.Design(**pol["design"])))
    assert again["steps"] == [] and again["design"] == pol["design"] and len(st.history) == n


def test_implausible_inputs_are_reported_once_per_parameter_with_the_worst_value(tmp_path):
    import warnings

    from trailersim.errors import InputWarning

    designs = [M.PAPER.replace(P_max=150e3, N=n) for n in (4.0, 7.0, 8.0)]
    J = {d.N: M.parameters(d, M.PAYLOAD0)["trailer.J_drive"] for d in designs}
    assert J[4.0] <= 10.0 < J[7.0] < J[8.0]          # the plausible range of J_drive: [0, 10] kg·m²
    st = Study(E.Evaluator(RAMP, cache_dir=tmp_path), SerialExecutor(), TARGETS,
               variables=("N",), bounds={"N": (2.0, 8.0)})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        st.evaluate(designs)
    assert not [w for w in caught if issubclass(w.category, InputWarning)
                and "trailer.J_drive" in str(w.message)]
    c = st.implausible["trailer.J_drive"]
    assert c["designs"] == 2 and c["worst"] == J[8.0] and c["design"]["N"] == 8.0
    notes = [n for n in st.implausible_notes() if n.startswith("trailer.J_drive")]
    assert len(notes) == 1 and "in 2 design(s)" in notes[0] and "[0, 10] kg.m2" in notes[0]
    # the same runs through trailersim.run warn as before
    with pytest.warns(InputWarning, match="trailer.J_drive"):
        trailersim.run("accel_0_60", mode=4, stop_time=0.01, progress=False,
                       overrides={"trailer.J_drive": J[8.0]})


@pytest.mark.parametrize("engine", ["fmpy", "native"])
def test_cycle_figures_from_the_short_record_equal_the_full_records_to_the_bit(engine, tmp_path):
    # the sizing records 5 signals of a cycle run; the figures must be those that
    # cycles.cycle_metrics gives from the 17 of cycles.RECORD, to the bit
    from trailersim import cycles
    from trailersim import scenario as S
    from trailersim.system import load_system

    if E.engine_problem(engine):
        pytest.skip(E.engine_problem(engine))
    plan = RAMP.replace(accel=(), cycles=(E.CYCLE_CITY,), stop_cap=30.0, engine=engine, brake=True)
    d = M.PAPER.replace(P_max=90e3)
    (job,) = [j for j in E.Evaluator(plan).jobs(d) if j["kind"] == "cycle"]
    assert job["record"] == E.RECORD["cycle"] and len(job["record"]) < len(cycles.RECORD)
    short = E.run_job(job)
    E._BANDS.pop(job["scenario"], None)
    fresh = E.run_job(job)                  # the trace's band computed anew, then kept
    again = E.run_job({**job, "overrides": {**job["overrides"], "motor.P_max": 95e3}})
    res = S.run(job["scenario"], **E._run_kwargs({**job, "record": list(cycles.RECORD)}))
    params = {**load_system().start_parameters(), **job["overrides"]}
    params["hitch.r_w"] = params["trailer.r_w"]
    m = cycles.cycle_metrics(res, S.scenario_trace(S.load_scenario(job["scenario"])), params)
    full = {"distance": m["distance"], "battery_J": m["energy"]["battery"], "soc_end": m["soc_end"],
            "range_m": m["range_m"], "max_abs_F": m["F_axial_max"], "trace_max_err": m["max_err"],
            "trace_rms_err": m["rms_err"], "trace_share_outside": m["share_outside"]}
    assert {k: short[k] for k in full} == full == {k: fresh[k] for k in full}
    # another design on the same cycle, the band from the memo: as cycle_metrics gives it too
    res2 = S.run(job["scenario"], **E._run_kwargs({**job, "record": list(cycles.RECORD),
                                                   "overrides": {**job["overrides"], "motor.P_max": 95e3}}))
    m2 = cycles.trace_miss(S.scenario_trace(S.load_scenario(job["scenario"])), res2.time, res2["car.vx"])
    assert (again["trace_max_err"], again["trace_rms_err"], again["trace_share_outside"]) == \
        (m2["max_err"], m2["rms_err"], m2["share_outside"])
    assert short["steps"] == int(res.steps) and short["distance"] > 20.0
