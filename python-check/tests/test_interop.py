"""The system in masters we did not write, from one SSP 1.0 archive (docs/interop.md).

* the SSP export of the system file validates against the SSP 1.0 XSD (shipped by
  pyssp-standard), with every component, connector, connection and parameter value;
* Open Simulation Platform's libcosim (libcosimpy) and Ecos (ecospy) load the .ssp itself and
  agree with trailersim's master, configured with the engine's sampling convention and clock,
  within 1e-9·(1 + |value|) on every output of every FMU (cruise and zigzag; measured: 0);
* FMU errors are detected in both (libcosim aborts its process, ecos only logs them);
* a replacement hitch + controller built with PythonFMU honours the generated interface
  contract and runs in libcosim from an SSP (cruise hitch force = the P law's oracle).

Third-party packages: libcosimpy needs Debian's ``libtbb12`` (a failure here says so); a
package that is not installed at all skips its tests with the pip command.
"""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import trailersim
from trailersim import load_system
from trailersim.ssp import export, resolve, validate_ssp
from trailersim.ssp.export import SSD_NAME, ssp_members
from trailersim.ssp.validate import schema_dir, ssd_version_of_schema, validate_xml

ROOT = Path(__file__).resolve().parents[2]
SWAP = Path(__file__).resolve().parents[1] / "swap"
DOC = ROOT / "docs" / "interop.md"
HITCH_XML = ROOT / "modelDescription" / "hitch.xml"
TOL = 1e-9

PIP = {"libcosim": "libcosimpy==0.0.6", "ecos": "ecospy==0.7.2", "pythonfmu": "pythonfmu==0.7.0",
       "pyssp_standard": "pyssp-standard==0.9.1"}
MODULE = {"libcosim": "libcosimpy", "ecos": "ecospy", "pythonfmu": "pythonfmu",
          "pyssp_standard": "pyssp_standard"}


def need(what: str):
    """Skip when the Python package is not installed at all; fail when it is installed but
    cannot be used (a missing system library is an install step to add, not a skip)."""
    if importlib.util.find_spec(MODULE[what]) is None:
        pytest.skip(f"{MODULE[what]} is not installed: pip install {PIP[what]} "
                    "(python-check/requirements.txt)")
    if what in ("libcosim", "ecos"):
        from trailersim.ssp.engines import availability
        why = availability(what)
        if why:
            pytest.fail(why, pytrace=False)


@pytest.fixture(scope="module", autouse=True)
def _fmus_built(fmu_dir):
    return fmu_dir


@pytest.fixture(scope="module")
def base_ssp(tmp_path_factory):
    need("pyssp_standard")
    return export(tmp_path_factory.mktemp("ssp") / "powered_trailer.ssp")


@pytest.fixture(scope="module")
def scenario_ssp(tmp_path_factory):
    need("pythonfmu")
    d = tmp_path_factory.mktemp("ssp_sc")
    return {sc: export(d / f"{sc}.ssp", scenario=sc, mode=4) for sc in ("cruise", "zigzag")}


def _ssd(path):
    from lxml import etree
    return etree.fromstring(ssp_members(path)[SSD_NAME])


NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


# ----------------------------------------------------------------------- 1. SSP export

def test_pyssp_standard_ships_the_ssp_1_0_schemas():
    need("pyssp_standard")
    d = schema_dir()
    for name in ("SystemStructureDescription.xsd", "SystemStructureParameterValues.xsd",
                 "SystemStructureCommon.xsd"):
        assert ssd_version_of_schema(d / name) == "1.0", name


def test_base_export_is_valid_ssp_1_0_with_the_system_file(base_ssp):
    assert validate_ssp(base_ssp) == []
    members = ssp_members(base_ssp)
    assert sorted(members) == sorted([SSD_NAME] + [f"resources/{c}.{e}" for c in
                                     ("car", "hitch", "trailer", "motor") for e in ("fmu", "ssv")])
    for c in ("car", "hitch", "trailer", "motor"):   # the FMUs themselves, byte for byte
        assert members[f"resources/{c}.fmu"] == (ROOT / "dist" / f"{c}.fmu").read_bytes()
    ssd = _ssd(base_ssp)
    assert ssd.get("version") == "1.0"
    sysf = load_system()
    comps = ssd.findall(".//ssd:Elements/ssd:Component", NS)
    assert [(c.get("name"), c.get("source")) for c in comps] == \
        [(n, f"resources/{n}.fmu") for n in sysf.components]
    conns = {(c.get("startElement") + "." + c.get("startConnector"),
              c.get("endElement") + "." + c.get("endConnector"))
             for c in ssd.findall(".//ssd:Connection", NS)}
    assert conns == {(c.source, c.target) for c in sysf.connections} and len(conns) == 24   # spec §5 and §8.3
    # every connector: kind = causality, type and unit = the FMU's
    for comp in comps:
        info = sysf.components[comp.get("name")].info
        for con in comp.findall("ssd:Connectors/ssd:Connector", NS):
            v = info.variables[con.get("name")]
            assert con.get("kind") == v.causality
            t = con[0]
            assert t.tag == f"{{{NS['ssc']}}}{v.type}"
            assert t.get("unit") == (v.unit if v.type == "Real" else None)
        n_io = sum(v.causality in ("input", "output", "parameter") for v in info.variables.values())
        assert len(comp.findall("ssd:Connectors/ssd:Connector", NS)) == n_io
    assert ssd.find("ssd:DefaultExperiment", NS) is not None
    assert 'baseStepSize="0.001"' in members[SSD_NAME].decode()


def test_parameter_values_are_bound_exactly(base_ssp, tmp_path):
    from lxml import etree
    spec = resolve(None, mode=4)
    members = ssp_members(base_ssp)
    for comp in spec.system.components:
        ps = etree.fromstring(members[f"resources/{comp}.ssv"])
        got = {}
        for p in ps.iterfind(".//ssv:Parameter", NS):
            t = p[0]
            tag = t.tag.split("}")[1]
            val = t.get("value")
            got[p.get("name")] = (float(val) if tag == "Real" else int(val) if tag == "Integer"
                                  else val == "true")
        want = {k.split(".", 1)[1]: v for k, v in spec.parameters.items() if k.startswith(comp + ".")}
        n_par = sum(v.causality == "parameter" for v in spec.system.components[comp].info.variables.values())
        assert got == want and len(got) == n_par, comp        # every parameter, bit-exact
    # the system file's parameter links: hitch.ff_* take the trailer's values
    for src, dst in load_system().parameter_links:
        assert spec.parameters[dst] == spec.parameters[src], (src, dst)
    # the inline variant is valid too and carries the same ParameterSets
    inline = export(tmp_path / "inline.ssp", inline=True)
    assert validate_ssp(inline) == []
    assert not [n for n in ssp_members(inline) if n.endswith(".ssv")]
    assert len(_ssd(inline).findall(".//ssd:ParameterValues/ssv:ParameterSet", NS)) == 4


def test_export_is_reproducible(base_ssp, scenario_ssp, tmp_path):
    assert export(tmp_path / "again.ssp").read_bytes() == Path(base_ssp).read_bytes()
    again = export(tmp_path / "zz.ssp", scenario="zigzag", mode=4)
    assert again.read_bytes() == Path(scenario_ssp["zigzag"]).read_bytes()


def test_the_validator_catches_what_the_schema_forbids(base_ssp):
    ssd = ssp_members(base_ssp)[SSD_NAME]
    bad = ssd.replace(b' kind="input"', b"", 1)
    assert any("kind" in e for e in validate_xml(bad, "ssd"))
    bad = ssd.replace(b'version="1.0"', b'version="one"', 1)
    assert validate_xml(bad, "ssd")
    ssv = ssp_members(base_ssp)["resources/hitch.ssv"].replace(b"<ssv:Real value=", b"<ssv:Real valu=", 1)
    assert validate_xml(ssv, "ssv")


def test_scenario_export_carries_trim_inputs_and_stop_time(scenario_ssp):
    p = scenario_ssp["zigzag"]
    assert validate_ssp(p) == []
    members = ssp_members(p)
    assert "resources/inputs.fmu" in members
    ssd = members[SSD_NAME].decode()
    assert 'startElement="inputs" startConnector="car_delta" endElement="car" endConnector="delta"' in ssd
    assert 'stopTime="12.0"' in ssd
    master, _, info = trailersim.prepare("zigzag", mode=4)
    tr = info["trim"].overrides
    ssv = members["resources/trailer.ssv"].decode() + members["resources/car.ssv"].decode() \
        + members["resources/hitch.ssv"].decode()
    for k in ("trailer.x0", "car.F_trac0", "hitch.F_lc0"):
        name = k.split(".", 1)[1]
        assert f'name="{name}"><ssv:Real value="{tr[k]!r}"' in ssv, k
    # the held speed is the input's start value, not a table FMU output
    v_ref = float(master.signals["car.v_ref"].values[0])
    assert f'name="v_ref"><ssv:Real value="{v_ref!r}"' in members["resources/car.ssv"].decode()
    assert 'endConnector="v_ref"' not in ssd
    # a scenario whose inputs are all constant needs no inputs FMU
    assert "resources/inputs.fmu" not in ssp_members(scenario_ssp["cruise"])


# ----------------------------------------------------------------------- 2. libcosim, ecos

@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
@pytest.mark.parametrize("scenario", ["cruise", "zigzag"])
def test_engine_agrees_with_trailersim_like_for_like(engine, scenario, scenario_ssp, record_property):
    need(engine)
    from trailersim.ssp.compare import compare
    c = compare(scenario, engine=engine, mode=4, ssp=scenario_ssp[scenario])
    record_property("max_rel_deviation", c.max_rel)
    record_property("worst", c.worst)
    for k, v in c.wall.items():
        record_property(f"wall_{k}", round(v, 4))
    print(f"  {scenario} {engine}: {c.samples} samples, {len(c.per_variable)} outputs, max rel "
          f"deviation {c.max_rel:.3e} ({c.worst}); run {c.wall[f'{engine}_run']:.2f} s, "
          f"trailersim {c.wall['trailersim_run']:.2f} s")
    n_steps = {"cruise": 20000, "zigzag": 12000}[scenario]
    assert c.samples == n_steps + (1 if engine == "ecos" else 0)
    for name in ("car.x", "car.y", "car.psi", "car.vx", "car.vy", "car.r", "trailer.x",
                 "trailer.y", "trailer.psi", "trailer.vx", "trailer.vy", "trailer.r", "motor.i",
                 "hitch.F_axial", "hitch.tau_cmd", "hitch.enable"):
        assert name in c.per_variable
    assert c.max_rel <= TOL, c.table([n for n, v in c.per_variable.items() if v > TOL])


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_service_brake_runs_alike_in_engine(engine, tmp_path, record_property):
    """spec §8.3 through a master we did not write: a 12 m/s stop (a user trace, 26 s) with the
    trailer's service brake on, the new connection hitch.F_brake_cmd → trailer.F_brake_cmd
    carried by the SSP; every output bit-identical to trailersim's."""
    need(engine)
    need("pythonfmu")
    from trailersim.ssp.compare import compare
    trace = tmp_path / "stop.csv"
    trace.write_text("time [s],speed [m/s]\n0,0\n8,12\n12,12\n20,0\n26,0\n")
    c = compare(str(trace), engine=engine, mode=4, overrides={"hitch.brake": True}, keep=True)
    f_b = np.max(np.abs(c.engine_result["trailer.F_brake"]))
    record_property("max_rel_deviation", c.max_rel)
    print(f"  stop, service brake on, {engine}: {c.samples} samples, max rel deviation "
          f"{c.max_rel:.3e} ({c.worst}), max |F_brake| {f_b:.0f} N")
    assert {"trailer.F_brake", "hitch.F_brake_cmd"} <= set(c.per_variable)
    assert f_b > 1000.0            # the brake acted (≈ 2.1 kN at this stop)
    assert c.max_rel <= TOL, c.table([n for n, v in c.per_variable.items() if v > TOL])


def test_engine_clocks():
    from trailersim.ssp.compare import engine_clock
    lc = engine_clock("libcosim", 0.0, 1e-3, 20000)
    ec = engine_clock("ecos", 0.0, 1e-3, 20000)
    ts = engine_clock("trailersim", 0.0, 1e-3, 20000)
    assert lc[20000] == 20.0 and lc[3] == 0.003          # n/1000, correctly rounded
    assert ts[9] == 9 * 0.001 != 0.009 == lc[9]          # trailersim: t0 + n·h
    assert abs(ec[20000] - 20.0) > 1e-13                 # ecos: a running sum drifts
    assert np.max(np.abs(lc - ts)) < 1e-12 and np.any(lc != ts)


@pytest.fixture(scope="module")
def bad_ssp(tmp_path_factory):
    need("pyssp_standard")
    # a trailer with no wheelbase: refused at fmi2ExitInitializationMode
    return export(tmp_path_factory.mktemp("bad") / "bad.ssp", scenario="cruise", mode=0,
                  overrides={"trailer.a": 0.0, "trailer.b": 0.0})


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_fmu_errors_are_detected(engine, bad_ssp):
    need(engine)
    from trailersim.ssp.engines import EngineError, run
    with pytest.raises(EngineError) as err:
        run(engine, bad_ssp, ["trailer.x"], stop_time=0.01)
    msg = str(err.value)
    assert "a + b > 0" in msg, msg          # the FMU's own message, from the engine's log
    if engine == "libcosim":
        assert "signal 6" in msg            # libcosim aborted its process (std::terminate)
    else:
        assert "fmi2Error" in msg           # ecos went on: only its debug log says so


def test_a_parameter_an_engine_cannot_apply_is_an_error(base_ssp, tmp_path):
    need("libcosim")
    from trailersim.ssp.engines import EngineError, run
    members = ssp_members(base_ssp)
    members["resources/hitch.ssv"] = members["resources/hitch.ssv"].replace(
        b'name="Kp"', b'name="Kq"')
    bad = tmp_path / "typo.ssp"
    with zipfile.ZipFile(bad, "w") as z:
        for n, d in members.items():
            z.writestr(n, d)
    with pytest.raises(EngineError, match="SSP parameter set"):
        run("libcosim", bad, ["hitch.F_axial"], stop_time=0.01)


# ----------------------------------------------------------------------- 3. the swap

def test_interface_contract_in_docs_is_generated_from_hitch_xml():
    from trailersim.ssp.contract import markdown, update_document
    assert DOC.is_file()
    table = markdown(HITCH_XML, source_label="modelDescription/hitch.xml")
    assert update_document(DOC, "hitch", table, check=True), \
        "docs/interop.md is stale: python -m trailersim.ssp contract ../modelDescription/hitch.xml " \
        "--update ../docs/interop.md"
    for name in ("car_hitch_x", "F_axial", "tau_cmd", "enable", "Kp"):
        assert f"| `{name}` |" in table


def test_contract_check_rejects_a_wrong_interface(tmp_path):
    from trailersim.ssp.contract import check_replacement
    assert check_replacement(ROOT / "dist" / "hitch.fmu", HITCH_XML) == []
    assert any("missing" in p for p in check_replacement(ROOT / "dist" / "car.fmu", HITCH_XML))
    xml = HITCH_XML.read_text(encoding="utf-8")
    wrong = tmp_path / "wrong.xml"
    wrong.write_text(xml.replace('<Real unit="N"/>', '<Real unit="kN"/>', 1)
                     .replace('dependencies=""/>', 'dependencies="12"/>'), encoding="utf-8")
    probs = check_replacement(wrong, HITCH_XML)
    assert any("unit 'kN'" in p for p in probs) and any("feed-through" in p for p in probs), probs


def test_swapped_hitch_runs_in_libcosim_from_an_ssp(tmp_path, record_property):
    need("pythonfmu")
    need("libcosim")
    sys.path.insert(0, str(SWAP))
    try:
        import run_swap
    finally:
        sys.path.remove(str(SWAP))
    o = run_swap.swap_run(tmp_path, kp=2.0, scenario="cruise", stop_time=10.0)
    assert o["contract_problems"] == [] and o["ssp_errors"] == []
    assert o["bound"] == ["hitch.F_lc0", "hitch.Kp", "hitch.bias", "hitch.c", "hitch.k",
                          "hitch.r_w", "hitch.tau_lc"]
    r = o["result"]
    F = r.mean("hitch.F_axial", 5.0)
    oracle = o["trim"].RL_trailer * o["r_w"] / (o["r_w"] + 2.0)
    dev, worst = o["deviation"]
    record_property("F_axial_swapped", F)
    record_property("deviation_vs_original_mode1", dev)
    print(f"  HitchP (P, Kp = 2) in libcosim: cruise F_axial {F:.4f} N (oracle {oracle:.4f} N); "
          f"vs hitch.fmu mode 1: {dev:.2e} ({worst})")
    assert F == pytest.approx(22.26, abs=0.01) and F == pytest.approx(oracle, rel=1e-4)
    assert dev <= TOL                  # the same law as the Rust hitch's mode 1, to round-off
    assert np.all(r["hitch.enable"] == 1.0)


def test_cli_exports_and_validates(tmp_path):
    out = tmp_path / "cli.ssp"
    p = subprocess.run([sys.executable, "-m", "trailersim.ssp", "--out", str(out)],
                       cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "valid SSP 1.0" in p.stdout and out.is_file()
    assert re.search(r'name="powered_trailer"', ssp_members(out)[SSD_NAME].decode())
