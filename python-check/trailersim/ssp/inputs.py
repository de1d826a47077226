"""The scenario-input FMU (PythonFMU): trailersim's scenario tables for masters that have none.

libcosim and ecos have scenario features of their own (libcosim's scenario manager sets
values at given times, ecos's ``add_scenario`` likewise), but both are *piecewise constant*
events; the scenarios here are linearly interpolated tables (zigzag: ``car.delta`` from the
paper's Table 8). So the tables travel inside the SSP as one more component, ``inputs``, an
FMU that PythonFMU builds from :mod:`trailersim.ssp.scenario_inputs` and a JSON of the
tables, its outputs wired to the inputs the system leaves free. Every master then reads the
same signal on the same grid (see the sampling note in ``scenario_inputs.py``).
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from ..master import Signal

SCRIPT = Path(__file__).resolve().parent / "scenario_inputs.py"
MODEL_IDENTIFIER = "ScenarioInputs"


def output_name(target: str) -> str:
    """``car.delta`` → ``car_delta`` (the input FMU's output that drives it)."""
    return target.replace(".", "_")


def signal_table(signals: dict[str, Signal], units: dict[str, str] | None = None,
                 step: float | None = None) -> dict:
    """The JSON the FMU reads: one entry per driven input, values in the FMU's unit."""
    out = []
    for target, sig in signals.items():
        out.append({
            "name": output_name(target), "target": target,
            "unit": (units or {}).get(target),
            "times": None if sig.times is None else [float(t) for t in sig.times],
            "values": [float(v) for v in sig.values],
        })
    return {"step": step, "signals": out}


def build_inputs_fmu(signals: dict[str, Signal], dest: Path, units: dict[str, str] | None = None,
                     step: float | None = None) -> Path:
    """Build ``dest`` (an ``.fmu``) with PythonFMU; returns its path."""
    try:
        from pythonfmu.builder import FmuBuilder
    except ImportError as e:  # pragma: no cover - pinned in requirements.txt
        raise RuntimeError("the scenario-input FMU needs PythonFMU: pip install pythonfmu") from e
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(signal_table(signals, units, step), indent=1)
    with tempfile.TemporaryDirectory(prefix="trailersim_inputs_") as tmp:
        table = Path(tmp) / "inputs_table.json"
        table.write_text(text, encoding="utf-8")
        built = Path(FmuBuilder.build_FMU(SCRIPT, dest=Path(tmp) / "built.fmu",
                                          project_files=[table], needsExecutionTool="false"))
        _reproducible(built, dest, text)
    return dest


def _reproducible(src: Path, dest: Path, table_text: str) -> None:
    """PythonFMU stamps a fresh uuid1 GUID and the build time into the description and the
    files' dates into the zip: rewrite with a GUID derived from the tables (uuid5), no
    timestamp, fixed dates, linux64 binary only — the same scenario gives the same bytes."""
    import hashlib
    import re
    import uuid
    import zipfile

    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, "trailersim-inputs:" + hashlib.sha256(
        (table_text + SCRIPT.read_text(encoding="utf-8")).encode()).hexdigest()))
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in sorted(zin.infolist(), key=lambda i: i.filename):
            name = item.filename
            if name.startswith("binaries/") and not name.startswith("binaries/linux64/"):
                continue
            if "__pycache__" in name:
                continue
            data = zin.read(name)
            if name == "modelDescription.xml":
                t = data.decode("utf-8")
                t = re.sub(r'guid="[^"]*"', f'guid="{{{guid}}}"', t, count=1)
                t = re.sub(r'\s*generationDateAndTime="[^"]*"', "", t, count=1)
                data = t.encode("utf-8")
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zout.writestr(info, data)
