"""The hitch + controller FMU alone, run by fmpy, against spec §4 and the oracles of §7
("Hitch alone", "Controller"), treating the FMU as a black box.

Expected values are computed here from the formulas of the spec (docs/spec/equations.md) with the FMU's parameters
read from the start values of its model description (plus explicit overrides). Open-loop runs
use ``fmpy.simulate_fmu`` with an input table (fmpy CS sets the inputs at the start of every
fmi2DoStep and records the outputs after it; the communication step is ``output_interval``);
closed-loop runs drive ``FMU2Slave`` from a Python loop whose own plant is the master:

* plant: a point-mass trailer (spec §2 table, loaded: m_x = m + J_drive/r_w²,
  road load RL(u) = Crr·m·g·tanh(u/0.1) + ½ρ·Cd·A·u²) pulled by a car whose ball moves at the
  constant 55 mph of the ``cruise`` scenario (§6), starting at that speed with zero stretch;
* drive: ideal, τ_wheel = clamp(tau_cmd, −regen, avail) when enable, 0 otherwise; wheel force
  τ/r_w;
* coupling: Jacobi — at each communication point the plant's values go in, F_trailer_x,
  F_axial, tau_cmd and enable are read (tau_cmd/enable of the last controller sample), then the
  FMU steps and the plant is integrated (RK4, forces held) over [t, t + h).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

from conftest import BUILD_HINT

# The plant (spec §2, loaded trailer; §6 cruise) — not parameters of the FMU.
M_TRAILER, J_DRIVE, R_W_TRAILER = 1500.0, 1.3, 0.1905
CRR, CD, AREA, RHO, G = 0.01, 0.3, 1.0, 1.2, 9.81
V55 = 24.587  # 55 mph
RL_TABLE2 = 255.965  # Table 2, loaded, 55 mph: a check of the plant only
TAU_AVAIL, TAU_REGEN, F_DRIVE_MAX = 855.0, 855.0, 6000.0

HITCH_INPUTS = [
    "car_hitch_x", "car_hitch_y", "car_hitch_vx", "car_hitch_vy", "tongue_x", "tongue_y",
    "tongue_vx", "tongue_vy", "psi_car", "psi_trailer", "omega_wheel", "tau_available",
    "tau_regen_available", "F_drive_max", "F_ref",
]
FORCES = ["F_car_x", "F_car_y", "F_trailer_x", "F_trailer_y", "F_axial"]


def road_load(u):
    return CRR * M_TRAILER * G * math.tanh(u / 0.1) + 0.5 * RHO * CD * AREA * u * abs(u)


def m_x():
    return M_TRAILER + J_DRIVE / R_W_TRAILER ** 2


# --------------------------------------------------------------------------------------------
# The FMU
# --------------------------------------------------------------------------------------------

class HitchFMU:
    def __init__(self, path: Path, unzipdir: Path):
        self.path = path
        self.unzipdir = unzipdir
        self.md = read_model_description(str(unzipdir))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.params = {}
        for v in self.md.modelVariables:
            if v.causality == "parameter":
                assert v.start is not None, f"parameter {v.name} has no start value"
                self.params[v.name] = (int(v.start) if v.type == "Integer" else
                                       v.start in ("true", "1") if v.type == "Boolean" else
                                       float(v.start))
        assert set(HITCH_INPUTS) == {v.name for v in self.md.modelVariables if v.causality == "input"}

    def p(self, name):
        return self.params[name]

    def vr(self, name):
        return self.vars[name].valueReference

    def simulate(self, rows, stop_time, h, start_values=None, output=None):
        """fmpy CS run, communication step h, inputs from rows of (time, {name: value})
        (every input named in HITCH_INPUTS, missing ones at 0), linear between rows."""
        dtype = [("time", np.float64)] + [(n, np.float64) for n in HITCH_INPUTS]
        table = np.array([(t,) + tuple(float(vals.get(n, 0.0)) for n in HITCH_INPUTS) for t, vals in rows],
                         dtype=dtype)
        result = simulate_fmu(
            str(self.unzipdir), model_description=self.md, start_time=0.0, stop_time=stop_time,
            step_size=h, output_interval=h, input=table, start_values=dict(start_values or {}),
            output=list(output or FORCES + ["phi", "delta_t", "F_load_cell", "tau_cmd", "enable"]),
        )
        n_expected = int(round(stop_time / h)) + 1
        assert len(result) == n_expected, f"fmpy recorded {len(result)} rows, expected {n_expected}"
        return result

    def slave(self, name):
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.unzipdir),
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate()
        return fmu


@pytest.fixture(scope="module")
def hitch(fmu_dir, tmp_path_factory) -> HitchFMU:
    path = fmu_dir / "hitch.fmu"
    if not path.is_file():
        pytest.fail(f"{path} missing: {BUILD_HINT}", pytrace=False)
    unzipdir = Path(extract(str(path), unzipdir=str(tmp_path_factory.mktemp("hitch_fmu"))))
    return HitchFMU(path, unzipdir)


def const_rows(values, stop_time):
    return [(0.0, values), (stop_time, values)]


def rel_err(got, want):
    return abs(got - want) / max(abs(want), 1e-300)


def wrap(a):
    """Into (−π, π]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


# --------------------------------------------------------------------------------------------
# Hitch alone (§7): static stretch, opposite forces, wrap
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("psi_t, d", [(0.0, 1.2798e-3), (0.7, 1e-3), (-2.5, 3.3e-4), (3.0, 5e-3), (1.2, -2e-3)])
def test_static_stretch_with_input_signals(hitch, psi_t, d):
    k = hitch.p("k")
    tongue = (1234.5, -67.25)
    vel = (24.587, -1.5)
    vals = {
        "car_hitch_x": tongue[0] + d * math.cos(psi_t), "car_hitch_y": tongue[1] + d * math.sin(psi_t),
        "car_hitch_vx": vel[0], "car_hitch_vy": vel[1],
        "tongue_x": tongue[0], "tongue_y": tongue[1], "tongue_vx": vel[0], "tongue_vy": vel[1],
        "psi_car": psi_t + 0.05, "psi_trailer": psi_t,
        "tau_available": TAU_AVAIL, "tau_regen_available": TAU_REGEN, "F_drive_max": F_DRIVE_MAX,
    }
    r = hitch.simulate(const_rows(vals, 0.02), stop_time=0.02, h=1e-3)
    dx = vals["car_hitch_x"] - vals["tongue_x"]
    dy = vals["car_hitch_y"] - vals["tongue_y"]
    assert np.allclose(r["F_trailer_x"], k * dx, rtol=0, atol=1e-9 * k * abs(d)), r["F_trailer_x"][:3]
    assert np.allclose(r["F_trailer_y"], k * dy, rtol=0, atol=1e-9 * k * abs(d)), r["F_trailer_y"][:3]
    # F_axial = k·d; the stretch recovered as F/k
    assert np.all(np.abs(r["F_axial"] - k * d) <= 1e-9 * k * abs(d)), (r["F_axial"][:3], k * d)
    assert np.all(np.abs(r["F_axial"] / k - d) < 1e-12)
    assert np.allclose(np.hypot(r["F_trailer_x"], r["F_trailer_y"]) / k, abs(d), rtol=1e-9, atol=0)
    # F_car = −F_trailer exactly
    assert np.array_equal(r["F_car_x"], -r["F_trailer_x"]) and np.array_equal(r["F_car_y"], -r["F_trailer_y"])


def test_zero_force_for_coincident_points_moving_together(hitch):
    p, v = (1234.5, -77.25), (24.587, -3.5)
    vals = {"car_hitch_x": p[0], "car_hitch_y": p[1], "car_hitch_vx": v[0], "car_hitch_vy": v[1],
            "tongue_x": p[0], "tongue_y": p[1], "tongue_vx": v[0], "tongue_vy": v[1],
            "psi_car": 0.3, "psi_trailer": 0.2}
    r = hitch.simulate(const_rows(vals, 0.01), stop_time=0.01, h=1e-3)
    for n in FORCES:
        assert np.all(r[n] == 0.0), (n, r[n])


@pytest.mark.parametrize("psi_car, psi_trailer", [(3.1, -3.1), (-3.1, 3.1), (2.0, -2.0), (0.3, 0.1), (-1.0, 2.5)])
def test_phi_wraps_at_pi(hitch, psi_car, psi_trailer):
    vals = {"psi_car": psi_car, "psi_trailer": psi_trailer}
    r = hitch.simulate(const_rows(vals, 0.01), stop_time=0.01, h=1e-3)
    want = wrap(psi_car - psi_trailer)
    assert -math.pi < want <= math.pi
    assert np.all(np.abs(r["phi"] - want) < 1e-12), (r["phi"][:3], want)
    assert np.all((r["phi"] > -math.pi) & (r["phi"] <= math.pi))
    assert np.array_equal(r["delta_t"], r["phi"]), "delta_t == phi"
    if (psi_car, psi_trailer) == (3.1, -3.1):
        assert abs(r["phi"][-1] - (6.2 - 2.0 * math.pi)) < 1e-12 and abs(r["phi"][-1] + 0.0831853) < 1e-7


# --------------------------------------------------------------------------------------------
# Controller in a closed loop (§4, §7)
# --------------------------------------------------------------------------------------------

def closed_loop(hitch, name, mode, t_end, h=1e-3, start_values=None):
    """Returns arrays t, F_axial, tau_cmd, enable (values read at each communication point)."""
    fmu = hitch.slave(name)
    in_vr = [hitch.vr(n) for n in ("car_hitch_x", "car_hitch_vx", "tongue_x", "tongue_vx", "omega_wheel",
                                   "tau_available", "tau_regen_available", "F_drive_max")]
    out_vr = [hitch.vr(n) for n in ("F_trailer_x", "F_axial", "tau_cmd")]
    en_vr = [hitch.vr("enable")]
    n = int(round(t_end / h))
    ts, fa, tc, en = np.empty(n), np.empty(n), np.empty(n), np.empty(n, dtype=bool)
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setInteger([hitch.vr("mode")], [mode])
        for key, value in (start_values or {}).items():
            if isinstance(value, int):
                fmu.setInteger([hitch.vr(key)], [value])
            else:
                fmu.setReal([hitch.vr(key)], [float(value)])
        fmu.exitInitializationMode()
        mx = m_x()
        x, u = 0.0, V55
        for i in range(n):
            t = i * h
            fmu.setReal(in_vr, [V55 * t, V55, x, u, u / R_W_TRAILER, TAU_AVAIL, TAU_REGEN, F_DRIVE_MAX])
            f_hitch, f_axial, tau_cmd = fmu.getReal(out_vr)
            enabled = bool(fmu.getBoolean(en_vr)[0])
            ts[i], fa[i], tc[i], en[i] = t, f_axial, tau_cmd, enabled
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            f_wheel = (min(max(tau_cmd, -TAU_REGEN), TAU_AVAIL) if enabled else 0.0) / R_W_TRAILER

            def acc(v, f_hitch=f_hitch, f_wheel=f_wheel):
                return (f_hitch + f_wheel - road_load(v)) / mx

            k1 = acc(u)
            k2 = acc(u + 0.5 * h * k1)
            k3 = acc(u + 0.5 * h * k2)
            k4 = acc(u + h * k3)
            x += h / 6.0 * (u + 2.0 * (u + 0.5 * h * k1) + 2.0 * (u + 0.5 * h * k2) + (u + h * k3))
            u += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return ts, fa, tc, en


def test_plant_road_load_is_table_2():
    assert abs(road_load(V55) - RL_TABLE2) < 0.01


def test_closed_loop_p_leaves_rl_over_1_plus_g(hitch):
    kp, r_w = hitch.p("Kp"), hitch.p("r_w")
    assert r_w == R_W_TRAILER, "test premise: the controller's wheel radius is the plant's"
    rl = road_load(V55)
    want = rl / (1.0 + kp / r_w)  # spec §4 (F_ref = bias = 0)
    assert abs(want - 35.07) < 0.01, want
    t, f, tau, en = closed_loop(hitch, "p_loop", mode=1, t_end=8.0)
    tail = f[t >= 7.0]
    err = (tail.min() - want) / want, (tail.max() - want) / want
    print(f"P: F_axial in [7, 8] s {tail.min():.5f}..{tail.max():.5f} N, oracle {want:.5f} N, "
          f"error {100 * err[0]:+.5f} %..{100 * err[1]:+.5f} %")
    assert max(abs(err[0]), abs(err[1])) < 0.005, (tail.min(), tail.max(), want)
    assert en.all()
    assert rel_err(tau[-1], kp * want) < 0.005


def test_closed_loop_pi_drives_the_force_to_zero(hitch):
    rl = road_load(V55)
    t, f, tau, en = closed_loop(hitch, "pi_loop", mode=2, t_end=10.0)
    tail = f[t >= 7.0]
    print(f"PI: F_axial in [7, 10] s {tail.min():.5f}..{tail.max():.5f} N; tau_cmd {tau[-1]:.4f} N·m")
    assert np.all(np.abs(tail) < 0.5), (tail.min(), tail.max())
    assert rel_err(tau[-1], rl * R_W_TRAILER) < 0.005


def test_closed_loop_towed_mode_0(hitch):
    rl = road_load(V55)
    t, f, tau, en = closed_loop(hitch, "towed_loop", mode=0, t_end=6.0)
    tail = f[t >= 5.0]
    assert np.all(np.abs(tail - rl) < 0.005 * rl), (tail.min(), tail.max(), rl)
    assert not en.any() and np.all(tau == 0.0)


# --------------------------------------------------------------------------------------------
# Load-cell noise (§4: Gaussian σ_lc, seeded, one draw per controller sample; bias)
# --------------------------------------------------------------------------------------------

def test_noise_statistics_and_determinism(hitch):
    k, tau_lc, t_s = hitch.p("k"), hitch.p("tau_lc"), hitch.p("T_s")
    sigma, bias = 50.0, 7.5
    h, stop = t_s, 20.0  # one recorded row per controller sample
    f_ax = 300.0
    vals = {"car_hitch_x": 10.0 + f_ax / k, "tongue_x": 10.0,
            "tau_available": TAU_AVAIL, "tau_regen_available": TAU_REGEN, "F_drive_max": F_DRIVE_MAX}

    def run(seed):
        r = hitch.simulate(const_rows(vals, stop), stop_time=stop, h=h,
                           start_values={"sigma_lc": sigma, "bias": bias, "seed": seed},
                           output=["F_axial", "F_load_cell"])
        assert np.allclose(r["F_axial"], f_ax, rtol=1e-9, atol=0)
        return r

    seed0 = hitch.p("seed")
    a = run(seed0)
    settled = a["time"] >= 40.0 * tau_lc  # lag residue e^-40·300 N: nothing
    z = (a["F_load_cell"] - a["F_axial"])[settled]
    n = z.size
    mean, sd = float(z.mean()), float(z.std(ddof=1))
    lag1 = float(np.corrcoef(z[:-1], z[1:])[0, 1])
    print(f"noise: n = {n}, mean {mean:.4f} N (bias {bias}, 3σ/√n = {3 * sigma / math.sqrt(n):.4f}), "
          f"sd {sd:.4f} N (σ {sigma}), lag-1 autocorrelation {lag1:+.4f}")
    assert abs(mean - bias) < 3.0 * sigma / math.sqrt(n), (mean, bias)
    assert abs(sd - sigma) < 0.05 * sigma, sd
    assert abs(lag1) < 0.05, "one independent draw per sample"
    # same seed: identical trace; another seed: a different one
    b = run(seed0)
    assert np.array_equal(a["F_load_cell"], b["F_load_cell"]), "same seed must give the same trace"
    c = run(seed0 + 1)
    differ = np.count_nonzero(a["F_load_cell"][settled] != c["F_load_cell"][settled])
    assert differ > 0.99 * n, f"another seed should give another trace ({differ} of {n} samples differ)"
    zc = (c["F_load_cell"] - c["F_axial"])[settled]
    assert abs(zc.std(ddof=1) - sigma) < 0.05 * sigma
    assert abs(float(np.corrcoef(z, zc)[0, 1])) < 0.05, "the two seeds' noise is uncorrelated"
