//! Every FMU of the project is the same binding: parameters `p`, inputs `u`, state `x`,
//! outputs `y` of a physics model of the shape `physics/mod.rs` describes. [`Bound`] is that
//! binding once; a model file only says, in one [`bind!`] call, its `ModelInfo` and the two
//! things the FMUs differ in (how its step is called, how much work a step takes): the rest
//! of its [`Physics`] and its variable table come from the physics module's shape.

use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::fmi2::finite;
use crate::fmi2::model::{Model, ModelInfo};
use crate::fmi2::table::Table;
use crate::num::Num;
use crate::physics::{NonFinite, ParamError};

/// Plain data the FMU state can hold.
pub trait Data: Clone + std::fmt::Debug + Serialize + DeserializeOwned + Send + 'static {}
impl<T: Clone + std::fmt::Debug + Serialize + DeserializeOwned + Send + 'static> Data for T {}

/// The most internal sub-steps (RK4 sub-steps, controller samples) one fmi2DoStep may take
/// (contract §7.1). One sub-step costs ≈ 0.1 µs, so a call stays below ≈ 0.1 s; at the
/// default h_int = 1 ms it allows communication steps up to 1000 s. A step that would need
/// more is refused with fmi2Error before any work, instead of running for hours (or, with
/// h_int = 5e-324, for ever).
pub const MAX_SUBSTEPS: f64 = 1e6;

/// How much work a step takes: `substeps` internal sub-steps of length `length`, which is
/// the parameter `parameter` (for the error message).
#[derive(Debug, Clone, Copy)]
pub struct Work {
    pub substeps: f64,
    pub parameter: &'static str,
    pub length: f64,
}

impl Work {
    /// `h / length` sub-steps of the parameter `parameter` = `length` (the car's and the
    /// trailer's RK4 sub-step `h_int`).
    #[inline]
    pub fn sub_steps(parameter: &'static str, length: f64, h: f64) -> Option<Work> {
        Some(Work {
            substeps: h / length,
            parameter,
            length,
        })
    }
}

/// One FMU's binding, as its model file declares it:
///
/// ```text
/// bind! {
///     /// doc of the physics type
///     CarPhysics, Car = car::{CarParams, CarInputs, CarState, CarOutputs};
///     info: ModelInfo { … };
///     fn step_outputs(p, x, u, _t, h) { car::step_outputs(p, x, u, h) }
///     fn work(p, _x, _t, h) { Work::sub_steps("h_int", p.h_int, h) }
/// }
/// ```
///
/// gives the zero-sized `CarPhysics` with its [`Physics`] (the parameters' `validate`, the
/// state's `initial`, the module's `outputs`, the variable table declared with the
/// parameters, the `ModelInfo`, and the functions as written, typed by the binding:
/// `step_outputs(p, x, u, t, h)` and `work(p, x, t, h)`) and `Car = Bound<CarPhysics>`, the
/// FMU's model.
/// Every physics module has that shape (`physics/mod.rs`), so what differs between the FMUs
/// is only what the call says.
macro_rules! bind {
    (
        $(#[$attr:meta])*
        $physics:ident, $model:ident = $module:ident::{$params:ident, $inputs:ident, $state:ident, $outputs:ident};
        info: $info:expr;
        fn step_outputs($p:ident, $x:ident, $u:ident, $t:ident, $h:ident) $step_outputs:block
        $(#[$work_attr:meta])*
        fn work($wp:ident, $wx:ident, $wt:ident, $wh:ident) $work:block
    ) => {
        $(#[$attr])*
        #[derive(Debug, Clone)]
        pub struct $physics;

        pub type $model = $crate::models::bound::Bound<$physics>;

        static INFO: $crate::fmi2::model::ModelInfo = $info;

        static TABLE: $crate::fmi2::table::Table<$model> =
            $crate::fmi2::table::Table::declared::<$params>();

        impl $crate::models::bound::Physics for $physics {
            type Params = $params;
            type Inputs = $inputs;
            type State = $state;
            type Outputs = $outputs;

            fn info() -> &'static $crate::fmi2::model::ModelInfo {
                &INFO
            }
            fn table() -> &'static $crate::fmi2::table::Table<$model> {
                &TABLE
            }
            fn validate(p: &$params) -> Result<(), $crate::physics::ParamError> {
                p.validate()
            }
            fn initial(p: &$params) -> $state {
                $state::initial(p)
            }
            fn outputs(p: &$params, x: &$state, u: &$inputs) -> $outputs {
                $module::outputs(p, x, u)
            }
            fn step_outputs(
                $p: &$params,
                $x: &$state,
                $u: &$inputs,
                $t: f64,
                $h: f64,
            ) -> Result<($state, $outputs), $crate::physics::NonFinite> $step_outputs
            $(#[$work_attr])*
            fn work(
                $wp: &$params,
                $wx: &$state,
                $wt: f64,
                $wh: f64,
            ) -> Option<$crate::models::bound::Work> $work
        }
    };
}
pub(crate) use bind;

/// A physics model as the binding sees it.
pub trait Physics: Clone + std::fmt::Debug + Send + 'static {
    type Params: Data + Default;
    type Inputs: Data + Default;
    type State: Data;
    type Outputs: Data;

    fn info() -> &'static ModelInfo;
    fn table() -> &'static Table<Bound<Self>>;
    fn validate(p: &Self::Params) -> Result<(), ParamError>;
    fn initial(p: &Self::Params) -> Self::State;
    fn outputs(p: &Self::Params, x: &Self::State, u: &Self::Inputs) -> Self::Outputs;
    /// A step from `t` by `h` and the outputs at its end: the same numbers as the module's
    /// `step` then [`Physics::outputs`], with the work the two share done once (each module's
    /// `step_outputs`, tested to the bit against the pair).
    fn step_outputs(
        p: &Self::Params,
        x: &Self::State,
        u: &Self::Inputs,
        t: f64,
        h: f64,
    ) -> Result<(Self::State, Self::Outputs), NonFinite>;
    /// The internal sub-steps a step from `t` by `h` would take at state `x` (`None`: a
    /// fixed amount of work, whatever `h`). The binding bounds it by [`MAX_SUBSTEPS`].
    fn work(p: &Self::Params, x: &Self::State, t: f64, h: f64) -> Option<Work>;
}

/// The FMU's whole state: what the declared rows read and write.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Bound<P: Physics> {
    pub p: P::Params,
    pub u: P::Inputs,
    pub x: P::State,
    pub y: P::Outputs,
}

// SAFETY: the offsets are those of the fields `p`, `u`, `y`, of the three types.
unsafe impl<P: Physics> crate::decl::Parts for Bound<P> {
    type Params = P::Params;
    type Inputs = P::Inputs;
    type Outputs = P::Outputs;
    const PARAMS_AT: usize = std::mem::offset_of!(Bound<P>, p);
    const INPUTS_AT: usize = std::mem::offset_of!(Bound<P>, u);
    const OUTPUTS_AT: usize = std::mem::offset_of!(Bound<P>, y);
}

impl<P: Physics> Bound<P> {
    /// Whether the outputs `y` at state `x` and the current inputs are all finite
    /// (contract §7.2); otherwise the first non-finite one, by its table name. By reference,
    /// so that the step's new state and outputs are moved into `self` once.
    #[inline]
    fn check_outputs(&self, x: &P::State, y: &P::Outputs) -> Result<(), String> {
        if finite::all_finite(y) {
            Ok(())
        } else {
            Err(self.non_finite_output(x, y))
        }
    }

    #[cold]
    #[inline(never)]
    fn non_finite_output(&self, x: &P::State, y: &P::Outputs) -> String {
        // A copy holding the bad outputs, to read them through the table.
        let probe = Bound::<P> {
            p: self.p.clone(),
            u: self.u.clone(),
            x: x.clone(),
            y: y.clone(),
        };
        let (name, value) = match Self::table().non_finite_output(&probe) {
            Some((name, value)) => (name.to_string(), value),
            None => finite::first_non_finite(y).unwrap_or(("?".into(), f64::NAN)),
        };
        format!("output {name} = {}", Num(value))
    }
}

impl<P: Physics> Model for Bound<P> {
    fn info() -> &'static ModelInfo {
        P::info()
    }

    fn table() -> &'static Table<Self> {
        P::table()
    }

    fn new() -> Self {
        let p = P::Params::default();
        let u = P::Inputs::default();
        let x = P::initial(&p);
        let y = P::outputs(&p, &x, &u);
        Bound { p, u, x, y }
    }

    fn initialize(&mut self, _start_time: f64) -> Result<(), String> {
        P::validate(&self.p).map_err(|e| e.to_string())?;
        self.x = P::initial(&self.p);
        Ok(())
    }

    fn admit_step(&self, t: f64, h: f64) -> Result<(), String> {
        let Some(w) = P::work(&self.p, &self.x, t, h) else {
            return Ok(());
        };
        // Refuses a NaN count too.
        if w.substeps.is_nan() || w.substeps > MAX_SUBSTEPS {
            return Err(format!(
                "a step of h = {} s needs {} internal sub-steps of {} = {} s, more than the limit of {MAX_SUBSTEPS:e} per fmi2DoStep: take shorter communication steps (at most {} s) or a larger {}",
                Num(h), Num(w.substeps), w.parameter, Num(w.length), Num(MAX_SUBSTEPS * w.length), w.parameter
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        // A pure step and its outputs: on error self is untouched, as the layer requires.
        match P::step_outputs(&self.p, &self.x, &self.u, t, h) {
            Ok((x, y)) if finite::all_finite(&y) => {
                self.x = x;
                self.y = y;
                Ok(())
            }
            Ok((x, y)) => Err(format!(
                "the step would make {}",
                self.non_finite_output(&x, &y)
            )),
            Err(e) => Err(e.to_string()),
        }
    }

    fn check_restored(&self, initialised: bool) -> Result<(), String> {
        if initialised {
            P::validate(&self.p).map_err(|e| e.to_string())?;
        }
        match finite::first_non_finite(&self.x) {
            Some((field, value)) => Err(format!("state {field} = {} is not finite", Num(value))),
            None => Ok(()),
        }
    }

    fn update_outputs(&mut self) -> Result<(), String> {
        let y = P::outputs(&self.p, &self.x, &self.u);
        self.check_outputs(&self.x, &y)?;
        self.y = y;
        Ok(())
    }
}
