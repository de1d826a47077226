"""The time loop of :meth:`Master.run`, generated per run as one flat Python function.

Why generated: measured at the run level, it is 1.2–1.4× faster than the same loop written
plainly over the units (wall of ``Master.run``, 10 s of cruise / zigzag, mode 4, 3 recorded
variables, median of 6 interleaved rounds: GS 0.237 s vs 0.288 s, Jacobi 0.218 s vs 0.314 s;
``python-check/bench_system.py --sections 1`` measures the RTF it gives).

:func:`loop_source` writes the source of ``steps`` for one run (system, ordering, recording):
the calls of every FMU in order with every argument a prebuilt ctypes object bound to a name,
the status of each call checked inline, the table-driven signals written, the whole ``vals``
row recorded; :func:`compile_loop` compiles it (its lines go into ``linecache``, so tracebacks
show them).
"""

from __future__ import annotations

import hashlib
import linecache
from ctypes import c_double, c_size_t, c_void_p

import numpy as np

from .unit import refused

TRANSFERS = ("_gather", "_set_inputs", "_get_outputs")


def loop_source(master, order: list, sig_values: np.ndarray, every: int,
                stop: tuple[int, float] | None) -> tuple[str, dict]:
    """The source of the time loop of this run and the names it uses.

    ``steps(n0, n1, REC, BREC)`` runs steps ``n0 … n1-1`` (from ``t0 + n0·h``): per step
    and FMU, in the ordering's sequence, the Real inputs gathered from ``vals``
    (``np.take``), fmi2SetReal, fmi2SetBoolean if a Boolean input changed, fmi2DoStep,
    fmi2GetReal into the FMU's slice of ``vals``, fmi2GetBoolean; then the table-driven
    signals at ``t_{n+1}``, and (every ``every`` steps) the whole rows ``vals`` → ``REC[row]``,
    ``bvals`` → ``BREC[row]``. It returns ``(steps done, rows written, stopped)``,
    ``stopped`` when ``stop = (slot, level)`` was reached (that row is always written).
    Every call's status is tested inline; :func:`trailersim.unit.refused` handles a non-OK one.

    The C functions are called through :data:`trailersim.unit.RAW_FN` pointers with prebuilt ctypes
    arguments. If a subclass overrides one of ``_gather``, ``_set_inputs``,
    ``_get_outputs``, the loop calls those three methods instead (all three: they share the
    Boolean inputs' last-set record); a unit whose ``f_do_step`` is not fmpy's function
    object any more is stepped through it, with Python floats ``t`` and ``h``.
    """
    from .master import Master

    hooked = any(getattr(type(master), m) is not getattr(Master, m) for m in TRANSFERS)
    env = {"refused": refused, "C_DOUBLE": c_double, "TAKE": master._take,
           "VALS": master.vals, "BVALS": master.bvals, "VC": master._vals_c, "BV": master._bvals_c,
           "T0": master.t0, "H": master.h, "HD": c_double(master.h), "EVERY": every}
    if hooked:
        env.update(GATHER=master._gather, SET_INPUTS=master._set_inputs,
                   GET_OUTPUTS=master._get_outputs)
    body: list[str] = []
    raw_step = False

    def call(k, fn, args, what, ind=""):
        body.append(f"{ind}st = {fn}{k}({args})")
        body.append(f"{ind}if st: refused(U{k}, '{what}', st, t)")

    def transfer(k, fn, vr, n, values, what, ind=""):
        """A get/set call of FMU ``k`` on its prebuilt arrays ``vr``, ``n``, ``values``."""
        call(k, fn, f"C{k}, {vr}{k}, {n}{k}, {values}{k}", what, ind)

    def transfers(k, u, method, calls):
        """The subclass's ``method`` if hooked (then False), else each of ``calls`` (count
        attribute, then :func:`transfer`'s arguments) whose count is not 0."""
        if hooked:
            body.append(f"{method}(U{k}, t)")
            return False
        for count, *args in calls:
            if getattr(u, count):
                transfer(k, *args)
        return True

    for k, u in enumerate(order):
        env[f"U{k}"] = u
        env[f"C{k}"] = c_void_p(u.component)
        if u.f_do_step is u.fmpy_do_step:
            env[f"DS{k}"] = u.raw_do_step
            raw_step = True
        else:   # wrapped by a subclass: called as fmpy's function object was
            env[f"DS{k}"] = u.f_do_step
            env[f"COMP{k}"] = u.component
        if hooked:
            continue
        env.update({f"SR{k}": u.raw_set_real, f"GR{k}": u.raw_get_real,
                    f"SB{k}": u.raw_set_bool, f"GB{k}": u.raw_get_bool,
                    f"IDX{k}": u.in_src, f"IBUF{k}": u.in_buf, f"IVR{k}": u.in_vr,
                    f"IC{k}": u._in_c, f"NI{k}": c_size_t(u.n_in),
                    f"OVR{k}": u.out_vr, f"OPTR{k}": u.out_ptr, f"NO{k}": c_size_t(u.n_out),
                    f"BOVR{k}": u.bout_vr, f"BOPTR{k}": u.bout_ptr,
                    f"NBO{k}": c_size_t(u.nb_out), f"BIVR{k}": u.bin_vr, f"BIC{k}": u._bin_c,
                    f"NBI{k}": c_size_t(u.nb_in)})

    def gather(k, u):
        if hooked:
            body.append(f"GATHER(U{k})")
        elif u.n_in:
            body.append(f"TAKE(IDX{k}, out=IBUF{k})")

    def set_inputs(k, u):
        real = ("n_in", "SR", "IVR", "NI", "IC", "fmi2SetReal")
        if transfers(k, u, "SET_INPUTS", [real]) and u.nb_in:
            # the Boolean inputs' buffer holds the values last set: set only on a change
            # (as _set_inputs does, whose record bin_last is kept up to date)
            src = [int(i) for i in u.bin_src]
            body.append("if " + " or ".join(f"BV[{i}] != BIC{k}[{j}]" for j, i in enumerate(src))
                        + ":")
            for j, i in enumerate(src):
                body.append(f"    BIC{k}[{j}] = BV[{i}]")
            transfer(k, "SB", "BIVR", "NBI", "BIC", "fmi2SetBoolean", ind="    ")
            body.append(f"    U{k}.bin_last = bytes(BIC{k})")

    def do_step(k, u):
        if u.f_do_step is u.fmpy_do_step:
            call(k, "DS", f"C{k}, TC, HD, 1", "fmi2DoStep")
        else:
            call(k, "DS", f"COMP{k}, t, H, 1", "fmi2DoStep")

    def get_outputs(k, u):
        transfers(k, u, "GET_OUTPUTS", [("n_out", "GR", "OVR", "NO", "OPTR", "fmi2GetReal"),
                                        ("nb_out", "GB", "BOVR", "NBO", "BOPTR", "fmi2GetBoolean")])

    units = list(enumerate(order))
    if master.ordering == "jacobi":
        for part in (gather, set_inputs, do_step, get_outputs):
            for k, u in units:
                body.append(f"# {u.name}: {part.__name__}")
                part(k, u)
    else:
        for k, u in units:
            body.append(f"# {u.name}")
            for part in (gather, set_inputs, do_step, get_outputs):
                part(k, u)
    # the driven inputs' values at t_{n+1}: recorded, applied over the next step (a
    # column that stays at its first value, written before the loop, is not rewritten)
    for j, slot in enumerate(master._sig_slots):
        col = sig_values[:, j]
        if not np.all(col == col[0]):
            env[f"SIG{j}"] = col.tolist()
            body.append(f"VC[{int(slot)}] = SIG{j}[n + 1]")
    record = []
    if master._rec_real:
        record.append("REC[row] = VALS")
    if master._rec_bool:
        record.append("BREC[row] = BVALS")
    record.append("row += 1")
    if every == 1:
        body += record
    else:
        body.append("if (n + 1) % EVERY == 0:")
        body += ["    " + line for line in record]
    if stop is not None:
        env["STOP"], env["LEVEL"] = stop
        body.append("if VC[STOP] >= LEVEL:")
        if every != 1:
            body.append("    if (n + 1) % EVERY:")
            body += ["        " + line for line in record]
        body.append("    return n + 1, row, True")
    head = ["def steps(n0, n1, REC, BREC):",
            f'    """{master.system.name}, {master.ordering}: {", ".join(u.name for u in order)}"""',
            "    row = 0",
            "    for n in range(n0, n1):",
            "        t = T0 + n * H"]
    if raw_step:
        head.append("        TC = C_DOUBLE(t)")
    source = "\n".join(head + ["        " + line for line in body]
                       + ["    return n1, row, False", ""])
    return source, env


def compile_loop(source: str, env: dict):
    """The ``steps`` function of :func:`loop_source`; its source goes into
    ``linecache`` so that tracebacks show the generated lines."""
    filename = f"<trailersim time loop {hashlib.sha1(source.encode()).hexdigest()[:12]}>"
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    ns = dict(env)
    exec(compile(source, filename, "exec"), ns)
    return ns["steps"]
