//! One module per FMU: the variable table binding a physics model to the export layer.
//! [`ALL`] lists them for the packaging tool and the tests.

use crate::fmi2::{description, documentation, model::Model, model::ModelInfo};

pub mod bound;
pub mod car;
pub mod hitch;
pub mod motor;
pub mod trailer;

/// One FMU of the project, as the packaging tool needs it.
pub struct Entry {
    pub info: fn() -> &'static ModelInfo,
    /// The Cargo package of its cdylib crate.
    pub package: &'static str,
    pub model_description_xml: fn() -> String,
    pub documentation_html: fn() -> String,
    pub check_table: fn() -> Result<(), String>,
}

const fn entry<M: Model>(package: &'static str) -> Entry {
    Entry {
        info: M::info,
        package,
        model_description_xml: description::model_description_xml::<M>,
        documentation_html: documentation::index_html::<M>,
        check_table: || M::table().check(),
    }
}

pub const ALL: &[Entry] = &[
    entry::<car::Car>("fmu-car"),
    entry::<trailer::Trailer>("fmu-trailer"),
    entry::<motor::Motor>("fmu-motor"),
    entry::<hitch::Hitch>("fmu-hitch"),
];
