"""PythonFMU class of the scenario-input FMU: the trailersim scenario tables as FMU outputs.

Built by :func:`trailersim.ssp.inputs.build_inputs_fmu` (``pythonfmu`` packs this file and
``inputs_table.json`` into ``resources/``); the SSP export wires its outputs to the inputs no
connection drives (``car.delta``, ``car.v_ref``, ...). Self-contained on purpose: it imports
only the standard library and ``pythonfmu`` (which the FMU embeds), never trailersim or numpy.

``inputs_table.json``::

    {"step": 0.001,
     "signals": [{"name": "car_delta", "target": "car.delta", "unit": "rad",
                  "times": [...] | null, "values": [...]}, ...]}

values in the target's (FMU) unit; ``times`` null: a constant; ``step`` the grid step
(absent: the first communication step size).

Sampling: the output after the step ending at ``t_{n+1}`` is the table at ``t_{n+1}``
(linear interpolation, held at the end values: the same arithmetic as ``numpy.interp``), with
``t_{n+1} = t0 + (n+1)·h`` recomputed from the step count and the table's grid step ``h``,
not from the master's time and step size, so that a master whose clock differs in the last
bits (libcosim counts integer nanoseconds and passes ``t_{n+1} − t_n`` as the step size, ecos
sums ``t + h``) still reads the same grid as trailersim's master. A co-simulation master that transfers after the step
(libcosim, ecos: Jacobi) hands the target FMU over ``[t_n, t_{n+1}]`` the value at ``t_n`` —
exactly what trailersim's master does with its scenario signals.
"""

from __future__ import annotations

import json
import os
from bisect import bisect_right

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Initial


def interp(x: float, xp: list, fp: list) -> float:
    """numpy.interp for one point (same branch structure and arithmetic)."""
    n = len(xp)
    if x <= xp[0]:
        return fp[0]
    if x >= xp[-1]:
        return fp[-1]
    j = bisect_right(xp, x) - 1          # xp[j] <= x < xp[j+1]
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    y = slope * (x - xp[j]) + fp[j]
    if y != y and j + 1 < n:             # NaN: numpy tries from the other end
        y = slope * (x - xp[j + 1]) + fp[j + 1]
        if y != y and fp[j] == fp[j + 1]:
            y = fp[j]
    return y


class ScenarioInputs(Fmi2Slave):
    """Time tables of a trailersim scenario as Real outputs (one per driven input)."""

    author = "powered-trailer"
    description = "trailersim scenario inputs (time tables) as FMU outputs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        path = os.path.join(self.resources or ".", "inputs_table.json")
        with open(path, encoding="utf-8") as f:
            table = json.load(f)
        self._signals = table["signals"]
        self._h = table.get("step")      # the grid step; else the first step size seen
        self._t0 = 0.0
        self._n = 0
        for s in self._signals:
            setattr(self, s["name"], float(self._at(s, 0.0)))
            self.register_variable(Real(
                s["name"], causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                initial=Fmi2Initial.exact,
                description=f"value for {s['target']} [{s.get('unit') or '1'}]"))

    @staticmethod
    def _at(s, t):
        if s.get("times") is None:
            return s["values"][0]
        return interp(t, s["times"], s["values"])

    def _publish(self, t):
        for s in self._signals:
            setattr(self, s["name"], float(self._at(s, t)))

    def setup_experiment(self, start_time, stop_time, tolerance):
        self._t0 = float(start_time)
        self._n = 0
        self._publish(self._t0)

    def enter_initialization_mode(self):
        self._publish(self._t0)

    def do_step(self, current_time, step_size):
        if not self._h:
            self._h = step_size
        n = int(round((current_time + step_size - self._t0) / self._h))
        self._publish(self._t0 + n * self._h)
        self._n = n
        return True
