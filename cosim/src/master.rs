//! The time loop: the same calls in the same order with the same arguments as
//! `trailersim.master.Master.run`, so that the FMUs compute the same bits.
//!
//! * per component in declaration order: `fmi2Instantiate` (instance name = component
//!   name), the parameters (Reals, Integers, Booleans, one call each), `fmi2SetupExperiment`
//!   (no tolerance, the stop time);
//! * the signals' values at `t0` into their slots; `fmi2EnterInitializationMode` for all;
//!   the feed-through propagation (`init_passes` rounds over the Gauss–Seidel order: gather
//!   the inputs from the slots — 0.0 for a slot no FMU has written yet — set Reals, set
//!   Booleans, get Reals and Booleans); `fmi2ExitInitializationMode` for all; the same
//!   propagation once more; the first recorded row;
//! * step `n` at `t = t0 + n·h` (a product, never a running sum): Gauss–Seidel — per FMU in
//!   order gather, `fmi2SetReal`, `fmi2SetBoolean` only when a Boolean input changed,
//!   `fmi2DoStep(t, h, true)`, `fmi2GetReal`, `fmi2GetBoolean`; Jacobi — all gathers, then
//!   per FMU the same set, step and get (the Python master makes all sets, all steps, all gets:
//!   the same calls on each instance, and instances share nothing); then the table-driven
//!   signals at `t_{n+1}`; every `every` steps a recorded row; `stop_when` checked after the row;
//! * `fmi2Terminate` for all, `fmi2FreeInstance` (drop).
//!
//! A status Warning goes on (the FMU logged why); Discard, Error, Fatal stop the run with
//! [`Error::Fmu`] naming the component, the call, the time and the FMU's last message.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};

use crate::error::{Error, Result};
use crate::fmulog::RunLog;
use crate::plan::{Plan, RecordSlot};

/// What a run returns: the recorded samples (column-major), their names and units, timing.
#[derive(Clone, Debug, Default)]
pub struct RunResult {
    pub name: String,
    pub time: Vec<f64>,
    pub names: Vec<String>,
    pub units: Vec<String>,
    /// `columns[j][k]`: variable `names[j]` at `time[k]`.
    pub columns: Vec<Vec<f64>>,
    pub steps: usize,
    pub stopped_early: bool,
    /// Wall and thread-CPU time of the time loop alone, and of the whole run (load,
    /// instantiate, initialise, loop, terminate).
    pub loop_wall: f64,
    pub loop_cpu: f64,
    pub total_wall: f64,
    pub init_passes: usize,
    pub ordering: &'static str,
}

impl RunResult {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.columns[j].as_slice())
    }

    /// Simulated seconds per second of loop CPU time.
    pub fn rtf_cpu(&self) -> f64 {
        let span =
            self.time.last().copied().unwrap_or(0.0) - self.time.first().copied().unwrap_or(0.0);
        span / self.loop_cpu.max(1e-12)
    }
}

/// Thread CPU time [s].
pub fn thread_cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec out-pointer; CLOCK_THREAD_CPUTIME_ID exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// Print every FMU log message to stderr, `[component]`-prefixed (and loggingOn).
    pub echo_log: bool,
    /// Allow a progress bar (stderr, only on a terminal, only after 1 s).
    pub progress: bool,
}

fn status_of(e: &Fmi2Error) -> &'static str {
    match e {
        Fmi2Error::Discard => "Discard",
        Fmi2Error::Error => "Error",
        Fmi2Error::Fatal => "Fatal",
        Fmi2Error::TypesPlatformMismatch(_) => "Error",
    }
}

struct Ctx<'a> {
    plan: &'a Plan,
    log: &'a RunLog,
}

impl Ctx<'_> {
    /// The status of a call: OK and Warning go on, anything else stops the run.
    #[inline(always)]
    fn check(
        &self,
        k: usize,
        r: std::result::Result<Fmi2Res, Fmi2Error>,
        call: &'static str,
        t: f64,
    ) -> Result<()> {
        match r {
            Ok(_) => Ok(()),
            Err(e) => Err(self.failed(k, &e, call, t)),
        }
    }

    /// Kept out of line: the time loop inlines only the status test (≈ 3 % fewer
    /// instructions per system step, bench_native.py section 3).
    #[cold]
    #[inline(never)]
    fn failed(&self, k: usize, e: &Fmi2Error, call: &'static str, t: f64) -> Error {
        let name = &self.plan.comps[k].name;
        Error::Fmu {
            component: name.clone(),
            call,
            time: t,
            status: status_of(e),
            message: self.log.last(name),
        }
    }
}

struct Buffers {
    vals: Vec<f64>,
    bvals: Vec<i32>,
    inbuf: Vec<Vec<f64>>,
    binbuf: Vec<Vec<i32>>,
}

impl Buffers {
    #[inline]
    fn gather(&mut self, plan: &Plan, k: usize) {
        let c = &plan.comps[k];
        let buf = &mut self.inbuf[k];
        for (b, &s) in buf.iter_mut().zip(&c.in_src) {
            *b = self.vals[s];
        }
    }
}

#[inline(always)]
fn set_inputs(
    cx: &Ctx,
    inst: &mut InstanceCS,
    b: &mut Buffers,
    k: usize,
    t: f64,
    force_bool: bool,
) -> Result<()> {
    let c = &cx.plan.comps[k];
    if !c.in_vr.is_empty() {
        cx.check(k, inst.set_real(&c.in_vr, &b.inbuf[k]), "fmi2SetReal", t)?;
    }
    if !c.bin_vr.is_empty() {
        let bb = &mut b.binbuf[k];
        let changed = c
            .bin_src
            .iter()
            .zip(bb.iter())
            .any(|(&s, &v)| b.bvals[s] != v);
        if force_bool || changed {
            for (v, &s) in bb.iter_mut().zip(&c.bin_src) {
                *v = b.bvals[s];
            }
            cx.check(k, inst.set_boolean(&c.bin_vr, bb), "fmi2SetBoolean", t)?;
        }
    }
    Ok(())
}

#[inline(always)]
fn get_outputs(cx: &Ctx, inst: &mut InstanceCS, b: &mut Buffers, k: usize, t: f64) -> Result<()> {
    let c = &cx.plan.comps[k];
    if !c.out_vr.is_empty() {
        let out = &mut b.vals[c.out_off..c.out_off + c.out_vr.len()];
        cx.check(k, inst.get_real(&c.out_vr, out), "fmi2GetReal", t)?;
    }
    if !c.bout_vr.is_empty() {
        let out = &mut b.bvals[c.bout_off..c.bout_off + c.bout_vr.len()];
        cx.check(k, inst.get_boolean(&c.bout_vr, out), "fmi2GetBoolean", t)?;
    }
    Ok(())
}

/// Runs a plan once (on the calling thread, which owns the instances throughout).
pub fn execute(plan: &Plan, opts: Options) -> Result<RunResult> {
    let wall0 = Instant::now();
    let log = RunLog::start(opts.echo_log);
    let cx = Ctx { plan, log: &log };
    let (t0, h, n_steps, every) = (plan.t0, plan.h, plan.n_steps, plan.every);
    let nc = plan.comps.len();

    let mut insts: Vec<InstanceCS> = Vec::with_capacity(nc);
    for (k, c) in plan.comps.iter().enumerate() {
        let inst = c
            .fmu
            .import
            .instantiate_cs(&c.name, false, opts.echo_log)
            .map_err(|e| Error::Fmu {
                component: c.name.clone(),
                call: "fmi2Instantiate",
                time: t0,
                status: "Error",
                message: format!("{e} ({}): {}", c.fmu.path.display(), log.last(&c.name)),
            })?;
        insts.push(inst);
        let inst = &mut insts[k];
        if !c.p_real.0.is_empty() {
            cx.check(
                k,
                inst.set_real(&c.p_real.0, &c.p_real.1),
                "fmi2SetReal (parameters)",
                t0,
            )?;
        }
        if !c.p_int.0.is_empty() {
            cx.check(
                k,
                inst.set_integer(&c.p_int.0, &c.p_int.1),
                "fmi2SetInteger (parameters)",
                t0,
            )?;
        }
        if !c.p_bool.0.is_empty() {
            cx.check(
                k,
                inst.set_boolean(&c.p_bool.0, &c.p_bool.1),
                "fmi2SetBoolean (parameters)",
                t0,
            )?;
        }
        cx.check(
            k,
            inst.setup_experiment(None, t0, Some(plan.stop_time)),
            "fmi2SetupExperiment",
            t0,
        )?;
    }

    // the signals sampled on the grid t0 + n·h, n = 0..=n_steps (numpy.interp)
    let sig_cols: Vec<(usize, Vec<f64>)> = plan
        .signals
        .iter()
        .map(|(slot, s)| {
            let col = (0..=n_steps).map(|n| s.at(t0 + n as f64 * h)).collect();
            (*slot, col)
        })
        .collect();
    let mut b = Buffers {
        vals: vec![0.0; plan.n_slots.max(1)],
        bvals: vec![0; plan.n_bslots.max(1)],
        inbuf: plan
            .comps
            .iter()
            .map(|c| vec![0.0; c.in_vr.len()])
            .collect(),
        binbuf: plan.comps.iter().map(|c| vec![0; c.bin_vr.len()]).collect(),
    };
    for (slot, col) in &sig_cols {
        b.vals[*slot] = col[0];
    }
    let varying: Vec<&(usize, Vec<f64>)> = sig_cols
        .iter()
        .filter(|(_, col)| col.iter().any(|&v| v != col[0]))
        .collect();

    for (k, inst) in insts.iter_mut().enumerate() {
        cx.check(
            k,
            Common::enter_initialization_mode(inst),
            "fmi2EnterInitializationMode",
            t0,
        )?;
    }
    propagate(&cx, &mut insts, &mut b, t0)?;
    for (k, inst) in insts.iter_mut().enumerate() {
        cx.check(
            k,
            Common::exit_initialization_mode(inst),
            "fmi2ExitInitializationMode",
            t0,
        )?;
    }
    propagate(&cx, &mut insts, &mut b, t0)?;

    // recording
    let n_rec = n_steps / every + 2;
    let mut columns: Vec<Vec<f64>> = plan
        .record
        .iter()
        .map(|_| Vec::with_capacity(n_rec))
        .collect();
    let record_row = |b: &Buffers, columns: &mut Vec<Vec<f64>>| {
        for (col, (_, _, rs)) in columns.iter_mut().zip(&plan.record) {
            col.push(match rs {
                RecordSlot::Real(s) => b.vals[*s],
                RecordSlot::Bool(s) => b.bvals[*s] as i8 as f64,
            });
        }
    };
    record_row(&b, &mut columns);

    let bar_allowed = opts.progress && std::io::stderr().is_terminal();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let loop_wall0 = Instant::now();
    let cpu0 = thread_cpu();
    let mut n_done = n_steps;
    let mut stopped = false;
    let mut rows = 1usize;
    let mut to_record = every;
    let order = &plan.order;
    let clock = match plan.clock {
        crate::spec::Clock::Grid => None,
        c => Some(c.points(t0, h, n_steps)),
    };
    for n in 0..n_steps {
        let (t, h) = match (&clock, plan.clock) {
            (None, _) => (t0 + n as f64 * h, h),
            (Some(p), crate::spec::Clock::Libcosim) => (p[n], p[n + 1] - p[n]),
            (Some(p), _) => (p[n], h),
        };
        match plan.ordering {
            crate::spec::Ordering::GaussSeidel => {
                for &k in order {
                    b.gather(plan, k);
                    let inst = &mut insts[k];
                    set_inputs(&cx, inst, &mut b, k, t, false)?;
                    cx.check(k, inst.do_step(t, h, true), "fmi2DoStep", t)?;
                    get_outputs(&cx, inst, &mut b, k, t)?;
                }
            }
            crate::spec::Ordering::Jacobi => {
                // Every input is taken from the outputs at t before any FMU steps; then each
                // FMU is set, stepped and read in turn, as in Gauss–Seidel: the same calls on
                // each instance, with one FMU's code and data hot at a time. (With three passes
                // over all four FMUs, Jacobi ran ≈ 6 % slower than Gauss–Seidel at the same
                // instruction count: 886× against 943× real time, bench_native.py.)
                for &k in order {
                    b.gather(plan, k);
                }
                for &k in order {
                    let inst = &mut insts[k];
                    set_inputs(&cx, inst, &mut b, k, t, false)?;
                    cx.check(k, inst.do_step(t, h, true), "fmi2DoStep", t)?;
                    get_outputs(&cx, inst, &mut b, k, t)?;
                }
            }
        }
        for (slot, col) in &varying {
            b.vals[*slot] = col[n + 1];
        }
        // a countdown, not (n + 1) % every: no integer division in every step
        to_record -= 1;
        let on_grid = to_record == 0;
        if on_grid {
            to_record = every;
            record_row(&b, &mut columns);
            rows += 1;
        }
        if let Some((slot, level)) = plan.stop_when {
            if b.vals[slot] >= level {
                if !on_grid {
                    record_row(&b, &mut columns);
                    rows += 1;
                }
                n_done = n + 1;
                stopped = true;
                break;
            }
        }
        if bar_allowed && (n + 1) % 500 == 0 {
            match &bar {
                Some(p) => p.set_position((n + 1) as u64),
                None if loop_wall0.elapsed() > Duration::from_secs(1) => {
                    let p = indicatif::ProgressBar::new(n_steps as u64);
                    p.set_style(
                        indicatif::ProgressStyle::with_template(
                            "{msg} [{bar:30}] {pos}/{len} steps, {per_sec}, eta {eta}",
                        )
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                    );
                    p.set_message(format!("{} {}", plan.name, plan.ordering.name()));
                    p.set_position((n + 1) as u64);
                    bar = Some(p);
                }
                None => {}
            }
        }
    }
    let loop_cpu = thread_cpu() - cpu0;
    let loop_wall = loop_wall0.elapsed().as_secs_f64();
    if let Some(p) = bar {
        p.finish_and_clear();
    }
    for (k, inst) in insts.iter_mut().enumerate() {
        cx.check(
            k,
            Common::terminate(inst),
            "fmi2Terminate",
            t0 + n_done as f64 * h,
        )?;
    }
    drop(insts);

    // record times: t0 + n·h at every `every`-th point, plus the stop point
    let mut time: Vec<f64> = (0..=n_done)
        .step_by(every)
        .map(|n| t0 + n as f64 * h)
        .collect();
    if time.len() < rows {
        time.push(t0 + n_done as f64 * h);
    }
    time.truncate(rows);
    Ok(RunResult {
        name: plan.name.clone(),
        time,
        names: plan.record.iter().map(|r| r.0.clone()).collect(),
        units: plan.record.iter().map(|r| r.1.clone()).collect(),
        columns,
        steps: n_done,
        stopped_early: stopped,
        loop_wall,
        loop_cpu,
        total_wall: wall0.elapsed().as_secs_f64(),
        init_passes: plan.init_passes,
        ordering: plan.ordering.name(),
    })
}

/// `Master._propagate`: outputs → inputs in dependency order, `init_passes` rounds over the
/// Gauss–Seidel order (whatever the ordering), Booleans always set.
fn propagate(cx: &Ctx, insts: &mut [InstanceCS], b: &mut Buffers, t: f64) -> Result<()> {
    for _ in 0..cx.plan.init_passes {
        for &k in &cx.plan.order {
            b.gather(cx.plan, k);
            set_inputs(cx, &mut insts[k], b, k, t, true)?;
            get_outputs(cx, &mut insts[k], b, k, t)?;
        }
    }
    Ok(())
}
