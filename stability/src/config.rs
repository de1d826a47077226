//! The four models' parameters as the co-simulation sets them (spec §9.1): the FMUs' defaults,
//! the system file's parameter links and controller modes, and `--set component.name=value`
//! by the FMI name of each variable table.

use powered_trailer::fmi2::table::Kind;
use powered_trailer::models::bound::{Bound, Physics};
use powered_trailer::models::{car::CarPhysics, hitch::HitchPhysics};
use powered_trailer::models::{motor::MotorPhysics, trailer::TrailerPhysics};
use powered_trailer::physics::car::CarParams;
use powered_trailer::physics::hitch::HitchParams;
use powered_trailer::physics::motor::MotorParams;
use powered_trailer::physics::trailer::TrailerParams;
use serde_json::Value;

/// The system file the Python master runs (components, parameter links, controller modes):
/// read at build time so that a mode means here what it means there.
const SYSTEM_JSON: &str =
    include_str!("../../python-check/trailersim/data/powered_trailer.system.json");

/// Parameters of the whole combination.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    pub car: CarParams,
    pub trailer: TrailerParams,
    pub hitch: HitchParams,
    pub motor: MotorParams,
}

impl Default for Config {
    /// The FMUs' defaults with the system's parameter links applied (controller mode 4).
    fn default() -> Self {
        let mut c = Config {
            car: CarParams::default(),
            trailer: TrailerParams::default(),
            hitch: HitchParams::default(),
            motor: MotorParams::default(),
        };
        c.apply_links(&[]);
        c
    }
}

/// A parameter assignment `component.name = value`.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub key: String,
    pub value: f64,
}

impl Setting {
    /// Parses `component.name=value`; the error names the text and what was expected.
    pub fn parse(text: &str) -> Result<Setting, String> {
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| format!("--set {text:?}: expected component.parameter=value"))?;
        let key = key.trim();
        if key.split_once('.').is_none() {
            return Err(format!(
                "--set {text:?}: expected component.parameter=value (component car, trailer, hitch or motor)"
            ));
        }
        let value = match value.trim() {
            "true" => 1.0,
            "false" => 0.0,
            v => v
                .parse::<f64>()
                .map_err(|_| format!("--set {text:?}: the value {v:?} is not a number"))?,
        };
        Ok(Setting {
            key: key.to_string(),
            value,
        })
    }
}

fn system() -> Value {
    serde_json::from_str(SYSTEM_JSON).expect("the system file is valid JSON (python-check tests)")
}

/// Sets parameter `name` of one model through its variable table (the FMI name and the
/// setter the FMU itself uses). Returns false when the table has no such parameter.
fn set_in_table<P: Physics>(p: &mut P::Params, name: &str, value: f64) -> bool {
    let mut m = Bound::<P> {
        p: p.clone(),
        u: P::Inputs::default(),
        x: P::initial(p),
        y: P::outputs(p, &P::initial(p), &P::Inputs::default()),
    };
    let table = P::table();
    let hit = if let Some(v) = table
        .reals
        .iter()
        .find(|v| v.meta.name == name && v.meta.kind == Kind::Parameter)
    {
        v.set(&mut m, value);
        true
    } else if let Some(v) = table
        .integers
        .iter()
        .find(|v| v.meta.name == name && v.meta.kind == Kind::Parameter)
    {
        let whole = value.fract() == 0.0;
        if whole {
            v.set(&mut m, value as i32);
        }
        whole
    } else if let Some(v) = table
        .booleans
        .iter()
        .find(|v| v.meta.name == name && v.meta.kind == Kind::Parameter)
    {
        v.set(&mut m, value != 0.0);
        true
    } else {
        false
    };
    *p = m.p;
    hit
}

fn get_in_table<P: Physics>(p: &P::Params, name: &str) -> Option<f64> {
    let m = Bound::<P> {
        p: p.clone(),
        u: P::Inputs::default(),
        x: P::initial(p),
        y: P::outputs(p, &P::initial(p), &P::Inputs::default()),
    };
    let t = P::table();
    if let Some(v) = t.reals.iter().find(|v| v.meta.name == name) {
        return Some(v.get(&m));
    }
    if let Some(v) = t.integers.iter().find(|v| v.meta.name == name) {
        return Some(v.get(&m) as f64);
    }
    t.booleans
        .iter()
        .find(|v| v.meta.name == name)
        .map(|v| if v.get(&m) { 1.0 } else { 0.0 })
}

impl Config {
    /// Sets one parameter by `component.name` (FMI names); the error names the key.
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), String> {
        let (comp, name) = key
            .split_once('.')
            .ok_or_else(|| format!("parameter {key:?}: expected component.parameter"))?;
        let ok = match comp {
            "car" => set_in_table::<CarPhysics>(&mut self.car, name, value),
            "trailer" => set_in_table::<TrailerPhysics>(&mut self.trailer, name, value),
            "hitch" => set_in_table::<HitchPhysics>(&mut self.hitch, name, value),
            "motor" => set_in_table::<MotorPhysics>(&mut self.motor, name, value),
            _ => {
                return Err(format!(
                    "parameter {key:?}: unknown component {comp:?} (expected car, trailer, hitch or motor)"
                ))
            }
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "parameter {key:?}: {comp} has no parameter {name:?} (see modelDescription/{comp}.xml)"
            ))
        }
    }

    /// Reads one parameter by `component.name`.
    pub fn get(&self, key: &str) -> Option<f64> {
        let (comp, name) = key.split_once('.')?;
        match comp {
            "car" => get_in_table::<CarPhysics>(&self.car, name),
            "trailer" => get_in_table::<TrailerPhysics>(&self.trailer, name),
            "hitch" => get_in_table::<HitchPhysics>(&self.hitch, name),
            "motor" => get_in_table::<MotorPhysics>(&self.motor, name),
            _ => None,
        }
    }

    /// The system file's parameter links (the feed-forward model follows the trailer) for
    /// every target not in `explicit`.
    fn apply_links(&mut self, explicit: &[Setting]) {
        let sys = system();
        for link in sys["parameter_links"]["links"]
            .as_array()
            .into_iter()
            .flatten()
        {
            let (Some(src), Some(dst)) = (link[0].as_str(), link[1].as_str()) else {
                continue;
            };
            if explicit.iter().any(|s| s.key == dst) {
                continue;
            }
            if let Some(v) = self.get(src) {
                self.set(dst, v)
                    .expect("system file links name existing parameters");
            }
        }
    }

    /// The combination for controller mode `mode` (the system file's mode parameters, e.g. the
    /// PID gains of spec §4), then `settings` on top, then the parameter links — the order
    /// the Python master applies them.
    pub fn build(mode: i32, settings: &[Setting]) -> Result<Config, String> {
        let mut c = Config {
            car: CarParams::default(),
            trailer: TrailerParams::default(),
            hitch: HitchParams::default(),
            motor: MotorParams::default(),
        };
        let sys = system();
        let m = &sys["modes"][mode.to_string()];
        if m.is_null() {
            return Err(format!(
                "--mode {mode}: expected 0 (towed), 1 (P), 2 (PI), 3 (PID) or 4 (PI + feed-forward)"
            ));
        }
        for (k, v) in m["parameters"].as_object().into_iter().flatten() {
            let v = v.as_f64().expect("mode parameters are numbers");
            c.set(k, v)?;
        }
        for s in settings {
            c.set(&s.key, s.value)?;
        }
        c.apply_links(settings);
        c.validate()?;
        Ok(c)
    }

    /// This combination in controller mode `mode` with that mode's parameters from the system
    /// file (e.g. the PID gains of spec §4 for mode 3), the rest unchanged.
    pub fn with_mode(&self, mode: i32) -> Result<Config, String> {
        let mut c = *self;
        c.set("hitch.mode", mode as f64)?;
        let sys = system();
        for (k, v) in sys["modes"][mode.to_string()]["parameters"]
            .as_object()
            .into_iter()
            .flatten()
        {
            c.set(k, v.as_f64().expect("mode parameters are numbers"))?;
        }
        Ok(c)
    }

    /// Every model's own parameter validation.
    pub fn validate(&self) -> Result<(), String> {
        let e = |comp: &str, e: powered_trailer::physics::ParamError| format!("{comp}: {e}");
        self.car.validate().map_err(|x| e("car", x))?;
        self.trailer.validate().map_err(|x| e("trailer", x))?;
        self.hitch.validate().map_err(|x| e("hitch", x))?;
        self.motor.validate().map_err(|x| e("motor", x))
    }

    /// The unloaded trailer of spec §6 (m = 1000 kg, Iz = 1053 kg·m²), links re-applied.
    pub fn unloaded(&self) -> Config {
        let mut c = *self;
        c.trailer.m = 1000.0;
        c.trailer.iz = 1053.0;
        c.apply_links(&[]);
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_by_fmi_name_and_links() {
        let c = Config::build(4, &[Setting::parse("trailer.m=1000").unwrap()]).unwrap();
        assert_eq!(c.trailer.m, 1000.0);
        assert_eq!(
            c.hitch.ff_m, 1000.0,
            "the feed-forward model follows the trailer"
        );
        let c = Config::build(3, &[]).unwrap();
        assert_eq!((c.hitch.mode, c.hitch.kp, c.hitch.ki), (3, 1.6, 20.0));
        assert_eq!(c.get("trailer.C_f"), Some(60_000.0));
    }

    #[test]
    fn bad_settings_are_named() {
        let e = Config::build(4, &[Setting::parse("trailer.nope=1").unwrap()]).unwrap_err();
        assert!(e.contains("trailer.nope"), "{e}");
        assert!(Setting::parse("trailer.m")
            .unwrap_err()
            .contains("expected"));
        assert!(Setting::parse("trailer.m=abc").unwrap_err().contains("abc"));
        let e = Config::build(7, &[]).unwrap_err();
        assert!(e.contains("--mode 7"), "{e}");
        let e = Config::build(4, &[Setting::parse("trailer.m=-1").unwrap()]).unwrap_err();
        assert!(e.contains("m"), "{e}");
    }
}
