//! The [`declare!`](crate::declare) macro: a model's variables, one row each.

/// Declares a model's parameters, inputs and outputs, one row per variable, in value-reference
/// order (append new rows at the end; see `decl` for what is generated):
///
/// ```ignore
/// powered_trailer::declare! {
///     /// Parameters of the car (spec §1).
///     params CarParams;
///     /// Inputs of the car (spec §5).
///     inputs CarInputs;
///     /// Outputs of the car (spec §5).
///     outputs CarOutputs;
///
///     input  v_ref: real = 0.0, "v_ref", "m/s", "Speed demand to the driver" { display: "km/h" };
///     output f_trac: real, "F_trac", "N", "Traction force" { depends: ["v_ref"] };
///     param  m: real = 1200.0, "m", "kg", "Mass" { min: 1.0, plausible: (500.0, 3000.0) };
/// }
/// ```
///
/// A row is `KIND field: TYPE [= default], "FMI name", "unit", "description" [{ options }];`
/// with KIND one of `param`, `input`, `output`, `discrete_output` (held between samples),
/// TYPE one of `real` (f64), `integer` (i32), `boolean` (bool); parameters and inputs have a
/// default (their start value), outputs none. Options, any of, in any order: `min`, `max`
/// (inclusive bounds, as FMI's: refused outside, by the FMU and by `check_declared`, so the two
/// cannot disagree), `display` (the unit shown), `plausible: (lo, hi)` (warned outside),
/// `depends: ["input", …]` (an output's direct feed-through), `init: ["param", …]` (the
/// parameters an output depends on in Initialization Mode; there its dependencies are these
/// and its `depends`). Integers and Booleans have the unit "".
#[macro_export]
macro_rules! declare {
    (
        $(#[$pa:meta])* params $P:ident;
        $(#[$ua:meta])* inputs $U:ident;
        $(#[$ya:meta])* outputs $Y:ident;
        $($rows:tt)*
    ) => {
        $crate::declare!(@row
            [[$(#[$pa])*] $P] [[$(#[$ua])*] $U] [[$(#[$ya])*] $Y]
            [] [] [] [[] []] [[] []] [[] []]
            $($rows)*
        );
    };

    // The state: three struct headers, the three structs' fields, and per type (real,
    // integer, boolean) [rows to emit] [one token per value reference taken so far].
    //
    // One row: into its struct's fields, then (@typed) into its type's rows.
    (@row $hp:tt $hu:tt $hy:tt [$($p:tt)*] $u:tt $y:tt $r:tt $i:tt $b:tt
     param $f:ident : $t:ident = $d:expr, $n:literal, $unit:literal, $desc:literal
     $({ $($o:tt)* })? ; $($rest:tt)*) => {
        $crate::declare!(@typed $t [param $f $n $unit $desc { $($($o)*)? }]
            $hp $hu $hy [$($p)* [$f $t ($d) $n $unit $desc { $($($o)*)? }]] $u $y $r $i $b
            $($rest)*);
    };
    (@row $hp:tt $hu:tt $hy:tt $p:tt [$($u:tt)*] $y:tt $r:tt $i:tt $b:tt
     input $f:ident : $t:ident = $d:expr, $n:literal, $unit:literal, $desc:literal
     $({ $($o:tt)* })? ; $($rest:tt)*) => {
        $crate::declare!(@typed $t [input $f $n $unit $desc { $($($o)*)? }]
            $hp $hu $hy $p [$($u)* [$f $t ($d) $n $unit $desc]] $y $r $i $b
            $($rest)*);
    };
    // A removed variable keeps its value reference: nothing else may take it.
    (@row $hp:tt $hu:tt $hy:tt $p:tt $u:tt $y:tt $r:tt $i:tt $b:tt
     retired $t:ident $n:literal ; $($rest:tt)*) => {
        $crate::declare!(@typed $t [retired] $hp $hu $hy $p $u $y $r $i $b $($rest)*);
    };
    // `output` or `discrete_output` (no default; any other word is refused here).
    (@row $hp:tt $hu:tt $hy:tt $p:tt $u:tt [$($y:tt)*] $r:tt $i:tt $b:tt
     $kind:ident $f:ident : $t:ident, $n:literal, $unit:literal, $desc:literal
     $({ $($o:tt)* })? ; $($rest:tt)*) => {
        $crate::__decl_output_kind!($kind);
        $crate::declare!(@typed $t [$kind $f $n $unit $desc { $($($o)*)? }]
            $hp $hu $hy $p $u [$($y)* [$f $t $n $unit $desc]] $r $i $b
            $($rest)*);
    };

    (@typed real [retired] $hp:tt $hu:tt $hy:tt $p:tt $u:tt $y:tt
     [$r:tt [$($rn:tt)*]] $i:tt $b:tt $($rest:tt)*) => {
        $crate::declare!(@row $hp $hu $hy $p $u $y [$r [$($rn)* x]] $i $b $($rest)*);
    };
    (@typed integer [retired] $hp:tt $hu:tt $hy:tt $p:tt $u:tt $y:tt
     $r:tt [$i:tt [$($in_:tt)*]] $b:tt $($rest:tt)*) => {
        $crate::declare!(@row $hp $hu $hy $p $u $y $r [$i [$($in_)* x]] $b $($rest)*);
    };
    (@typed boolean [retired] $hp:tt $hu:tt $hy:tt $p:tt $u:tt $y:tt
     $r:tt $i:tt [$b:tt [$($bn:tt)*]] $($rest:tt)*) => {
        $crate::declare!(@row $hp $hu $hy $p $u $y $r $i [$b [$($bn)* x]] $($rest)*);
    };
    (@typed real [$($row:tt)*] $hp:tt $hu:tt $hy:tt $p:tt $u:tt $y:tt
     [[$($r:tt)*] [$($rn:tt)*]] $i:tt $b:tt $($rest:tt)*) => {
        $crate::declare!(@row $hp $hu $hy $p $u $y
            [[$($r)* [(0 $(+ $crate::__decl_one!($rn))*) $($row)*]] [$($rn)* x]] $i $b $($rest)*);
    };
    (@typed integer [$($row:tt)*] $hp:tt $hu:tt $hy:tt $p:tt $u:tt $y:tt
     $r:tt [[$($i:tt)*] [$($in_:tt)*]] $b:tt $($rest:tt)*) => {
        $crate::declare!(@row $hp $hu $hy $p $u $y
            $r [[$($i)* [(0 $(+ $crate::__decl_one!($in_))*) $($row)*]] [$($in_)* x]] $b $($rest)*);
    };
    (@typed boolean [$($row:tt)*] $hp:tt $hu:tt $hy:tt $p:tt $u:tt $y:tt
     $r:tt $i:tt [[$($b:tt)*] [$($bn:tt)*]] $($rest:tt)*) => {
        $crate::declare!(@row $hp $hu $hy $p $u $y
            $r $i [[$($b)* [(0 $(+ $crate::__decl_one!($bn))*) $($row)*]] [$($bn)* x]] $($rest)*);
    };

    // All rows read: emit.
    (@row
     [[$(#[$pa:meta])*] $P:ident] [[$(#[$ua:meta])*] $U:ident] [[$(#[$ya:meta])*] $Y:ident]
     [$([$pf:ident $pt:ident ($pd:expr) $pn:literal $punit:literal $pdesc:literal {$($po:tt)*}])*]
     [$([$uf:ident $ut:ident ($ud:expr) $un:literal $uunit:literal $udesc:literal])*]
     [$([$yf:ident $yt:ident $yn:literal $yunit:literal $ydesc:literal])*]
     [[$([$rv:tt $($rrow:tt)*])*] $rc:tt]
     [[$([$iv:tt $($irow:tt)*])*] $ic:tt]
     [[$([$bv:tt $($brow:tt)*])*] $bc:tt]
    ) => {
        $crate::__decl_struct!([$(#[$pa])*] $P "The declared defaults."
            $([$pf $pt ($pd) $pn $punit $pdesc])*);

        impl $P {
            /// Every parameter finite and within its declared bounds; the error names the
            /// first that is not.
            pub fn check_declared(&self) -> ::core::result::Result<(), $crate::decl::ParamError> {
                $($crate::decl::check($pn, self.$pf, &$crate::__decl_opts!($($po)*))?;)*
                Ok(())
            }
        }

        $crate::__decl_struct!([$(#[$ua])*] $U "The declared start values."
            $([$uf $ut ($ud) $un $uunit $udesc])*);

        $crate::__decl_struct!([$(#[$ya])*] $Y "Zero (outputs have no start value)."
            $([$yf $yt (::core::default::Default::default()) $yn $yunit $ydesc])*);

        impl<H: 'static + $crate::decl::Parts<Params = $P, Inputs = $U, Outputs = $Y>> $crate::decl::Declared<H> for $P {
            const REALS: &'static [$crate::decl::Var<H, f64>] =
                &[$($crate::__decl_var!(H $P $U $Y $rv $($rrow)*),)*];
            const INTEGERS: &'static [$crate::decl::Var<H, i32>] =
                &[$($crate::__decl_var!(H $P $U $Y $iv $($irow)*),)*];
            const BOOLEANS: &'static [$crate::decl::Var<H, bool>] =
                &[$($crate::__decl_var!(H $P $U $Y $bv $($brow)*),)*];
        }
    };
}

/// A struct of declared fields (a row's description, FMI name and unit as the field's doc)
/// and its `Default` of the given values.
#[doc(hidden)]
#[macro_export]
macro_rules! __decl_struct {
    ([$(#[$a:meta])*] $S:ident $what:literal
     $([$f:ident $t:ident ($d:expr) $n:literal $unit:literal $desc:literal])*) => {
        $(#[$a])*
        #[derive(Clone, Copy, Debug, PartialEq, ::serde::Serialize, ::serde::Deserialize)]
        pub struct $S {
            $(#[doc = concat!($desc, " (`", $n, "`, ", $unit, ")")] pub $f: $crate::__decl_ty!($t),)*
        }

        impl ::core::default::Default for $S {
            #[doc = $what]
            fn default() -> Self {
                Self { $($f: $d,)* }
            }
        }
    };
}

/// Accepts the two kinds of output rows and nothing else.
#[doc(hidden)]
#[macro_export]
macro_rules! __decl_output_kind {
    (output) => {};
    (discrete_output) => {};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __decl_one {
    ($x:tt) => {
        1
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __decl_ty {
    (real) => {
        f64
    };
    (integer) => {
        i32
    };
    (boolean) => {
        bool
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __decl_opts {
    ($($k:ident : $v:expr),* $(,)?) => {
        $crate::decl::Opts { $($k: $crate::__decl_opt!($k $v),)* ..$crate::decl::Opts::NONE }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __decl_opt {
    (depends $v:expr) => {
        &$v
    };
    (init $v:expr) => {
        &$v
    };
    // min, max, display, plausible (an unknown option is refused by `Opts`, which has no
    // such field)
    ($k:ident $v:expr) => {
        Some($v)
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __decl_var {
    // One row of the table: its kind and where its field is (the part of the instance
    // holding it, `decl::Parts`, and the field's offset in that part's struct).
    (@var $H:ident $vr:tt $kind:ident $part:ident $S:ident $f:ident $n:literal $u:literal $d:literal
     {$($o:tt)*}) => {
        // SAFETY: the offset of field `$f` of `$S` in the part `$S` of `$H`, and the row's
        // type is the field's (both from this one row).
        unsafe {
            $crate::decl::Var::new(
                $vr,
                $n,
                $crate::decl::Kind::$kind,
                $u,
                $d,
                $crate::__decl_opts!($($o)*),
                <$H as $crate::decl::Parts>::$part + ::core::mem::offset_of!($S, $f),
            )
        }
    };
    ($H:ident $P:ident $U:ident $Y:ident $vr:tt param $f:ident $($row:tt)*) => {
        $crate::__decl_var!(@var $H $vr Parameter PARAMS_AT $P $f $($row)*)
    };
    ($H:ident $P:ident $U:ident $Y:ident $vr:tt input $f:ident $($row:tt)*) => {
        $crate::__decl_var!(@var $H $vr Input INPUTS_AT $U $f $($row)*)
    };
    ($H:ident $P:ident $U:ident $Y:ident $vr:tt output $f:ident $($row:tt)*) => {
        $crate::__decl_var!(@var $H $vr Output OUTPUTS_AT $Y $f $($row)*)
    };
    ($H:ident $P:ident $U:ident $Y:ident $vr:tt discrete_output $f:ident $($row:tt)*) => {
        $crate::__decl_var!(@var $H $vr DiscreteOutput OUTPUTS_AT $Y $f $($row)*)
    };
}
