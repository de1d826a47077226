//! The run description: everything one run needs, resolved — the FMUs, every parameter value
//! to set, the connections, every externally driven input as a table in the FMU's unit, the
//! experiment, what to record. The native master executes it and decides nothing about the
//! model. It is produced by `trailersim.native` from a resolved scenario (scenario files,
//! bases, modes, unit conversions, parameter links and the trim exist once, in Python), by
//! [`crate::system`] from a system JSON file, or by [`crate::ssp`] from an SSP archive.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// `Default`: no components, no recording choices; a reader of a system file or an archive
/// fills in what it holds and leaves the rest (`..Default::default()`).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Names the run in messages and in the progress bar.
    #[serde(default = "default_name")]
    pub name: String,
    /// In declaration order: the order of instantiation, of setting parameters, of
    /// entering/exiting initialisation, and of the default recording.
    pub components: Vec<ComponentSpec>,
    /// `["comp.output", "comp.input"]`, Real or Boolean.
    pub connections: Vec<(String, String)>,
    /// Qualified parameter → value, set in this order (per component: Reals in one
    /// fmi2SetReal, then Integers, then Booleans) before fmi2SetupExperiment.
    #[serde(default)]
    pub parameters: Vec<(String, serde_json::Value)>,
    /// The inputs no connection drives.
    #[serde(default)]
    pub signals: Vec<SignalSpec>,
    #[serde(default)]
    pub start_time: f64,
    pub stop_time: f64,
    pub step: f64,
    #[serde(default = "default_ordering")]
    pub ordering: String,
    /// The Gauss–Seidel order (and the order of the initialisation passes); components it
    /// does not list follow in declaration order.
    #[serde(default)]
    pub order: Vec<String>,
    /// Qualified outputs / driven inputs to record; `None`: every Real and Boolean output of
    /// every component, then the signals.
    #[serde(default)]
    pub record: Option<Vec<String>>,
    /// Record every `record_interval / step` steps (rounded, at least 1).
    #[serde(default)]
    pub record_interval: Option<f64>,
    /// Stop at the first communication point where this output reaches the level.
    #[serde(default)]
    pub stop_when: Option<(String, f64)>,
    /// A scenario's declarative metrics (`trailersim.evaluate_metrics`'s kinds).
    #[serde(default)]
    pub metrics: serde_json::Map<String, serde_json::Value>,
    /// Passed through to the result untouched (scenario, mode, trim, …).
    #[serde(default)]
    pub meta: serde_json::Value,
    /// The communication points passed to `fmi2DoStep` (see [`Clock`]).
    #[serde(default)]
    pub clock: Clock,
}

/// Which clock gives `currentCommunicationPoint` and the step size: trailersim's grid
/// `t0 + n·h` (the default), libcosim's integer nanoseconds (`t_n = (t0_ns + n·h_ns)/1e9`,
/// step `t_{n+1} − t_n`), or Ecos's running sum `t_{n+1} = t_n + h` — to compare like with
/// like against those engines (`trailersim.ssp.compare.engine_clock`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Clock {
    #[default]
    Grid,
    Libcosim,
    Ecos,
}

impl Clock {
    /// The points `t_0 … t_n` (n + 1 values).
    pub fn points(self, t0: f64, h: f64, n: usize) -> Vec<f64> {
        match self {
            Clock::Grid => (0..=n).map(|k| t0 + k as f64 * h).collect(),
            Clock::Libcosim => {
                let h_ns = (h * 1e9).round() as i64;
                let t0_ns = (t0 * 1e9).round() as i64;
                (0..=n as i64)
                    .map(|k| (t0_ns + k * h_ns) as f64 / 1e9)
                    .collect()
            }
            Clock::Ecos => {
                let mut out = Vec::with_capacity(n + 1);
                let mut t = t0;
                for _ in 0..=n {
                    out.push(t);
                    t += h;
                }
                out
            }
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentSpec {
    pub name: String,
    pub fmu: PathBuf,
    /// The GUID the description was resolved against; a different FMU file is an error.
    #[serde(default)]
    pub guid: Option<String>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSpec {
    pub name: String,
    /// `None`: a constant (`values[0]`); else a table interpolated as `numpy.interp` does.
    #[serde(default)]
    pub times: Option<Vec<f64>>,
    /// JSON has no NaN: a `null` value stands for one and is rejected with its index.
    #[serde(deserialize_with = "nan_for_null")]
    pub values: Vec<f64>,
}

fn nan_for_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Vec<f64>, D::Error> {
    let v: Vec<Option<f64>> = Deserialize::deserialize(d)?;
    Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

fn default_name() -> String {
    "run".to_string()
}

fn default_ordering() -> String {
    "gauss-seidel".to_string()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ordering {
    Jacobi,
    GaussSeidel,
}

impl Ordering {
    pub fn parse(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().replace('_', "-").as_str() {
            "jacobi" => Ok(Ordering::Jacobi),
            "gauss-seidel" | "gs" | "seidel" => Ok(Ordering::GaussSeidel),
            other => Err(Error::input(format!(
                "ordering {other:?}: expected jacobi or gauss-seidel"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Ordering::Jacobi => "jacobi",
            Ordering::GaussSeidel => "gauss-seidel",
        }
    }
}

impl RunSpec {
    /// Reads a run description from JSON text; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| {
            Error::input(format!(
                "{origin}:{}: invalid run description: {e}",
                e.line()
            ))
        })
    }

    /// Number of steps from start to stop; the step must divide the interval.
    pub fn n_steps(&self) -> Result<usize> {
        let (t0, h, stop) = (self.start_time, self.step, self.stop_time);
        if !(h > 0.0 && h.is_finite()) {
            return Err(Error::input(format!("step {h}: must be finite and > 0")));
        }
        if !stop.is_finite() {
            return Err(Error::input(format!("stop time {stop}: must be finite")));
        }
        let n = ((stop - t0) / h).round();
        // the same test as trailersim's Master.run
        if n < 1.0 || (t0 + n * h - stop).abs() > 1e-9 * stop.abs().max(1.0) {
            return Err(Error::input(format!(
                "stop time {stop} s is not t0 + n·h (t0 = {t0} s, h = {h} s): the step must divide the run"
            )));
        }
        Ok(n as usize)
    }
}
