"""The worked example of docs/interop.md: swap the hitch + controller for ``HitchP`` (a P law
in Python) and run the system in libcosim from an SSP.

    cd python-check
    ../.venv/bin/python swap/run_swap.py                 # cruise, Kp = 2, 20 s
    ../.venv/bin/python swap/run_swap.py --kp 1.2 --stop-time 10 --keep out/

Steps: build ``HitchP.fmu`` (swap/build_hitch_p.py), check it against the contract
(modelDescription/hitch.xml), export the cruise scenario as an SSP with ``hitch`` →
``HitchP.fmu`` (trim for a P controller with that gain: ``mode 1``, ``Kp``; only the
parameters HitchP declares are bound), validate it, run it in libcosim, and print the hitch
force beside (a) the oracle of the P law ``RL·r_w/(r_w + Kp)``, (b) the original hitch FMU
run by trailersim's master in mode 1 with the same gain and libcosim's convention, (c) the
default system (mode 4, PI + feed-forward) for contrast.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))       # python-check/: trailersim
sys.path.insert(0, str(HERE))              # swap/: build

import build_hitch_p as swap_build  # noqa: E402

from trailersim.ssp import engines  # noqa: E402
from trailersim.ssp.compare import deviations, reference, system_outputs  # noqa: E402
from trailersim.ssp.contract import check_replacement  # noqa: E402
from trailersim.ssp.export import resolve, write_ssp  # noqa: E402
from trailersim.ssp.validate import validate_ssp  # noqa: E402


def swap_run(workdir: Path, kp: float = 2.0, scenario: str = "cruise", stop_time: float | None = None,
             record=None, compare_original: bool = True) -> dict:
    """Everything the worked example shows, as a dict (the test uses it)."""
    workdir = Path(workdir)
    fmu = swap_build.build(workdir / "HitchP.fmu")
    problems = check_replacement(fmu, swap_build.REFERENCE_XML)
    overrides = {"hitch.Kp": kp}
    spec = resolve(scenario, mode=1, overrides=overrides, replace={"hitch": fmu})
    ssp = write_ssp(spec, workdir / f"{scenario}_hitch_p.ssp")
    errors = validate_ssp(ssp)
    rec = record or system_outputs(spec.system)
    res = engines.run("libcosim", ssp, rec, stop_time=stop_time)
    out = {"fmu": fmu, "ssp": ssp, "contract_problems": problems, "ssp_errors": errors,
           "result": res, "bound": sorted(k for k in spec.parameters if k.startswith("hitch.")),
           "trim": None, "deviation": None, "original": None,
           "r_w": float(spec.parameters["hitch.r_w"]), "kp": kp}
    if compare_original:
        ref = reference(scenario, "libcosim", mode=1, overrides=overrides, record=rec,
                        stop_time=stop_time)
        per, _ = deviations(res, ref, res.meta["first_sample"])
        worst = max(per, key=per.get)
        out.update(trim=ref.meta["trim"], deviation=(per[worst], worst), original=ref)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kp", type=float, default=2.0)
    ap.add_argument("--scenario", default="cruise")
    ap.add_argument("--stop-time", type=float, default=None)
    ap.add_argument("--keep", default=None, help="directory to keep HitchP.fmu and the .ssp in")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="swap_"))
    try:
        o = swap_run(tmp, kp=args.kp, scenario=args.scenario, stop_time=args.stop_time)
        r = o["result"]
        t_from = 0.5 * float(r.time[-1])
        print(f"HitchP.fmu vs the contract (modelDescription/hitch.xml): "
              f"{'honoured' if not o['contract_problems'] else o['contract_problems']}")
        print(f"{o['ssp'].name}: {'valid SSP 1.0' if not o['ssp_errors'] else o['ssp_errors']}; "
              f"hitch parameters bound: {', '.join(b.split('.', 1)[1] for b in o['bound'])}")
        print(f"libcosim: {r.meta['steps']} steps in {r.meta['wall_time']:.2f} s "
              f"(load {r.meta['load_time']:.2f} s)")
        tr = o["trim"]
        F = r.mean("hitch.F_axial", t_from)
        print(f"{args.scenario}, Kp = {args.kp:g}: mean hitch force from {t_from:g} s {F:.4f} N, "
              f"tau_cmd {r.mean('hitch.tau_cmd', t_from):.4f} N.m, P_wheel {r.mean('motor.P_wheel', t_from):.1f} W")
        if tr is not None:
            RL = tr.RL_trailer
            rw = o["r_w"]
            print(f"  P-law oracle RL·r_w/(r_w + Kp) = {RL:.3f}·{rw}/({rw} + {args.kp:g}) = "
                  f"{RL * rw / (rw + args.kp):.4f} N (trim {tr.F_axial:.4f} N)")
            dev, worst = o["deviation"]
            print(f"  the original hitch.fmu in mode 1 with Kp = {args.kp:g} (trailersim, libcosim "
                  f"convention): mean {o['original'].mean('hitch.F_axial', t_from):.4f} N; max rel. "
                  f"deviation over every output {dev:.2e} ({worst})")
        default = __import__("trailersim").run(args.scenario, mode=4, stop_time=args.stop_time,
                                               record=["hitch.F_axial"], progress=False)
        print(f"  the default system (mode 4, PI + feed-forward): {default.mean('hitch.F_axial', t_from):.2e} N")
        if args.keep:
            k = Path(args.keep)
            k.mkdir(parents=True, exist_ok=True)
            for p in (o["fmu"], o["ssp"]):
                shutil.copy2(p, k / p.name)
            print(f"  kept {k / o['fmu'].name}, {k / o['ssp'].name}")
        return 0 if not o["contract_problems"] and not o["ssp_errors"] else 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
