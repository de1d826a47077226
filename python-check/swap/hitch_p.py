"""A replacement for the hitch + controller FMU, written in Python (PythonFMU): same interface,
different control law.

``HitchP`` honours the interface of ``modelDescription/hitch.xml`` (every input and output:
names, types, units, causality, variability; see docs/interop.md, "The hitch interface
contract") and replaces the controller by a plain **P law with its own gain**, sampled at
every communication point:

* hitch: the same 2-D spring-damper of zero rest length,
  ``F_on_trailer = k·(p_car_ball − p_tongue) + c·(v_car_ball − v_tongue)``,
  ``F_axial = F_on_trailer · (cos ψ_t, sin ψ_t)``, ``phi = delta_t = wrap(ψ_car − ψ_trailer)``
  — pure functions of the current inputs (direct feed-through, as hitch.xml declares);
* load cell: first-order lag ``tau_lc`` advanced exactly over each step with the inputs
  held, ``F_load_cell = f_lc + bias`` (no noise);
* controller, at the start of each step, with that step's inputs:
  ``e = F_load_cell − F_ref``, ``tau_cmd = clamp(Kp·e, −max(tau_regen_available, 0),
  max(min(tau_available, F_drive_max·r_w), 0))``, ``enable = true``. No integral, no
  feed-forward: in steady cruise the hitch carries ``F = RL·r_w/(r_w + Kp)`` (the paper's
  P controller; with ``Kp = 2`` and the loaded trailer at 55 mph, 22.26 N).
  ``F_brake_cmd = 0``: this controller never commands the trailer's service brake (spec §8.3,
  hitch.xml's ``brake`` off).

Parameters (a subset of hitch.xml's, same names and units): ``k``, ``c``, ``tau_lc``,
``bias``, ``Kp``, ``r_w``, ``F_lc0``. The SSP export binds only those; hitch.xml's ``mode``,
``Ki``, ``ff_*``, … have no meaning here and are not declared.

This file is packed into the FMU by PythonFMU (``swap/build_hitch_p.py``); it imports only the
standard library and pythonfmu.
"""

from __future__ import annotations

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Initial

INPUTS = ["car_hitch_x", "car_hitch_y", "car_hitch_vx", "car_hitch_vy", "tongue_x", "tongue_y",
          "tongue_vx", "tongue_vy", "psi_car", "psi_trailer", "omega_wheel", "tau_available",
          "tau_regen_available", "F_drive_max", "F_ref"]
PARAMETERS = {"k": 2.0e5, "c": 1.0e4, "tau_lc": 5e-3, "bias": 0.0, "Kp": 2.0, "r_w": 0.1905,
              "F_lc0": 0.0}
FORCE_OUTPUTS = ["F_car_x", "F_car_y", "F_trailer_x", "F_trailer_y", "F_axial", "F_load_cell",
                 "phi", "delta_t"]


def wrap_angle(a: float) -> float:
    """Into (−π, π], as the Rust hitch does."""
    if -math.pi < a <= math.pi:
        return a
    r = a % (2.0 * math.pi)
    return r - 2.0 * math.pi if r > math.pi else r


class HitchP(Fmi2Slave):
    """Hitch spring-damper + load cell + P controller (Kp), the hitch.fmu interface."""

    author = "powered-trailer"
    description = ("Replacement hitch + controller: the same spring-damper and load cell, a "
                   "P-only force controller (tau_cmd = Kp*(F_load_cell - F_ref), clamped)")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous))
        for name, value in PARAMETERS.items():
            setattr(self, name, value)
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed,
                                        initial=Fmi2Initial.exact))
        for j, name in enumerate(FORCE_OUTPUTS):
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        initial=Fmi2Initial.calculated,
                                        getter=(lambda j=j: self._outputs()[j])))
        self.tau_cmd = 0.0
        self.enable = True
        self.register_variable(Real("tau_cmd", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.discrete,
                                    initial=Fmi2Initial.calculated))
        self.register_variable(Boolean("enable", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete,
                                       initial=Fmi2Initial.calculated))
        self.F_brake_cmd = 0.0    # no service brake (spec §8.3): the output stays 0
        self.register_variable(Real("F_brake_cmd", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.discrete,
                                    initial=Fmi2Initial.calculated))
        self._f_lc = None

    # -- physics ----------------------------------------------------------------------

    def _force_on_trailer(self):
        fx = self.k * (self.car_hitch_x - self.tongue_x) + self.c * (self.car_hitch_vx - self.tongue_vx)
        fy = self.k * (self.car_hitch_y - self.tongue_y) + self.c * (self.car_hitch_vy - self.tongue_vy)
        return fx, fy

    def _axial(self):
        fx, fy = self._force_on_trailer()
        return fx * math.cos(self.psi_trailer) + fy * math.sin(self.psi_trailer)

    def _lag(self):
        return self.F_lc0 if self._f_lc is None else self._f_lc

    def _outputs(self):
        fx, fy = self._force_on_trailer()
        phi = wrap_angle(self.psi_car - self.psi_trailer)
        return (-fx, -fy, fx, fy, self._axial(), self._lag() + self.bias, phi, phi)

    # -- FMI ----------------------------------------------------------------------------

    def exit_initialization_mode(self):
        self._f_lc = float(self.F_lc0)
        self.tau_cmd = 0.0
        self.enable = True

    def do_step(self, current_time, step_size):
        if self._f_lc is None:
            self._f_lc = float(self.F_lc0)
        # controller sample at the step's start, with the inputs held over the step
        e = self._f_lc + self.bias - self.F_ref
        u = self.Kp * e
        lo = -self.tau_regen_available if self.tau_regen_available > 0.0 else 0.0
        hi = min(self.tau_available, self.F_drive_max * self.r_w)
        hi = hi if hi > 0.0 else 0.0
        self.tau_cmd = hi if u > hi else (lo if u < lo else u)
        self.enable = True
        # load cell: exact first-order lag over the step (the axial force is held)
        f = self._axial()
        self._f_lc = f + (self._f_lc - f) * math.exp(-step_size / self.tau_lc)
        return all(math.isfinite(x) for x in (self._f_lc, self.tau_cmd))
