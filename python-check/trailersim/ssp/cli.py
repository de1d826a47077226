"""Command line of the SSP tools: ``python -m trailersim.ssp {export,validate,run,compare,contract}``.

    python -m trailersim.ssp export --out ../dist/powered_trailer.ssp          # the system file
    python -m trailersim.ssp --out ../dist/powered_trailer.ssp                 # (same: the default)
    python -m trailersim.ssp export --scenario zigzag --mode 4 --out out/zigzag.ssp
    python -m trailersim.ssp validate ../dist/powered_trailer.ssp
    python -m trailersim.ssp run libcosim out/zigzag.ssp --csv out/zigzag_libcosim.csv
    python -m trailersim.ssp compare --scenarios cruise,zigzag --engines libcosim,ecos
    python -m trailersim.ssp contract ../modelDescription/hitch.xml --update ../docs/interop.md

:func:`add_parser` hangs the same commands under another parser: with the two lines

    from .ssp.cli import add_parser as _ssp_parser
    _ssp_parser(sub)

in ``trailersim/__main__.py``'s ``main()`` (before ``parse_args``), ``python -m trailersim ssp
--out ../dist/powered_trailer.ssp`` is the same command.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

SUBCOMMANDS = ("export", "validate", "run", "compare", "contract")


def _overrides(items):
    from ..scenario import parse_overrides
    return parse_overrides(items)


def cmd_export(args) -> int:
    from .export import export
    from .validate import validate_ssp

    if args.out is None:
        from ..system import repo_root
        args.out = str(repo_root() / "dist" / (f"powered_trailer_{args.scenario}.ssp" if args.scenario
                                                else "powered_trailer.ssp"))
    replace = {}
    for it in args.replace or []:
        comp, _, path = it.partition("=")
        if not path:
            raise SystemExit(f"--replace {it!r}: expected component=path/to.fmu")
        replace[comp] = Path(path)
    out = export(args.out, scenario=args.scenario, mode=args.mode, overrides=_overrides(args.set),
                 inline=args.inline, replace=replace or None, stop_time=args.stop_time)
    errs = validate_ssp(out)
    print(f"{out}: {'valid SSP 1.0' if not errs else f'{len(errs)} problem(s)'}")
    for e in errs:
        print(f"  {e}")
    return 1 if errs else 0


def cmd_validate(args) -> int:
    from .validate import schema_dir, validate_ssp

    errs = validate_ssp(args.ssp)
    print(f"{args.ssp}: {'valid' if not errs else 'INVALID'} (SSP 1.0 schemas of {schema_dir()})")
    for e in errs:
        print(f"  {e}")
    return 1 if errs else 0


def cmd_run(args) -> int:
    from . import engines

    record = args.record.split(",") if args.record else engines.default_record(args.ssp)
    r = engines.run(args.engine, args.ssp, record, stop_time=args.stop_time)
    m = r.meta
    print(f"{args.engine}: {Path(args.ssp).name}: {m['steps']} steps of {m['step']:g} s, "
          f"load {m['load_time']:.3f} s, run {m['wall_time']:.3f} s (with read-out of "
          f"{len(record)} variables per step)")
    for name in record[:12]:
        print(f"  {name:24s} {r[name][-1]:.10g}")
    if args.csv:
        Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
        r.to_csv(args.csv)
        print(f"  wrote {args.csv}")
    return 0


def cmd_compare(args) -> int:
    from .compare import compare

    worst = 0.0
    print(f"{'scenario':10s} {'engine':9s} {'samples':>7s} {'max rel dev':>12s}  {'worst variable':22s} "
          f"{'engine run':>10s} {'trailersim':>10s}")
    for sc in args.scenarios.split(","):
        for eng in args.engines.split(","):
            c = compare(sc, engine=eng, mode=args.mode, overrides=_overrides(args.set),
                        stop_time=args.stop_time)
            worst = max(worst, c.max_rel)
            print(f"{sc:10s} {eng:9s} {c.samples:7d} {c.max_rel:12.3e}  {c.worst:22s} "
                  f"{c.wall[f'{eng}_run']:9.3f}s {c.wall['trailersim_run']:9.3f}s")
    return 0 if worst <= 1e-9 else 1


def cmd_contract(args) -> int:
    from .contract import main as contract_main

    argv = [args.description] + (["--update", args.update] if args.update else []) + \
        (["--check", args.check] if args.check else []) + (["--name", args.name] if args.name else [])
    return contract_main(argv)


def add_parser(sub) -> argparse.ArgumentParser:
    """``ssp`` with its subcommands under an existing subparsers object."""
    p = sub.add_parser("ssp", help="SSP 1.0 export, validation, libcosim/ecos runs, contract")
    _fill(p)
    return p


def _fill(p: argparse.ArgumentParser):
    s = p.add_subparsers(dest="ssp_cmd")
    e = s.add_parser("export", help="write the system (or a scenario) as an .ssp")
    _export_args(e)
    v = s.add_parser("validate", help="validate an .ssp against the SSP 1.0 XSD")
    v.add_argument("ssp")
    v.set_defaults(fn=cmd_validate)
    r = s.add_parser("run", help="run an .ssp in libcosim or ecos")
    r.add_argument("engine", choices=["libcosim", "ecos"])
    r.add_argument("ssp")
    r.add_argument("--stop-time", type=float, default=None)
    r.add_argument("--record", default=None, help="comma-separated component.variable")
    r.add_argument("--csv", default=None)
    r.set_defaults(fn=cmd_run)
    c = s.add_parser("compare", help="libcosim / ecos against trailersim's master, like for like")
    c.add_argument("--scenarios", default="cruise,zigzag")
    c.add_argument("--engines", default="libcosim,ecos")
    c.add_argument("--mode", type=int, default=4)
    c.add_argument("--set", action="append", metavar="COMP.PARAM=VALUE")
    c.add_argument("--stop-time", type=float, default=None)
    c.set_defaults(fn=cmd_compare)
    k = s.add_parser("contract", help="interface table of a model description (markdown)")
    k.add_argument("description")
    k.add_argument("--name", default=None)
    g = k.add_mutually_exclusive_group()
    g.add_argument("--update", metavar="DOC")
    g.add_argument("--check", metavar="DOC")
    k.set_defaults(fn=cmd_contract)
    # no subcommand: export (``python -m trailersim ssp --out x.ssp``)
    _export_args(p)


def _export_args(e):
    e.add_argument("--out", default=None, help="the .ssp to write (default ../dist/powered_trailer.ssp)")
    e.add_argument("--scenario", default=None, help="a scenario: its trim, inputs FMU and stop time")
    e.add_argument("--mode", type=int, default=4, help="hitch controller mode (default 4)")
    e.add_argument("--set", action="append", metavar="COMP.PARAM=VALUE", help="parameter override")
    e.add_argument("--inline", action="store_true", help="parameter sets inside the .ssd, not resources/*.ssv")
    e.add_argument("--replace", action="append", metavar="COMP=FMU", help="another FMU for a component")
    e.add_argument("--stop-time", type=float, default=None)
    e.set_defaults(fn=cmd_export)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trailersim.ssp", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    _fill(ap)
    args = ap.parse_args(argv)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
