"""The main job until the whole-system master exists: simulate the packed drive-motor FMU
with fmpy at the operating points of physics.md §3 and print what it delivers against the
analytic steady state (parameters read from the FMU's own modelDescription.xml).

    python python-check/run_motor.py [path/to/motor.fmu]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

ROOT = Path(__file__).resolve().parent.parent


def steady_torque(p: dict, omega_wheel: float, tau_cmd: float) -> tuple[float, float]:
    """Steady wheel torque and current of §3 for a motoring demand: the current limit is
    min(I_max, P_max/(K ω_m)) and the chopper voltage limit (V_bat − K ω_m)/R."""
    om = p["N"] * omega_wheel
    i_ref = (tau_cmd / (p["N"] * p["eta"]) + p["B"] * om) / p["K"]
    i_lim = min(p["I_max"], p["P_max"] / max(p["K"] * om, 1.0), (p["V_bat"] - p["K"] * om) / p["R"])
    i = min(i_ref, i_lim)
    return p["N"] * p["eta"] * (p["K"] * i - p["B"] * om), i


def main(fmu: Path) -> int:
    md = read_model_description(str(fmu))
    p = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"}
    print(f"{md.modelName} ({fmu.name}), GUID {md.guid}")
    print(f"{'omega_wheel':>12} {'tau_cmd':>9} {'tau_wheel':>10} {'analytic':>10} {'i [A]':>8} {'P_wheel [kW]':>13}")
    worst = 0.0
    for omega, tau in [(20.0, 300.0), (20.0, 5000.0), (100.0, 300.0), (100.0, 5000.0), (150.0, 5000.0), (190.0, 500.0)]:
        signal = np.array([(0.0, tau, omega, True), (1.0, tau, omega, True)],
                          dtype=[("time", float), ("tau_cmd", float), ("omega_wheel", float), ("enable", bool)])
        r = simulate_fmu(str(fmu), stop_time=0.2, output_interval=1e-3, input=signal,
                         output=["tau_wheel", "i", "P_wheel"])
        expected, _ = steady_torque(p, omega, tau)
        got = r["tau_wheel"][-1]
        worst = max(worst, abs(got - expected) / abs(expected))
        print(f"{omega:12.1f} {tau:9.1f} {got:10.3f} {expected:10.3f} {r['i'][-1]:8.2f} {r['P_wheel'][-1] / 1e3:13.3f}")
    print(f"largest relative deviation from the analytic steady state: {worst:.2e}")
    return 0 if worst < 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "dist" / "motor.fmu"))
