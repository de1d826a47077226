//! Rust baselines: the work of one fmi2DoStep (and of one master cycle) done by calling the
//! physics and the `Model` implementation directly, as contenders to interleave with the
//! FMU's calls, so that the FMI layer's overhead shows as a ratio.

use std::hint::black_box;

use powered_trailer::fmi2::model::Model;
use powered_trailer::models::bound::{Bound, Physics};

use crate::description::{Held, Value};
use crate::stats::Contender;
use crate::H;

/// The direct Rust calls of one model.
pub struct BaselineSet<'a> {
    pub physics_name: &'static str,
    /// `[physics step_outputs, Model::do_step]`, beside fmi2DoStep.
    pub step: Vec<Contender<'a>>,
    /// The same two, beside a master's cycle (set + fmi2DoStep + get).
    pub cycle: Vec<Contender<'a>>,
}

/// The physics of one fmi2DoStep (the step and the outputs at its end, `Physics::step_outputs`,
/// which `Model::do_step` calls) behind a call that is never inlined: the baseline pays one
/// real call per step like the FMU does, and callgrind runs collect on `*_physics_step*`.
#[inline(never)]
fn bench_physics_step<P: Physics>(
    p: &P::Params,
    x: &P::State,
    u: &P::Inputs,
    t: f64,
    h: f64,
) -> P::State {
    let (x, y) = P::step_outputs(p, x, u, t, h)
        .unwrap_or_else(|e| panic!("{} physics step failed: {e}", P::info().model_identifier));
    black_box(y);
    x
}

#[inline(never)]
fn model_do_step<M: Model>(m: &mut M, t: f64, h: f64) {
    if let Err(e) = m.do_step(t, h) {
        panic!("Model::do_step failed: {e}");
    }
}

/// A model at the chosen inputs, initialised at t = 0, set through its own variable table.
fn fresh_model<M: Model>(inputs: &[Held]) -> M {
    let table = M::table();
    let mut m = M::new();
    for h in inputs {
        // By value reference, not position: retired variables leave holes (table::Slots).
        let vr = h.vr;
        let set_ok = match h.value {
            Value::Real(v) => table
                .real_column()
                .get(vr)
                .filter(|r| r.settable())
                .map(|r| r.set(&mut m, v)),
            Value::Integer(v) => table
                .integer_column()
                .get(vr)
                .filter(|r| r.settable())
                .map(|r| r.set(&mut m, v)),
            Value::Boolean(v) => table
                .boolean_column()
                .get(vr)
                .filter(|r| r.settable())
                .map(|r| r.set(&mut m, v)),
        };
        assert!(
            set_ok.is_some(),
            "{} has no setter in the table of {}",
            h.name,
            M::info().model_identifier
        );
    }
    m.initialize(0.0).expect("initialize");
    m
}

/// `n` physics steps from `x0` at (p, u); the last state.
#[inline(always)]
fn physics_run<P: Physics>(p: &P::Params, u: &P::Inputs, x0: &P::State, n: usize) -> P::State {
    let mut x = x0.clone();
    for k in 0..n {
        x = bench_physics_step::<P>(
            black_box(p),
            &x,
            black_box(u),
            black_box(k as f64 * H),
            black_box(H),
        );
    }
    x
}

/// `n` `Model::do_step` calls of a fresh model.
#[inline(always)]
fn model_run<M: Model>(inputs: &[Held], n: usize) {
    let mut m = fresh_model::<M>(inputs);
    for k in 0..n {
        model_do_step(&mut m, black_box(k as f64 * H), black_box(H));
    }
    black_box(&m);
}

/// A contender without preparation.
fn contender<'a>(
    label: String,
    only: &'static str,
    counted: &'static str,
    run: impl FnMut(usize) + 'a,
) -> Contender<'a> {
    Contender {
        label,
        only,
        counted,
        prepare: Box::new(|| {}),
        run: Box::new(run),
    }
}

/// The contenders of model `P`: the physics of a step and `Model::do_step`, beside fmi2DoStep
/// (`step`) and beside a master's cycle, set + fmi2DoStep + get (`cycle`: the step computes the
/// outputs a get then reads, so a cycle's physics is a step's). The physics ones start from the
/// parameters, inputs and state of [`fresh_model`], so they run the very operating point the
/// FMU runs; the model ones build their instance inside the timed sample (≈ 1 µs of ≈ 10 ms).
pub fn baselines<'a, P: Physics>(
    inputs: &'a [Held],
    physics_name: &'static str,
) -> BaselineSet<'a> {
    let Bound { p, u, x: x0, .. } = fresh_model::<Bound<P>>(inputs);
    let pair = |physics_only: &'static str, model_only: &'static str| {
        let (p, u, x0) = (p.clone(), u.clone(), x0.clone());
        vec![
            contender(
                format!("{physics_name} (the physics)"),
                physics_only,
                "*_physics_step*",
                move |n| {
                    black_box(physics_run::<P>(&p, &u, &x0, n));
                },
            ),
            contender(
                "Model::do_step (the layer's call into the model)".into(),
                model_only,
                "*model_do_step*",
                move |n| model_run::<Bound<P>>(inputs, n),
            ),
        ]
    };
    BaselineSet {
        physics_name,
        step: pair("physics-step", "model-step"),
        cycle: pair("physics-cycle", "model-cycle"),
    }
}
