//! The benchmark of one FMU: every measurement, its rows, and its summary line.

use std::hint::black_box;
use std::path::Path;

use fmi::fmi2::binding::{fmi2Component, fmi2ValueReference};
use powered_trailer::models::Entry;

use crate::config::Config;
use crate::description::Description;
use crate::library::{check, set_some, Fmu, Inputs, Library, SetFn, TRUE};
use crate::stats::{measure, measure_group, paired_ratio, Contender, Stats};
use crate::tables::{rust_baselines, TARGETS_NS};
use crate::H;

pub struct Summary {
    pub id: &'static str,
    pub dostep: Option<Stats>,
    pub physics: Option<Stats>,
    /// fmi2DoStep / physics step, median of the per-round ratios.
    pub ratio: Option<f64>,
    pub target: Option<f64>,
}

fn row(label: &str, s: &Stats, per_value: Option<usize>) {
    let extra = match per_value {
        Some(n) if n > 1 => format!("   ({:.1} ns per value, n = {n})", s.median / n as f64),
        _ => String::new(),
    };
    println!(
        "  {label:<52} {:>8.1} {:>8.1} {:>8.1} {:>6.0}% {:>8.1}{extra}",
        s.median,
        s.min,
        s.max,
        s.spread_pct(),
        s.cpu_median
    );
}

pub fn bench_fmu(entry: &Entry, lib_path: &Path, cfg: &Config) -> Result<Summary, String> {
    let id = (entry.info)().model_identifier;
    let description =
        Description::parse(&(entry.model_description_xml)()).map_err(|e| format!("{id}: {e}"))?;
    let resolved = description.resolve_inputs(id)?;
    let inputs = Inputs::new(&resolved);
    let outputs: Vec<fmi2ValueReference> = description
        .real_outputs()
        .map(|v| v.value_reference)
        .collect();
    let first_output = description.real_outputs().next().map(|v| v.name.clone());
    let lib = Library::open(lib_path)?;
    let fmu =
        Fmu::instantiate(&lib, &description.guid, &inputs).map_err(|e| format!("{id}: {e}"))?;
    let c = fmu.c;

    println!("\n== {id}  ({}) ==", lib_path.display());
    println!(
        "  guid {}; instantiated with a NULL logger: accepted",
        description.guid
    );
    if resolved.is_empty() {
        println!("  no inputs");
    }
    for origin in ["realistic", "start"] {
        let shown: Vec<String> = resolved
            .iter()
            .filter(|h| h.origin == origin)
            .map(|h| format!("{} = {}", h.name, h.value))
            .collect();
        if !shown.is_empty() {
            let what = if origin == "start" {
                "at their start values"
            } else {
                "held at (REALISTIC_INPUTS)"
            };
            let mut line = format!("  inputs {what}:");
            for (i, item) in shown.iter().enumerate() {
                let sep = if i + 1 < shown.len() { "," } else { "" };
                if line.len() + item.len() + 2 > 110 {
                    println!("{line}");
                    line = "     ".into();
                }
                line.push(' ');
                line.push_str(item);
                line.push_str(sep);
            }
            println!("{line}");
        }
    }
    println!(
        "  h = {} ms; {} samples (+1 warm-up) of {} steps / {} calls; ns per operation",
        H * 1e3,
        cfg.samples,
        cfg.steps,
        cfg.calls
    );
    println!("  indented rows: the same work as direct Rust calls, interleaved round by round with the row above");
    println!(
        "  {:<52} {:>8} {:>8} {:>8} {:>7} {:>8}",
        "wall clock (Instant); cpu = thread CPU time", "median", "min", "max", "spread", "cpu med"
    );

    let runs = cfg.samples + 1;
    let mut only_calls: Option<(&str, usize)> = None;
    let (physics_name, base_step, base_cycle) = match rust_baselines(id, &resolved) {
        Some(b) => (Some(b.physics_name), b.step, b.cycle),
        None => (None, vec![], vec![]),
    };
    let n_out = outputs.len();
    let fmu_ref = &fmu;
    // The C entry points, resolved when the library was opened.
    let (do_step, get_real) = (lib.do_step.unwrap(), lib.get_real.unwrap());
    let (set_real, set_integer, set_boolean) = (
        lib.set_real.unwrap(),
        lib.set_integer.unwrap(),
        lib.set_boolean.unwrap(),
    );

    // 1. fmi2DoStep alone, inputs held, interleaved with the direct Rust calls.
    let mut group = vec![Contender {
        label: "fmi2DoStep (h = 1 ms)".into(),
        only: "dostep",
        counted: "fmi2DoStep",
        prepare: Box::new(move || fmu_ref.restart()),
        run: Box::new(move |n| {
            let mut st = 0;
            for k in 0..n {
                st |= unsafe { do_step(c, black_box(k as f64 * H), H, TRUE) };
            }
            check(black_box(st), "fmi2DoStep");
        }),
    }];
    group.extend(base_step);
    let steps = run_group(cfg, cfg.steps, group, runs, &mut only_calls, "physics-step");
    steps.print_paired(&format!(
        "fmi2DoStep / {}",
        physics_name.unwrap_or("physics")
    ));
    let GroupResult {
        fmu: dostep,
        physics,
        paired,
    } = steps;

    // 2. Getters on an instance one step in: the outputs are computed by the first get and
    // cached afterwards, so these are the cost of the call itself.
    let mut out = vec![0.0; n_out];
    if n_out > 0 && (cfg.wants("get1") || cfg.wants("getall")) {
        fmu.restart();
        unsafe { check(do_step(c, 0.0, H, TRUE), "fmi2DoStep") };
    }
    let first = &outputs[..n_out.min(1)];
    let getters = [
        (
            "get1",
            first,
            format!(
                "fmi2GetReal, 1 output ({}, cached)",
                first_output.as_deref().unwrap_or("?")
            ),
        ),
        (
            "getall",
            &outputs[..],
            format!("fmi2GetReal, all {n_out} Real outputs (cached)"),
        ),
    ];
    for (only, vrs, label) in getters {
        if n_out == 0 || !cfg.wants(only) {
            continue;
        }
        let n = vrs.len();
        let s = measure(
            cfg,
            cfg.calls,
            || {},
            |k| {
                let mut st = 0;
                for _ in 0..k {
                    st |= unsafe { get_real(c, black_box(vrs.as_ptr()), n, out.as_mut_ptr()) };
                    black_box(&mut out);
                }
                check(st, "fmi2GetReal");
            },
        );
        row(&label, &s, Some(n));
        only_calls = Some(("fmi2GetReal", runs * cfg.calls + 1));
    }
    if cfg.wants("set") {
        if set_all(
            cfg,
            c,
            set_real,
            &inputs.real_vr,
            &inputs.real_val,
            "fmi2SetReal",
            "Real",
        ) {
            only_calls = Some(("fmi2SetReal", runs * cfg.calls));
        }
        set_all(
            cfg,
            c,
            set_integer,
            &inputs.int_vr,
            &inputs.int_val,
            "fmi2SetInteger",
            "Integer",
        );
        set_all(
            cfg,
            c,
            set_boolean,
            &inputs.bool_vr,
            &inputs.bool_val,
            "fmi2SetBoolean",
            "Boolean",
        );
    }

    // 3. What a master does every communication step, interleaved with the Rust equivalent.
    let outputs_ref = &outputs;
    let mut group = vec![Contender {
        label: "cycle: set all inputs + fmi2DoStep + get all outputs".into(),
        only: "cycle",
        counted: "fmi2DoStep",
        prepare: Box::new(move || fmu_ref.restart()),
        run: Box::new(move |n| {
            let mut st = 0;
            for k in 0..n {
                st |= fmu_ref.set_inputs();
                st |= unsafe { do_step(c, black_box(k as f64 * H), H, TRUE) };
                if n_out > 0 {
                    st |= unsafe { get_real(c, outputs_ref.as_ptr(), n_out, out.as_mut_ptr()) };
                }
                black_box(&mut out);
            }
            check(st, "master cycle");
        }),
    }];
    group.extend(base_cycle);
    run_group(
        cfg,
        cfg.steps,
        group,
        runs,
        &mut only_calls,
        "physics-cycle",
    )
    .print_paired("cycle / physics step_outputs");
    if physics_name.is_none() {
        println!("  (no Rust baseline registered for {id}: add it to rust_baselines() in benches/fmi_abi/tables.rs)");
    }
    drop(fmu);

    let target = TARGETS_NS.iter().find(|(m, _)| *m == id).map(|(_, t)| *t);
    if let (Some(t), Some(d)) = (target, dostep) {
        if d.median <= t {
            println!(
                "  target fmi2DoStep ≤ {t:.0} ns: MET (median {:.1} ns, {:.0}% of the budget)",
                d.median,
                100.0 * d.median / t
            );
        } else {
            println!(
                "  target fmi2DoStep ≤ {t:.0} ns: MISSED by {:.1} ns ({:.0}% over; min {:.1} ns)",
                d.median - t,
                100.0 * (d.median / t - 1.0),
                d.min
            );
            if d.cpu_median <= t {
                println!(
                    "    but the thread's CPU time meets it (median {:.1} ns): the thread was descheduled, the \
                     machine is busy; rerun when it is quieter",
                    d.cpu_median
                );
            }
            if let Some(p) = physics {
                println!(
                    "    in the same rounds the physics alone ran at {:.2}× its fastest sample: well above 1 means a \
                     slow phase of the machine (rerun; the instruction counts of docs/performance.md do not vary)",
                    p.median / p.min
                );
            }
        }
    }
    if cfg.only.is_some() {
        if let Some((f, n)) = only_calls {
            println!(
                "  FMI_BENCH_ONLY={}: {n} calls of {f}",
                cfg.only.as_deref().unwrap_or("")
            );
        }
    }
    Ok(Summary {
        id,
        dostep,
        physics,
        ratio: paired.map(|p| p.0),
        target,
    })
}

/// Measures and prints one setter called with all `vrs` (none: nothing, `false`).
fn set_all<T>(
    cfg: &Config,
    c: fmi2Component,
    set: SetFn<T>,
    vrs: &[fmi2ValueReference],
    values: &[T],
    function: &str,
    type_name: &str,
) -> bool {
    let n_vr = vrs.len();
    if n_vr == 0 {
        return false;
    }
    let s = measure(
        cfg,
        cfg.calls,
        || {},
        |n| {
            let mut st = 0;
            for _ in 0..n {
                st |= set_some(c, set, black_box(vrs), black_box(values));
            }
            check(st, function);
        },
    );
    row(
        &format!("{function}, all {n_vr} {type_name} inputs"),
        &s,
        Some(n_vr),
    );
    true
}

/// What [`run_group`] found: the FMU contender's stats, the physics baseline's, and their
/// ratio paired per round (median, min, max).
struct GroupResult {
    fmu: Option<Stats>,
    pub physics: Option<Stats>,
    paired: Option<(f64, f64, f64)>,
}

impl GroupResult {
    /// The FMU/physics ratio paired round by round (`what` names it), if both ran.
    fn print_paired(&self, what: &str) {
        if let (Some(d), Some(p), Some((r, lo, hi))) = (self.fmu, self.physics, self.paired) {
            println!(
                "    → {what}: {r:.2}× paired per round ({lo:.2}–{hi:.2}); overhead {:+.1} ns (medians)",
                d.median - p.median
            );
        }
    }
}

/// Measures the FMU contender `group[0]` interleaved with the baselines after it (those
/// `FMI_BENCH_ONLY` selects) and prints the rows; `physics_only` names the physics baseline.
fn run_group(
    cfg: &Config,
    ops: usize,
    mut group: Vec<Contender>,
    runs: usize,
    only_calls: &mut Option<(&'static str, usize)>,
    physics_only: &str,
) -> GroupResult {
    group.retain(|c| cfg.wants(c.only));
    if group.is_empty() {
        return GroupResult {
            fmu: None,
            physics: None,
            paired: None,
        };
    }
    let samples = measure_group(cfg, ops, &mut group);
    let find = |only: &str| group.iter().position(|c| c.only == only);
    let fmu_at = find("dostep").or_else(|| find("cycle"));
    let phys_at = find(physics_only);
    for (i, c) in group.iter().enumerate() {
        let indent = if Some(i) == fmu_at { "" } else { "  " };
        row(&format!("{indent}{}", c.label), &samples[i].stats(), None);
        *only_calls = Some((c.counted, runs * ops));
    }
    GroupResult {
        fmu: fmu_at.map(|i| samples[i].stats()),
        physics: phys_at.map(|i| samples[i].stats()),
        paired: fmu_at
            .zip(phys_at)
            .map(|(f, p)| paired_ratio(&samples[f], &samples[p])),
    }
}
