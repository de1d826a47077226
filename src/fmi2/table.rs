//! The variable table: one per FMU, the single source of its interface. It drives the
//! get and set of the export layer, `modelDescription.xml` and the FMU's
//! documentation, so the three cannot drift apart.
//!
//! A model's rows come from its declaration ([`crate::decl`]): value references are the
//! position among the variables of a type, in declaration order, so a new variable is
//! appended. `Table::check` checks the rest of the table's consistency (a unit test of every
//! model calls it).

use super::states::State;
use super::units;
use crate::decl::{Declared, Var};

pub use crate::decl::{Dependencies, Kind, Meta};

/// FMI 2.0's reading of a [`Kind`]: the causality/variability/initial combinations this
/// project uses (a subset of the standard's table in §2.2.7).
impl Kind {
    pub fn causality(self) -> &'static str {
        match self {
            Kind::Parameter => "parameter",
            Kind::Input => "input",
            Kind::Output | Kind::DiscreteOutput => "output",
        }
    }

    pub fn variability(self, real: bool) -> &'static str {
        match self {
            Kind::Parameter => "fixed",
            Kind::Input | Kind::Output if real => "continuous",
            _ => "discrete",
        }
    }

    pub fn initial(self) -> Option<&'static str> {
        match self {
            Kind::Parameter => Some("exact"),
            Kind::Input => None,
            Kind::Output | Kind::DiscreteOutput => Some("calculated"),
        }
    }

    /// FMI 2.0 §4.2.4: fixed parameters before initialisation ends, inputs always.
    pub fn settable_in(self, state: State) -> bool {
        match self {
            Kind::Parameter => matches!(state, State::Instantiated | State::InitializationMode),
            Kind::Input => matches!(
                state,
                State::Instantiated | State::InitializationMode | State::StepComplete
            ),
            Kind::Output | Kind::DiscreteOutput => false,
        }
    }

    /// Why a variable of this kind cannot be set in `state`, for the log line.
    pub fn why_not_settable(self, state: State) -> &'static str {
        match self {
            Kind::Output | Kind::DiscreteOutput => "it is an output; outputs are never set",
            Kind::Parameter => {
                "it is a fixed parameter; those are set before fmi2ExitInitializationMode"
            }
            Kind::Input => match state {
                State::StepFailed | State::Terminated => {
                    "inputs cannot be set after a failed step or fmi2Terminate"
                }
                _ => "inputs cannot be set in this state",
            },
        }
    }
}

impl<M> Table<M> {
    /// Every start value (of `defaults`, a fresh model) within its declared and plausible
    /// range: a default the FMU would refuse, or warn about, is a mistake of the declaration.
    pub fn check_defaults(&self, defaults: &M) -> Result<(), String> {
        for v in self.reals.iter().filter(|v| v.meta.kind.has_start()) {
            let x = v.get(defaults);
            let lo = v.plausible.map_or(v.min, |p| Some(p.0));
            let hi = v.plausible.map_or(v.max, |p| Some(p.1));
            if lo.is_some_and(|lo| x < lo) || hi.is_some_and(|hi| x > hi) {
                return Err(format!(
                    "{} defaults to {x}, outside its range [{lo:?}, {hi:?}]",
                    v.meta.name
                ));
            }
        }
        Ok(())
    }
}

/// A Real variable of the model `M` (a declared row, see [`crate::decl`]).
pub type RealVar<M> = Var<M, f64>;
pub type IntegerVar<M> = Var<M, i32>;
pub type BooleanVar<M> = Var<M, bool>;

/// The variable table of one FMU.
pub struct Table<M: 'static> {
    pub reals: &'static [RealVar<M>],
    pub integers: &'static [IntegerVar<M>],
    pub booleans: &'static [BooleanVar<M>],
    /// Value reference → row, per type (Real, Integer, Boolean), computed from the rows by
    /// [`Table::new`], so it cannot disagree with them.
    slots: [Slots; 3],
}

/// Value reference → position of its row, for one variable type: fmi2Get/Set index their row
/// directly, also past the holes retired variables leave (trailer `l`, `b_w`), instead of
/// searching. Built at compile time from the rows.
#[derive(Clone, Copy)]
pub struct Slots([u16; Slots::CAPACITY]);

impl Slots {
    /// Value references of one type are below this; a table with more fails to compile.
    pub const CAPACITY: usize = 256;
    const NONE: u16 = u16::MAX;

    const fn of<H, T>(vars: &[Var<H, T>]) -> Slots {
        let mut slots = [Slots::NONE; Slots::CAPACITY];
        let mut i = 0;
        while i < vars.len() {
            let vr = vars[i].meta.vr as usize;
            assert!(
                vr < Slots::CAPACITY,
                "value reference beyond Slots::CAPACITY"
            );
            assert!(slots[vr] == Slots::NONE, "value reference used twice");
            slots[vr] = i as u16;
            i += 1;
        }
        Slots(slots)
    }

    /// The row of value reference `vr` in `vars` (the rows `self` was built from).
    #[inline(always)]
    pub fn row<'a, V>(&self, vars: &'a [V], vr: u32) -> Option<&'a V> {
        // NONE is beyond every table, so one bounds check refuses both holes and strangers.
        vars.get(*self.0.get(vr as usize)? as usize)
    }
}

/// The rows of one variable type and their [`Slots`]: what fmi2Get/Set work on.
pub struct Column<'a, V> {
    pub vars: &'a [V],
    pub slots: &'a Slots,
}

impl<V> Clone for Column<'_, V> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<V> Copy for Column<'_, V> {}

impl<'a, V> Column<'a, V> {
    /// The row of value reference `vr`, if there is one.
    #[inline(always)]
    pub fn get(self, vr: u32) -> Option<&'a V> {
        self.slots.row(self.vars, vr)
    }
}

impl<M> Table<M> {
    /// The table of these rows (value references increasing in each, `Table::check`).
    pub const fn new(
        reals: &'static [RealVar<M>],
        integers: &'static [IntegerVar<M>],
        booleans: &'static [BooleanVar<M>],
    ) -> Self {
        Table {
            reals,
            integers,
            booleans,
            slots: [Slots::of(reals), Slots::of(integers), Slots::of(booleans)],
        }
    }

    /// The table of a model whose variables `D` declares.
    pub const fn declared<D: Declared<M>>() -> Self
    where
        M: 'static,
    {
        Table::new(D::REALS, D::INTEGERS, D::BOOLEANS)
    }

    pub fn real_column(&self) -> Column<'_, RealVar<M>> {
        Column {
            vars: self.reals,
            slots: &self.slots[0],
        }
    }

    pub fn integer_column(&self) -> Column<'_, IntegerVar<M>> {
        Column {
            vars: self.integers,
            slots: &self.slots[1],
        }
    }

    pub fn boolean_column(&self) -> Column<'_, BooleanVar<M>> {
        Column {
            vars: self.booleans,
            slots: &self.slots[2],
        }
    }

    /// All variables' metadata in `modelDescription.xml` order (Reals, Integers, Booleans);
    /// the position + 1 is the ScalarVariable index used by ModelStructure.
    pub fn metas(&self) -> impl Iterator<Item = &Meta> + '_ {
        self.reals
            .iter()
            .map(|v| &v.meta)
            .chain(self.integers.iter().map(|v| &v.meta))
            .chain(self.booleans.iter().map(|v| &v.meta))
    }

    /// The first Real output of `m` that is not finite, with its value.
    pub fn non_finite_output(&self, m: &M) -> Option<(&'static str, f64)> {
        self.reals
            .iter()
            .filter(|v| v.meta.kind.is_output())
            .map(|v| (v.meta.name, v.get(m)))
            .find(|(_, value)| !value.is_finite())
    }

    /// The 1-based ScalarVariable index of `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.metas().position(|m| m.name == name).map(|i| i + 1)
    }

    /// Every rule the layer and the description rely on; returns what is wrong.
    pub fn check(&self) -> Result<(), String> {
        fn increasing<'a>(what: &str, metas: impl Iterator<Item = &'a Meta>) -> Result<(), String> {
            let mut last: Option<&Meta> = None;
            for m in metas {
                if let Some(l) = last.filter(|l| l.vr >= m.vr) {
                    return Err(format!(
                        "{what} {} has value reference {} after {} with {}: value references increase in declaration order",
                        m.name, m.vr, l.name, l.vr
                    ));
                }
                last = Some(m);
            }
            Ok(())
        }
        increasing("Real", self.reals.iter().map(|v| &v.meta))?;
        increasing("Integer", self.integers.iter().map(|v| &v.meta))?;
        increasing("Boolean", self.booleans.iter().map(|v| &v.meta))?;

        let metas: Vec<&Meta> = self.metas().collect();
        for (i, m) in metas.iter().enumerate() {
            if metas[..i].iter().any(|o| o.name == m.name) {
                return Err(format!("variable name {} is used twice", m.name));
            }
            if m.description.is_empty() {
                return Err(format!("variable {} has no description", m.name));
            }
            let declares = !(m.depends_on.is_empty() && m.init_depends_on.is_empty());
            if declares && !m.kind.is_output() {
                return Err(format!(
                    "{} declares dependencies but is not an output",
                    m.name
                ));
            }
            // `depends` names inputs (feed-through), `init` parameters (FMI 2.0 §2.2.8: the
            // Knowns of Initialization Mode are the inputs and the initial="exact" variables)
            let lists = [
                (m.depends_on, Kind::Input),
                (m.init_depends_on, Kind::Parameter),
            ];
            for (list, want) in lists {
                for (j, dep) in list.iter().enumerate() {
                    if list[..j].contains(dep) {
                        return Err(format!("{} lists {dep} twice", m.name));
                    }
                    match metas.iter().find(|o| o.name == *dep) {
                        Some(o) if o.kind == want => {}
                        Some(_) => {
                            return Err(format!(
                                "{} depends on {dep}, which is not a{} {}",
                                m.name,
                                if want == Kind::Input { "n" } else { "" },
                                want.causality()
                            ))
                        }
                        None => {
                            return Err(format!("{} depends on unknown variable {dep}", m.name))
                        }
                    }
                }
            }
        }
        for v in self.reals {
            if let Some(d) = v.display_unit.filter(|d| !units::has_display(v.unit, d)) {
                return Err(format!(
                    "{} is shown in {d:?}, which units::UNITS does not define for {:?}",
                    v.meta.name, v.unit
                ));
            }
            if let Some((lo, hi)) = v.plausible {
                let inside =
                    lo <= hi && v.min.map_or(true, |m| lo >= m) && v.max.map_or(true, |m| hi <= m);
                if !inside {
                    return Err(format!(
                        "{}: plausible range [{lo}, {hi}] is not inside [min, max]",
                        v.meta.name
                    ));
                }
            }
            if units::find(v.unit).is_none() {
                return Err(format!(
                    "{} has unit {:?}, which units::UNITS does not define",
                    v.meta.name, v.unit
                ));
            }
        }
        Ok(())
    }
}
