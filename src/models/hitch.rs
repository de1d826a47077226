//! The hitch + controller FMU (modelIdentifier `hitch`): spec §4 bound to its table.

use super::bound::{bind, Work};
use crate::fmi2::model::ModelInfo;
use crate::physics::hitch::{self, HitchInputs, HitchOutputs, HitchParams, HitchState};

bind! {
    /// The hitch physics as the binding sees it; the FMU's model is [`Hitch`].
    HitchPhysics, Hitch = hitch::{HitchParams, HitchInputs, HitchState, HitchOutputs};
    info: ModelInfo {
        model_identifier: "hitch",
        model_name: "PoweredTrailer.HitchController",
        description: "Load-sensing hitch (2-D spring-damper, load cell) and the trailer's force controller \
                      (off, P, PI, PID, PI + road-load feed-forward) asking the drive for a wheel torque (spec §4)",
        default_step: 1e-3,
        default_stop_time: 10.0,
        spec_sections: &["4"],
    };
    fn step_outputs(p, x, u, t, h) {
        hitch::step_outputs(p, x, u, t, h)
    }
    /// One controller sample every T_s from the next due one (`t_start + samples·T_s`, or
    /// `t` before the first sample) to `t + h`.
    fn work(p, x, t, h) {
        let next = if x.samples == 0 {
            t
        } else {
            x.t_start + x.samples as f64 * p.t_s
        };
        Some(Work {
            // (negative when the next sample lies beyond t + h; NaN, refused, for a NaN T_s)
            substeps: (t + h - next) / p.t_s + 1.0,
            parameter: "T_s",
            length: p.t_s,
        })
    }
}
