//! An SSP 1.0 archive (`.ssp`: `SystemStructure.ssd` + the FMUs and parameter sets it names)
//! as a run: the components in the order of `<ssd:Elements>`, their parameter bindings
//! (`.ssv` files or inline, names relative to the component, a binding's `prefix` removed),
//! the connections, the `DefaultExperiment` (start, stop) and the step of the Open
//! Simulation Platform annotation (`osp:FixedStepAlgorithm baseStepSize`). The archive
//! carries no Gauss–Seidel order, so it runs Jacobi — the scheme of libcosim and Ecos — unless
//! told otherwise.

use std::io::Read;
use std::path::Path;

use serde_json::Value;

use crate::error::{Error, Result};
use crate::spec::{ComponentSpec, RunSpec};

/// A run of an archive; the archive's files are unpacked into `dir` for as long as it lives.
pub struct SspRun {
    pub spec: RunSpec,
    pub dir: tempfile::TempDir,
}

fn local<'a>(n: &roxmltree::Node<'a, '_>) -> &'a str {
    n.tag_name().name()
}

fn children<'a, 'i>(
    n: roxmltree::Node<'a, 'i>,
    name: &'static str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> {
    n.children()
        .filter(move |c| c.is_element() && local(c) == name)
}

fn parameter_set(
    doc: &roxmltree::Document,
    comp: &str,
    prefix: &str,
    origin: &str,
    out: &mut Vec<(String, Value)>,
) -> Result<()> {
    for p in doc
        .descendants()
        .filter(|n| n.is_element() && local(n) == "Parameter")
    {
        let name = p.attribute("name").unwrap_or("");
        let name = name.strip_prefix(prefix).unwrap_or(name);
        let Some(v) = p.children().find(|c| c.is_element()) else {
            continue;
        };
        let raw = v.attribute("value").unwrap_or("");
        let bad = || {
            Error::input(format!(
                "{origin}: parameter {name}: value {raw:?} is not a {}",
                local(&v)
            ))
        };
        let value = match local(&v) {
            "Real" => Value::from(raw.parse::<f64>().map_err(|_| bad())?),
            "Integer" | "Enumeration" => Value::from(raw.parse::<i64>().map_err(|_| bad())?),
            "Boolean" => Value::from(match raw {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad()),
            }),
            other => {
                return Err(Error::input(format!(
                    "{origin}: parameter {name}: {other} values are not supported"
                )))
            }
        };
        out.push((format!("{comp}.{name}"), value));
    }
    Ok(())
}

/// Reads `path`; `stop` overrides the archive's stop time.
pub fn load(path: &Path, stop: Option<f64>) -> Result<SspRun> {
    let name = path.display().to_string();
    if !path.is_file() {
        return Err(Error::input(format!("{name}: no such SSP archive")));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::input(format!("{name}: {e}")))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| Error::input(format!("{name}: not a zip archive: {e}")))?;
    let dir = tempfile::Builder::new()
        .prefix("cosim_ssp_")
        .tempdir()
        .map_err(|e| Error::run(format!("{name}: cannot unpack: {e}")))?;
    zip.extract(dir.path())
        .map_err(|e| Error::input(format!("{name}: cannot unpack: {e}")))?;
    let mut ssd = String::new();
    std::fs::File::open(dir.path().join("SystemStructure.ssd"))
        .and_then(|mut f| f.read_to_string(&mut ssd))
        .map_err(|e| Error::input(format!("{name}: SystemStructure.ssd: {e}")))?;
    let origin = format!("{name}: SystemStructure.ssd");
    let doc =
        roxmltree::Document::parse(&ssd).map_err(|e| Error::input(format!("{origin}: {e}")))?;
    let root = doc.root_element();
    let system = children(root, "System")
        .next()
        .ok_or_else(|| Error::input(format!("{origin}: no <ssd:System>")))?;
    let mut components = Vec::new();
    let mut parameters = Vec::new();
    if let Some(elements) = children(system, "Elements").next() {
        for (i, c) in children(elements, "Component").enumerate() {
            let cn = c.attribute("name").unwrap_or("");
            let src = c.attribute("source").unwrap_or("");
            let what = format!("{origin}: Elements/Component[{i}] ({cn})");
            if cn.is_empty() || !src.ends_with(".fmu") {
                return Err(Error::input(format!(
                    "{what}: needs a name and an .fmu source (have {src:?})"
                )));
            }
            components.push(ComponentSpec {
                name: cn.to_string(),
                fmu: dir.path().join(src),
                guid: None,
            });
            for b in
                children(c, "ParameterBindings").flat_map(|pb| children(pb, "ParameterBinding"))
            {
                let prefix = b.attribute("prefix").unwrap_or("");
                if let Some(s) = b.attribute("source") {
                    let text = std::fs::read_to_string(dir.path().join(s))
                        .map_err(|e| Error::input(format!("{what}: parameter binding {s}: {e}")))?;
                    let d = roxmltree::Document::parse(&text)
                        .map_err(|e| Error::input(format!("{name}: {s}: {e}")))?;
                    parameter_set(&d, cn, prefix, &format!("{name}: {s}"), &mut parameters)?;
                } else {
                    // inline ParameterValues: parse the subtree as it stands
                    let sub = &ssd[b.range()];
                    let wrapped = format!(
                        "<w xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
                         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
                         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\">{sub}</w>"
                    );
                    let d = roxmltree::Document::parse(&wrapped).map_err(|e| {
                        Error::input(format!("{what}: inline parameter binding: {e}"))
                    })?;
                    parameter_set(&d, cn, prefix, &what, &mut parameters)?;
                }
            }
        }
    }
    let mut connections = Vec::new();
    if let Some(conns) = children(system, "Connections").next() {
        for (i, c) in children(conns, "Connection").enumerate() {
            let a = |k| c.attribute(k).unwrap_or("");
            if a("startElement").is_empty() || a("endElement").is_empty() {
                return Err(Error::input(format!(
                    "{origin}: Connections/Connection[{i}]: a connection to the system's own connectors is not supported"
                )));
            }
            connections.push((
                format!("{}.{}", a("startElement"), a("startConnector")),
                format!("{}.{}", a("endElement"), a("endConnector")),
            ));
        }
    }
    let exp = children(root, "DefaultExperiment").next();
    let start = exp
        .and_then(|e| e.attribute("startTime"))
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let archive_stop: Option<f64> = exp
        .and_then(|e| e.attribute("stopTime"))
        .and_then(|s| s.parse().ok());
    let step: Option<f64> = doc
        .descendants()
        .find(|n| n.is_element() && local(n) == "FixedStepAlgorithm")
        .and_then(|n| n.attribute("baseStepSize"))
        .and_then(|s| s.parse().ok());
    let stop = stop.or(archive_stop).ok_or_else(|| {
        Error::input(format!(
            "{origin}: the archive has no DefaultExperiment stopTime: give --stop"
        ))
    })?;
    let spec = RunSpec {
        name: system.attribute("name").unwrap_or("ssp").to_string(),
        components,
        connections,
        parameters,
        start_time: start,
        stop_time: stop,
        step: step.unwrap_or(f64::NAN),
        ordering: "jacobi".into(),
        ..Default::default()
    };
    Ok(SspRun { spec, dir })
}
