//! From a run description to a plan: every check of the wiring against the FMUs' model
//! descriptions (what `trailersim.system.load_system` and `Master._validate` check), and the
//! transfer arrays of the time loop (what `Master._build` builds: one slot per Real output
//! the master reads, contiguous per component in declaration order, then the signals; the
//! inputs of each FMU gathered from those slots in the order connections, then signals).

use std::collections::HashMap;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::fmu::{FmuCache, LoadedFmu};
use crate::model::{VarType, Variable};
use crate::signal::Signal;
use crate::spec::{Ordering, RunSpec};

pub struct CompPlan {
    pub name: String,
    pub fmu: Arc<LoadedFmu>,
    pub out_vr: Vec<u32>,
    pub out_off: usize,
    pub bout_vr: Vec<u32>,
    pub bout_off: usize,
    pub in_vr: Vec<u32>,
    pub in_src: Vec<usize>,
    pub bin_vr: Vec<u32>,
    pub bin_src: Vec<usize>,
    pub p_real: (Vec<u32>, Vec<f64>),
    pub p_int: (Vec<u32>, Vec<i32>),
    pub p_bool: (Vec<u32>, Vec<i32>),
}

pub enum RecordSlot {
    Real(usize),
    Bool(usize),
}

pub struct Plan {
    pub name: String,
    pub comps: Vec<CompPlan>,
    /// Indices into `comps` in the Gauss–Seidel order.
    pub order: Vec<usize>,
    pub ordering: Ordering,
    pub n_slots: usize,
    pub n_bslots: usize,
    pub signals: Vec<(usize, Signal)>,
    pub record: Vec<(String, String, RecordSlot)>,
    pub init_passes: usize,
    pub stop_when: Option<(usize, f64)>,
    pub t0: f64,
    pub h: f64,
    pub stop_time: f64,
    pub n_steps: usize,
    pub every: usize,
    pub clock: crate::spec::Clock,
}

fn split(q: &str) -> Result<(&str, &str)> {
    q.split_once('.')
        .ok_or_else(|| Error::input(format!("{q:?}: expected 'component.variable'")))
}

struct Lookup<'a> {
    index: HashMap<&'a str, usize>,
    fmus: &'a [Arc<LoadedFmu>],
    names: &'a [String],
}

impl<'a> Lookup<'a> {
    fn var(&self, q: &str, what: &str) -> Result<(usize, &'a Variable)> {
        let (c, v) = split(q).map_err(|e| Error::input(format!("{what}: {e}")))?;
        let &i = self.index.get(c).ok_or_else(|| {
            Error::input(format!(
                "{what}: {q}: unknown component {c:?} (have {})",
                self.names.join(", ")
            ))
        })?;
        let var = self.fmus[i].info.variable(v).ok_or_else(|| {
            Error::input(format!(
                "{what}: {q}: unknown variable ({c} = {} has no {v:?})",
                self.fmus[i]
                    .path
                    .file_name()
                    .map(|n| n.to_string_lossy())
                    .unwrap_or_default()
            ))
        })?;
        Ok((i, var))
    }
}

impl Plan {
    pub fn new(spec: &RunSpec, cache: &FmuCache) -> Result<Plan> {
        let n_steps = spec.n_steps()?;
        let ordering = Ordering::parse(&spec.ordering)?;
        let names: Vec<String> = spec.components.iter().map(|c| c.name.clone()).collect();
        let mut index = HashMap::new();
        let mut fmus = Vec::new();
        for (i, c) in spec.components.iter().enumerate() {
            let what = format!("components[{i}] ({})", c.name);
            if index.insert(c.name.as_str(), i).is_some() {
                return Err(Error::input(format!("{what}: duplicate component name")));
            }
            let fmu = cache
                .get(&c.fmu)
                .map_err(|e| Error::input(format!("{what}: {e}")))?;
            if let Some(g) = &c.guid {
                if *g != fmu.info.guid {
                    return Err(Error::input(format!(
                        "{what}: {}: GUID {} differs from the {g} the run was described for \
                         (the FMU was rebuilt or replaced since; resolve the run again)",
                        c.fmu.display(),
                        fmu.info.guid
                    )));
                }
            }
            fmus.push(fmu);
        }
        let lk = Lookup {
            index,
            fmus: &fmus,
            names: &names,
        };

        // connections: as trailersim.system.load_system checks them
        struct Conn<'a> {
            src: usize,
            src_var: &'a Variable,
            dst: usize,
            dst_var: &'a Variable,
            source: String,
            target: String,
        }
        let mut conns: Vec<Conn> = Vec::new();
        let mut driven: HashMap<String, usize> = HashMap::new();
        for (i, (a, b)) in spec.connections.iter().enumerate() {
            let what = format!("connections[{i}] [{a:?}, {b:?}]");
            let (sc, so) = lk.var(a, &format!("{what}: source"))?;
            let (dc, di) = lk.var(b, &format!("{what}: target"))?;
            if so.causality != "output" {
                return Err(Error::input(format!(
                    "{what}: causality mismatch: source {a} is {:?}, a connection needs an \"output\"",
                    so.causality
                )));
            }
            if di.causality != "input" {
                return Err(Error::input(format!(
                    "{what}: causality mismatch: target {b} is {:?}, a connection needs an \"input\"",
                    di.causality
                )));
            }
            if so.ty != di.ty {
                return Err(Error::input(format!(
                    "{what}: type mismatch: {a} is {}, {b} is {}",
                    so.ty.name(),
                    di.ty.name()
                )));
            }
            if !matches!(so.ty, VarType::Real | VarType::Boolean) {
                return Err(Error::input(format!(
                    "{what}: {} connections are not supported (Real, Boolean)",
                    so.ty.name()
                )));
            }
            // both ends declare a unit and they differ (an FMU of another tool may declare
            // none, e.g. PythonFMU's; the SSP's connectors carry the unit then)
            if matches!((&so.unit, &di.unit), (Some(a), Some(b)) if a != b) {
                return Err(Error::input(format!(
                    "{what}: unit mismatch: {a} [{}] -> {b} [{}]",
                    so.unit.as_deref().unwrap_or(""),
                    di.unit.as_deref().unwrap_or("")
                )));
            }
            if sc == dc {
                return Err(Error::input(format!(
                    "{what}: connects {} to itself",
                    names[sc]
                )));
            }
            if let Some(j) = driven.insert(b.clone(), i) {
                return Err(Error::input(format!(
                    "{what}: input {b} is driven twice: already by connections[{j}]"
                )));
            }
            conns.push(Conn {
                src: sc,
                src_var: so,
                dst: dc,
                dst_var: di,
                source: a.clone(),
                target: b.clone(),
            });
        }

        // signals
        let mut signals_in: Vec<(usize, &Variable, Signal)> = Vec::new();
        for s in &spec.signals {
            let what = format!("signal {}", s.name);
            let (c, v) = lk.var(&s.name, &what)?;
            if v.causality != "input" || v.ty != VarType::Real {
                return Err(Error::input(format!(
                    "{what}: {} {}, expected a Real input",
                    v.causality,
                    v.ty.name()
                )));
            }
            if let Some(j) = driven.get(&s.name) {
                return Err(Error::input(format!(
                    "{what}: input driven twice: already by connections[{j}]"
                )));
            }
            if signals_in.iter().any(|(_, _, x)| x.name == s.name) {
                return Err(Error::input(format!(
                    "{what}: input driven twice: two signals"
                )));
            }
            signals_in.push((c, v, Signal::new(s)?));
        }

        // record: default every Real/Boolean output, then the signals
        let record_names: Vec<String> = match &spec.record {
            Some(r) => r.clone(),
            None => {
                let mut r = Vec::new();
                for (i, f) in fmus.iter().enumerate() {
                    for v in &f.info.variables {
                        if v.causality == "output"
                            && matches!(v.ty, VarType::Real | VarType::Boolean)
                        {
                            r.push(format!("{}.{}", names[i], v.name));
                        }
                    }
                }
                for (_, _, s) in &signals_in {
                    if !r.contains(&s.name) {
                        r.push(s.name.clone());
                    }
                }
                r
            }
        };
        let mut record_vars = Vec::new();
        for q in &record_names {
            let what = format!("record {q}");
            let (c, v) = lk.var(q, &what)?;
            if v.causality != "output" && v.causality != "input" {
                return Err(Error::input(format!(
                    "{what}: only outputs and inputs can be recorded"
                )));
            }
            if !matches!(v.ty, VarType::Real | VarType::Boolean) {
                return Err(Error::input(format!(
                    "{what}: {} variables are not recorded",
                    v.ty.name()
                )));
            }
            record_vars.push((q.clone(), c, v));
        }

        // slots (Master._build)
        let nc = fmus.len();
        let mut needed: Vec<Vec<&Variable>> = vec![Vec::new(); nc];
        let mut bneeded: Vec<Vec<&Variable>> = vec![Vec::new(); nc];
        for c in &conns {
            if c.src_var.ty == VarType::Real {
                needed[c.src].push(c.src_var)
            } else {
                bneeded[c.src].push(c.src_var)
            }
        }
        for (_, c, v) in &record_vars {
            if v.causality == "output" {
                if v.ty == VarType::Real {
                    needed[*c].push(v)
                } else {
                    bneeded[*c].push(v)
                }
            }
        }
        let mut slot: HashMap<String, usize> = HashMap::new();
        let mut bslot: HashMap<String, usize> = HashMap::new();
        let mut outs = Vec::new();
        for i in 0..nc {
            let uniq = |list: &Vec<&Variable>, map: &mut HashMap<String, usize>| {
                let off = map.len();
                let mut vrs = Vec::new();
                for v in list {
                    let q = format!("{}.{}", names[i], v.name);
                    if !map.contains_key(&q) {
                        let n = map.len();
                        map.insert(q, n);
                        vrs.push(v.vr);
                    }
                }
                (off, vrs)
            };
            let (out_off, out_vr) = uniq(&needed[i], &mut slot);
            let (bout_off, bout_vr) = uniq(&bneeded[i], &mut bslot);
            outs.push((out_off, out_vr, bout_off, bout_vr));
        }
        let mut signals = Vec::new();
        for (_, _, s) in &signals_in {
            let n = slot.len();
            slot.insert(s.name.clone(), n);
            signals.push((n, s.clone()));
        }
        let src_of: HashMap<&str, &str> = conns
            .iter()
            .map(|c| (c.target.as_str(), c.source.as_str()))
            .collect();

        // parameters, per component in the given order
        let mut params: Vec<CompParams> = (0..nc).map(|_| CompParams::default()).collect();
        for (q, value) in &spec.parameters {
            let what = format!("parameter {q}");
            let (c, v) = lk.var(q, &what)?;
            // An input nothing drives may be given a start value (FMI 2.0 §2.2.7: inputs
            // are settable before initialisation; an SSP binds constant scenario inputs so);
            // a driven input's start would be overwritten at once, so it is refused.
            let is_driven =
                driven.contains_key(q.as_str()) || signals_in.iter().any(|(_, _, s)| s.name == *q);
            match v.causality.as_str() {
                "parameter" => {}
                "input" if !is_driven => {}
                "input" => {
                    return Err(Error::input(format!(
                        "{what}: an input driven by a connection or a signal; a start value would be overwritten"
                    )))
                }
                other => {
                    return Err(Error::input(format!(
                        "{what}: causality {other:?}, expected \"parameter\" or an undriven \"input\""
                    )))
                }
            }
            params[c].push(v, value, &what)?;
        }

        let mut comps = Vec::new();
        for (i, ((out_off, out_vr, bout_off, bout_vr), p)) in
            outs.into_iter().zip(params).enumerate()
        {
            let mut in_vr = Vec::new();
            let mut in_src = Vec::new();
            let mut bin_vr = Vec::new();
            let mut bin_src = Vec::new();
            for c in conns.iter().filter(|c| c.dst == i) {
                if c.dst_var.ty == VarType::Real {
                    in_vr.push(c.dst_var.vr);
                    in_src.push(slot[&c.source]);
                } else {
                    bin_vr.push(c.dst_var.vr);
                    bin_src.push(bslot[&c.source]);
                }
            }
            for (c, v, s) in &signals_in {
                if *c == i {
                    in_vr.push(v.vr);
                    in_src.push(slot[&s.name]);
                }
            }
            comps.push(CompPlan {
                name: names[i].clone(),
                fmu: fmus[i].clone(),
                out_vr,
                out_off,
                bout_vr,
                bout_off,
                in_vr,
                in_src,
                bin_vr,
                bin_src,
                p_real: p.real,
                p_int: p.int,
                p_bool: p.bool,
            });
        }

        let mut record = Vec::new();
        for (q, _, v) in &record_vars {
            let src = if v.causality == "output" {
                q.as_str()
            } else {
                src_of.get(q.as_str()).copied().unwrap_or(q.as_str())
            };
            let unit = v.unit.clone().unwrap_or_else(|| "1".to_string());
            let unit = if unit.is_empty() {
                "1".to_string()
            } else {
                unit
            };
            let rs = if v.ty == VarType::Real {
                RecordSlot::Real(*slot.get(src).ok_or_else(|| {
                    Error::input(format!(
                        "record {q}: an input neither connected nor driven by a signal (it stays at its start value {})",
                        v.start.as_deref().unwrap_or("None")
                    ))
                })?)
            } else {
                RecordSlot::Bool(*bslot.get(src).ok_or_else(|| {
                    Error::input(format!("record {q}: a Boolean input no connection drives"))
                })?)
            };
            record.push((q.clone(), unit, rs));
        }

        // feed-through levels (Master.feedthrough_levels): an algebraic loop is an error
        let into: HashMap<&str, usize> = conns
            .iter()
            .enumerate()
            .map(|(k, c)| (c.target.as_str(), k))
            .collect();
        let mut level: Vec<Option<usize>> = vec![None; conns.len()];
        fn lvl(
            k: usize,
            conns: &[(usize, String, String)],
            into: &HashMap<&str, usize>,
            fmus: &[Arc<LoadedFmu>],
            names: &[String],
            level: &mut Vec<Option<usize>>,
            visiting: &mut Vec<bool>,
        ) -> Result<usize> {
            if let Some(l) = level[k] {
                return Ok(l);
            }
            let (src, src_var, target) = &conns[k];
            if visiting[k] {
                return Err(Error::input(format!(
                    "algebraic loop through {}.{src_var} -> {target}",
                    names[*src]
                )));
            }
            visiting[k] = true;
            let mut l = 0usize;
            if let Some(deps) = fmus[*src].info.feedthrough.get(src_var) {
                for d in deps {
                    let q = format!("{}.{d}", names[*src]);
                    if let Some(&u) = into.get(q.as_str()) {
                        l = l.max(1 + lvl(u, conns, into, fmus, names, level, visiting)?);
                    }
                }
            }
            level[k] = Some(l);
            visiting[k] = false;
            Ok(l)
        }
        let flat: Vec<(usize, String, String)> = conns
            .iter()
            .map(|c| (c.src, c.src_var.name.clone(), c.target.clone()))
            .collect();
        let mut visiting = vec![false; conns.len()];
        let mut max_level = 0;
        for k in 0..conns.len() {
            max_level = max_level.max(lvl(
                k,
                &flat,
                &into,
                &fmus,
                &names,
                &mut level,
                &mut visiting,
            )?);
        }
        // Master._propagate: passes = 1 + max level, run passes + 1 times
        let init_passes = 1 + max_level + 1;

        // Gauss–Seidel order
        let mut order = Vec::new();
        for n in &spec.order {
            let &i = lk.index.get(n.as_str()).ok_or_else(|| {
                Error::input(format!(
                    "order {:?}: unknown component {n:?} (the system has {})",
                    spec.order,
                    names.join(", ")
                ))
            })?;
            if !order.contains(&i) {
                order.push(i);
            }
        }
        for i in 0..nc {
            if !order.contains(&i) {
                order.push(i);
            }
        }

        let stop_when = match &spec.stop_when {
            None => None,
            Some((q, level)) => Some((
                *slot.get(q.as_str()).ok_or_else(|| {
                    Error::input(format!("stop_when {q}: not an output the master reads"))
                })?,
                *level,
            )),
        };
        let every = match spec.record_interval {
            Some(ri) if ri > 0.0 => ((ri / spec.step).round() as usize).max(1),
            _ => 1,
        };
        Ok(Plan {
            name: spec.name.clone(),
            comps,
            order,
            ordering,
            n_slots: slot.len(),
            n_bslots: bslot.len(),
            signals,
            record,
            init_passes,
            stop_when,
            t0: spec.start_time,
            h: spec.step,
            stop_time: spec.stop_time,
            n_steps,
            every,
            clock: spec.clock,
        })
    }
}

#[derive(Default)]
struct CompParams {
    real: (Vec<u32>, Vec<f64>),
    int: (Vec<u32>, Vec<i32>),
    bool: (Vec<u32>, Vec<i32>),
}

impl CompParams {
    /// As `Master._set_parameters` converts: Real `float(value)`, Integer `int(value)` (a
    /// non-integral number is an error), Boolean `bool(value)`.
    fn push(&mut self, v: &Variable, value: &serde_json::Value, what: &str) -> Result<()> {
        use serde_json::Value as J;
        let num = match value {
            J::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
            J::Number(n) => n.as_f64(),
            _ => None,
        };
        let bad = || Error::input(format!("{what} = {value}: expected a {}", v.ty.name()));
        match v.ty {
            VarType::Real => {
                let x = num.ok_or_else(bad)?;
                self.real.0.push(v.vr);
                self.real.1.push(x);
            }
            VarType::Integer | VarType::Enumeration => {
                let x = num.ok_or_else(bad)?;
                if x.fract() != 0.0 || x.abs() > i32::MAX as f64 {
                    return Err(Error::input(format!("{what} = {value}: an Integer")));
                }
                self.int.0.push(v.vr);
                self.int.1.push(x as i32);
            }
            VarType::Boolean => {
                let x = num.ok_or_else(bad)?;
                self.bool.0.push(v.vr);
                self.bool.1.push((x != 0.0) as i32);
            }
            VarType::String => return Err(bad()),
        }
        Ok(())
    }
}
