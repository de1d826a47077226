"""Drive cycles through the whole system (spec §8): the EPA cycles as FASTSim ships them,
a user's CSV trace, the car following the trace, stops, and the energy balance.

Oracles we did not write: the EPA's published duration and distance of each cycle, and the
tractive energy computed straight from the trace with the car's road-load parameters (no
simulation signal enters it). Runs: the car alone on both cycles (≈ 10 s each) and the whole
system in mode 4 on both (≈ 40 s each, shared by several tests).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim import ScenarioError, load_scenario, prepare
from trailersim import cycles as C
from trailersim.scenario import stop_time_of

fastsim = pytest.importorskip("fastsim", reason=f"FASTSim not installed: pip install "
                                                f"{C.FASTSIM_REQUIREMENT}")

# EPA's published figures (40 CFR 86 App. I, 40 CFR 600 App. I)
PUBLISHED = {"udds": (1369.0, 7.45), "hwfet": (765.0, 10.26)}


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_cycle_duration_and_distance_are_the_published_values(name):
    tr = C.load_trace(load_scenario(name)["cycle"])
    duration, miles = PUBLISHED[name]
    print(f"{name}: {tr.duration:.1f} s, {tr.distance / C.MILE:.4f} mi ({tr.source})")
    assert abs(tr.duration - duration) <= 0.005 * duration
    assert abs(tr.distance / C.MILE - miles) <= 0.005 * miles
    assert stop_time_of(load_scenario(name)) == tr.time[-1]
    assert tr.source.startswith(f"FASTSim {fastsim.__version__}")


def test_fastsim_missing_gives_one_clear_message(monkeypatch):
    import builtins
    real = builtins.__import__

    def no_fastsim(name, *a, **k):
        if name == "fastsim":
            raise ImportError("No module named 'fastsim'")
        return real(name, *a, **k)

    C.fastsim_cycle.cache_clear()
    monkeypatch.setattr(builtins, "__import__", no_fastsim)
    with pytest.raises(ScenarioError, match=r"FASTSim, which is not installed: pip install "
                                            r"fastsim==3\.1\.0"):
        load_scenario("udds")
    monkeypatch.undo()
    C.fastsim_cycle.cache_clear()


def test_user_csv_trace_units_and_errors(tmp_path):
    p = tmp_path / "trace.csv"
    p.write_text("time [s],speed [km/h],grade [%]\n0,0,2\n10,36,2\n20,36,2\n30,0,2\n")
    sc = load_scenario(str(p))
    tr = C.load_trace(sc["cycle"])
    assert np.allclose(tr.speed, [0, 10, 10, 0]) and tr.grade == pytest.approx(math.atan(0.02))
    assert stop_time_of(sc) == 30.0 and tr.distance == pytest.approx(200.0)
    master, stop, info = prepare(str(p), mode=0, components=["car"])
    assert info["parameters_all"]["car.grade"] == pytest.approx(math.atan(0.02))
    assert master.signals["car.v_ref"].at(np.array([5.0]))[0] == pytest.approx(5.0)
    for text, msg in [
        ("time [s],speed\n0,0\n1,1\n", r"trace.csv:1: speed unit None: state one of"),
        ("time [s],speed [furlong/s]\n0,0\n", r"speed unit 'furlong/s'"),
        ("time [s],velocity [mph]\n0,0\n", r"no speed column"),
        ("time [s],speed [mph]\n0,0\n1,x\n", r"trace.csv:3: expected 2 numbers"),
        ("time [s],speed [mph]\n0,0\n0,1\n", r"trace.csv:3: times must increase \(0 s, then 0 s\)"),
        ("time [s],speed [mph],grade [1]\n0,0,0\n1,1,0.01\n", r"grade varies in time"),
    ]:
        p.write_text(text)
        with pytest.raises(ScenarioError, match=msg):
            load_scenario(str(p))


def test_trace_miss_band_is_the_epa_tolerance():
    tr = C.Trace("ramp", "test", np.array([0.0, 10.0, 20.0]), np.array([0.0, 10.0, 10.0]))
    t = np.linspace(0, 20, 2001)
    exact = C.trace_miss(tr, t, tr.v_ref(t))
    assert exact["max_err"] == 0.0 and exact["share_outside"] == 0.0
    # lagging by 1 s stays inside the ±1 s band; 1 s plus 2 mph below does not (on the ramp)
    assert C.trace_miss(tr, t, tr.v_ref(t - 1.0))["share_outside"] == 0.0
    low = C.trace_miss(tr, t, tr.v_ref(t - 1.0) - C.EPA_SPEED_TOL - 0.01)
    assert low["share_outside"] == pytest.approx(1.0, abs=1e-3)
    assert low["max_err"] == pytest.approx(1.0 + C.EPA_SPEED_TOL + 0.01, abs=1e-9)


@pytest.fixture(scope="module")
def car_alone():
    runs = {}
    for name in sorted(PUBLISHED):
        master, stop, info = prepare(name, mode=None, components=["car"], record=C.RECORD_CAR)
        runs[name] = (master.run(stop, progress=False), info)
    return runs


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_car_alone_tractive_energy_matches_the_trace(car_alone, name):
    res, info = car_alone[name]
    p = info["parameters_all"]
    oracle = C.tractive_energy(info["trace"], p["car.m"], p["car.Crr"], p["car.rho"] * p["car.CdA"])
    m = C.cycle_metrics(res, info["trace"], p)
    print(f"{name}: wheel {m['car_wheel_J'] / 1e6:.4f} MJ, trace {oracle / 1e6:.4f} MJ "
          f"({m['car_wheel_J'] / oracle - 1:+.3%}); miss max {m['max_err']:.3f} m/s, "
          f"rms {m['rms_err']:.3f} m/s, outside ±2 mph/1 s {m['share_outside']:.2%}")
    assert abs(m["car_wheel_J"] / oracle - 1) < 0.01
    assert m["share_outside"] == 0.0, "the driver follows the trace within the EPA band"
    assert abs(m["distance"] / info["trace"].distance - 1) < 0.005


@pytest.fixture(scope="module")
def powered():
    runs = {}
    for name in sorted(PUBLISHED):
        master, stop, info = prepare(name, mode=4, record=C.RECORD)
        runs[name] = (master.run(stop, progress=False), info)
    return runs


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_energy_balance_closes(powered, name):
    res, info = powered[name]
    e = C.energy_terms(res, info["parameters_all"])
    print(f"{name}: battery {e['battery'] / 3.6e6:.4f} kWh = wheel {e['wheel'] / 3.6e6:.4f} + gear "
          f"{e['gear'] / 3.6e6:.4f} + copper {e['copper'] / 3.6e6:.4f} + friction "
          f"{e['friction'] / 3.6e6:.4f} kWh (regen at the wheel {e['wheel_regen'] / 3.6e6:.4f} kWh); "
          f"residual {e['residual']:.2e}")
    assert e["wheel_regen"] > 0 and e["copper"] > 0 and e["friction"] > 0 and e["gear"] > 0
    assert abs(e["battery"] - e["sum"]) <= 1e-3 * e["battery_drawn"]


@pytest.fixture(scope="module")
def stop_runs(tmp_path_factory):
    """A short stop: 0 → 12 m/s in 8 s, 4 s cruise, down to 0 in 8 s (1.5 m/s²), 6 s held;
    the whole system in mode 4, loaded, the service brake off and on (spec §8.3)."""
    p = tmp_path_factory.mktemp("stop") / "stop.csv"
    p.write_text("time [s],speed [m/s]\n0,0\n8,12\n12,12\n20,0\n26,0\n")
    rec = C.RECORD + ["trailer.F_brake", "hitch.F_brake_cmd"]
    runs = {}
    for brake in (False, True):
        master, stop, info = prepare(str(p), mode=4, overrides={"hitch.brake": brake}, record=rec)
        runs[brake] = (master.run(stop, progress=False), info)
    return runs


def test_stop_no_reverse_and_the_service_brake_takes_what_the_drive_cannot(stop_runs):
    peaks = {}
    for brake, (res, info) in stop_runs.items():
        slow = res["car.vx"] < 2.0
        t_slow = res.time[slow & (res.time > 14.0)]
        peaks[brake] = float(np.max(np.abs(res["hitch.F_axial"][slow & (res.time > 14.0)])))
        held = res.time > 22.0
        print(f"brake {'on' if brake else 'off'}: peak |F_axial| below 2 m/s {peaks[brake]:.0f} N "
              f"(from {t_slow[0]:.2f} s), min car.vx {res['car.vx'].min():.2e}, min trailer.vx "
              f"{res['trailer.vx'].min():.2e} m/s, max F_brake {np.max(np.abs(res['trailer.F_brake'])):.0f} N")
        # spec §8.2: the car never reverses (v_ref ≥ 0) and is held at standstill; the
        # unbraked trailer rebounds on the hitch spring against the held car (≈ 2 Hz, a few
        # cm/s), the braked one is held too
        assert res["car.vx"].min() > -1e-6
        assert res["trailer.vx"].min() > (-1e-3 if brake else -0.1)
        assert np.max(np.abs(res["car.vx"][held])) < 1e-4
        assert np.ptp(res["car.x"][held]) < 1e-3
        if not brake:   # default off: the paper's trailer, no brake force at all
            assert np.all(res["trailer.F_brake"] == 0.0) and np.all(res["hitch.F_brake_cmd"] == 0.0)
        else:
            cmd, tau = res["hitch.F_brake_cmd"], res["hitch.tau_cmd"]
            on = cmd > 0
            assert np.any(on)
            # the brake only where the drive regenerates all it can (the controller sampled
            # the drive's limit as it was at the start of the step: the previous record)
            k = np.nonzero(on)[0]
            k = k[k > 0]
            assert np.allclose(tau[k], -res["motor.tau_regen_available"][k - 1], atol=1e-6, rtol=1e-9)
            assert np.all(cmd <= info["parameters_all"]["trailer.F_brake_max"] + 1e-9)
    assert peaks[True] < 0.5 * peaks[False], peaks
