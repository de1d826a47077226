//! The car FMU (modelIdentifier `car`): spec §1 bound to its variable table.

use super::bound::{bind, Work};
use crate::fmi2::model::ModelInfo;
use crate::physics::car::{self, CarInputs, CarOutputs, CarParams, CarState};

bind! {
    /// The car physics as the binding sees it; the FMU's model is [`Car`].
    CarPhysics, Car = car::{CarParams, CarInputs, CarState, CarOutputs};
    info: ModelInfo {
        model_identifier: "car",
        model_name: "PoweredTrailer.Car",
        description: "Small car towing the trailer: linear bicycle model (3 DOF + pose) with a limited driver/powertrain \
                      speed loop and the hitch force at its ball (spec §1)",
        default_step: 1e-3,
        default_stop_time: 10.0,
        spec_sections: &["1", "8.2"],
    };
    fn step_outputs(p, x, u, _t, h) {
        car::step_outputs(p, x, u, h)
    }
    fn work(p, _x, _t, h) {
        Work::sub_steps("h_int", p.h_int, h)
    }
}
