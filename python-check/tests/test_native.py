"""The native master (cosim/, Rust through rust-fmi) against trailersim's Python master.

Bit for bit: on a subset of scenarios, modes and both orderings (``native_check.py`` runs all
of them at full length), every recorded output of ``engine="native"`` has the same bits at
the same times as the Python master's. The native master is built by the workspace's cargo
test (``make test``); alone: ``cargo build --release -p cosim``.
"""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

import trailersim
from trailersim import native
from trailersim.errors import InputWarning
from trailersim.native import NativeError
from trailersim.scenario import ScenarioError, evaluate_metrics, load_scenario


@pytest.fixture(scope="module", autouse=True)
def _built(fmu_dir):
    native.binary()     # NativeError with the build command if it is missing


def assert_same(a, b):
    assert list(a.values) == list(b.values)
    assert a.units == b.units
    assert a.time.tobytes() == b.time.tobytes()
    differ = [n for n in a.values if a[n].tobytes() != b[n].tobytes()]
    assert not differ, f"{len(differ)} outputs differ, first {differ[0]}: " \
        f"max |Δ| {np.max(np.abs(a[differ[0]] - b[differ[0]])):.3g}"


CASES = [  # scenario, mode, ordering, stop time (None: the scenario's)
    ("cruise", 4, "gauss-seidel", 3.0),
    ("cruise", 4, "jacobi", 3.0),
    ("zigzag", 4, "jacobi", 4.0),
    ("zigzag", 0, "gauss-seidel", 4.0),
    ("simple_turn", 3, "gauss-seidel", 3.0),
    ("grade", 1, "jacobi", 2.0),
    ("noisy", 2, "gauss-seidel", 2.0),
    ("udds", 4, "gauss-seidel", 30.0),      # a drive cycle's speed table
]


@pytest.mark.parametrize("scenario,mode,ordering,stop", CASES,
                         ids=[f"{s}-m{m}-{o}" for s, m, o, _ in CASES])
def test_bit_identical_to_the_python_master(scenario, mode, ordering, stop):
    kw = dict(mode=mode, ordering=ordering, stop_time=stop)
    assert_same(trailersim.run(scenario, **kw), trailersim.run(scenario, engine="native", **kw))


def test_stop_when_record_interval_subset_and_order_are_the_python_masters():
    kw = dict(mode=4, stop_when=("car.vx", 20.0), record_interval=0.013)
    a = trailersim.run("accel_0_60", **kw)
    b = trailersim.run("accel_0_60", engine="native", **kw)
    assert a.meta["stopped_early"] and b.meta["stopped_early"]
    assert_same(a, b)
    kw = dict(components=["car"], stop_time=3.0, record=["car.x", "car.vx", "car.delta"])
    assert_same(trailersim.run("zigzag", **kw), trailersim.run("zigzag", engine="native", **kw))
    kw = dict(order=["hitch", "car", "trailer", "motor"], stop_time=2.0)
    assert_same(trailersim.run("zigzag", **kw), trailersim.run("zigzag", engine="native", **kw))


def test_cli_scenario_csv_is_the_python_masters_csv(tmp_path):
    """``cosim run --scenario`` resolves through trailersim and writes Result.to_csv's text."""
    py = tmp_path / "python.csv"
    nat = tmp_path / "native.csv"
    trailersim.run("zigzag", mode=3, overrides={"trailer.m": 1100.0}, stop_time=1.5, out=py)
    p = subprocess.run([str(native.binary()), "run", "--scenario", "zigzag", "--mode", "3",
                        "--set", "trailer.m=1100", "--stop", "1.5", "--out", str(nat)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert nat.read_text() == py.read_text()


def test_metrics_and_the_batch_call():
    spec = load_scenario("cruise")
    py = trailersim.run("cruise", mode=4)
    want = evaluate_metrics(py)
    with pytest.warns(InputWarning, match="hitch.k"):    # deliberately implausible: it fails
        rows = native.run_batch([{"scenario": "cruise", "mode": 4},
                                 {"scenario": "cruise", "mode": 4, "overrides": {"hitch.k": 1e10}},
                                 {"scenario": "cruise", "mode": 0, "stop_time": 5.0}], jobs=2)
    assert [r["index"] for r in rows] == [0, 1, 2]
    ok = rows[0]
    assert ok["ok"] and set(ok["metrics"]) == set(spec["metrics"])
    for k, v in want.items():
        assert ok["metrics"][k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    # the batch records only what the metrics need
    needed = set()
    for m in spec["metrics"].values():
        needed.update(m[k] for k in ("first_crossing", "mean", "std", "max", "min", "max_abs",
                                     "final") if k in m)
        needed.update(m.get("initial_difference", []))
    assert set(ok["names"]) == needed
    # one failed run does not stop the others
    assert not rows[1]["ok"] and "fmi2DoStep" in rows[1]["error"] and "Discard" in rows[1]["error"]
    assert rows[2]["ok"] and rows[2]["steps"] == 5000
    assert ok["rtf_cpu"] > 0 and ok["loop_cpu"] > 0


def test_fmu_refusal_is_one_clear_error():
    with pytest.raises(NativeError) as e, pytest.warns(InputWarning, match="hitch.k"):
        trailersim.run("cruise", overrides={"hitch.k": 1e10}, stop_time=1.0, engine="native")
    msg = str(e.value)
    assert re.match(r"car: fmi2DoStep at t = 0\.0\d+ s returned Discard: .*non-finite", msg), msg
    assert e.value.exit_code == 1


def test_nan_in_an_input_table_is_named():
    sc = load_scenario("zigzag")
    sc["inputs"]["car.delta"]["table"][2][1] = float("nan")
    with pytest.raises(ScenarioError, match=r"input car.delta: table value \[2\] is nan"):
        trailersim.run(sc, stop_time=1.0, engine="native")


def test_describe_cli_errors_exit_2():
    p = subprocess.run([str(native.binary()), "run", "--scenario", "no_such_scenario"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert "no scenario 'no_such_scenario'" in p.stderr


def test_ssp_archives_agree_with_libcosim_bit_for_bit(tmp_path):
    """Foreign engine, foreign FMU: the project's SSP and the PythonFMU hitch swap
    (python-check/swap) run natively from the archive, Jacobi on libcosim's clock, equal
    libcosim's samples t_1 … t_N bit for bit."""
    import sys
    from pathlib import Path

    from trailersim.ssp import engines
    from trailersim.ssp.compare import system_outputs
    from trailersim.ssp.export import resolve, write_ssp
    from trailersim.system import fmu_dir

    assert engines.availability("libcosim") is None, engines.availability("libcosim")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "swap"))
    import build_hitch_p as swap_build

    fmu = swap_build.build(tmp_path / "HitchP.fmu")
    spec = resolve("cruise", mode=1, overrides={"hitch.Kp": 2.0}, replace={"hitch": fmu})
    swapped = write_ssp(spec, tmp_path / "cruise_hitch_p.ssp")
    for ssp, rec in ((fmu_dir() / "powered_trailer.ssp", None),
                     (swapped, system_outputs(spec.system))):
        rec = rec or engines.default_record(ssp)
        lc = engines.run("libcosim", ssp, rec, stop_time=0.5)
        nat = native.run_file(ssp, stop_time=0.5, clock="libcosim", ordering="jacobi", record=rec)
        assert lc.time.tobytes() == nat.time[1:].tobytes()
        differ = [n for n in rec if lc[n].tobytes() != nat[n][1:].tobytes()]
        assert not differ, f"{ssp.name}: {differ}"


def test_ssp_start_value_on_a_driven_input_is_refused(tmp_path):
    """An SSP may bind an undriven input's start value (the cruise's car.v_ref); on an input a
    connection drives, the start would be overwritten at once: refused, naming the input."""
    import zipfile

    from trailersim.ssp.export import export, ssp_members

    src = export(tmp_path / "zigzag.ssp", scenario="zigzag", mode=4)   # car.delta from inputs.fmu
    members = ssp_members(src)
    ssv = members["resources/car.ssv"].decode()
    members["resources/car.ssv"] = ssv.replace(
        "<ssv:Parameters>", '<ssv:Parameters>\n    <ssv:Parameter name="delta"><ssv:Real value="0.0" unit="rad"/></ssv:Parameter>', 1
    ).encode()
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    with pytest.raises(NativeError, match=r"parameter car\.delta: an input driven by a connection"):
        native.run_file(bad, stop_time=0.01)
