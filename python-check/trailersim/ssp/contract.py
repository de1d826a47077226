"""The interface contract of a subsystem, generated from its model description.

    python -m trailersim.ssp contract ../modelDescription/hitch.xml --update ../docs/interop.md
    python -m trailersim.ssp contract ../modelDescription/hitch.xml --check ../docs/interop.md

:func:`markdown` writes the variable table (name, type, causality, variability, initial,
unit, start, range, direct feed-through, description) of a ``modelDescription.xml`` (or of an
``.fmu``); ``--update`` puts it into a document between the markers
``<!-- BEGIN GENERATED: <name> interface -->`` and ``<!-- END GENERATED: <name> interface -->``,
``--check`` fails when the document's copy is stale (the test does this).

:func:`check_replacement` tells whether another FMU may stand in for the reference in the
system: every input and output of the reference exists in it with the same type, causality,
variability and unit; no output depends directly on more inputs than the reference declares
(an undeclared feed-through could close an algebraic loop, e.g. ``tau_cmd`` → motor →
``tau_available`` → ``tau_cmd``); it is a Co-Simulation FMU for FMI 2.0. Parameters are the
replacement's own business (the SSP binds those it declares).
"""

from __future__ import annotations

import argparse
import re
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

from lxml import etree


@dataclass
class Var:
    index: int
    name: str
    type: str
    causality: str
    variability: str
    initial: str
    unit: str
    start: str
    min: str
    max: str
    description: str
    depends: tuple[str, ...] | None = None     # outputs: names of inputs (None: all)


def _read_xml(path: str | Path) -> bytes:
    p = Path(path)
    if p.suffix == ".fmu":
        with zipfile.ZipFile(p) as z:
            return z.read("modelDescription.xml")
    return p.read_bytes()


def read_interface(path: str | Path) -> tuple[dict, list[Var]]:
    """(header attributes, variables) of a model description or FMU."""
    doc = etree.fromstring(_read_xml(path))
    types = {t.get("name"): t[0] for t in doc.findall("TypeDefinitions/SimpleType")}
    out = []
    for i, v in enumerate(doc.findall("ModelVariables/ScalarVariable"), 1):
        t = v[0]
        unit = t.get("unit") or ""
        if not unit and t.get("declaredType") in types:
            unit = types[t.get("declaredType")].get("unit") or ""
        causality = v.get("causality", "local")
        variability = v.get("variability", "continuous")
        initial = v.get("initial") or ""
        out.append(Var(index=i, name=v.get("name"), type=t.tag, causality=causality,
                       variability=variability, initial=initial, unit=unit,
                       start=t.get("start") or "", min=t.get("min") or "", max=t.get("max") or "",
                       description=v.get("description") or ""))
    by_index = {v.index: v for v in out}
    for u in doc.findall("ModelStructure/Outputs/Unknown"):
        v = by_index[int(u.get("index"))]
        deps = u.get("dependencies")
        v.depends = None if deps is None else tuple(by_index[int(d)].name for d in deps.split())
    header = dict(doc.attrib)
    cs = doc.find("CoSimulation")
    header["modelIdentifier"] = cs.get("modelIdentifier") if cs is not None else ""
    header["coSimulation"] = cs is not None
    return header, out


def _cell(s: str) -> str:
    return s.replace("|", "\\|") if s else ""


def markdown(path: str | Path, title: str | None = None, source_label: str | None = None) -> str:
    """The contract table of one model description (inputs, outputs, then parameters)."""
    header, vars_ = read_interface(path)
    name = title or header.get("modelIdentifier") or header.get("modelName")
    label = source_label or Path(path).name
    order = {"input": 0, "output": 1, "parameter": 2, "calculatedParameter": 3}
    rows = sorted((v for v in vars_ if v.causality in order), key=lambda v: (order[v.causality], v.index))
    lines = [f"Generated from `{label}` ({header.get('modelName', '')}, FMI {header.get('fmiVersion', '')}) "
             f"by `python -m trailersim.ssp contract`: do not edit by hand.", "",
             "| name | type | causality | variability | initial | unit | start | range | "
             "direct feed-through from | description |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for v in rows:
        rng = ""
        if v.min or v.max:
            rng = f"[{v.min or '−∞'}, {v.max or '∞'}]"
        dep = ""
        if v.causality == "output":
            dep = "(all inputs)" if v.depends is None else (", ".join(f"`{d}`" for d in v.depends) or "—")
        lines.append(f"| `{v.name}` | {v.type} | {v.causality} | {v.variability} | {v.initial} | "
                     f"{_cell(v.unit)} | {_cell(v.start)} | {_cell(rng)} | {dep} | {_cell(v.description)} |")
    n_in = sum(v.causality == "input" for v in rows)
    n_out = sum(v.causality == "output" for v in rows)
    n_par = sum(v.causality == "parameter" for v in rows)
    lines += ["", f"{n_in} inputs, {n_out} outputs, {n_par} parameters ({name})."]
    return "\n".join(lines)


def _markers(name: str) -> tuple[str, str]:
    return (f"<!-- BEGIN GENERATED: {name} interface -->", f"<!-- END GENERATED: {name} interface -->")


def update_document(doc: str | Path, name: str, table: str, check: bool = False) -> bool:
    """Replace the generated block ``name`` in ``doc`` (``check``: only compare). Returns
    True when the document already held exactly this table."""
    doc = Path(doc)
    text = doc.read_text(encoding="utf-8")
    begin, end = _markers(name)
    block = f"{begin}\n{table}\n{end}"
    pat = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if not pat.search(text):
        if check:
            return False
        text = text.rstrip("\n") + "\n\n" + block + "\n"
        doc.write_text(text, encoding="utf-8")
        return False
    current = pat.search(text).group(0)
    if current == block:
        return True
    if not check:
        doc.write_text(pat.sub(lambda m: block, text), encoding="utf-8")
    return False


def check_replacement(candidate: str | Path, reference: str | Path) -> list[str]:
    """Why ``candidate`` cannot replace ``reference`` (empty: it can). See the module doc."""
    h_c, vc = read_interface(candidate)
    h_r, vr = read_interface(reference)
    problems = []
    if h_c.get("fmiVersion") != "2.0":
        problems.append(f"fmiVersion {h_c.get('fmiVersion')!r}, the system runs FMI 2.0")
    if not h_c.get("coSimulation"):
        problems.append("not a Co-Simulation FMU")
    cand = {v.name: v for v in vc}
    for r in vr:
        if r.causality not in ("input", "output"):
            continue
        c = cand.get(r.name)
        if c is None:
            problems.append(f"{r.causality} {r.name}: missing")
            continue
        for attr in ("type", "causality", "variability", "unit"):
            if getattr(c, attr) != getattr(r, attr):
                problems.append(f"{r.name}: {attr} {getattr(c, attr)!r}, the contract says {getattr(r, attr)!r}")
        if r.causality == "output":
            allowed = set(r.depends) if r.depends is not None else None
            got = None if c.depends is None else set(c.depends)
            if allowed is not None:
                if got is None:
                    problems.append(f"{r.name}: declares no dependencies (= every input), the contract "
                                    f"allows only {sorted(allowed) or 'none'}")
                elif not got <= allowed:
                    problems.append(f"{r.name}: direct feed-through from {sorted(got - allowed)} "
                                    "that the contract does not allow")
    for c in vc:
        if c.causality == "input" and c.name not in {r.name for r in vr if r.causality == "input"}:
            problems.append(f"input {c.name}: not in the contract (nothing would drive it)")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trailersim.ssp contract", description=__doc__.splitlines()[0])
    ap.add_argument("description", help="modelDescription.xml or .fmu")
    ap.add_argument("--name", default=None, help="block name (default: the modelIdentifier)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--update", metavar="DOC", help="write the table into DOC between the markers")
    g.add_argument("--check", metavar="DOC", help="exit 1 when DOC's table is stale")
    args = ap.parse_args(argv)
    header, _ = read_interface(args.description)
    name = args.name or header.get("modelIdentifier")
    label = f"modelDescription/{Path(args.description).name}" if Path(args.description).suffix == ".xml" \
        else Path(args.description).name
    table = markdown(args.description, source_label=label)
    if args.update:
        same = update_document(args.update, name, table)
        print(f"{args.update}: {name} interface {'unchanged' if same else 'written'}")
        return 0
    if args.check:
        ok = update_document(args.check, name, table, check=True)
        print(f"{args.check}: {name} interface {'up to date' if ok else 'STALE: run with --update'}")
        return 0 if ok else 1
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
