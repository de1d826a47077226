//! The trailer FMU (modelIdentifier `trailer`): spec §2 bound to its variable table.

use super::bound::{bind, Work};
use crate::fmi2::model::ModelInfo;
use crate::physics::trailer::{self, TrailerInputs, TrailerOutputs, TrailerParams, TrailerState};

bind! {
    /// The trailer physics as the binding sees it; the FMU's model is [`Trailer`].
    TrailerPhysics, Trailer = trailer::{TrailerParams, TrailerInputs, TrailerState, TrailerOutputs};
    info: ModelInfo {
        model_identifier: "trailer",
        model_name: "PoweredTrailer.Trailer",
        description: "Three-wheel trailer with a single steered and driven front wheel (3 DOF + pose): load transfer onto \
                      the drive wheel, traction limit, drawbar steering, rotating drive inertia (spec §2)",
        default_step: 1e-3,
        default_stop_time: 10.0,
        spec_sections: &["2", "1.1"],
    };
    fn step_outputs(p, x, u, _t, h) {
        trailer::step_outputs(p, x, u, h)
    }
    fn work(p, _x, _t, h) {
        Work::sub_steps("h_int", p.h_int, h)
    }
}
