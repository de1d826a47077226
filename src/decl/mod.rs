//! One declaration per variable (spec §5's interface, the parameter tables of §1–§4).
//!
//! A model declares each of its parameters, inputs and outputs once, with the [`declare!`]
//! macro: field, type, FMI name, unit, display unit, default, bounds, plausible range and
//! description. From that one place come
//!
//! * the physics' `*Params`, `*Inputs` and `*Outputs` structs and their `Default`;
//! * `*Params::check_declared`, the bounds check that the physics' `validate` calls first
//!   (genuine cross-parameter rules stay explicit code there);
//! * the variable rows ([`Var`]) the export layer turns into its table, `modelDescription.xml`,
//!   the FMU's HTML documentation and `docs/parameters.md`.
//!
//! This module is vocabulary only: it knows neither an equation nor the FMI standard. The
//! physics uses it to declare its quantities; `fmi2` reads the rows. Value references are
//! derived: the position of a variable among those of its type, in declaration order, so a
//! new variable is appended at the end (`tests/value_references.rs` fails if one moves).
//!
//! [`declare!`]: crate::declare

use std::fmt;
use std::marker::PhantomData;

mod declare;

/// What a variable is to the model (spec §5). Booleans and Integers are discrete.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Fixed for a run: set before the run starts.
    Parameter,
    /// Set by the environment, held over a step; continuous for Reals.
    Input,
    /// Computed by the model, continuous for Reals.
    Output,
    /// Computed by the model at samples and held between them.
    DiscreteOutput,
}

impl Kind {
    /// Whether the variable carries a start value (parameters and inputs).
    pub fn has_start(self) -> bool {
        matches!(self, Kind::Parameter | Kind::Input)
    }

    pub fn is_output(self) -> bool {
        matches!(self, Kind::Output | Kind::DiscreteOutput)
    }
}

/// Names of the variables an output depends on: its direct feed-through (inputs it follows
/// at a communication point, empty: a function of the state only) or, for `init`, the
/// parameters it follows in Initialization Mode.
pub type Dependencies = &'static [&'static str];

/// Metadata shared by every variable type.
#[derive(Debug, Clone, Copy)]
pub struct Meta {
    /// The value reference: position among the variables of its type, in declaration order.
    pub vr: u32,
    pub name: &'static str,
    pub kind: Kind,
    pub description: &'static str,
    /// Direct feed-through: the inputs the output follows at a communication point.
    pub depends_on: Dependencies,
    /// The parameters the output follows in Initialization Mode (with `depends_on`, its
    /// dependencies there: the initial state is a function of the parameters alone).
    pub init_depends_on: Dependencies,
}

/// The optional part of a declaration, `{ key: value, … }` in [`declare!`](crate::declare).
#[derive(Debug, Clone, Copy)]
pub struct Opts<T> {
    /// Smallest accepted value (inclusive, as FMI's `min`).
    pub min: Option<T>,
    /// Largest accepted value (inclusive, as FMI's `max`).
    pub max: Option<T>,
    /// The unit people read it in (a display unit of the unit, see `fmi2::units`).
    pub display: Option<&'static str>,
    /// The range a sensible run stays in; outside it a user is warned, not refused.
    pub plausible: Option<(T, T)>,
    pub depends: Dependencies,
    pub init: Dependencies,
}

impl<T> Opts<T> {
    pub const NONE: Self = Opts {
        min: None,
        max: None,
        display: None,
        plausible: None,
        depends: &[],
        init: &[],
    };
}

/// A declared variable of type `T` (f64, i32 or bool), read from and written into the
/// holder `H` of a model's parameters, inputs and outputs (see [`Parts`]).
pub struct Var<H, T> {
    pub meta: Meta,
    /// A unit of `fmi2::units::UNITS` ("1" for dimensionless, "rad" for angles); "" for
    /// Integers and Booleans.
    pub unit: &'static str,
    pub display_unit: Option<&'static str>,
    pub min: Option<T>,
    pub max: Option<T>,
    /// `min` and `max` with an absent bound as the type's finite extreme ([`Value::LOWEST`],
    /// [`Value::HIGHEST`]): `range.0 <= v <= range.1` is the whole test of an acceptable
    /// value, two comparisons that NaN and ±∞ fail too.
    pub range: (T, T),
    pub plausible: Option<(T, T)>,
    /// The byte offset of the variable's field in `H`. Read and written through it instead of
    /// through accessor functions: a plain load or store in fmi2Get/Set instead of an indirect
    /// call (7577 → 7131 instructions per system step, 6 %, bench_native.py section 3).
    at: usize,
    holder: PhantomData<fn(&H) -> T>,
}

impl<H, T: Value> Var<H, T> {
    /// A row of [`declare!`](crate::declare).
    ///
    /// # Safety
    /// `at` is the byte offset in `H` of a field of type `T` (declare! takes both from the
    /// same row: `Parts`' offset of the part plus `offset_of!` of the field in it).
    #[allow(clippy::too_many_arguments)]
    pub const unsafe fn new(
        vr: u32,
        name: &'static str,
        kind: Kind,
        unit: &'static str,
        description: &'static str,
        o: Opts<T>,
        at: usize,
    ) -> Self {
        Var {
            meta: Meta {
                vr,
                name,
                kind,
                description,
                depends_on: o.depends,
                init_depends_on: o.init,
            },
            unit,
            display_unit: o.display,
            min: o.min,
            max: o.max,
            range: (
                match o.min {
                    Some(min) => min,
                    None => T::LOWEST,
                },
                match o.max {
                    Some(max) => max,
                    None => T::HIGHEST,
                },
            ),
            plausible: o.plausible,
            at,
            holder: PhantomData,
        }
    }
}

impl<H, T: Copy> Var<H, T> {
    /// The variable's value in `h`.
    #[inline(always)]
    pub fn get(&self, h: &H) -> T {
        // SAFETY: `at` is the offset of a `T` field inside `H` (`Var::new`).
        unsafe { (h as *const H).cast::<u8>().add(self.at).cast::<T>().read() }
    }

    /// Whether the variable has a value to set: parameters and inputs, not outputs.
    pub fn settable(&self) -> bool {
        self.meta.kind.has_start()
    }

    /// Sets the variable in `h` (a parameter or an input: outputs are computed, and the FMI
    /// layer never sets them).
    #[inline(always)]
    pub fn set(&self, h: &mut H, v: T) {
        debug_assert!(self.settable(), "{} is an output", self.meta.name);
        // SAFETY: as in `get`; `h` is borrowed mutably.
        unsafe { (h as *mut H).cast::<u8>().add(self.at).cast::<T>().write(v) }
    }
}

/// Whatever holds a model's parameters, inputs and outputs (the FMU instance does); the
/// declared rows read and write their fields at these offsets.
///
/// # Safety
/// `PARAMS_AT`, `INPUTS_AT` and `OUTPUTS_AT` are the byte offsets (`offset_of!`) in `Self`
/// of a field of type `Params`, `Inputs` and `Outputs`.
pub unsafe trait Parts {
    type Params;
    type Inputs;
    type Outputs;
    const PARAMS_AT: usize;
    const INPUTS_AT: usize;
    const OUTPUTS_AT: usize;
}

/// The declared variables of a model, by type, in declaration order; implemented by
/// [`declare!`](crate::declare) on the model's parameter struct.
pub trait Declared<H: 'static> {
    const REALS: &'static [Var<H, f64>];
    const INTEGERS: &'static [Var<H, i32>];
    const BOOLEANS: &'static [Var<H, bool>];
}

/// A parameter value that is physically impossible, named as the declaration names it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    pub name: &'static str,
    pub reason: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "parameter {} {}", self.name, self.reason)
    }
}

impl std::error::Error for ParamError {}

/// Checks `ok` (and that `value` is finite) and names the parameter when it fails.
pub fn require(name: &'static str, value: f64, ok: bool, what: &str) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError {
            name,
            reason: format!("= {} is invalid: must be {what}", crate::num::Num(value)),
        })
    }
}

/// A value type a declaration can hold, with the check its declared bounds imply.
pub trait Value: Copy + fmt::Display + PartialOrd {
    /// The smallest and the largest finite value of the type.
    const LOWEST: Self;
    const HIGHEST: Self;
    fn is_finite_value(self) -> bool;
    fn as_f64(self) -> f64;
}

impl Value for f64 {
    const LOWEST: f64 = -f64::MAX;
    const HIGHEST: f64 = f64::MAX;
    fn is_finite_value(self) -> bool {
        self.is_finite()
    }
    fn as_f64(self) -> f64 {
        self
    }
}

impl Value for i32 {
    const LOWEST: i32 = i32::MIN;
    const HIGHEST: i32 = i32::MAX;
    fn is_finite_value(self) -> bool {
        true
    }
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Value for bool {
    const LOWEST: bool = false;
    const HIGHEST: bool = true;
    fn is_finite_value(self) -> bool {
        true
    }
    fn as_f64(self) -> f64 {
        f64::from(u8::from(self))
    }
}

/// The declared range of `o` in words: ">= 0", "in [1e-6, 0.01]", "finite".
pub fn range_text<T: Value>(o: &Opts<T>) -> String {
    match (o.min, o.max) {
        (Some(lo), Some(hi)) => format!("in [{lo}, {hi}]"),
        (Some(lo), None) => format!(">= {lo}"),
        (None, Some(hi)) => format!("<= {hi}"),
        (None, None) => "finite".to_string(),
    }
}

/// The declared bounds of a parameter, checked: finite and within `o`'s range.
pub fn check<T: Value>(name: &'static str, value: T, o: &Opts<T>) -> Result<(), ParamError> {
    let above = o.min.map_or(true, |lo| value >= lo);
    let below = o.max.map_or(true, |hi| value <= hi);
    if value.is_finite_value() && above && below {
        Ok(())
    } else {
        Err(ParamError {
            name,
            reason: format!(
                "= {} is invalid: must be {}",
                crate::num::Num(value.as_f64()),
                range_text(o)
            ),
        })
    }
}
