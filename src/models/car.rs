//! The car FMU (modelIdentifier `car`): spec §1 bound to its variable table.

use super::bound::{Bound, Physics, Work};
use crate::fmi2::model::ModelInfo;
use crate::fmi2::table::Table;
use crate::physics::car::{self, CarInputs, CarOutputs, CarParams, CarState};
use crate::physics::{NonFinite, ParamError};

/// The car physics as the binding sees it; the FMU's model is [`Car`].
#[derive(Debug, Clone)]
pub struct CarPhysics;

pub type Car = Bound<CarPhysics>;

static INFO: ModelInfo = ModelInfo {
    model_identifier: "car",
    model_name: "PoweredTrailer.Car",
    description: "Small car towing the trailer: linear bicycle model (3 DOF + pose) with a limited driver/powertrain \
                  speed loop and the hitch force at its ball (spec §1)",
    default_step: 1e-3,
    default_stop_time: 10.0,
    spec_sections: &["1", "8.2"],
};

static TABLE: Table<Car> = Table::declared::<CarParams>();

impl Physics for CarPhysics {
    type Params = CarParams;
    type Inputs = CarInputs;
    type State = CarState;
    type Outputs = CarOutputs;

    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn table() -> &'static Table<Car> {
        &TABLE
    }
    fn validate(p: &CarParams) -> Result<(), ParamError> {
        p.validate()
    }
    fn initial(p: &CarParams) -> CarState {
        CarState::initial(p)
    }
    fn step(
        p: &CarParams,
        x: &CarState,
        u: &CarInputs,
        _t: f64,
        h: f64,
    ) -> Result<CarState, NonFinite> {
        car::step(p, x, u, h)
    }
    fn outputs(p: &CarParams, x: &CarState, u: &CarInputs) -> CarOutputs {
        car::outputs(p, x, u)
    }
    fn work(p: &CarParams, _x: &CarState, _t: f64, h: f64) -> Option<Work> {
        Some(Work {
            substeps: h / p.h_int,
            parameter: "h_int",
            length: p.h_int,
        })
    }
}
