"""The whole system through the packed FMUs: trailersim's master (fmpy FMU2Slave) on
car + hitch + trailer + motor, against the oracles of spec §7 and the paper's Table 2.

Durations are as short as each oracle allows (trimmed starts reach their steady state at
once; the one settling run shows the trim is not needed for the answer). Figures are printed
(``pytest -s``) and attached as ``record_property`` for reports.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import trailersim
from trailersim import SystemError_, evaluate_metrics, load_system
from trailersim.system import DEFAULT_SYSTEM

# paper Table 2 at 55 mph (24.587 m/s)
RL_LOADED = 255.965       # N
RL_UNLOADED = 206.91      # N
RLP_LOADED = 6293.0       # W
V55 = 24.587
MPH60 = 26.8224


@pytest.fixture(scope="module", autouse=True)
def _fmus_built(fmu_dir):
    """Fails with the build hint when dist/ holds no FMU (conftest.fmu_dir)."""
    return fmu_dir


def _show(record_property, **figures):
    for k, v in figures.items():
        record_property(k, v)
    print("  " + ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}"
                           for k, v in figures.items()))


# ------------------------------------------------------------------ the system description

def test_system_file_is_the_wiring_of_physics_5():
    s = load_system()
    assert list(s.components) == ["car", "hitch", "trailer", "motor"]
    pairs = {(c.source, c.target) for c in s.connections}
    # 23 of §5 and the service-brake command of §8.3
    assert len(pairs) == len(s.connections) == 24
    for side in ("x", "y", "vx", "vy"):
        assert (f"car.hitch_{side}", f"hitch.car_hitch_{side}") in pairs
        assert (f"trailer.tongue_{side}", f"hitch.tongue_{side}") in pairs
    for p in [("car.psi", "hitch.psi_car"), ("trailer.psi", "hitch.psi_trailer"),
              ("trailer.omega_wheel", "hitch.omega_wheel"), ("trailer.omega_wheel", "motor.omega_wheel"),
              ("hitch.F_car_x", "car.F_hitch_x"), ("hitch.F_car_y", "car.F_hitch_y"),
              ("hitch.F_trailer_x", "trailer.F_hitch_x"), ("hitch.F_trailer_y", "trailer.F_hitch_y"),
              ("hitch.delta_t", "trailer.delta_t"), ("hitch.tau_cmd", "motor.tau_cmd"),
              ("hitch.enable", "motor.enable"), ("motor.tau_wheel", "trailer.tau_wheel"),
              ("motor.tau_available", "hitch.tau_available"),
              ("motor.tau_regen_available", "hitch.tau_regen_available"),
              ("trailer.F_drive_max", "hitch.F_drive_max"),
              ("hitch.F_brake_cmd", "trailer.F_brake_cmd")]:
        assert p in pairs, p
    assert [c.type for c in s.connections if c.target == "motor.enable"] == ["Boolean"]
    # every input but the scenario's (car.delta, car.v_ref, hitch.F_ref) is driven
    driven = {c.target for c in s.connections}
    free = sorted(f"{c.name}.{v.name}" for c in s.components.values()
                  for v in c.info.variables.values() if v.causality == "input"
                  and f"{c.name}.{v.name}" not in driven)
    assert free == ["car.delta", "car.v_ref", "hitch.F_ref"]


@pytest.mark.parametrize("old,new,expect", [
    ('["car.psi", "hitch.psi_car"]', '["car.psi", "hitch.psi_kar"]', "unknown variable"),
    ('["car.psi", "hitch.psi_car"]', '["hitch.psi_car", "car.psi"]', "causality mismatch"),
    ('["car.psi", "hitch.psi_car"]', '["car.hitch_vx", "hitch.psi_car"]', "unit mismatch"),
    ('["car.psi", "hitch.psi_car"]', '["car.hitch_y", "hitch.tongue_y"]', "already driven"),
])
def test_system_loader_names_the_bad_entry(tmp_path, old, new, expect):
    text = DEFAULT_SYSTEM.read_text(encoding="utf-8")
    assert old in text
    line = text[:text.index(old)].count("\n") + 1
    bad = tmp_path / "bad.system.json"
    bad.write_text(text.replace(old, new), encoding="utf-8")
    with pytest.raises(SystemError_) as err:
        load_system(bad)
    msg = str(err.value)
    assert expect in msg and "connections[" in msg, msg
    if expect != "already driven":
        assert f"bad.system.json:{line}:" in msg, msg


def test_a_refused_parameter_names_component_and_reason():
    with pytest.raises(trailersim.CoSimulationError, match=r"trailer: fmi2ExitInitializationMode.*a \+ b"):
        trailersim.run("cruise", mode=0, overrides={"trailer.a": 0.0, "trailer.b": 0.0}, stop_time=0.01)


def test_unknown_override_is_refused():
    with pytest.raises(trailersim.ScenarioError, match="no variable 'mass'"):
        trailersim.prepare("cruise", overrides={"trailer.mass": 1000})


# ------------------------------------------------------------------ cruise (Table 2)

REC_CRUISE = ["hitch.F_axial", "motor.P_wheel", "car.vx", "trailer.vx", "car.hitch_x",
              "trailer.tongue_x", "hitch.enable", "car.F_trac"]


@pytest.fixture(scope="module")
def cruise_towed():
    return trailersim.run("cruise", mode=0, stop_time=5.0, record=REC_CRUISE)


def test_cruise_towed_steady_force_is_table_2_road_load(cruise_towed, record_property):
    r = cruise_towed
    F = r.mean("hitch.F_axial", 3.0)
    _show(record_property, F_axial_towed_loaded=F, RL_table2=RL_LOADED,
          rel_error=F / RL_LOADED - 1, real_time_factor=r.real_time_factor)
    assert F == pytest.approx(RL_LOADED, rel=0.01)
    assert np.all(r["hitch.enable"] == 0) and np.all(r["motor.P_wheel"] == 0.0)
    assert r.final("car.vx") == pytest.approx(V55, abs=1e-3)


def test_trimmed_towed_start_spring_stretch(cruise_towed, record_property):
    r = cruise_towed
    stretch = r["car.hitch_x"] - r["trailer.tongue_x"]
    _show(record_property, stretch_t0_mm=stretch[0] * 1e3, stretch_end_mm=stretch[-1] * 1e3,
          trim_stretch_mm=r.meta["trim"].stretch * 1e3)
    assert stretch[0] * 1e3 == pytest.approx(1.2798, abs=5e-5)
    # trimmed: it stays there (a steady state, not a start that settles)
    assert np.max(np.abs(stretch * 1e3 - 1.2798)) < 0.013
    assert np.max(np.abs(r["hitch.F_axial"] - r["hitch.F_axial"][0])) < 0.01 * RL_LOADED


def test_cruise_towed_unloaded_road_load(record_property):
    r = trailersim.run("unloaded", mode=0, stop_time=4.0, record=["hitch.F_axial"])
    F = r.mean("hitch.F_axial", 2.0)
    _show(record_property, F_axial_towed_unloaded=F, RL_table2_unloaded=RL_UNLOADED)
    assert F == pytest.approx(RL_UNLOADED, rel=0.01)


def test_cruise_powered_pi_ff_zero_force_and_table_2_power(record_property):
    r = trailersim.run("cruise", mode=4, stop_time=5.0, record=REC_CRUISE)
    F = r.window("hitch.F_axial", 1.0)
    P = r.mean("motor.P_wheel", 3.0)
    _show(record_property, max_abs_F_axial_mode4=float(np.max(np.abs(F))), P_wheel_W=P,
          RLP_table2_W=RLP_LOADED, P_rel_error=P / RLP_LOADED - 1)
    assert np.max(np.abs(F)) < 5.0
    assert P == pytest.approx(RLP_LOADED, rel=0.02)
    assert np.all(r["hitch.enable"] == 1)


def test_cruise_p_mode_steady_error_from_a_settling_start(record_property):
    """Mode 1 started at speed with no force trim (it settles by itself): F = RL/(1 + Kp/r_w)."""
    r = trailersim.run("cruise", mode=1, trim=False, stop_time=15.0, record=["hitch.F_axial"])
    p = r.meta["trim"]
    F = r.mean("hitch.F_axial", 13.0)
    expected = 35.07
    _show(record_property, F_axial_P_mode=F, expected=expected,
          formula=RL_LOADED / (1 + 1.2 / 0.1905))
    assert F == pytest.approx(expected, rel=0.01)
    assert p.F_axial == 0.0  # really untrimmed


def test_cruise_pi_mode_drives_the_force_to_zero(record_property):
    r = trailersim.run("cruise", mode=2, stop_time=4.0, record=["hitch.F_axial", "motor.P_wheel"])
    F = r.mean("hitch.F_axial", 2.0)
    _show(record_property, F_axial_PI=F, P_wheel_PI=r.mean("motor.P_wheel", 2.0))
    assert abs(F) < 1.0


def test_trimmed_start_on_a_grade_is_steady(record_property):
    r = trailersim.run("grade", mode=4, stop_time=3.0,
                       record=["hitch.F_axial", "car.vx", "trailer.vx", "motor.P_wheel"])
    tr = r.meta["trim"]
    _show(record_property, int_e0=tr.overrides["hitch.int_e0"], F_axial_end=r.final("hitch.F_axial"),
          P_wheel_grade=r.final("motor.P_wheel"))
    assert abs(r.final("hitch.F_axial")) < 1.0
    assert np.max(np.abs(r["car.vx"] - 20.0)) < 2e-3
    assert r.final("motor.P_wheel") == pytest.approx(tr.RL_trailer * 20.0, rel=0.01)


# ------------------------------------------------------------------ 0-60 mph

def _t060(scenario, **kw):
    rec = ["car.vx"] if kw.get("components") else ["car.vx", "hitch.F_axial", "motor.P_wheel"]
    r = trailersim.run(scenario, record=rec, stop_when=("car.vx", MPH60), **kw)
    t = r.first_crossing("car.vx", MPH60)
    assert t is not None, f"{scenario} {kw}: never reached 60 mph in {r.time[-1]} s"
    assert not r.has_nan()
    return t, r


def test_car_alone_0_60(record_property):
    t_full, r = _t060("accel_full", components=["car"])
    t_ramp, _ = _t060("accel_0_60", components=["car"])
    assert r.meta["components"] == ["car"]
    _show(record_property, car_alone_full_throttle_s=t_full, car_alone_ramp_s=t_ramp)
    assert t_full == pytest.approx(10.0, abs=0.5)
    assert t_ramp >= 26.8224 / 2.68 - 1e-6   # it cannot beat its own demand


def test_0_60_towed_vs_powered_and_drive_rating(record_property):
    """Ramp demand (accel_0_60): car alone, towing the plain trailer (mode 0) and the powered
    trailer (mode 4) at several drive ratings; the smallest rating of the sweep that brings the
    combination within 0.5 s of the car alone."""
    t_car, _ = _t060("accel_0_60", components=["car"])
    t_towed, rt = _t060("accel_0_60", mode=0)
    sweep = {}
    for P in (55927.0, 75000.0, 100000.0, 150000.0):
        t, r = _t060("accel_0_60", mode=4, overrides={"motor.P_max": P})
        sweep[P] = (t, float(np.max(r["hitch.F_axial"])), float(np.max(r["motor.P_wheel"])))
    within = [P for P, (t, _, _) in sweep.items() if t <= t_car + 0.5]
    figures = {"car_alone_s": t_car, "towed_s": t_towed,
               "towed_max_F_axial": float(np.max(rt["hitch.F_axial"]))}
    for P, (t, F, Pw) in sweep.items():
        figures[f"powered_{P / 1e3:.0f}kW_s"] = t
        figures[f"powered_{P / 1e3:.0f}kW_maxF"] = F
        figures[f"powered_{P / 1e3:.0f}kW_maxPwheel_kW"] = Pw / 1e3
    figures["smallest_P_max_within_0.5s"] = min(within) if within else float("nan")
    _show(record_property, **figures)
    t75hp = sweep[55927.0][0]
    assert t_towed > t75hp + 5.0                       # powered is far faster than towed
    times = [sweep[P][0] for P in sorted(sweep)]
    assert all(a >= b - 1e-3 for a, b in zip(times, times[1:]))   # more power never slower
    assert t75hp > t_car + 0.5                         # 75 hp is not enough to match the car
    assert within, "no drive rating of the sweep keeps up with the car alone"
    assert sweep[55927.0][1] > 5 * sweep[max(within)][1] > 0  # the hitch force shrinks


# ------------------------------------------------------------------ manoeuvres, orderings

@pytest.mark.parametrize("name", ["straight", "simple_turn", "zigzag"])
def test_manoeuvres_run_without_nan(name, record_property):
    rec = ["car.delta", "hitch.phi", "hitch.F_axial", "car.y", "trailer.psi", "car.vx"]
    r = trailersim.run(name, mode=4, record=rec)
    assert not r.has_nan()
    assert r.time[-1] == pytest.approx(r.meta["scenario_spec"]["paper"]["rows"][-1][0] + 5.0)
    paper = np.asarray(r.meta["scenario_spec"]["paper"]["rows"], dtype=float)
    # the steering table reached the car in rad at the paper's times
    np.testing.assert_allclose(np.degrees(np.interp(paper[:, 0], r.time, r["car.delta"])),
                               paper[:, 1], atol=1e-9)
    m = evaluate_metrics(r)
    _show(record_property, **{k: v for k, v in m.items() if v is not None},
          real_time_factor=r.real_time_factor)
    assert np.max(np.abs(np.degrees(r["hitch.phi"]))) < 15.0
    assert np.max(np.abs(r["hitch.F_axial"])) < 50.0     # PI + FF holds the force small
    assert abs(r.final("car.vx") - 10.0) < 0.05


def test_jacobi_and_gauss_seidel_both_run_and_agree(record_property):
    rec = ["hitch.F_axial", "hitch.phi", "trailer.y"]
    out = {}
    for ordering in ("jacobi", "gauss-seidel"):
        r = trailersim.run("zigzag", mode=4, ordering=ordering, stop_time=4.0, record=rec)
        assert r.meta["ordering"] == ordering and not r.has_nan()
        out[ordering] = r
    j, g = out["jacobi"], out["gauss-seidel"]
    dF = float(np.max(np.abs(j["hitch.F_axial"] - g["hitch.F_axial"])))
    dphi = float(np.degrees(np.max(np.abs(j["hitch.phi"] - g["hitch.phi"]))))
    _show(record_property, max_dF_jacobi_vs_gs=dF, max_dphi_deg=dphi,
          wall_jacobi=j.wall_time, wall_gs=g.wall_time)
    assert dF < 5.0 and dphi < 0.05


def test_feedthrough_is_resolved_before_the_first_step():
    """Trimmed powered start at 10 m/s: at t = 0 the hitch already sees the car's ball and the
    trailer's tongue at the same point (forces 0) and the drive's speed is the trailer's."""
    r = trailersim.run("straight", mode=4, stop_time=0.01,
                       record=["hitch.F_axial", "trailer.omega_wheel", "hitch.enable", "car.hitch_x",
                               "trailer.tongue_x"])
    assert r["car.hitch_x"][0] == pytest.approx(r["trailer.tongue_x"][0], abs=1e-12)
    assert r["hitch.F_axial"][0] == pytest.approx(0.0, abs=1e-9)
    assert r["trailer.omega_wheel"][0] == pytest.approx(10.0 / 0.1905, rel=1e-12)
    assert r.meta["init_passes"] >= 3


# ------------------------------------------------------------------ CLI and CSV

def test_cli_list_and_run_write_a_csv(tmp_path):
    root = Path(trailersim.__file__).resolve().parent.parent
    env_py = sys.executable
    out = subprocess.run([env_py, "-m", "trailersim", "list"], cwd=root, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for name in ("straight", "simple_turn", "zigzag", "cruise", "accel_0_60", "grade", "wet",
                 "noisy", "unloaded", "zigzag_highway"):
        assert name in out.stdout
    out = subprocess.run([env_py, "-m", "trailersim", "run", "zigzag", "--mode", "4",
                          "--set", "trailer.m=1000", "--step", "1e-3", "--ordering", "gauss-seidel",
                          "--stop-time", "0.5", "--out", str(tmp_path)],
                         cwd=root, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    # the name encodes the override and the settings that differ from the defaults (issue 15)
    csvs = list(tmp_path.glob("zigzag_mode4__trailer.m=1000__s*.csv"))
    assert len(csvs) == 1, list(tmp_path.iterdir())
    csv = csvs[0]
    side = json.loads(csv.with_suffix(".json").read_text(encoding="utf-8"))
    assert side["overrides"] == {"trailer.m": 1000.0} and side["mode"] == 4 and side["step"] == 1e-3
    assert side["ordering"] == "gauss-seidel" and side["settings"]["stop_time"] == 0.5
    assert set(side["fmus"]) == {"car", "hitch", "trailer", "motor"}
    assert all(f["guid"].startswith("{") for f in side["fmus"].values())
    header = csv.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[0] == "time [s]"
    assert "hitch.F_axial [N]" in header and "car.delta [rad]" in header and "hitch.enable [1]" in header
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (501, len(header))
    assert "trim at 10 m/s" in out.stdout


def test_scenario_files_are_declarative_json():
    from trailersim.scenario import SCENARIO_DIR
    for p in SCENARIO_DIR.glob("*.json"):
        json.loads(p.read_text(encoding="utf-8"))
        sc = trailersim.load_scenario(p.stem)
        assert sc["name"] == p.stem
        assert "stop_time" in sc and "inputs" in sc
