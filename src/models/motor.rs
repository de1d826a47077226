//! The drive-motor FMU (modelIdentifier `motor`): spec §3 bound to its variable table.

use super::bound::{Bound, Physics, Work};
use crate::fmi2::model::ModelInfo;
use crate::fmi2::table::Table;
use crate::physics::motor::{self, MotorInputs, MotorOutputs, MotorParams, MotorState};
use crate::physics::{NonFinite, ParamError};

/// The motor physics as the binding sees it; the FMU's model is [`Motor`].
#[derive(Debug, Clone)]
pub struct MotorPhysics;

pub type Motor = Bound<MotorPhysics>;

static INFO: ModelInfo = ModelInfo {
    model_identifier: "motor",
    model_name: "PoweredTrailer.DriveMotor",
    description: "DC drive motor of the powered trailer: current-controlled two-quadrant chopper, \
                  reduction gear to the trailer's front wheel, battery energy and SOC (spec §3)",
    default_step: 1e-3,
    default_stop_time: 10.0,
    spec_sections: &["3"],
};

static TABLE: Table<Motor> = Table::declared::<MotorParams>();

impl Physics for MotorPhysics {
    type Params = MotorParams;
    type Inputs = MotorInputs;
    type State = MotorState;
    type Outputs = MotorOutputs;

    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn table() -> &'static Table<Motor> {
        &TABLE
    }
    fn validate(p: &MotorParams) -> Result<(), ParamError> {
        p.validate()
    }
    fn initial(p: &MotorParams) -> MotorState {
        MotorState::initial(p)
    }
    fn step(
        p: &MotorParams,
        x: &MotorState,
        u: &MotorInputs,
        _t: f64,
        h: f64,
    ) -> Result<MotorState, NonFinite> {
        motor::step(p, x, u, h)
    }
    fn outputs(p: &MotorParams, x: &MotorState, u: &MotorInputs) -> MotorOutputs {
        motor::outputs(p, x, u)
    }
    fn step_outputs(
        p: &MotorParams,
        x: &MotorState,
        u: &MotorInputs,
        _t: f64,
        h: f64,
    ) -> Result<(MotorState, MotorOutputs), NonFinite> {
        motor::step_outputs(p, x, u, h)
    }
    /// The armature current is integrated in closed form: one piece per step, whatever h.
    fn work(_p: &MotorParams, _x: &MotorState, _t: f64, _h: f64) -> Option<Work> {
        None
    }
}
