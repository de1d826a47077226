"""Build the replacement hitch FMU (``hitch_p.py``, PythonFMU) and give it hitch.xml's units.

    ../.venv/bin/python swap/build_hitch_p.py --out /tmp/hitch_p.fmu        # (from python-check/)

PythonFMU 0.7 writes no units, no ``<UnitDefinitions>`` and no output ``dependencies`` (an
absent ``dependencies`` attribute means "depends on every input" in FMI 2.0). The interface
contract (docs/interop.md) requires the units of hitch.xml, and trailersim's system loader
refuses a connection whose two ends differ in unit, so after PythonFMU has built the archive
this script rewrites its ``modelDescription.xml``:

* every Real variable gets the ``unit`` (and ``declaredType``, with the type definition) of the
  variable of the same name in ``modelDescription/hitch.xml``;
* ``<UnitDefinitions>`` (those units used) and ``<TypeDefinitions>`` are copied from hitch.xml;
* ``<ModelStructure>``: the outputs with hitch.xml's dependencies (mapped by name onto the new
  indices), and the initial unknowns;
* the Windows binary PythonFMU adds is dropped (linux64 only, like the other FMUs).

The result passes fmpy's validation and the contract check
(:func:`trailersim.ssp.contract.check_replacement`).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import zipfile
from pathlib import Path

from lxml import etree

HERE = Path(__file__).resolve().parent
SCRIPT = HERE / "hitch_p.py"


def _repo_root() -> Path:
    for c in HERE.parents:
        if (c / "Cargo.toml").is_file() and "[workspace]" in (c / "Cargo.toml").read_text(encoding="utf-8"):
            return c
    return HERE.parent.parent


REFERENCE_XML = _repo_root() / "modelDescription" / "hitch.xml"


def patch_model_description(xml: bytes, reference: bytes) -> bytes:
    """The PythonFMU description with the reference's units, types and dependencies."""
    doc = etree.fromstring(xml)
    ref = etree.fromstring(reference)
    ref_vars = ref.findall("ModelVariables/ScalarVariable")
    ref_by_name = {v.get("name"): v for v in ref_vars}
    ref_index = {i + 1: v.get("name") for i, v in enumerate(ref_vars)}
    new_vars = doc.findall("ModelVariables/ScalarVariable")
    new_index = {v.get("name"): i + 1 for i, v in enumerate(new_vars)}
    used_units, used_types = set(), set()
    for v in new_vars:
        r = ref_by_name.get(v.get("name"))
        if r is None:
            continue
        if not v.get("description") and r.get("description"):
            v.set("description", r.get("description"))
        rt, nt = r[0], v[0]
        if rt.tag != nt.tag:
            raise ValueError(f"{v.get('name')}: {nt.tag} here, {rt.tag} in the reference")
        if nt.tag == "Real":
            for attr in ("declaredType", "unit"):
                if rt.get(attr):
                    nt.set(attr, rt.get(attr))
            if rt.get("unit"):
                used_units.add(rt.get("unit"))
            if rt.get("declaredType"):
                used_types.add(rt.get("declaredType"))
    # UnitDefinitions / TypeDefinitions after CoSimulation, in the schema's order
    anchor = doc.find("CoSimulation")
    pos = list(doc).index(anchor) + 1
    for tag, keep in (("UnitDefinitions", used_units), ("TypeDefinitions", used_types)):
        old = doc.find(tag)
        if old is not None:
            doc.remove(old)
        src = ref.find(tag)
        if src is None or not keep:
            continue
        el = etree.Element(tag)
        for child in src:
            if child.get("name") in keep:
                el.append(etree.fromstring(etree.tostring(child)))
        for t in el.iter("Real"):          # a type's unit must be defined too
            if t.get("unit"):
                used_units.add(t.get("unit"))
        doc.insert(pos, el)
        pos += 1
    ud = doc.find("UnitDefinitions")
    if ud is not None:
        have = {u.get("name") for u in ud}
        for u in ref.find("UnitDefinitions"):
            if u.get("name") in used_units and u.get("name") not in have:
                ud.append(etree.fromstring(etree.tostring(u)))
    # ModelStructure from the reference's, by name
    ms = doc.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    ref_ms = ref.find("ModelStructure")
    for section in ("Outputs", "InitialUnknowns"):
        src = ref_ms.find(section)
        if src is None:
            continue
        out = etree.SubElement(ms, section)
        for u in src:
            name = ref_index[int(u.get("index"))]
            if name not in new_index:
                continue
            e = etree.SubElement(out, "Unknown", index=str(new_index[name]))
            deps = u.get("dependencies")
            if deps is not None:
                names = [ref_index[int(d)] for d in deps.split()]
                e.set("dependencies", " ".join(str(new_index[n]) for n in names if n in new_index))
        if len(out) == 0:
            ms.remove(out)
    etree.indent(doc, space="  ")
    return etree.tostring(doc, xml_declaration=True, encoding="UTF-8")


def build(out: str | Path, reference: Path = REFERENCE_XML) -> Path:
    """Build ``out`` (.fmu) from hitch_p.py; returns its path."""
    from pythonfmu.builder import FmuBuilder

    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="hitch_p_") as tmp:
        built = Path(FmuBuilder.build_FMU(SCRIPT, dest=Path(tmp) / "HitchP.fmu",
                                          needsExecutionTool="false"))
        with zipfile.ZipFile(built) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                if item.filename.startswith("binaries/") and not item.filename.startswith("binaries/linux64/"):
                    continue
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = patch_model_description(data, Path(reference).read_bytes())
                zout.writestr(item, data)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="HitchP.fmu", help="the .fmu to write")
    args = ap.parse_args(argv)
    p = build(args.out)
    print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
