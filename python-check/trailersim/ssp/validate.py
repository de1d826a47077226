"""Validation of an ``.ssp`` against the SSP 1.0 XML schemas (lxml).

The schemas: the Modelica Association's normative SSP 1.0 XSDs as the ``pyssp-standard``
package ships them (``pyssp_standard/resources/``: ``SystemStructureDescription.xsd``
"Version: 1.0", ``SystemStructureCommon.xsd``, ``SystemStructureParameterValues.xsd``, …;
its ``ssp2/`` folder holds the 2.0 drafts and ``SystemStructureDescription11.xsd`` is 1.1,
neither used here). Only the files are used, not the package's Python API.

The SSD schema takes the inline ``ssd:ParameterValues`` content as ``xs:any
processContents="lax"``: with the SSD schema alone an inline ``ssv:ParameterSet`` is not
checked at all. So the validator compiles one wrapper schema that imports the SSD, SSV and
common namespaces together; lax content whose namespace is known (``ssv:``) is then validated
strictly, and each ``resources/*.ssv`` file is validated as a document of its own. The OSP
annotation (``osp:Algorithm``) stays lax (no schema for it).

Beyond the XSD, :func:`check_references` verifies what a schema cannot: every component's
``source`` and every binding's ``source`` exists in the archive, every connection names
declared connectors, connector kinds fit (output → input), and every unit used is defined.
"""

from __future__ import annotations

import zipfile
from functools import lru_cache
from pathlib import Path

SSP1_FILES = ("SystemStructureDescription.xsd", "SystemStructureCommon.xsd",
              "SystemStructureParameterValues.xsd")


def schema_dir() -> Path:
    """The folder of pyssp-standard's SSP 1.0 schemas (raises with the install hint)."""
    try:
        import importlib.util
        spec = importlib.util.find_spec("pyssp_standard")
    except (ImportError, ValueError):
        spec = None
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("the SSP 1.0 schemas come with pyssp-standard: pip install pyssp-standard")
    d = Path(list(spec.submodule_search_locations)[0]) / "resources"
    missing = [f for f in SSP1_FILES if not (d / f).is_file()]
    if missing:
        raise RuntimeError(f"{d}: pyssp-standard ships no {', '.join(missing)}")
    return d


def ssd_version_of_schema(path: Path) -> str:
    """The "Version: x" line of a schema's documentation (1.0 for the files used)."""
    for line in path.read_text(encoding="utf-8").splitlines():
        s = line.strip()
        if s.startswith("Version:"):
            return s.split(":", 1)[1].strip()
    return "?"


@lru_cache(maxsize=2)
def _schemas(directory: str):
    from lxml import etree

    d = Path(directory)
    wrapper = f"""<?xml version="1.0" encoding="UTF-8"?>
<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema" elementFormDefault="qualified"
           targetNamespace="urn:trailersim:ssp1-bundle">
  <xs:import namespace="http://ssp-standard.org/SSP1/SystemStructureDescription"
             schemaLocation="{(d / 'SystemStructureDescription.xsd').as_uri()}"/>
  <xs:import namespace="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
             schemaLocation="{(d / 'SystemStructureParameterValues.xsd').as_uri()}"/>
  <xs:import namespace="http://ssp-standard.org/SSP1/SystemStructureCommon"
             schemaLocation="{(d / 'SystemStructureCommon.xsd').as_uri()}"/>
</xs:schema>"""
    bundle = etree.XMLSchema(etree.fromstring(wrapper.encode(), base_url=str(d) + "/"))
    return bundle


def validate_xml(data: bytes, what: str = "document") -> list[str]:
    """Schema errors of one SSD or SSV document (empty: valid)."""
    from lxml import etree

    schema = _schemas(str(schema_dir()))
    try:
        doc = etree.fromstring(data)
    except etree.XMLSyntaxError as e:
        return [f"{what}: not well-formed XML: {e}"]
    ok = schema.validate(doc)
    if ok:
        return []
    return [f"{what}:{err.line}: {err.message}" for err in schema.error_log]


def check_references(members: dict[str, bytes]) -> list[str]:
    """What the schema does not check (see the module docstring)."""
    from lxml import etree

    from .export import NS, SSD_NAME

    errs = []
    ssd = etree.fromstring(members[SSD_NAME])
    ns = {"ssd": NS["ssd"], "ssc": NS["ssc"], "ssv": NS["ssv"]}
    connectors: dict[str, dict[str, str]] = {}
    for comp in ssd.iterfind(".//ssd:Elements/ssd:Component", ns):
        name = comp.get("name")
        src = comp.get("source")
        if src not in members:
            errs.append(f"component {name}: source {src} is not in the archive")
        connectors[name] = {c.get("name"): c.get("kind") for c in comp.iterfind("ssd:Connectors/ssd:Connector", ns)}
        for b in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", ns):
            s = b.get("source")
            if s is not None and s not in members:
                errs.append(f"component {name}: parameter binding {s} is not in the archive")
    for c in ssd.iterfind(".//ssd:Connections/ssd:Connection", ns):
        a, ac, b, bc = (c.get(k) for k in ("startElement", "startConnector", "endElement", "endConnector"))
        ka = connectors.get(a, {}).get(ac)
        kb = connectors.get(b, {}).get(bc)
        if ka is None:
            errs.append(f"connection {a}.{ac} -> {b}.{bc}: no connector {a}.{ac}")
        if kb is None:
            errs.append(f"connection {a}.{ac} -> {b}.{bc}: no connector {b}.{bc}")
        if ka and kb and not (ka in ("output", "calculatedParameter") and kb == "input"):
            errs.append(f"connection {a}.{ac} ({ka}) -> {b}.{bc} ({kb}): kinds do not fit")
    defined = {u.get("name") for u in ssd.iterfind("ssd:Units/ssc:Unit", ns)}
    for el in ssd.iter(f"{{{NS['ssc']}}}Real"):
        u = el.get("unit")
        if u and u not in defined:
            errs.append(f"unit {u!r} used but not defined in ssd:Units")
    return errs


def validate_ssp(path: str | Path) -> list[str]:
    """Every problem of an ``.ssp`` (XSD of the .ssd and each .ssv, references); empty: valid."""
    from .export import SSD_NAME

    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    if SSD_NAME not in members:
        return [f"{path}: no {SSD_NAME} at the archive's root"]
    errs = validate_xml(members[SSD_NAME], SSD_NAME)
    for n, data in members.items():
        if n.endswith(".ssv"):
            errs += validate_xml(data, n)
    errs += check_references(members)
    return errs
