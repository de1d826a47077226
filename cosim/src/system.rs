//! A system description (`python-check/trailersim/data/*.system.json`) as a run: the
//! components and their FMUs (`$FMU_DIR`, else `dist/` of the repository holding the file),
//! the system's parameter overrides, its parameter links (a link's target takes its source's
//! value unless the system sets the target itself), the connections and the experiment. No
//! scenario: no inputs, no trim (those come resolved from `trailersim.native`).

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{Error, Result};
use crate::fmu::FmuCache;
use crate::spec::{ComponentSpec, RunSpec};

/// The first ancestor of `start` holding a `Cargo.toml` with a `[workspace]` table.
pub fn repo_root(start: &Path) -> Option<PathBuf> {
    let start = start.canonicalize().ok()?;
    start
        .ancestors()
        .find(|d| {
            std::fs::read_to_string(d.join("Cargo.toml"))
                .map(|t| t.contains("[workspace]"))
                .unwrap_or(false)
        })
        .map(Path::to_path_buf)
}

/// Where the packed FMUs are: the flag, `$FMU_DIR`, or `<repo>/dist` (the repository holding
/// `near`, else the current directory's).
pub fn fmu_dir(flag: Option<&Path>, near: &Path) -> PathBuf {
    if let Some(d) = flag {
        return d.to_path_buf();
    }
    if let Some(d) = std::env::var_os("FMU_DIR") {
        return PathBuf::from(d);
    }
    repo_root(near)
        .or_else(|| std::env::current_dir().ok().and_then(|c| repo_root(&c)))
        .map(|r| r.join("dist"))
        .unwrap_or_else(|| PathBuf::from("dist"))
}

/// 1-based line of the first line of `text` that holds every needle as a JSON string.
fn line_of(text: &str, needles: &[&str]) -> Option<usize> {
    let pats: Vec<String> = needles
        .iter()
        .map(|n| Value::from(*n).to_string())
        .collect();
    text.lines()
        .position(|l| pats.iter().all(|p| l.contains(p.as_str())))
        .map(|i| i + 1)
}

fn start_value(v: &crate::model::Variable) -> Option<Value> {
    use crate::model::VarType::*;
    let s = v.start.as_deref()?;
    Some(match v.ty {
        Real => Value::from(s.parse::<f64>().ok()?),
        Integer | Enumeration => Value::from(s.parse::<i64>().ok()?),
        Boolean => Value::from(s == "true" || s == "1"),
        String => return None,
    })
}

/// Reads `path` into a run from `start` to `stop` (the system's own step and ordering unless
/// given); FMUs are looked up in `fmus` and loaded through `cache` (to read start values).
pub fn load(path: &Path, fmus: &Path, stop: f64, cache: &FmuCache) -> Result<RunSpec> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("{name}: cannot read the system file: {e}")))?;
    let raw: Value = serde_json::from_str(&text)
        .map_err(|e| Error::input(format!("{name}:{}: invalid JSON: {e}", e.line())))?;
    let at = |entry: &str, needles: &[&str]| match line_of(&text, needles) {
        Some(l) => format!("{name}:{l}: {entry}"),
        None => format!("{name}: {entry}"),
    };
    let comps = raw
        .get("components")
        .and_then(Value::as_array)
        .ok_or_else(|| Error::input(format!("{name}: missing \"components\" (a list)")))?;
    let mut components = Vec::new();
    let mut parameters: Vec<(String, Value)> = Vec::new();
    for (i, c) in comps.iter().enumerate() {
        let (Some(cn), Some(fmu)) = (
            c.get("name").and_then(Value::as_str),
            c.get("fmu").and_then(Value::as_str),
        ) else {
            return Err(Error::input(format!(
                "{}: needs \"name\" and \"fmu\"",
                at(&format!("components[{i}]"), &[])
            )));
        };
        let p = fmus.join(fmu);
        let loaded = cache.get(&p).map_err(|e| {
            Error::input(format!(
                "{}: {e}",
                at(&format!("components[{i}] ({cn})"), &[cn])
            ))
        })?;
        components.push(ComponentSpec {
            name: cn.to_string(),
            fmu: p,
            guid: None,
        });
        if let Some(ps) = c.get("parameters").and_then(Value::as_object) {
            for (k, v) in ps {
                if loaded.info.variable(k).is_none() {
                    return Err(Error::input(format!(
                        "{}: parameters.{k}: {cn} ({fmu}) has no variable {k:?}",
                        at(&format!("components[{i}] ({cn})"), &[cn])
                    )));
                }
                parameters.push((format!("{cn}.{k}"), v.clone()));
            }
        }
    }
    let mut connections = Vec::new();
    for (i, pair) in raw
        .get("connections")
        .and_then(Value::as_array)
        .ok_or_else(|| Error::input(format!("{name}: missing \"connections\" (a list)")))?
        .iter()
        .enumerate()
    {
        match pair.as_array().map(|a| a.as_slice()) {
            Some([Value::String(a), Value::String(b)]) => connections.push((a.clone(), b.clone())),
            _ => {
                return Err(Error::input(format!(
                    "{}: expected [\"comp.output\", \"comp.input\"]",
                    at(&format!("connections[{i}] {pair}"), &[])
                )))
            }
        }
    }
    // parameter links: the target takes the source's value (system override or FMU start)
    let links = raw
        .get("parameter_links")
        .map(|pl| pl.get("links").unwrap_or(pl))
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    for (i, l) in links.iter().enumerate() {
        let entry = format!("parameter_links[{i}] {l}");
        let Some([Value::String(src), Value::String(dst)]) = l.as_array().map(|a| a.as_slice())
        else {
            return Err(Error::input(format!(
                "{name}: {entry}: expected [\"comp.param\", \"comp.param\"]"
            )));
        };
        if parameters.iter().any(|(k, _)| k == dst) {
            continue;
        }
        let value = match parameters.iter().find(|(k, _)| k == src) {
            Some((_, v)) => Some(v.clone()),
            None => {
                let (c, v) = src.split_once('.').unwrap_or(("", ""));
                let ci = components.iter().position(|x| x.name == c).ok_or_else(|| {
                    Error::input(format!(
                        "{}: source {src}: unknown component",
                        at(&entry, &[src, dst])
                    ))
                })?;
                let f = cache.get(&components[ci].fmu)?;
                let var = f.info.variable(v).ok_or_else(|| {
                    Error::input(format!(
                        "{}: source {src}: unknown variable",
                        at(&entry, &[src, dst])
                    ))
                })?;
                start_value(var)
            }
        };
        if let Some(v) = value {
            parameters.push((dst.clone(), v));
        }
    }
    let exp = raw.get("experiment").cloned().unwrap_or(Value::Null);
    let f = |k: &str, d: f64| exp.get(k).and_then(Value::as_f64).unwrap_or(d);
    let order = exp
        .get("gauss_seidel_order")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_else(|| components.iter().map(|c| c.name.clone()).collect());
    Ok(RunSpec {
        name: raw
            .get("name")
            .and_then(Value::as_str)
            .unwrap_or("system")
            .to_string(),
        components,
        connections,
        parameters,
        start_time: f("start_time", 0.0),
        stop_time: stop,
        step: f("step", 1e-3),
        ordering: exp
            .get("ordering")
            .and_then(Value::as_str)
            .unwrap_or("gauss-seidel")
            .to_string(),
        order,
        ..Default::default()
    })
}
