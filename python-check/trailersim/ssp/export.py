"""SSP 1.0 export of the system file (``data/powered_trailer.system.json``).

One ``.ssp`` (a zip) holds::

    SystemStructure.ssd          the system: components, connectors, connections, bindings
    resources/<component>.fmu    the FMUs (car, hitch, trailer, motor; + inputs for a scenario)
    resources/<component>.ssv    one parameter set per component (unless ``inline=True``:
                                 then the same ssv:ParameterSet sits inside the .ssd)

Everything comes from the same data the fmpy master runs: the components and the 23
connections of the system file, every connector's kind and type (and unit) from the FMU's
model description, and the parameter values as :func:`trailersim.prepare` resolves them
(FMU start < system < mode < scenario < overrides; the parameter links ``hitch.ff_* ←
trailer.*``; the trim of ``trim.py`` for a scenario that starts trimmed). Every parameter of
every FMU is bound, with its value, so the file says everything a run depends on.

A scenario export (``scenario="zigzag"``) binds each constant scenario input as the
input's start value (``car.v_ref`` of every speed-holding scenario), adds the component
``inputs`` (a PythonFMU, see :mod:`trailersim.ssp.inputs`) whose outputs drive the inputs
given by a time table (``car.delta`` of the zigzag), if any, and the scenario's stop time as
``DefaultExperiment``.

Values are written with Python's ``repr`` (shortest round-trip decimal): libcosim (boost
``lexical_cast``) and ecos (pugixml ``as_double``, i.e. ``strtod``) read back the same double.
Names are the namespace prefixes ``ssd:``, ``ssc:``, ``ssv:`` exactly: both libcosim (boost
property_tree) and ecos (pugixml) match the prefixed element names literally, not namespaces.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr as _q

from ..master import Signal
from ..system import System, load_system, read_fmu_info, split_name

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
OSP_ANNOTATION = "com.opensimulationplatform"
SSD_NAME = "SystemStructure.ssd"
INPUTS_COMPONENT = "inputs"
GENERATION_TOOL = "trailersim.ssp"
# a fixed stamp: the same inputs give a byte-identical .ssp (entries with a fixed date; the
# inputs FMU is made reproducible too, see inputs._reproducible)
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)


@dataclass
class SspSpec:
    """Everything an export writes: the system, the values, the experiment."""

    system: System
    parameters: dict[str, object]                 # qualified → value (every parameter bound)
    signals: dict[str, Signal] = field(default_factory=dict)   # driven inputs → tables
    start_time: float = 0.0
    stop_time: float | None = None
    step: float = 1e-3
    name: str = "powered_trailer"
    description: str = ""
    parameter_set: str = "trailersim"
    scenario: str | None = None
    mode: int | None = None
    fmu_paths: dict[str, Path] = field(default_factory=dict)   # component → FMU file

    def components(self) -> list[str]:
        return list(self.system.components)


# ------------------------------------------------------------------------------ resolving

def resolve(scenario=None, mode: int | None = 4, overrides: dict | None = None,
            system: System | str | Path | dict | None = None, step: float | None = None,
            stop_time: float | None = None, replace: dict[str, Path] | None = None,
            parameters_from: System | None = None) -> SspSpec:
    """The values to export: those of :func:`trailersim.prepare` for a scenario (trim,
    signals, stop time), otherwise the system's own (start values, system overrides, the mode,
    the parameter links).

    ``replace``: component → another FMU file with the same interface (the swap); its model
    description is checked against every connection like the original's, and only the
    parameters it declares are bound. The values are still resolved on the original system
    (``parameters_from``, default: the system file), so the trim and links keep their meaning.
    """
    from ..scenario import prepare

    base = system if isinstance(system, System) else load_system(system)
    src = parameters_from or base
    signals: dict[str, Signal] = {}
    stop = stop_time
    sc_name = None
    if scenario is not None:
        master, stop_sc, info = prepare(scenario, mode=mode, overrides=overrides, step=step,
                                        system=src, ordering="jacobi")
        params = dict(info["parameters_all"])
        signals = dict(master.signals)
        stop = stop_sc if stop is None else stop
        sc_name = info["scenario"]
        h = master.h
        start = master.t0
        comps = list(master.system.components)
    else:
        params = src.start_parameters()
        explicit = {}
        for c in src.components.values():
            explicit.update({f"{c.name}.{k}": v for k, v in c.parameters.items()})
        if mode is not None and "hitch" in src.components:
            explicit.update(src.modes[int(mode)]["parameters"])
        explicit.update(overrides or {})
        for k in explicit:
            v = src.variable(k)
            if v.causality != "parameter":
                raise ValueError(f"{k}: causality {v.causality!r}, expected 'parameter'")
        params.update(explicit)
        for s_, t_ in src.parameter_links:
            if t_ not in explicit:
                params[t_] = params[s_]
        h = float(step or src.experiment["step"])
        start = float(src.experiment.get("start_time", 0.0))
        comps = list(src.components)

    sys_ = base
    if replace:
        raw = dict(base.raw)
        raw["components"] = [dict(c, fmu=str(Path(replace[c["name"]]).resolve()))
                             if c["name"] in replace else dict(c) for c in raw["components"]]
        # links whose target the replacement lacks are the replacement's business
        pl = raw.get("parameter_links", {})
        links = pl.get("links", []) if isinstance(pl, dict) else pl
        keep = []
        for s_, t_ in links:
            comp, var = split_name(t_)
            if comp in replace and var not in read_fmu_info(Path(replace[comp])).variables:
                continue
            keep.append([s_, t_])
        raw["parameter_links"] = {"links": keep}
        raw["modes"] = {}
        sys_ = load_system(raw)
    sys_ = sys_.subset(comps) if comps != list(sys_.components) else sys_
    # bind only what each FMU declares
    bound = {}
    for k, v in params.items():
        comp, var = split_name(k)
        if comp in sys_.components and var in sys_.components[comp].info.variables:
            if sys_.components[comp].info.variables[var].causality == "parameter":
                bound[k] = v
    # A constant scenario input is bound as the input's start value (FMI 2.0 §2.2.7: settable
    # before initialisation; libcosim and Ecos apply a binding to any variable): the same value
    # the master sets each step, without a table FMU. Only time tables go to the inputs FMU.
    for target in [t for t, sg in signals.items() if sg.times is None]:
        comp, var = split_name(target)
        if comp in sys_.components and var in sys_.components[comp].info.variables:
            bound[target] = float(signals.pop(target).values[0])
    fmu_paths = {n: c.info.path for n, c in sys_.components.items()}
    label = f"{sc_name}, mode {mode}" if sc_name else (f"mode {mode}" if mode is not None else "")
    return SspSpec(system=sys_, parameters=bound, signals=signals, start_time=start,
                   stop_time=stop, step=h, name=base.name if sc_name is None else f"{base.name}_{sc_name}",
                   description=(base.raw.get("description", "") + (f" [{label}]" if label else "")),
                   parameter_set="trailersim", scenario=sc_name, mode=mode, fmu_paths=fmu_paths)


# ------------------------------------------------------------------------------ writing XML

def _num(v) -> str:
    """A value as the SSV/SSD text: repr for floats (round-trip), plain for ints/bools."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    f = float(v)
    if f != f or f in (float("inf"), float("-inf")):
        raise ValueError(f"non-finite value {v!r}")
    r = repr(f)
    return r


def _type_element(prefix: str, vtype: str, unit: str | None, value=None) -> str:
    t = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String",
         "Enumeration": "Integer"}[vtype]
    attrs = ""
    if value is not None:
        if t == "Real":
            value = float(value)
        elif t == "Integer":
            if float(value) != int(value):
                raise ValueError(f"Integer value {value!r}")
            value = int(value)
        elif t == "Boolean":
            value = bool(value)
        attrs += f" value={_q(_num(value) if t != 'String' else str(value))}"
    if t == "Real" and unit:
        attrs += f" unit={_q(unit)}"
    return f"<{prefix}:{t}{attrs}/>"


def parameter_set_xml(spec: SspSpec, comp: str, standalone: bool, indent: str = "") -> str:
    """An ``ssv:ParameterSet`` with every bound parameter of one component."""
    info = spec.system.components[comp].info
    lines = []
    if standalone:
        lines.append('<?xml version="1.0" encoding="UTF-8"?>')
        head = (f'<ssv:ParameterSet xmlns:ssv={_q(NS["ssv"])} xmlns:ssc={_q(NS["ssc"])} '
                f'version="1.0" name={_q(spec.parameter_set)} '
                f'generationTool={_q(GENERATION_TOOL)}'
                f' description={_q(f"{comp}: parameter values ({_label(spec)})")}>')
    else:
        head = (f'<ssv:ParameterSet version="1.0" name={_q(spec.parameter_set)}'
                f' description={_q(f"{comp}: parameter values ({_label(spec)})")}>')
    lines.append(indent + head)
    lines.append(indent + "  <ssv:Parameters>")
    for var in info.variables.values():
        q = f"{comp}.{var.name}"
        if q not in spec.parameters:
            continue
        lines.append(indent + f"    <ssv:Parameter name={_q(var.name)}>"
                     + _type_element("ssv", var.type, var.unit, spec.parameters[q])
                     + "</ssv:Parameter>")
    lines.append(indent + "  </ssv:Parameters>")
    units = sorted({v.unit for v in info.variables.values()
                    if f"{comp}.{v.name}" in spec.parameters and v.type == "Real" and v.unit})
    if units and standalone:
        lines.append(indent + "  <ssv:Units>")
        lines += [indent + "    " + u for u in _unit_elements(spec, units)]
        lines.append(indent + "  </ssv:Units>")
    lines.append(indent + "</ssv:ParameterSet>")
    return "\n".join(lines)


def _label(spec: SspSpec) -> str:
    bits = []
    if spec.scenario:
        bits.append(f"scenario {spec.scenario}")
    if spec.mode is not None:
        bits.append(f"mode {spec.mode}")
    return ", ".join(bits) or "system defaults"


def _unit_definitions(spec: SspSpec) -> dict[str, dict]:
    """Unit name → BaseUnit exponents/factor/offset, from the FMUs' UnitDefinitions."""
    out: dict[str, dict] = {}
    for c in spec.system.components.values():
        md = c.info.description
        for u in getattr(md, "unitDefinitions", []) or []:
            bu = u.baseUnit
            attrs = {}
            if bu is not None:
                for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                    val = getattr(bu, k, 0)
                    if val:
                        attrs[k] = int(val)
                for k in ("factor", "offset"):
                    val = getattr(bu, k, None)
                    if val is not None and float(val) != (1.0 if k == "factor" else 0.0):
                        attrs[k] = float(val)
            prev = out.setdefault(u.name, attrs)
            if prev != attrs:
                raise ValueError(f"unit {u.name!r} defined differently by two FMUs: {prev} / {attrs}")
    return out


def _unit_elements(spec: SspSpec, names) -> list[str]:
    defs = _unit_definitions(spec)
    out = []
    for n in names:
        attrs = "".join(f" {k}={_q(_num(v))}" for k, v in defs.get(n, {}).items())
        out.append(f"<ssc:Unit name={_q(n)}><ssc:BaseUnit{attrs}/></ssc:Unit>")
    return out


def _connectors(spec: SspSpec, comp: str) -> list[tuple[str, str, str, str | None, str]]:
    """(name, kind, type, unit, description) of every input, output and parameter."""
    out = []
    for v in spec.system.components[comp].info.variables.values():
        if v.causality in ("input", "output", "parameter", "calculatedParameter"):
            desc = ""
            md = spec.system.components[comp].info.description
            if md is not None:
                for mv in md.modelVariables:
                    if mv.name == v.name:
                        desc = mv.description or ""
                        break
            out.append((v.name, v.causality, v.type, v.unit, desc))
    return out


def build_ssd(spec: SspSpec, inline: bool = False, inputs_fmu: Path | None = None) -> str:
    """The ``SystemStructure.ssd`` text."""
    comps = spec.components()
    conns = [(c.src, c.src_var, c.dst, c.dst_var) for c in spec.system.connections]
    inputs_info = None
    if spec.signals:
        if inputs_fmu is None:
            raise ValueError("a scenario export needs the inputs FMU (build_inputs_fmu)")
        inputs_info = read_fmu_info(inputs_fmu)
        from .inputs import output_name
        for target in spec.signals:
            tc, tv = split_name(target)
            conns.append((INPUTS_COMPONENT, output_name(target), tc, tv))
    used_units = set()
    L = ['<?xml version="1.0" encoding="UTF-8"?>']
    L.append(f'<ssd:SystemStructureDescription xmlns:ssd={_q(NS["ssd"])} xmlns:ssc={_q(NS["ssc"])} '
             f'xmlns:ssv={_q(NS["ssv"])} xmlns:osp={_q(NS["osp"])} version="1.0" '
             f'name={_q(spec.name)} description={_q(spec.description)} '
             f'generationTool={_q(GENERATION_TOOL)}>')
    L.append(f'  <ssd:System name={_q(spec.name)} description={_q(_label(spec))}>')
    L.append("    <ssd:Elements>")
    elements = [(c, spec.fmu_paths[c]) for c in comps]
    if inputs_info is not None:
        elements.append((INPUTS_COMPONENT, inputs_fmu))
    for comp, _path in elements:
        L.append(f'      <ssd:Component name={_q(comp)} source={_q(f"resources/{comp}.fmu")} '
                 f'type="application/x-fmu-sharedlibrary">')
        L.append("        <ssd:Connectors>")
        if comp == INPUTS_COMPONENT:
            from .inputs import output_name
            rows = []
            for target in spec.signals:
                tv = spec.system.variable(target)
                rows.append((output_name(target), "output", "Real", tv.unit,
                             f"scenario {spec.scenario}: {target}"))
        else:
            rows = _connectors(spec, comp)
        for name, kind, vtype, unit, desc in rows:
            if vtype == "Real" and unit:
                used_units.add(unit)
            d = f" description={_q(desc)}" if desc else ""
            L.append(f'          <ssd:Connector name={_q(name)} kind={_q(kind)}{d}>'
                     + _type_element("ssc", vtype, unit) + "</ssd:Connector>")
        L.append("        </ssd:Connectors>")
        if comp != INPUTS_COMPONENT and any(k.startswith(comp + ".") for k in spec.parameters):
            L.append("        <ssd:ParameterBindings>")
            if inline:
                L.append("          <ssd:ParameterBinding>")
                L.append("            <ssd:ParameterValues>")
                L.append(parameter_set_xml(spec, comp, standalone=False, indent="              "))
                L.append("            </ssd:ParameterValues>")
                L.append("          </ssd:ParameterBinding>")
            else:
                L.append(f'          <ssd:ParameterBinding source={_q(f"resources/{comp}.ssv")}/>')
            L.append("        </ssd:ParameterBindings>")
        L.append("      </ssd:Component>")
    L.append("    </ssd:Elements>")
    L.append("    <ssd:Connections>")
    for sc, sv, dc, dv in conns:
        L.append(f"      <ssd:Connection startElement={_q(sc)} startConnector={_q(sv)} "
                 f"endElement={_q(dc)} endConnector={_q(dv)}/>")
    L.append("    </ssd:Connections>")
    L.append("  </ssd:System>")
    if used_units:
        L.append("  <ssd:Units>")
        L += ["    " + u for u in _unit_elements(spec, sorted(used_units))]
        L.append("  </ssd:Units>")
    stop = f" stopTime={_q(_num(float(spec.stop_time)))}" if spec.stop_time is not None else ""
    L.append(f"  <ssd:DefaultExperiment startTime={_q(_num(float(spec.start_time)))}{stop}>")
    L.append("    <ssd:Annotations>")
    L.append(f'      <ssc:Annotation type="{OSP_ANNOTATION}">')
    L.append(f"        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize={_q(_num(spec.step))}/></osp:Algorithm>")
    L.append("      </ssc:Annotation>")
    L.append("    </ssd:Annotations>")
    L.append("  </ssd:DefaultExperiment>")
    L.append("</ssd:SystemStructureDescription>")
    return "\n".join(L) + "\n"


# ------------------------------------------------------------------------------ the archive

def write_ssp(spec: SspSpec, out: str | Path, inline: bool = False) -> Path:
    """Write the ``.ssp``; returns its path. A scenario export builds the inputs FMU."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="trailersim_ssp_") as tmp:
        inputs_fmu = None
        if spec.signals:
            from .inputs import build_inputs_fmu
            units = {t: spec.system.variable(t).unit for t in spec.signals}
            inputs_fmu = build_inputs_fmu(spec.signals, Path(tmp) / f"{INPUTS_COMPONENT}.fmu", units,
                                          step=spec.step)
        ssd = build_ssd(spec, inline=inline, inputs_fmu=inputs_fmu)
        files: list[tuple[str, bytes | Path]] = [(SSD_NAME, ssd.encode("utf-8"))]
        for comp in spec.components():
            files.append((f"resources/{comp}.fmu", Path(spec.fmu_paths[comp])))
            if not inline and any(k.startswith(comp + ".") for k in spec.parameters):
                files.append((f"resources/{comp}.ssv",
                              (parameter_set_xml(spec, comp, standalone=True) + "\n").encode("utf-8")))
        if inputs_fmu is not None:
            files.append((f"resources/{INPUTS_COMPONENT}.fmu", inputs_fmu))
        tmp_out = Path(tmp) / out.name
        with zipfile.ZipFile(tmp_out, "w", zipfile.ZIP_DEFLATED) as z:
            for arc, data in files:
                info = zipfile.ZipInfo(arc, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                z.writestr(info, data if isinstance(data, bytes) else Path(data).read_bytes())
        shutil.move(str(tmp_out), out)
    return out


def export(out: str | Path, scenario=None, mode: int | None = 4, overrides: dict | None = None,
           inline: bool = False, replace: dict[str, Path] | None = None, step: float | None = None,
           stop_time: float | None = None, system=None) -> Path:
    """``resolve`` + ``write_ssp``: the one call behind ``python -m trailersim.ssp export``."""
    spec = resolve(scenario, mode=mode, overrides=overrides, system=system, step=step,
                   stop_time=stop_time, replace=replace)
    return write_ssp(spec, out, inline=inline)


def read_ssd(ssp: str | Path) -> bytes:
    with zipfile.ZipFile(ssp) as z:
        return z.read(SSD_NAME)


def ssp_members(ssp: str | Path) -> dict[str, bytes]:
    with zipfile.ZipFile(ssp) as z:
        return {n: z.read(n) for n in z.namelist()}


__all__ = ["SspSpec", "resolve", "build_ssd", "write_ssp", "export", "read_ssd", "ssp_members",
           "parameter_set_xml", "NS", "SSD_NAME", "INPUTS_COMPONENT"]
