//! Shared harness of the integration tests: they load the packed `dist/<id>.fmu` through
//! rust-fmi's importer (a third-party FMI master), never through our own library code,
//! and read value references from the archive's modelDescription.xml.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::fmi2::Fmi2Error;
use fmi::traits::FmiImport;

/// `dist/` beside the workspace, or `$FMU_DIR`.
pub fn dist_dir() -> PathBuf {
    std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("dist"))
}

/// The identifiers of the FMUs the project builds.
pub fn model_ids() -> Vec<&'static str> {
    powered_trailer::models::ALL
        .iter()
        .map(|e| (e.info)().model_identifier)
        .collect()
}

pub struct Fmu {
    pub id: &'static str,
    pub import: Fmi2Import,
}

/// Imports `dist/<id>.fmu`; the message says how to make it if it is missing.
pub fn load(id: &'static str) -> Fmu {
    init_log_capture();
    let path = dist_dir().join(format!("{id}.fmu"));
    assert!(
        path.exists(),
        "{} is missing: run `cargo run --release -p fmu-pack` first",
        path.display()
    );
    let import: Fmi2Import = fmi::import::from_path(&path)
        .unwrap_or_else(|e| panic!("importing {}: {e}", path.display()));
    Fmu { id, import }
}

impl Fmu {
    pub fn vr(&self, name: &str) -> u32 {
        self.import
            .model_description()
            .model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{} has no variable {name}", self.id))
            .value_reference
    }

    pub fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.vr(n)).collect()
    }

    /// Names of the Real variables with this causality ("input", "output", "parameter").
    pub fn reals(&self, causality: &str) -> Vec<String> {
        self.import
            .model_description()
            .get_model_variables()
            .filter(|v| matches!(v.elem, ScalarVariableElement::Real(_)))
            .filter(|v| format!("{:?}", v.causality).eq_ignore_ascii_case(causality))
            .map(|v| v.name.clone())
            .collect()
    }

    pub fn start(&self, name: &str) -> f64 {
        match &self
            .import
            .model_description()
            .model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{} has no variable {name}", self.id))
            .elem
        {
            ScalarVariableElement::Real(r) => {
                r.start.unwrap_or_else(|| panic!("{name} has no start"))
            }
            other => panic!("{name} is not a Real: {other:?}"),
        }
    }

    /// An attribute of a variable's type element (`<Real min="…"/>`) in the archive's
    /// modelDescription.xml, read with quick-xml: rust-fmi's schema does not keep min/max.
    pub fn type_attribute(&self, var: &str, attr: &str) -> Option<String> {
        use quick_xml::events::Event;
        let path = dist_dir().join(format!("{}.fmu", self.id));
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        let xml = std::io::read_to_string(zip.by_name("modelDescription.xml").unwrap()).unwrap();
        let mut reader = quick_xml::Reader::from_str(&xml);
        let mut inside = false;
        loop {
            match reader
                .read_event()
                .expect("modelDescription.xml is well-formed")
            {
                Event::Start(e) if e.name().as_ref() == b"ScalarVariable" => {
                    inside = e
                        .try_get_attribute("name")
                        .unwrap()
                        .is_some_and(|a| a.unescape_value().unwrap() == var);
                }
                Event::Start(e) | Event::Empty(e) if inside => {
                    return e
                        .try_get_attribute(attr)
                        .unwrap()
                        .map(|a| a.unescape_value().unwrap().into_owned());
                }
                Event::Eof => return None,
                _ => {}
            }
        }
    }

    /// A co-simulation instance, set up at t = 0 and initialised (parameters may be set
    /// by `configure` before initialisation ends).
    pub fn started(&self, name: &str, configure: impl FnOnce(&mut InstanceCS)) -> InstanceCS {
        let mut inst = self
            .import
            .instantiate_cs(name, false, true)
            .expect("fmi2Instantiate");
        inst.setup_experiment(None, 0.0, None)
            .expect("fmi2SetupExperiment");
        Common::enter_initialization_mode(&mut inst).expect("fmi2EnterInitializationMode");
        configure(&mut inst);
        Common::exit_initialization_mode(&mut inst).expect("fmi2ExitInitializationMode");
        inst
    }
}

pub fn get(inst: &mut InstanceCS, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    inst.get_real(vrs, &mut out).expect("fmi2GetReal");
    out
}

pub fn get1(inst: &mut InstanceCS, vr: u32) -> f64 {
    get(inst, &[vr])[0]
}

/// The status a call returned, by name (rust-fmi's error type has no PartialEq).
pub fn status<T>(r: Result<T, Fmi2Error>) -> &'static str {
    match r {
        Ok(_) => "OK",
        Err(Fmi2Error::Discard) => "Discard",
        Err(Fmi2Error::Error) => "Error",
        Err(Fmi2Error::Fatal) => "Fatal",
        Err(_) => "other",
    }
}

/// fmi2SetReal of `names` (panics naming them and the values if refused).
pub fn set(fmu: &Fmu, inst: &mut InstanceCS, names: &[&str], values: &[f64]) {
    inst.set_real(&fmu.vrs(names), values)
        .unwrap_or_else(|e| panic!("fmi2SetReal {names:?} = {values:?}: {e:?}"));
}

pub fn set1(fmu: &Fmu, inst: &mut InstanceCS, name: &str, value: f64) {
    set(fmu, inst, &[name], &[value]);
}

/// The output (or any Real) `name`, read by fmi2GetReal.
pub fn out(fmu: &Fmu, inst: &mut InstanceCS, name: &str) -> f64 {
    get1(inst, fmu.vr(name))
}

/// |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

pub fn step(inst: &mut InstanceCS, t: f64, h: f64) {
    inst.do_step(t, h, true)
        .unwrap_or_else(|e| panic!("fmi2DoStep at t = {t}, h = {h}: {e:?}"));
}

/// Log lines the FMUs sent to rust-fmi's logger, which forwards them to the `log` crate with
/// the instance name as target. Each test uses its own instance names.
pub struct Capture {
    lines: Mutex<Vec<(String, log::Level, String)>>,
}

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if record.module_path() == Some("logger") {
            self.lines.lock().unwrap().push((
                record.target().to_string(),
                record.level(),
                record.args().to_string(),
            ));
        }
    }
    fn flush(&self) {}
}

static CAPTURE: OnceLock<&'static Capture> = OnceLock::new();

fn init_log_capture() {
    CAPTURE.get_or_init(|| {
        let c: &'static Capture = Box::leak(Box::new(Capture {
            lines: Mutex::new(Vec::new()),
        }));
        log::set_logger(c).expect("one logger per test binary");
        log::set_max_level(log::LevelFilter::Trace);
        c
    });
}

/// The messages logged so far by the instance `name`.
pub fn log_of(name: &str) -> Vec<String> {
    CAPTURE
        .get()
        .map(|c| {
            c.lines
                .lock()
                .unwrap()
                .iter()
                .filter(|(t, _, _)| t == name)
                .map(|(_, _, m)| m.clone())
                .collect()
        })
        .unwrap_or_default()
}

/// Asserts that `name` logged a line containing every one of `words`.
pub fn assert_logged(name: &str, words: &[&str]) {
    let lines = log_of(name);
    assert!(
        lines.iter().any(|l| words.iter().all(|w| l.contains(w))),
        "no log line of {name} contains {words:?}; lines: {lines:#?}"
    );
}

/// Inputs that make each model do something non-trivial at time `t` (for the generic
/// contract tests: state round trips, independence, threads). Models without an entry are
/// driven by their start values.
pub fn stimulate(fmu: &Fmu, inst: &mut InstanceCS, t: f64) {
    match fmu.id {
        "motor" => {
            let tau = 300.0 + 250.0 * (7.0 * t).sin();
            let omega = 20.0 + 60.0 * t;
            inst.set_real(&fmu.vrs(&["tau_cmd", "omega_wheel"]), &[tau, omega])
                .expect("set motor inputs");
            inst.set_boolean(&[fmu.vr("enable")], &[1])
                .expect("set enable");
        }
        "car" => {
            // Accelerating from rest, weaving, pulled back by a trailer-like hitch force.
            let delta = 0.03 * (1.5 * t).sin();
            inst.set_real(
                &fmu.vrs(&["delta", "v_ref", "F_hitch_x", "F_hitch_y"]),
                &[delta, 15.0, -250.0, 30.0 * t.sin()],
            )
            .expect("set car inputs");
        }
        "trailer" => {
            // Driven from rest, steered by a weaving drawbar, pushed and pulled at the coupler.
            let delta_t = 0.05 * (2.0 * t).sin();
            inst.set_real(
                &fmu.vrs(&["tau_wheel", "F_hitch_x", "F_hitch_y", "delta_t"]),
                &[
                    300.0 + 200.0 * (3.0 * t).sin(),
                    100.0,
                    -40.0 * t.cos(),
                    delta_t,
                ],
            )
            .expect("set trailer inputs");
        }
        "hitch" => {
            // The car pulls the trailer at 10 m/s through a stretch that wobbles, the car
            // weaves, and the drive's limits bind now and then.
            let stretch = 1.3e-3 + 4e-4 * (5.0 * t).sin();
            let drive = [
                "omega_wheel",
                "tau_available",
                "tau_regen_available",
                "F_drive_max",
            ];
            let names: Vec<&str> = HITCH_POSE.iter().chain(&drive).copied().collect();
            let values = [
                10.0 * t + stretch,
                1e-4 * t.sin(),
                10.0 + 2e-3 * (5.0 * t).cos(),
                1e-4 * t.cos(),
                10.0 * t,
                0.0,
                10.0,
                0.0,
                0.05 * (2.0 * t).sin(),
                0.04 * (2.0 * t - 0.3).sin(),
                10.0 / 0.1905,
                60.0 + 40.0 * (3.0 * t).sin(),
                80.0,
                5000.0,
            ];
            inst.set_real(&fmu.vrs(&names), &values)
                .expect("set hitch inputs");
        }
        _ => {}
    }
}

/// The hitch's pose inputs: the car's ball and the trailer's coupler (ground position and
/// velocity), then the two headings.
pub const HITCH_POSE: [&str; 10] = [
    "car_hitch_x",
    "car_hitch_y",
    "car_hitch_vx",
    "car_hitch_vy",
    "tongue_x",
    "tongue_y",
    "tongue_vx",
    "tongue_vy",
    "psi_car",
    "psi_trailer",
];

/// Runs `n` steps of `h` from `t0`, stimulating, and returns every output after each step.
pub fn run(fmu: &Fmu, inst: &mut InstanceCS, t0: f64, h: f64, n: usize) -> Vec<Vec<f64>> {
    let outputs = fmu.vrs(
        &fmu.reals("output")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        stimulate(fmu, inst, t);
        step(inst, t, h);
        rows.push(get(inst, &outputs));
    }
    rows
}

/// Bitwise equality of two trajectories, with the first difference in the message.
pub fn assert_bitwise_equal(a: &[Vec<f64>], b: &[Vec<f64>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                x.to_bits() == y.to_bits(),
                "{what}: step {k}, output {j}: {x:e} vs {y:e}"
            );
        }
    }
}
