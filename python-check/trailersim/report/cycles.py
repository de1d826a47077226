"""Report section: the EPA drive cycles through the whole system (spec §8, issue 10).

Per cycle (UDDS, HWFET), towed (mode 0) and each powered mode, loaded and unloaded trailer:
energy per distance at the car's wheels and at the trailer's battery, regeneration, SOC at
the end, range to SOC 0 (extrapolated from one cycle), hitch force, drive saturation, trace
miss; the trailer's service brake (spec §8.3) on and off at the stops; plots of the speed
trace against the achieved speed, the hitch force and the SOC.

The runs are this module's own (not the report's plan): a cycle is 0.8–1.4 million steps, and
the energy balance needs every step of a few signals (``cycles.RECORD``), so each run records
only those, is reduced to its figures and a 0.5 s trace for the plots, and is dropped.
``--quick`` runs none (the section says so); ``--scenarios udds`` or ``hwfet`` runs one cycle.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from .sections import Section

GROUPS = ["udds", "hwfet"]
MODES = (0, 1, 2, 3, 4)
LOADS = {"loaded": {}, "unloaded": {"trailer.m": 1000.0, "trailer.Iz": 1053.0}}
BRAKE = {"hitch.brake": True}
MODE_NAME = {0: "towed", 1: "P", 2: "PI", 3: "PID", 4: "PI+FF"}
CYCLE_NAME = {"udds": "UDDS (city)", "hwfet": "HWFET (highway)"}
STOP_SPEED = 2.0      # m/s: "at stops" = the car below the speed where regeneration fades (§3)
PLOT_DT = 0.5         # s between plotted samples
KWH = 3.6e6
CAPTION = ("speed trace against the achieved speed (mph), hitch force F_axial (N; each 0.5 s "
           "window's extreme), battery SOC (%)")


def plan(groups, quick):
    return []         # see the module docstring: the section runs its own


def _one(cycle: str, mode, overrides: dict, stream) -> dict:
    from .. import cycles as C
    from ..scenario import prepare
    car_only = mode is None
    rec = C.RECORD_CAR if car_only else C.RECORD + ["trailer.F_brake", "hitch.F_brake_cmd"]
    master, stop, info = prepare(cycle, mode=mode, overrides=overrides,
                                 components=["car"] if car_only else None, record=rec)
    res = master.run(stop, progress=False)
    m = C.cycle_metrics(res, info["trace"], info["parameters_all"])
    t = res.time
    k = max(1, int(round(PLOT_DT / res.meta["step"])))
    m["plot"] = {"t": t[::k], "v_ref": info["trace"].v_ref(t[::k]), "vx": res["car.vx"][::k]}
    if not car_only:
        f = res["hitch.F_axial"]
        slow = res["car.vx"] < STOP_SPEED
        m["F_stop_max"] = float(np.max(np.abs(f[slow]))) if np.any(slow) else 0.0
        # the plotted hitch force keeps each 0.5 s window's extreme (the stops' peaks are short)
        n = len(f) // k
        fw = f[:n * k].reshape(n, k)
        pick = np.argmax(np.abs(fw), axis=1)
        m["plot"]["F_axial"] = fw[np.arange(n), pick]
        m["plot"]["tF"] = t[:n * k].reshape(n, k)[np.arange(n), pick]
        m["plot"]["soc"] = res["motor.soc"][::k]
        m["brake_J"] = float(np.trapezoid(np.abs(res["trailer.F_brake"] * res["trailer.vx"]), t))
        m["E_bat"] = info["parameters_all"].get("motor.E_bat")
        m["soc0"] = float(res["motor.soc"][0])
    m["wall"] = res.wall_time
    label = "car alone" if car_only else (f"mode {mode} " + ", ".join(f"{a}={b}" for a, b in overrides.items()))
    print(f"  cycles: {cycle:5s} {label:44s} {t[-1]:6.0f} s sim {res.wall_time:6.1f} s wall",
          file=stream, flush=True)
    return m


def run_all(cycles=GROUPS, stream=None) -> dict:
    """Every run of the section: {(cycle, load, mode, brake): metrics}; (cycle, 'car') alone."""
    stream = stream or sys.stdout
    out = {}
    for cyc in cycles:
        out[cyc, "car"] = _one(cyc, None, {}, stream)
        for load, ov in LOADS.items():
            for mode in MODES:
                out[cyc, load, mode, False] = _one(cyc, mode, dict(ov), stream)
        out[cyc, "loaded", 4, True] = _one(cyc, 4, dict(BRAKE), stream)
    return out


def _plot(cyc: str, R: dict, path):
    from .plots import _finish, plt
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(9.0, 8.0), sharex=True)
    p = R[cyc, "loaded", 4, False]["plot"]
    a1.plot(p["t"], p["v_ref"] / 0.44704, "k-", lw=1.6, label="trace (v_ref)")
    a1.plot(p["t"], p["vx"] / 0.44704, "C1-", lw=0.8, label="achieved, PI+FF loaded")
    a1.set_ylabel("speed (mph)")
    a1.legend(fontsize=8, loc="upper right")
    for key, lab, st in (((cyc, "loaded", 0, False), "towed", "C0-"),
                         ((cyc, "loaded", 4, False), "PI+FF", "C1-"),
                         ((cyc, "loaded", 4, True), "PI+FF + service brake", "C2-")):
        q = R[key]["plot"]
        a2.plot(q["tF"], q["F_axial"], st, lw=0.7, label=lab)
    a2.set_ylabel("hitch force F_axial (N)")
    a2.legend(fontsize=8, loc="upper right")
    for key, lab, st in (((cyc, "loaded", 4, False), "PI+FF loaded", "C1-"),
                         ((cyc, "unloaded", 4, False), "PI+FF unloaded", "C1--"),
                         ((cyc, "loaded", 1, False), "P loaded", "C3-")):
        q = R[key]["plot"]
        a3.plot(q["t"], q["soc"] * 100.0, st, lw=1.0, label=lab)
    a3.set_ylabel("battery SOC (%)")
    a3.set_xlabel("time (s)")
    a3.legend(fontsize=8)
    a1.set_title(f"{CYCLE_NAME[cyc]}: trace vs achieved, hitch force (loaded), SOC")
    for ax in (a1, a2, a3):
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    fig.tight_layout()
    return _finish(fig, path)


def _km(x) -> str:
    return "∞" if x is None or not math.isfinite(x) else f"{x / 1e3:.0f}"


def tables_html(R: dict, cycles) -> str:
    from . import html as H
    rows = []
    for cyc in cycles:
        c = R[cyc, "car"]
        rows.append([f"{cyc}", "—", "car alone", H.fmt(c["car_wheel_kWh_100km"], 2), "—", "—",
                     "—", "—", "—", "—", "—", "—",
                     f"{c['max_err']:.2f} / {c['rms_err']:.3f} / {c['share_outside'] * 100:.1f}"])
        for load in LOADS:
            for mode in MODES:
                m = R[cyc, load, mode, False]
                rows.append([cyc, load, MODE_NAME[mode], H.fmt(m["car_wheel_kWh_100km"], 2),
                             H.fmt(m["battery_kWh_100km"], 2),
                             f"{m['regen_J'] / KWH:.3f} ({m['regen_share'] * 100:.0f} %)",
                             H.fmt(m["soc_end"] * 100, 1), _km(m["range_m"]),
                             H.fmt(m["F_axial_max"], 0), H.fmt(m["F_axial_rms"], 1),
                             H.fmt(m["F_stop_max"], 0), H.fmt(m["saturated_s"], 1),
                             f"{m['max_err']:.2f} / {m['rms_err']:.3f} / {m['share_outside'] * 100:.1f}"])
    main = H.table(["cycle", "trailer", "mode", "car wheels (kWh/100 km)", "battery (kWh/100 km)",
                    "regenerated (kWh, share)", "SOC end (%)", "range to SOC 0 (km)",
                    "max |F_axial| (N)", "RMS F_axial (N)", "max |F| at stops (N)",
                    "drive saturated (s)", "trace miss: max (m/s) / RMS (m/s) / outside band (%)"],
                   rows, left=3)
    brows = []
    for cyc in cycles:
        for brake in (False, True):
            m = R[cyc, "loaded", 4, brake]
            brows.append([cyc, "on" if brake else "off", H.fmt(m["F_stop_max"], 0),
                          H.fmt(m["F_axial_max"], 0), H.fmt(m["F_axial_rms"], 1),
                          H.fmt(m["battery_kWh_100km"], 2), f"{m['brake_J'] / 1e3:.1f}",
                          H.fmt(m["saturated_s"], 1)])
    brake = H.table(["cycle", "service brake", "max |F_axial| at stops (N)", "max |F_axial| (N)",
                     "RMS F_axial (N)", "battery (kWh/100 km)", "brake energy (kJ)",
                     "drive saturated (s)"], brows, left=2)
    return main, brake


def verdict(R: dict, cycles) -> str:
    parts = []
    for cyc in cycles:
        m = R[cyc, "loaded", 4, False]
        e_bat = (m.get("E_bat") or 0.0) / KWH
        parts.append(f"{e_bat:.0f} kWh carries the loaded trailer {_km(m['range_m'])} km on the "
                     f"{'highway' if cyc == 'hwfet' else 'city'} cycle ({cyc.upper()}, PI+FF, "
                     f"SOC {m['soc0'] * 100:.0f} % to 0, extrapolated from one cycle)")
    return "; ".join(parts) + "."


def section(ctx) -> Section | None:
    from . import html as H
    req = ctx.meta.get("groups_requested")
    chosen = list(GROUPS) if req is None else [g for g in req if g in GROUPS]
    if req is not None and not chosen:
        return None
    if ctx.quick or not chosen:
        return Section("cycles", "EPA drive cycles (spec §8)",
                       "<p>Not run in <code>--quick</code>: <code>trailersim report "
                       "--scenarios udds,hwfet</code> or <code>make run</code>.</p>")
    from ..cycles import CycleError
    from ..scenario import ScenarioError
    t0 = time.perf_counter()
    try:
        R = run_all(chosen)
    except (CycleError, ScenarioError) as e:
        return Section("cycles", "EPA drive cycles (spec §8)",
                       f"<p>Not run: {H.esc(e)}</p>", summary=f"Drive cycles: not run ({e}).")
    figs = [_plot(c, R, ctx.out / f"cycle_{c}.png") for c in chosen]
    main, brake = tables_html(R, chosen)
    v = verdict(R, chosen)
    wall = time.perf_counter() - t0
    f_stop = {c: (R[c, "loaded", 4, False]["F_stop_max"], R[c, "loaded", 4, True]["F_stop_max"])
              for c in chosen}
    stops = "; ".join(f"{c.upper()} {a:.0f} N without, {b:.0f} N with it" for c, (a, b) in f_stop.items())
    body = f"""
<p><b>{H.esc(v)}</b></p>
<p>The EPA's city (UDDS, 1369 s, 7.45 mi) and highway (HWFET, 765 s, 10.26 mi) cycles as
NREL's FASTSim ships them, loaded by its own loader; the car's driver follows the trace
(spec §8.1). Each run: the car towing the trailer, straight and level, from rest, towed and in
every controller mode, loaded (1500 kg) and unloaded (1000 kg). Energies from the recorded
signals at every step (the balance battery = wheel + gear + copper + friction closes within
0.1 %, tested); range to SOC 0 is extrapolated linearly from one cycle's SOC use (the cycle
repeated at the same consumption), not simulated. At stops (the car below {STOP_SPEED:g} m/s,
where regeneration fades) the unbraked trailer is stopped through the hitch; the trailer's
service brake (spec §8.3, off by default) takes the braking the drive cannot regenerate:
peak hitch force at stops, PI+FF loaded: {H.esc(stops)}. The trace miss is against the EPA band
(±2 mph within ±1 s of the trace). The drive's friction B·ω_m² (spec §3: 0.01 N·m·s/rad,
≈ 2.8 kW at 55 mph) is a large part of the battery energy on the highway.</p>
{''.join(H._figure((f, CAPTION)) for f in figs)}
{main}
<p>The service brake, PI+FF, loaded trailer:</p>
{brake}
<p class="small">{sum(1 for _ in R)} runs in {wall:.0f} s wall.</p>
"""
    return Section("cycles", "EPA drive cycles: energy, range, hitch force (spec §8)", body,
                   summary="Drive cycles: " + v)
