//! `docs/parameters.md`: every FMU's variables as Markdown tables, from the same table as
//! the code and the description (written by `fmu-pack --update-descriptions`, checked by
//! `tests/parameters_doc.rs`).

use super::model::Model;
use super::table::{Kind, Meta};
use crate::decl::Var;

/// The heading line of the whole document.
pub const HEADER: &str = "# Parameters and variables of the FMUs\n\n\
Generated from the declarations (`declare!` in `src/physics/*.rs`) by \
`cargo run --release -p fmu-pack -- --update-descriptions`; do not edit. Units are SI as \
computed; \"shown in\" is the display unit of the description. Values outside [min, max] are \
refused by the FMU; outside the plausible range a run is warned. vr is the value reference \
(per type).\n";

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

struct Row {
    meta: Meta,
    ty: &'static str,
    unit: String,
    shown: String,
    start: String,
    min: String,
    max: String,
    plausible: String,
}

fn row<M, T: Copy + ToString>(v: &Var<M, T>, ty: &'static str, defaults: &M) -> Row {
    let shown = match v.display_unit {
        Some(d) => d.to_string(),
        None if v.unit == "rad" => "deg".to_string(),
        None => String::new(),
    };
    let min = opt(v.min);
    Row {
        meta: v.meta,
        ty,
        unit: v.unit.to_string(),
        shown,
        start: if v.meta.kind.has_start() {
            v.get(defaults).to_string()
        } else {
            String::new()
        },
        min,
        max: opt(v.max),
        plausible: v
            .plausible
            .map(|(lo, hi)| format!("{} … {}", lo.to_string(), hi.to_string()))
            .unwrap_or_default(),
    }
}

/// The section of one FMU: its parameters, inputs and outputs, each in declaration order.
pub fn section<M: Model>() -> String {
    let info = M::info();
    let table = M::table();
    let defaults = M::new();
    let rows: Vec<Row> = (table.reals.iter().map(|v| row(v, "Real", &defaults)))
        .chain(table.integers.iter().map(|v| row(v, "Integer", &defaults)))
        .chain(table.booleans.iter().map(|v| row(v, "Boolean", &defaults)))
        .collect();
    let mut out = format!(
        "\n## {} (`{}`)\n\n{}\n",
        info.model_name,
        info.model_identifier,
        cell(info.description)
    );
    let groups: [(&str, &dyn Fn(Kind) -> bool); 3] = [
        ("Parameters", &|k| k == Kind::Parameter),
        ("Inputs", &|k| k == Kind::Input),
        ("Outputs", &|k: Kind| k.is_output()),
    ];
    for (title, wanted) in groups {
        let mut group: Vec<&Row> = rows.iter().filter(|r| wanted(r.meta.kind)).collect();
        if group.is_empty() {
            continue;
        }
        group.sort_by_key(|r| (r.ty != "Real", r.ty != "Integer", r.meta.vr));
        out.push_str(&format!(
            "\n### {title}\n\n| name | vr | type | unit | shown in | {} | min | max | plausible | description |\n|---|---|---|---|---|---|---|---|---|---|\n",
            if title == "Outputs" { "variability" } else { "default" }
        ));
        for r in group {
            let start = if title == "Outputs" {
                r.meta.kind.variability(r.ty == "Real").to_string()
            } else {
                r.start.clone()
            };
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                r.meta.name,
                r.meta.vr,
                r.ty,
                cell(&r.unit),
                cell(&r.shown),
                start,
                r.min,
                r.max,
                r.plausible,
                cell(r.meta.description)
            ));
        }
    }
    out
}
