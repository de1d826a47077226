//! The drive-motor FMU (modelIdentifier `motor`): spec §3 bound to its variable table.

use super::bound::bind;
use crate::fmi2::model::ModelInfo;
use crate::physics::motor::{self, MotorInputs, MotorOutputs, MotorParams, MotorState};

bind! {
    /// The motor physics as the binding sees it; the FMU's model is [`Motor`].
    MotorPhysics, Motor = motor::{MotorParams, MotorInputs, MotorState, MotorOutputs};
    info: ModelInfo {
        model_identifier: "motor",
        model_name: "PoweredTrailer.DriveMotor",
        description: "DC drive motor of the powered trailer: current-controlled two-quadrant chopper, \
                      reduction gear to the trailer's front wheel, battery energy and SOC (spec §3)",
        default_step: 1e-3,
        default_stop_time: 10.0,
        spec_sections: &["3"],
    };
    fn step_outputs(p, x, u, _t, h) {
        motor::step_outputs(p, x, u, h)
    }
    /// The armature current is integrated in closed form: one piece per step, whatever h.
    fn work(_p, _x, _t, _h) {
        None
    }
}
