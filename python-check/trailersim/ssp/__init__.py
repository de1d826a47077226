"""trailersim.ssp — the system as an SSP 1.0 archive, and other masters running it.

    from trailersim import ssp
    ssp.export("dist/powered_trailer.ssp")                       # the system file as .ssp
    ssp.export("out/zigzag.ssp", scenario="zigzag", mode=4)      # + trim values + input FMU
    ssp.validate_ssp("dist/powered_trailer.ssp")                 # [] when valid (SSP 1.0 XSD)
    r = ssp.run_libcosim("out/zigzag.ssp")                       # Open Simulation Platform
    r = ssp.run_ecos("out/zigzag.ssp")                           # Ecos
    ssp.compare("zigzag", engine="libcosim")                     # against trailersim's master

Modules: ``export`` (SSD/SSV writer, archive), ``validate`` (XSD + references),
``inputs``/``scenario_inputs`` (the PythonFMU scenario-input FMU), ``engines`` (libcosim
and ecos runners, log capture), ``compare`` (like-for-like runs of trailersim's master and the
deviation figures), ``contract`` (the interface table of an FMU as markdown), ``cli``.
"""

from .export import SspSpec, build_ssd, export, read_ssd, resolve, ssp_members, write_ssp
from .validate import check_references, schema_dir, validate_ssp, validate_xml

__all__ = ["SspSpec", "build_ssd", "export", "read_ssd", "resolve", "ssp_members", "write_ssp",
           "check_references", "schema_dir", "validate_ssp", "validate_xml",
           "run_libcosim", "run_ecos", "compare"]


def __getattr__(name):  # the engines import third-party libraries: load them on first use
    if name in ("run_libcosim", "run_ecos"):
        from . import engines
        return getattr(engines, name)
    if name == "compare":
        from .compare import compare
        return compare
    raise AttributeError(name)
