//! `<ModelStructure>` of every packed FMU is the truth (contract §7.6), proven by
//! perturbation through the C ABI (rust-fmi's importer, a master we did not write):
//!
//! * `<InitialUnknowns>`: in Initialization Mode, each Known FMI 2.0 §2.2.8 allows there
//!   (every input and every parameter: all are initial="exact") is changed alone; exactly the
//!   initial unknowns that declare it move.
//! * `<Outputs>`: after initialisation and some steps, each input is changed alone without a
//!   step; exactly the outputs that declare it (their direct feed-through) move.
//!
//! A dependency is observed when an output's bits change and back when the Known is restored.
//! Each FMU is probed at a few operating points, chosen (from the physics, comments below) so
//! that every branch an output can take is active at one of them: a dependency that only one
//! branch has (the car's traction limit, the trailer's friction limit) is seen there. The
//! declared lists must equal the union of what was seen: a dependency declared but never
//! observed fails, and so does one observed but not declared.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::*;
use fmi::fmi2::instance::{Common, InstanceCS};

/// A variable of the archive's modelDescription.xml.
#[derive(Debug, Clone)]
struct Var {
    name: String,
    vr: u32,
    ty: Ty,
    causality: String,
    min: Option<f64>,
    max: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Ty {
    Real,
    Integer,
    Boolean,
}

/// The variables (in index order) and the two ModelStructure lists (unknown → its Knowns,
/// by name) of `fmu`'s archive, read with quick-xml: an absent `dependencies` attribute
/// (which FMI reads as "every Known") fails here, so that the tests below check real lists.
struct Description {
    vars: Vec<Var>,
    outputs: BTreeMap<String, BTreeSet<String>>,
    initial: BTreeMap<String, BTreeSet<String>>,
}

fn description(fmu: &Fmu) -> Description {
    use quick_xml::events::Event;
    let path = dist_dir().join(format!("{}.fmu", fmu.id));
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let xml = std::io::read_to_string(zip.by_name("modelDescription.xml").unwrap()).unwrap();
    let mut reader = quick_xml::Reader::from_str(&xml);
    let attr = |e: &quick_xml::events::BytesStart, name: &str| {
        e.try_get_attribute(name)
            .unwrap()
            .map(|a| a.unescape_value().unwrap().into_owned())
    };
    let mut vars: Vec<Var> = Vec::new();
    let mut lists: Vec<(String, usize, String)> = Vec::new();
    let mut section = String::new();
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) | Event::Empty(e) => {
                let tag = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                match tag.as_str() {
                    "ScalarVariable" => vars.push(Var {
                        name: attr(&e, "name").unwrap(),
                        vr: attr(&e, "valueReference").unwrap().parse().unwrap(),
                        ty: Ty::Real,
                        causality: attr(&e, "causality").unwrap_or_default(),
                        min: None,
                        max: None,
                    }),
                    "Real" | "Integer" | "Boolean" if section == "ModelVariables" => {
                        let v = vars.last_mut().unwrap();
                        v.ty = match tag.as_str() {
                            "Real" => Ty::Real,
                            "Integer" => Ty::Integer,
                            _ => Ty::Boolean,
                        };
                        v.min = attr(&e, "min").map(|s| s.parse().unwrap());
                        v.max = attr(&e, "max").map(|s| s.parse().unwrap());
                    }
                    "ModelVariables" | "Outputs" | "InitialUnknowns" => section = tag,
                    "Unknown" => lists.push((
                        section.clone(),
                        attr(&e, "index").unwrap().parse().unwrap(),
                        attr(&e, "dependencies").unwrap_or_else(|| {
                            panic!("{}: an Unknown in {section} has no dependencies", fmu.id)
                        }),
                    )),
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let mut outputs = BTreeMap::new();
    let mut initial = BTreeMap::new();
    for (section, index, deps) in lists {
        let names = deps
            .split_whitespace()
            .map(|d| vars[d.parse::<usize>().unwrap() - 1].name.clone())
            .collect();
        let name = vars[index - 1].name.clone();
        match section.as_str() {
            "Outputs" => outputs.insert(name, names),
            _ => initial.insert(name, names),
        };
    }
    Description {
        vars,
        outputs,
        initial,
    }
}

/// A value of any of the three types, compared bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Value {
    R(f64),
    I(i32),
    B(bool),
}

impl Value {
    fn bits(self) -> u64 {
        match self {
            Value::R(x) => x.to_bits(),
            Value::I(i) => i as u64,
            Value::B(b) => b as u64,
        }
    }
}

fn read(inst: &mut InstanceCS, v: &Var) -> Value {
    match v.ty {
        Ty::Real => Value::R(get1(inst, v.vr)),
        Ty::Integer => {
            let mut x = [0];
            inst.get_integer(&[v.vr], &mut x).expect("fmi2GetInteger");
            Value::I(x[0])
        }
        Ty::Boolean => {
            let mut x = [0];
            inst.get_boolean(&[v.vr], &mut x).expect("fmi2GetBoolean");
            Value::B(x[0] != 0)
        }
    }
}

fn write(inst: &mut InstanceCS, v: &Var, value: Value) {
    let ok = match value {
        Value::R(x) => inst.set_real(&[v.vr], &[x]).is_ok(),
        Value::I(i) => inst.set_integer(&[v.vr], &[i]).is_ok(),
        Value::B(b) => inst.set_boolean(&[v.vr], &[b as i32]).is_ok(),
    };
    assert!(ok, "setting {} = {value:?} was refused", v.name);
}

/// A different value inside the declared range: +10 % (or +0.1 from 0), else −10 %; the next
/// Integer; the other Boolean.
fn perturbed(v: &Var, value: Value) -> Value {
    match value {
        Value::R(x) => {
            let up = if x == 0.0 { 0.1 } else { x + 0.1 * x.abs() };
            if v.max.map_or(true, |m| up <= m) {
                Value::R(up)
            } else {
                Value::R(x - 0.1 * x.abs())
            }
        }
        Value::I(i) => Value::I(if v.max.map_or(true, |m| f64::from(i) < m) {
            i + 1
        } else {
            i - 1
        }),
        Value::B(b) => Value::B(!b),
    }
}

/// An operating point: values of parameters and inputs, by name (Reals; `mode` etc. as f64,
/// Booleans 0/1).
type Point = &'static [(&'static str, f64)];

fn apply(inst: &mut InstanceCS, d: &Description, point: Point) {
    for &(name, x) in point {
        let v = d
            .vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"));
        let value = match v.ty {
            Ty::Real => Value::R(x),
            Ty::Integer => Value::I(x as i32),
            Ty::Boolean => Value::B(x != 0.0),
        };
        write(inst, v, value);
    }
}

/// Changes each of `knowns` alone and records which of `unknowns` move: unknown → Knowns.
fn observe(
    inst: &mut InstanceCS,
    knowns: &[&Var],
    unknowns: &[&Var],
    seen: &mut BTreeMap<String, BTreeSet<String>>,
    what: &str,
) {
    let snapshot = |inst: &mut InstanceCS| -> Vec<u64> {
        unknowns.iter().map(|u| read(inst, u).bits()).collect()
    };
    let base = snapshot(inst);
    for k in knowns {
        let old = read(inst, k);
        write(inst, k, perturbed(k, old));
        let after = snapshot(inst);
        for (u, (a, b)) in unknowns.iter().zip(base.iter().zip(&after)) {
            if a != b {
                seen.entry(u.name.clone())
                    .or_default()
                    .insert(k.name.clone());
            }
        }
        write(inst, k, old);
        assert_eq!(
            snapshot(inst),
            base,
            "{what}: restoring {} restores every output",
            k.name
        );
    }
}

/// Declared == observed for every unknown, all mismatches in one message.
fn compare(
    id: &str,
    list: &str,
    declared: &BTreeMap<String, BTreeSet<String>>,
    seen: &BTreeMap<String, BTreeSet<String>>,
) {
    let empty = BTreeSet::new();
    let mut wrong = Vec::new();
    for (u, decl) in declared {
        let obs = seen.get(u).unwrap_or(&empty);
        let missing: Vec<_> = obs.difference(decl).collect();
        let unseen: Vec<_> = decl.difference(obs).collect();
        if !missing.is_empty() || !unseen.is_empty() {
            wrong.push(format!(
                "  {u}: observed but not declared {missing:?}; declared but never observed {unseen:?} (observed {obs:?})"
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "{id} <{list}> is not what the FMU does:\n{}",
        wrong.join("\n")
    );
    println!("{id} <{list}> exact at every point:");
    for (u, decl) in declared {
        println!(
            "  {u} <- {}",
            decl.iter().cloned().collect::<Vec<_>>().join(" ")
        );
    }
}

fn outputs_of(d: &Description) -> Vec<&Var> {
    d.vars.iter().filter(|v| v.causality == "output").collect()
}

/// `<InitialUnknowns>` of `id`: every input and parameter changed alone in Initialization
/// Mode at each of `points`.
fn initial_unknowns_are_exact(id: &'static str, points: &[Point]) {
    let fmu = load(id);
    let d = description(&fmu);
    let unknowns = outputs_of(&d);
    assert_eq!(
        d.initial.keys().collect::<BTreeSet<_>>(),
        unknowns.iter().map(|u| &u.name).collect(),
        "{id}: every output is an initial unknown"
    );
    let knowns: Vec<&Var> = d
        .vars
        .iter()
        .filter(|v| v.causality == "input" || v.causality == "parameter")
        .collect();
    let mut seen = BTreeMap::new();
    for (n, point) in points.iter().enumerate() {
        let name = format!("{id}-initial-{n}");
        let mut inst = fmu.import.instantiate_cs(&name, false, true).unwrap();
        inst.setup_experiment(None, 0.0, None).unwrap();
        Common::enter_initialization_mode(&mut inst).unwrap();
        apply(&mut inst, &d, point);
        observe(&mut inst, &knowns, &unknowns, &mut seen, &name);
    }
    compare(id, "InitialUnknowns", &d.initial, &seen);
}

/// `<Outputs>` of `id`: at each of `points` (parameters and inputs set in Initialization
/// Mode, then `steps` steps of 1 ms so that the state is off its initial values), every input
/// changed alone without a step.
fn outputs_are_exact(id: &'static str, points: &[Point], steps: usize) {
    let fmu = load(id);
    let d = description(&fmu);
    let unknowns = outputs_of(&d);
    let knowns: Vec<&Var> = d.vars.iter().filter(|v| v.causality == "input").collect();
    let mut seen = BTreeMap::new();
    for (n, point) in points.iter().enumerate() {
        let name = format!("{id}-outputs-{n}");
        let mut inst = fmu.started(&name, |inst| apply(inst, &d, point));
        for k in 0..steps {
            step(&mut inst, k as f64 * 1e-3, 1e-3);
        }
        observe(&mut inst, &knowns, &unknowns, &mut seen, &name);
    }
    compare(id, "Outputs", &d.outputs, &seen);
}

// ------------------------------------------------------------------------------------ car

/// The driver law's four branches (spec §1, §8.2) at speed, and the brake holding the car at
/// rest or creeping: cruise (F_cmd free), the traction limit F_trac_max (low speed) and the power limit
/// P_max (high speed), braking and the brake limit F_brake_max, and standstill on a grade
/// with a braking trim, where the brake cancels every other force (so F_trac follows the
/// hitch force and the grade). A heading ≠ 0 puts both hitch-force components in the body
/// frame.
#[rustfmt::skip]
const CAR: &[Point] = &[
    &[("v0", 15.0), ("psi0", 0.3), ("v_ref", 15.2), ("F_hitch_x", -250.0), ("F_hitch_y", 60.0), ("delta", 0.02)],
    &[("v0", 5.0), ("psi0", 0.3), ("v_ref", 20.0), ("F_hitch_x", -250.0), ("F_hitch_y", 60.0)],
    &[("v0", 30.0), ("psi0", 0.3), ("v_ref", 40.0), ("F_hitch_x", -250.0), ("F_hitch_y", 60.0)],
    &[("v0", 15.0), ("psi0", 0.3), ("v_ref", 14.0), ("F_hitch_x", -250.0), ("F_hitch_y", 60.0)],
    &[("v0", 15.0), ("psi0", 0.3), ("v_ref", 10.0), ("F_hitch_x", -250.0), ("F_hitch_y", 60.0)],
    &[("v0", 0.0), ("psi0", 0.3), ("v_ref", 0.0), ("F_trac0", -2000.0), ("grade", 0.05), ("F_hitch_x", 300.0), ("F_hitch_y", 60.0)],
    // creeping (1 cm/s) with the brake below its demand: it cancels rolling resistance and
    // drag too, which are 0 at rest
    &[("v0", 0.01), ("psi0", 0.3), ("v_ref", 0.0), ("F_trac0", -3000.0), ("grade", 0.05), ("F_hitch_x", 300.0), ("F_hitch_y", 60.0)],
];

#[test]
fn car_initial_unknowns_are_exact() {
    initial_unknowns_are_exact("car", CAR);
}

#[test]
fn car_outputs_are_exact() {
    outputs_are_exact("car", CAR, 20);
}

// -------------------------------------------------------------------------------- trailer

/// Driving within the friction limit, at the driving and the braking friction limit, slower
/// than u_min (where the lateral force fades), braking, each steered and pulled at a heading.
#[rustfmt::skip]
const TRAILER: &[Point] = &[
    &[("v0", 10.0), ("psi0", 0.3), ("tau_wheel", 100.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02)],
    &[("v0", 10.0), ("psi0", 0.3), ("tau_wheel", 5000.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02)],
    &[("v0", 10.0), ("psi0", 0.3), ("tau_wheel", -5000.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02)],
    &[("v0", 1.0), ("psi0", 0.3), ("tau_wheel", 100.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02)],
    // at the friction limits below ≈ 2 m/s, where the rolling resistance (Crr·m·g·tanh(u/0.1))
    // and so the load transfer still change with the speed: at 10 m/s tanh is 1.0 exactly
    &[("v0", 0.5), ("psi0", 0.3), ("tau_wheel", 5000.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02)],
    &[("v0", 0.5), ("psi0", 0.3), ("tau_wheel", -5000.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02)],
    // the service brake (spec §8.3) at speed, below and beyond F_brake_max, and below its
    // demand at rest and creeping (1 cm/s), where it cancels every other force
    &[("v0", 10.0), ("psi0", 0.3), ("tau_wheel", 100.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02), ("F_brake_cmd", 2000.0)],
    &[("v0", 10.0), ("psi0", 0.3), ("tau_wheel", 100.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02), ("F_brake_cmd", 8000.0)],
    &[("v0", 0.0), ("psi0", 0.3), ("tau_wheel", 100.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02), ("F_brake_cmd", 3000.0), ("grade", 0.05)],
    &[("v0", 0.01), ("psi0", 0.3), ("tau_wheel", 100.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02), ("F_brake_cmd", 3000.0), ("grade", 0.05)],
    // … and against a drive at its friction limit (a strong brake, so that it holds)
    &[("v0", 0.01), ("psi0", 0.3), ("tau_wheel", 5000.0), ("F_hitch_x", -200.0), ("F_hitch_y", 50.0), ("delta_t", 0.02), ("F_brake_cmd", 12000.0), ("F_brake_max", 15000.0)],
];

#[test]
fn trailer_initial_unknowns_are_exact() {
    initial_unknowns_are_exact("trailer", TRAILER);
}

#[test]
fn trailer_outputs_are_exact() {
    outputs_are_exact("trailer", TRAILER, 20);
}

// ---------------------------------------------------------------------------------- motor

/// The drive enabled: motoring and regenerating with a current, in the regeneration fade
/// (ω_wheel < 10.5 rad/s), with the current clipped by the power limit (i0 above
/// P_max/(K·ω_m)), at the chopper's voltage limit (a large R), each side of the declutch speed
/// (min(omega_declutch, V_bat/(K·N)), either term binding); declutched by an empty battery
/// (soc_limits_drive); and disabled.
#[rustfmt::skip]
const MOTOR: &[Point] = &[
    &[("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 50.0), ("enable", 1.0)],
    &[("i0", -100.0), ("tau_cmd", -200.0), ("omega_wheel", 50.0), ("enable", 1.0)],
    &[("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 5.0), ("enable", 1.0)],
    &[("i0", 400.0), ("tau_cmd", 200.0), ("omega_wheel", 150.0), ("enable", 1.0)],
    &[("R", 1.0), ("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 150.0), ("enable", 1.0)],
    &[("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 199.0), ("enable", 1.0)],
    // V_bat/(K·N) = 200 rad/s binding: a larger V_bat engages the drive at 201, a larger K
    // declutches it at 199
    &[("omega_declutch", 300.0), ("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 201.0), ("enable", 1.0)],
    &[("omega_declutch", 300.0), ("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 199.0), ("enable", 1.0)],
    &[("soc_limits_drive", 1.0), ("soc0", 0.0), ("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 50.0), ("enable", 1.0)],
    &[("i0", 100.0), ("tau_cmd", 200.0), ("omega_wheel", 50.0), ("enable", 0.0)],
];

#[test]
fn motor_initial_unknowns_are_exact() {
    initial_unknowns_are_exact("motor", MOTOR);
}

#[test]
fn motor_outputs_are_exact() {
    outputs_are_exact("motor", MOTOR, 20);
}

// ---------------------------------------------------------------------------------- hitch

/// The car pulling the trailer at a heading, stretched and articulated, with a load-cell trim,
/// in the default mode (PI + feed-forward) and towed (mode 0).
#[rustfmt::skip]
const HITCH: &[Point] = &[
    &[("car_hitch_x", 10.0013), ("car_hitch_y", 3.0002), ("car_hitch_vx", 9.5), ("car_hitch_vy", 2.9), ("tongue_x", 10.0), ("tongue_y", 3.0), ("tongue_vx", 9.4), ("tongue_vy", 2.8), ("psi_car", 0.32), ("psi_trailer", 0.3), ("omega_wheel", 52.0), ("tau_available", 60.0), ("tau_regen_available", 80.0), ("F_drive_max", 5000.0), ("F_lc0", 100.0), ("int_e0", 1.0)],
    // mode 0 (towed): the clutch command is off, the only state an initial output shows of mode
    &[("car_hitch_x", 10.0013), ("car_hitch_y", 3.0002), ("car_hitch_vx", 9.5), ("car_hitch_vy", 2.9), ("tongue_x", 10.0), ("tongue_y", 3.0), ("tongue_vx", 9.4), ("tongue_vy", 2.8), ("psi_car", 0.32), ("psi_trailer", 0.3), ("omega_wheel", 52.0), ("tau_available", 60.0), ("tau_regen_available", 80.0), ("F_drive_max", 5000.0), ("mode", 0.0)],
];

#[test]
fn hitch_initial_unknowns_are_exact() {
    initial_unknowns_are_exact("hitch", HITCH);
}

#[test]
fn hitch_outputs_are_exact() {
    outputs_are_exact("hitch", HITCH, 20);
}
