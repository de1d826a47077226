//! The layer's own behaviour on a toy model whose step can be made to fail: the paths a
//! healthy physics model never takes through the ABI (fmi2Discard, recovery from it).

use serde::{Deserialize, Serialize};

use super::ffi::Status;
use super::instance::{Core, Instance};
use super::logger::Logger;
use super::model::{Model, ModelInfo};
use super::snapshot;
use super::states::State;
use super::table::{Kind, RealVar, Table};
use crate::decl::Opts;

/// x' = a·x; the step is refused when it would overflow.
#[derive(Clone, Serialize, Deserialize)]
struct Growth {
    a: f64,
    x: f64,
    y: f64,
}

static INFO: ModelInfo = ModelInfo {
    model_identifier: "growth",
    model_name: "Growth",
    description: "x' = a x",
    default_step: 1e-3,
    default_stop_time: 1.0,
    spec_sections: &[],
};

/// Growth's rows: the input `a` (with `a_opts`) at value reference 0, the output `y` at `y_vr`.
const fn growth_rows(a_opts: Opts<f64>, y_vr: u32) -> [RealVar<Growth>; 2] {
    // SAFETY: the offsets of Growth's f64 fields a and y.
    unsafe {
        [
            RealVar::new(
                0,
                "a",
                Kind::Input,
                "1/s",
                "growth rate",
                a_opts,
                std::mem::offset_of!(Growth, a),
            ),
            RealVar::new(
                y_vr,
                "y",
                Kind::Output,
                "1",
                "x",
                Opts::NONE,
                std::mem::offset_of!(Growth, y),
            ),
        ]
    }
}

static REALS: &[RealVar<Growth>] = &growth_rows(Opts::NONE, 1);
static TABLE: Table<Growth> = Table::new(REALS, &[], &[]);

impl Model for Growth {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn table() -> &'static Table<Self> {
        &TABLE
    }
    fn new() -> Self {
        Growth {
            a: 1.0,
            x: 1.0,
            y: 1.0,
        }
    }
    fn initialize(&mut self, _: f64) -> Result<(), String> {
        self.x = 1.0;
        Ok(())
    }
    fn do_step(&mut self, _: f64, h: f64) -> Result<(), String> {
        let x = self.x * (self.a * h).exp();
        if !x.is_finite() {
            return Err("x would overflow".into());
        }
        self.x = x;
        self.y = x;
        Ok(())
    }
    fn update_outputs(&mut self) -> Result<(), String> {
        self.y = self.x;
        Ok(())
    }
}

fn started() -> Instance<Growth> {
    let mut inst = Instance::<Growth>::new(
        Logger::new(None, std::ptr::null_mut(), "t", false),
        "{guid}",
    );
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst
}

fn y(inst: &mut Instance<Growth>) -> f64 {
    let mut out = [0.0];
    inst.get(TABLE.real_column(), &[1], &mut out, |v| v)
        .unwrap();
    out[0]
}

#[test]
fn a_non_finite_step_is_discarded_and_recoverable_from_a_saved_state() {
    let mut inst = started();
    inst.do_step(0.0, 0.5).unwrap();
    let saved: Core<Growth> = inst.core.clone();
    let blob = snapshot::serialize("{guid}", &inst.core);
    let before = y(&mut inst);

    inst.set(TABLE.real_column(), &[0], &[1e308], Ok).unwrap();
    let fail = inst.do_step(0.5, 0.5).unwrap_err();
    assert_eq!(fail.status, Status::Discard);
    assert!(
        fail.message.contains("x would overflow"),
        "{}",
        fail.message
    );
    assert_eq!(inst.core.state, State::StepFailed);
    assert!(
        inst.terminated_status(),
        "fmi2Terminated is true after a discard"
    );
    assert_eq!(
        inst.time(),
        0.5,
        "fmi2LastSuccessfulTime is the step's start"
    );
    assert_eq!(
        y(&mut inst).to_bits(),
        before.to_bits(),
        "the failed step committed nothing"
    );
    assert!(
        inst.do_step(0.5, 0.5).is_err(),
        "no stepping on after a discard"
    );

    inst.restore(saved).unwrap();
    assert_eq!(inst.core.state, State::StepComplete);
    inst.do_step(0.5, 0.5).unwrap();
    let via_memory = y(&mut inst);

    let mut other = started();
    other
        .restore(snapshot::deserialize::<Growth>("{guid}", &blob).unwrap())
        .unwrap();
    other.do_step(0.5, 0.5).unwrap();
    assert_eq!(via_memory.to_bits(), y(&mut other).to_bits());
    assert!((via_memory - 1.0f64.exp()).abs() < 1e-15);
}

#[test]
fn a_refused_set_sets_nothing() {
    let mut inst = started();
    let fail = inst
        .set(TABLE.real_column(), &[0, 1], &[2.0, 3.0], Ok)
        .unwrap_err();
    assert!(
        fail.message.contains("y (vr 1)") && fail.message.contains("output"),
        "{}",
        fail.message
    );
    inst.do_step(0.0, 1.0).unwrap();
    assert!((y(&mut inst) - 1.0f64.exp()).abs() < 1e-15, "a stayed 1");
}

#[test]
fn stop_time_is_enforced_with_tolerance() {
    let mut inst = Instance::<Growth>::new(
        Logger::new(None, std::ptr::null_mut(), "t", false),
        "{guid}",
    );
    inst.setup_experiment(None, 0.0, Some(0.3)).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let mut t = 0.0;
    for _ in 0..3 {
        inst.do_step(t, 0.1).unwrap();
        t += 0.1; // 0.30000000000000004 after three steps: still on the grid.
    }
    let fail = inst.do_step(t, 0.1).unwrap_err();
    assert!(fail.message.contains("beyond stopTime"), "{}", fail.message);
}

#[test]
fn serialised_states_of_another_model_are_refused() {
    let inst = started();
    let blob = snapshot::serialize("{guid}", &inst.core);
    let err = snapshot::deserialize::<Growth>("{other}", &blob)
        .err()
        .unwrap();
    assert!(err.contains("another version"), "{err}");
}

/// The rows of `TABLE` with a retired variable's hole at value reference 1.
static HOLED_REALS: &[RealVar<Growth>] = &growth_rows(
    Opts {
        min: Some(-10.0),
        max: Some(10.0),
        ..Opts::NONE
    },
    2,
);
static HOLED: Table<Growth> = Table::new(HOLED_REALS, &[], &[]);

#[test]
fn value_references_index_their_rows_past_a_hole() {
    let mut inst = started();
    let col = HOLED.real_column();
    let mut out = [0.0; 2];
    inst.get(col, &[2, 0], &mut out, |v| v).unwrap();
    assert_eq!(out, [1.0, 1.0], "y (vr 2, row 1) and a (vr 0, row 0)");
    for vr in [1, 3, 255, 256, 65535, u32::MAX] {
        let fail = inst.get(col, &[vr], &mut out[..1], |v| v).unwrap_err();
        assert!(
            fail.message
                .contains(&format!("unknown value reference {vr} ")),
            "{}",
            fail.message
        );
        let fail = inst.set(col, &[0, vr], &[2.0, 2.0], Ok).unwrap_err();
        assert!(
            fail.message
                .contains(&format!("unknown value reference {vr} ")),
            "{}",
            fail.message
        );
    }
    inst.set(col, &[0], &[2.0], Ok).unwrap();
    inst.get(col, &[0], &mut out[..1], |v| v).unwrap();
    assert_eq!(out[0], 2.0);
}

#[test]
fn the_fast_range_test_agrees_with_the_reasons() {
    use super::instance::Access;
    let bounded = &HOLED_REALS[0];
    let open = &HOLED_REALS[1];
    let values = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        -f64::MAX,
        -10.0,
        10.0,
        f64::from_bits(10f64.to_bits() + 1),
        -f64::from_bits(10f64.to_bits() + 1),
        0.0,
        -0.0,
        5e-324,
    ];
    for v in values {
        for var in [bounded, open] {
            let why = var.reject(v);
            assert_eq!(
                var.admits(v),
                why.is_none(),
                "{} = {v}: {why:?}",
                var.meta.name
            );
        }
    }
    assert!(!open.admits(f64::NAN) && !open.admits(f64::INFINITY));
    assert!(open.admits(f64::MAX) && open.admits(-f64::MAX));
    let msg = |v: f64| bounded.reject(v).unwrap();
    assert!(msg(f64::NAN).contains("not finite"), "{}", msg(f64::NAN));
    assert!(msg(-11.0).contains("below min = -10"), "{}", msg(-11.0));
    assert!(msg(11.0).contains("above max = 10"), "{}", msg(11.0));
    assert!(msg(f64::INFINITY).contains("not finite"));
}

#[test]
fn a_refused_value_anywhere_in_the_list_sets_nothing() {
    let mut inst = started();
    let col = HOLED.real_column();
    for bad in [f64::NAN, 11.0, -f64::INFINITY] {
        let fail = inst.set(col, &[0, 0], &[3.0, bad], Ok).unwrap_err();
        assert!(
            fail.message.contains("a (vr 0) refused") && fail.message.contains("nothing was set"),
            "{}",
            fail.message
        );
    }
    let mut out = [0.0];
    inst.get(col, &[0], &mut out, |v| v).unwrap();
    assert_eq!(out[0], 1.0, "a kept its start value");
}
