"""The car and trailer FMUs alone, run by fmpy, against spec §1, §2 and the oracles of §7,
treating each FMU as a black box.

Expected values are computed here from the formulas of the spec (docs/spec/equations.md) with the FMU's parameters
read from the start values of its model description (plus explicit overrides):

* car (§1, §7 "Car alone"): full throttle (v_ref = 40 m/s from rest) 0–60 mph in 10 ± 0.5 s,
  also against the test's own RK4 of m·u̇ = min(F_trac_max, P_max/max(u, 1)) − RL(u); steady
  yaw-rate gain r/δ = u/(L + K_us·u²), K_us = (m/L)(a2/C_af − a1/C_ar), at 20 m/s within 1 %;
* trailer (§2): coast-down from 25 m/s, ax(0+) = −RL(25)/m_x with m_x = m + J_drive/r_w², and
  u(t) against the test's RK4 of du/dt = −RL(u)/m_x;
* both: an fmpy run with output_interval 1e-3 agrees with one at 1e-2 (inputs changing only at
  multiples of 10 ms); an FMU state taken through fmpy's FMU2Slave (get, serialise, de-serialise,
  set) reproduces the trajectory bit for bit; fmpy's validator reports nothing.

fmpy (0.3.32, CS) uses ``output_interval`` as the communication step (``step_size`` is ignored);
it applies the inputs at the start of every fmi2DoStep (linear between table rows, a repeated
time is a step and the row after it applies from that instant on) and records the outputs
after the step; the row at t = 0 is recorded after fmi2ExitInitializationMode.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import BUILD_HINT

G = 9.81  # the spec (docs/spec/equations.md) conventions
U_RR = 0.1  # tanh(u / 0.1) of the rolling resistance (§1)
MPH60 = 26.8224  # 60 mph, m/s (§6 accel_0_60)

CAR_INPUTS = ["delta", "v_ref", "F_hitch_x", "F_hitch_y"]
TRAILER_INPUTS = ["tau_wheel", "F_hitch_x", "F_hitch_y", "delta_t", "F_brake_cmd"]   # spec §5, §8.3


# --------------------------------------------------------------------------------------------
# The FMUs
# --------------------------------------------------------------------------------------------

class VehicleFMU:
    def __init__(self, path: Path, unzipdir: Path, inputs):
        self.path = path
        self.unzipdir = unzipdir
        self.md = read_model_description(str(unzipdir))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.params = {}
        for v in self.md.modelVariables:
            if v.causality == "parameter":
                assert v.start is not None, f"parameter {v.name} has no start value"
                self.params[v.name] = float(v.start)
        self.inputs = list(inputs)
        assert set(self.inputs) == {v.name for v in self.md.modelVariables if v.causality == "input"}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]

    def p(self, overrides=None):
        """Parameters from the start values, with overrides (checked to be parameters)."""
        p = dict(self.params)
        unknown = set(overrides or {}) - set(p)
        assert not unknown, f"not parameters of {self.path.name}: {sorted(unknown)}"
        p.update(overrides or {})
        return p

    def vr(self, name):
        return self.vars[name].valueReference

    def simulate(self, table, stop_time, h, start_values=None, output=None):
        """fmpy CS run with communication step h (passed as output_interval and step_size)."""
        result = simulate_fmu(
            str(self.unzipdir), model_description=self.md, start_time=0.0, stop_time=stop_time,
            step_size=h, output_interval=h, input=table, start_values=dict(start_values or {}),
            output=list(output or self.outputs),
        )
        n_expected = int(round(stop_time / h)) + 1
        assert len(result) == n_expected, f"fmpy recorded {len(result)} rows, expected {n_expected}"
        return result

    def slave(self, name):
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.unzipdir),
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate()
        return fmu


def _load(fmu_dir, tmp_path_factory, stem, inputs):
    path = fmu_dir / f"{stem}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} missing: {BUILD_HINT}", pytrace=False)
    unzipdir = Path(extract(str(path), unzipdir=str(tmp_path_factory.mktemp(f"{stem}_fmu"))))
    return VehicleFMU(path, unzipdir, inputs)


@pytest.fixture(scope="module")
def car(fmu_dir, tmp_path_factory) -> VehicleFMU:
    return _load(fmu_dir, tmp_path_factory, "car", CAR_INPUTS)


@pytest.fixture(scope="module")
def trailer(fmu_dir, tmp_path_factory) -> VehicleFMU:
    return _load(fmu_dir, tmp_path_factory, "trailer", TRAILER_INPUTS)


def const_table(fmu: VehicleFMU, values: dict, stop_time):
    """Constant inputs: the named values, every other input at its start value."""
    unknown = set(values) - set(fmu.inputs)
    assert not unknown, f"not inputs of {fmu.path.name}: {sorted(unknown)}"
    names = fmu.inputs
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    row = tuple(float(values[n]) if n in values else float(fmu.vars[n].start) for n in names)
    return np.array([(0.0,) + row, (float(stop_time),) + row], dtype=dtype)


def piecewise_table(names, value_at, segment, stop_time):
    """Inputs constant on [t_j, t_j + segment), t_j = j·segment, value_at(t_j) → values."""
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    n = int(round(stop_time / segment))
    rows = []
    for j in range(n):
        v = tuple(float(x) for x in value_at(j * segment))
        rows.append((j * segment,) + v)
        rows.append(((j + 1) * segment,) + v)
    return np.array(rows, dtype=dtype)


def rel_err(got, want):
    return abs(got - want) / max(abs(want), 1e-300)


def first_crossing(t, v, level):
    """First upward crossing of level, linearly interpolated between samples."""
    i = int(np.argmax(v >= level))
    assert v[i] >= level and i > 0, f"{level} never crossed (max {v.max()})"
    return t[i - 1] + (level - v[i - 1]) / (v[i] - v[i - 1]) * (t[i] - t[i - 1])


# --------------------------------------------------------------------------------------------
# The formulas of spec §1 and §2
# --------------------------------------------------------------------------------------------

def car_road_load(p, u):
    """Crr·m·g·cos θ·tanh(u/0.1) + ½ρ·CdA·u|u| + m·g·sin θ."""
    th = p["grade"]
    return (p["Crr"] * p["m"] * G * math.cos(th) * math.tanh(u / U_RR)
            + 0.5 * p["rho"] * p["CdA"] * u * abs(u) + p["m"] * G * math.sin(th))


def car_full_throttle(p, u):
    """min(F_trac_max, P_max / max(u, 1 m/s))."""
    return min(p["F_trac_max"], p["P_max"] / max(u, 1.0))


def k_us(p):
    """(m/L)(a2/C_af − a1/C_ar)."""
    L = p["a1"] + p["a2"]
    return p["m"] / L * (p["a2"] / p["C_af"] - p["a1"] / p["C_ar"])


def trailer_m_x(p):
    return p["m"] + p["J_drive"] / p["r_w"] ** 2


def trailer_road_load(p, u):
    """Crr·m·g·cos θ·tanh(u/0.1) + ½ρ·Cd·A·u|u| + m·g·sin θ."""
    th = p["grade"]
    return (p["Crr"] * p["m"] * G * math.cos(th) * math.tanh(u / U_RR)
            + 0.5 * p["rho"] * p["Cd"] * p["A"] * u * abs(u) + p["m"] * G * math.sin(th))


def rk4(f, u0, t_end, dt):
    """(t, u) samples of u̇ = f(u) by classic RK4."""
    n = int(round(t_end / dt))
    ts, us = np.empty(n + 1), np.empty(n + 1)
    u = u0
    ts[0], us[0] = 0.0, u0
    for k in range(n):
        k1 = f(u)
        k2 = f(u + 0.5 * dt * k1)
        k3 = f(u + 0.5 * dt * k2)
        k4 = f(u + dt * k3)
        u += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        ts[k + 1], us[k + 1] = (k + 1) * dt, u
    return ts, us


# --------------------------------------------------------------------------------------------
# Car alone (§7)
# --------------------------------------------------------------------------------------------

def test_car_full_throttle_0_60_mph_in_10_s(car):
    p = car.p()
    r = car.simulate(const_table(car, {"v_ref": 40.0}, 12.0), stop_time=12.0, h=1e-3, output=["vx", "F_trac"])
    t60 = first_crossing(r["time"], r["vx"], MPH60)
    # full throttle all the way: the driver sits on its limit
    limit = np.array([car_full_throttle(p, u) for u in r["vx"]])
    assert np.allclose(r["F_trac"], limit, rtol=1e-12, atol=0), "F_trac is the traction/power limit"
    ts, us = rk4(lambda u: (car_full_throttle(p, u) - car_road_load(p, u)) / p["m"], 0.0, 11.0, 1e-4)
    t60_ode = first_crossing(ts, us, MPH60)
    print(f"car alone, full throttle (fmpy): 0–60 mph in {t60:.4f} s (the test's ODE {t60_ode:.4f} s; "
          f"paper 10 ± 0.5 s)")
    assert abs(t60 - 10.0) <= 0.5, t60
    assert abs(t60 - t60_ode) < 2e-3, (t60, t60_ode)


def test_car_yaw_rate_gain_at_20_m_s(car):
    u0, delta = 20.0, 0.01
    p = car.p({"v0": u0})
    r = car.simulate(const_table(car, {"delta": delta, "v_ref": u0}, 30.0), stop_time=30.0, h=1e-2,
                     start_values={"v0": u0}, output=["vx", "r"])
    u, yaw = float(r["vx"][-1]), float(r["r"][-1])
    assert abs(u - u0) < 1e-3, u
    assert abs(r["r"][-1] - r["r"][-2]) < 1e-7 * abs(yaw), "steady"
    gain = yaw / delta
    want = u / (p["a1"] + p["a2"] + k_us(p) * u * u)
    err = (gain - want) / want
    print(f"yaw gain at 20 m/s (fmpy): r/δ = {gain:.6f} 1/s vs u/(L + K_us·u²) = {want:.6f} 1/s, "
          f"error {100 * err:+.3e} %")
    assert abs(err) < 0.01, (gain, want)


# --------------------------------------------------------------------------------------------
# Trailer coast-down (§2)
# --------------------------------------------------------------------------------------------

def test_trailer_coast_down_deceleration(trailer):
    v0 = 25.0
    p = trailer.p({"v0": v0})
    mx = trailer_m_x(p)
    r = trailer.simulate(const_table(trailer, {"tau_wheel": 0.0}, 20.0), stop_time=20.0, h=1e-3,
                         start_values={"v0": v0}, output=["ax", "vx", "omega_wheel"])
    want0 = -trailer_road_load(p, v0) / mx
    err0 = (r["ax"][0] - want0) / want0
    ts, us = rk4(lambda u: -trailer_road_load(p, u) / mx, v0, 20.0, 1e-4)
    u_ref = us[::10]  # the fmpy rows are at multiples of 1 ms
    assert np.allclose(ts[::10], r["time"], rtol=0, atol=1e-9)
    du = np.abs(r["vx"] - u_ref)
    # the recorded ax is u̇ at the end of each step: −RL(u)/m_x along the run
    ax_want = np.array([-trailer_road_load(p, u) / mx for u in r["vx"]])
    print(f"coast-down (fmpy): ax(0+) {r['ax'][0]:.9f} vs −RL(25)/m_x {want0:.9f} m/s² (relative {err0:+.2e}); "
          f"u(20 s) {r['vx'][-1]:.9f} vs ODE {u_ref[-1]:.9f} m/s, worst |Δu| {du.max():.3e} m/s")
    assert abs(err0) < 1e-6
    assert du.max() < 1e-6
    assert np.allclose(r["ax"], ax_want, rtol=1e-9, atol=0)
    assert np.allclose(r["omega_wheel"], r["vx"] / p["r_w"], rtol=1e-12, atol=0), "ω_wheel = u/r_w with δ_t = 0"


# --------------------------------------------------------------------------------------------
# Both: communication-step independence, FMU-state round trip, validation
# --------------------------------------------------------------------------------------------

def car_inputs_at(t):
    return (0.03 * math.sin(1.5 * t), 15.0 + 3.0 * math.sin(0.8 * t), -300.0, 100.0 * math.sin(t))


def trailer_inputs_at(t):
    return (200.0 + 150.0 * math.sin(3.0 * t), 100.0, -40.0 * math.cos(t), 0.05 * math.sin(2.0 * t),
            0.0)   # F_brake_cmd: no brake (spec §8.3)


@pytest.mark.parametrize("which", ["car", "trailer"])
def test_output_interval_1ms_and_10ms_agree(request, which):
    fmu = request.getfixturevalue(which)
    value_at, start = (car_inputs_at, {"v0": 12.0}) if which == "car" else (trailer_inputs_at, {"v0": 10.0})
    stop = 5.0
    table = piecewise_table(fmu.inputs, value_at, 1e-2, stop)
    fine = fmu.simulate(table, stop_time=stop, h=1e-3, start_values=start, output=["x", "y", "psi"])
    coarse = fmu.simulate(table, stop_time=stop, h=1e-2, start_values=start, output=["x", "y", "psi"])
    # the 10 ms rows of the fine run
    sub = fine[::10]
    assert np.allclose(sub["time"], coarse["time"], rtol=0, atol=1e-9)
    dx, dy = np.abs(sub["x"] - coarse["x"]).max(), np.abs(sub["y"] - coarse["y"]).max()
    print(f"{which} (fmpy): output_interval 1e-3 vs 1e-2 over {stop} s: worst |Δx| {dx:.3e} m, |Δy| {dy:.3e} m "
          f"(end x {coarse['x'][-1]:.3f} m, y {coarse['y'][-1]:.3f} m)")
    assert dx < 1e-6 and dy < 1e-6, (dx, dy)
    assert abs(coarse["y"][-1]) > 0.1, "the test premise: the run turns"


def car_scenario(t):
    """Full throttle with weaving, the driver's clamp released at 6 s, a trailer-like drag."""
    return [0.02 * math.sin(1.3 * t), 40.0 if t < 6.0 else 16.0, -260.0, 40.0 * math.sin(2.0 * t)]


def trailer_scenario(t):
    """Driven into the traction limit now and then, weaving drawbar, pushed and pulled."""
    return [400.0 + 1200.0 * math.sin(1.1 * t), 150.0, -50.0 * math.cos(1.7 * t), 0.06 * math.sin(0.9 * t)]


def _record(fmu, slave, scenario, t0, h, n):
    in_vr = [fmu.vr(v) for v in fmu.inputs]
    out_vr = [fmu.vr(v) for v in fmu.outputs]
    rows = np.empty((n, len(out_vr)))
    for k in range(n):
        t = t0 + k * h
        slave.setReal(in_vr, scenario(t))
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        rows[k] = slave.getReal(out_vr)
    return rows


def _started(fmu, name, start_values):
    slave = fmu.slave(name)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for key, value in start_values.items():
        slave.setReal([fmu.vr(key)], [float(value)])
    slave.exitInitializationMode()
    return slave


def _assert_bitwise(a, b, what):
    same = a.view(np.uint64) == b.view(np.uint64)
    if not same.all():
        k, j = np.argwhere(~same)[0]
        pytest.fail(f"{what}: first difference at step {k}, output {j}: {a[k, j]!r} vs {b[k, j]!r}")


@pytest.mark.parametrize("which", ["car", "trailer"])
def test_fmu_state_round_trip_is_bit_identical(request, which):
    fmu = request.getfixturevalue(which)
    scenario, start = (car_scenario, {}) if which == "car" else (trailer_scenario, {"v0": 5.0})
    h, n0, n = 1e-3, 3000, 3000
    t1 = n0 * h
    slave = _started(fmu, f"{which}-py-state", start)
    fresh = None
    try:
        _record(fmu, slave, scenario, 0.0, h, n0)
        state = slave.getFMUstate()
        blob = slave.serializeFMUstate(state)
        reference = _record(fmu, slave, scenario, t1, h, n)
        # back from the in-memory state
        slave.setFMUstate(state)
        _assert_bitwise(reference, _record(fmu, slave, scenario, t1, h, n), f"{which}: in-memory state")
        # back from the serialised bytes
        restored = slave.deSerializeFMUstate(blob)
        slave.setFMUstate(restored)
        _assert_bitwise(reference, _record(fmu, slave, scenario, t1, h, n), f"{which}: de-serialised state")
        slave.freeFMUstate(restored)
        slave.freeFMUstate(state)
        # into a fresh instance (default parameters: the state carries everything)
        fresh = _started(fmu, f"{which}-py-state-fresh", {})
        moved = fresh.deSerializeFMUstate(blob)
        fresh.setFMUstate(moved)
        _assert_bitwise(reference, _record(fmu, fresh, scenario, t1, h, n), f"{which}: state in a fresh instance")
        fresh.freeFMUstate(moved)
        print(f"{which} (fmpy FMU2Slave): FMU state of {len(blob)} bytes at t = {t1} s reproduces {n} steps "
              f"bit for bit (in memory, de-serialised, in a fresh instance)")
    finally:
        for s in (slave, fresh):
            if s is not None:
                s.terminate()
                s.freeInstance()


@pytest.mark.parametrize("which", ["car", "trailer"])
def test_fmpy_validation_is_clean(request, which):
    fmu = request.getfixturevalue(which)
    problems = validate_fmu(str(fmu.path))
    assert problems == [], problems
