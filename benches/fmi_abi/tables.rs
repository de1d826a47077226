//! The per-model knowledge of the benchmark, by model identifier: doStep targets, realistic
//! operating points and the Rust baselines. A new FMU is benchmarked without an entry here
//! (inputs at their start values, no target, no baseline ratio).

use powered_trailer::models::{
    car::CarPhysics, hitch::HitchPhysics, motor::MotorPhysics, trailer::TrailerPhysics,
};

use crate::baselines::{baselines, BaselineSet};
use crate::description::{Held, Value};

/// Target cost of one fmi2DoStep (median), ns.
pub const TARGETS_NS: &[(&str, f64)] = &[
    ("motor", 100.0),
    ("car", 150.0),
    ("trailer", 150.0),
    ("hitch", 60.0),
];

/// Realistic operating points, by model identifier and variable name. Inputs not listed here
/// keep the start value of modelDescription.xml; a model without an entry runs entirely at its
/// start values (add a line when a new FMU lands).
pub const REALISTIC_INPUTS: &[(&str, &[(&str, Value)])] = &[
    (
        "car",
        // Driving away towards 25 m/s on a slight steer, pulling a trailer (250 N back).
        &[
            ("delta", Value::Real(0.02)),
            ("v_ref", Value::Real(25.0)),
            ("F_hitch_x", Value::Real(-250.0)),
            ("F_hitch_y", Value::Real(10.0)),
        ],
    ),
    (
        "trailer",
        // Driven and pulled on a slight drawbar angle.
        &[
            ("tau_wheel", Value::Real(50.0)),
            ("F_hitch_x", Value::Real(250.0)),
            ("F_hitch_y", Value::Real(-10.0)),
            ("delta_t", Value::Real(0.02)),
        ],
    ),
    (
        "motor",
        // A driving operating point: 300 N·m at the wheel, 100 rad/s (19 m/s), clutch closed.
        &[
            ("tau_cmd", Value::Real(300.0)),
            ("omega_wheel", Value::Real(100.0)),
            ("enable", Value::Boolean(true)),
        ],
    ),
    (
        "hitch",
        // Towing at 20 m/s on a gentle curve (headings 0.05 / 0.04 rad), the hitch stretched by
        // 2 mm (≈ 400 N pull), drive limits of a motor near that speed. Held open loop, the
        // controller (default mode 4, PI + feed-forward) saturates at tau_available after a
        // few samples, which is the steady "full assist" path.
        &[
            ("car_hitch_x", Value::Real(100.002)),
            ("car_hitch_y", Value::Real(5.0001)),
            ("car_hitch_vx", Value::Real(19.975)),
            ("car_hitch_vy", Value::Real(0.9996)),
            ("tongue_x", Value::Real(100.0)),
            ("tongue_y", Value::Real(5.0)),
            ("tongue_vx", Value::Real(19.975)),
            ("tongue_vy", Value::Real(0.9996)),
            ("psi_car", Value::Real(0.05)),
            ("psi_trailer", Value::Real(0.04)),
            ("omega_wheel", Value::Real(105.0)),
            ("tau_available", Value::Real(500.0)),
            ("tau_regen_available", Value::Real(400.0)),
            ("F_drive_max", Value::Real(5000.0)),
            ("F_ref", Value::Real(0.0)),
        ],
    ),
];

/// The Rust baselines, by model identifier (one line per FMU).
pub fn rust_baselines<'a>(id: &str, inputs: &'a [Held]) -> Option<BaselineSet<'a>> {
    match id {
        "car" => Some(baselines::<CarPhysics>(
            inputs,
            "physics::car::step_outputs",
        )),
        "trailer" => Some(baselines::<TrailerPhysics>(
            inputs,
            "physics::trailer::step",
        )),
        "motor" => Some(baselines::<MotorPhysics>(
            inputs,
            "physics::motor::step_outputs",
        )),
        "hitch" => Some(baselines::<HitchPhysics>(
            inputs,
            "physics::hitch::step_outputs",
        )),
        _ => None,
    }
}
