//! Physics of the powered trailer (`docs/spec/equations.md`, cited as `spec §N`): plain Rust, no FMI.
//!
//! Every model follows one shape so that its variable table can bind it:
//! `*Params` (Default = the design's defaults, `validate()`), `*Inputs`, `*State`
//! (`initial(&params)`), `*Outputs`, a pure `step(&params, &state, &inputs, h)` that
//! returns the next state or an error (the caller's state is untouched),
//! `outputs(&params, &state, &inputs)`, and `step_outputs`, the two in one call with what they
//! share computed once (the FMU's fmi2DoStep calls it; each model's tests hold it to the pair
//! bit for bit).

use std::fmt;

pub use crate::decl::{require, ParamError};

/// A step whose result is not finite; `what` names the first offending quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite {
    pub what: &'static str,
}

impl fmt::Display for NonFinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the step would make {} non-finite", self.what)
    }
}

impl std::error::Error for NonFinite {}

/// Checks that every `(name, value)` pair is finite.
pub fn finite(values: &[(&'static str, f64)]) -> Result<(), NonFinite> {
    match values.iter().find(|(_, v)| !v.is_finite()) {
        Some((what, _)) => Err(NonFinite { what }),
        None => Ok(()),
    }
}

pub const G: f64 = 9.81;

pub mod car;
pub mod hitch;
pub mod motor;
pub mod planar;
pub mod solver;
pub mod trailer;
