//! `documentation/index.html` of an FMU: what it is, its equations and every variable with
//! its unit, from the same table as the code and the description. The equations are the
//! model's sections of the spec (`docs/spec/equations.md`), rendered from its Markdown, so
//! that they are written once.

use pulldown_cmark::{html, Event, Options, Parser, Tag, TagEnd};

use super::model::Model;
use super::table::Meta;

/// The spec, as the repository holds it.
const SPEC: &str = include_str!("../../docs/spec/equations.md");

/// The section number and level of a numbered Markdown heading (`## 4. Hitch` → ("4", 2),
/// `### 4.1 Sampling` → ("4.1", 3)).
fn heading(line: &str) -> Option<(&str, usize)> {
    let level = line.bytes().take_while(|&b| b == b'#').count();
    let rest = line[level..].strip_prefix(' ')?;
    let number = rest.split_whitespace().next()?.trim_end_matches('.');
    (level >= 2 && number.split('.').all(|p| p.parse::<u32>().is_ok())).then_some((number, level))
}

/// The Markdown of `spec §number`: its heading and everything up to the next heading of the
/// same or a higher level (its subsections included).
pub fn spec_section(number: &str) -> Option<&'static str> {
    let mut start = None;
    let mut at = 0;
    for line in SPEC.split_inclusive('\n') {
        let level = line.bytes().take_while(|&b| b == b'#').count();
        if level > 0 {
            match start {
                None if heading(line.trim_end()).is_some_and(|(n, _)| n == number) => {
                    start = Some((at, level))
                }
                Some((from, l)) if level <= l => return Some(&SPEC[from..at]),
                _ => {}
            }
        }
        at += line.len();
    }
    start.map(|(from, _)| &SPEC[from..])
}

/// HTML of the model's spec sections, headings one level down (the page's `<h2>` is theirs).
fn equations_html(sections: &[&str]) -> String {
    let mut out = String::new();
    for number in sections {
        let md = spec_section(number).unwrap_or_else(|| {
            panic!("ModelInfo cites spec §{number}, which docs/spec/equations.md does not have")
        });
        let events = Parser::new_ext(md, Options::ENABLE_TABLES).map(|e| match e {
            Event::Start(Tag::Heading {
                level,
                id,
                classes,
                attrs,
            }) => Event::Start(Tag::Heading {
                level: (level as usize + 1).try_into().unwrap_or(level),
                id,
                classes,
                attrs,
            }),
            Event::End(TagEnd::Heading(level)) => Event::End(TagEnd::Heading(
                (level as usize + 1).try_into().unwrap_or(level),
            )),
            e => e,
        });
        html::push_html(&mut out, events);
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn row(out: &mut String, m: &Meta, real: bool, unit: &str, start: String, range: String) {
    // <Outputs> and <InitialUnknowns> of the description, in words (contract §7.6)
    let deps = if m.kind.is_output() {
        let direct = if m.depends_on.is_empty() {
            "state only".to_string()
        } else {
            m.depends_on.join(", ")
        };
        if m.init_depends_on.is_empty() {
            direct
        } else {
            format!("{direct}; initially also {}", m.init_depends_on.join(", "))
        }
    } else {
        String::new()
    };
    out.push_str(&format!(
        "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        escape(m.name),
        m.vr,
        m.kind.causality(),
        m.kind.variability(real),
        escape(unit),
        start,
        range,
        escape(&deps),
        escape(m.description)
    ));
}

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

pub fn index_html<M: Model>() -> String {
    let info = M::info();
    let table = M::table();
    let defaults = M::new();
    let mut rows = String::new();
    for v in table.reals {
        let start = if v.meta.kind.has_start() {
            v.get(&defaults).to_string()
        } else {
            String::new()
        };
        let range = format!("[{}, {}]", opt(v.min), opt(v.max));
        row(&mut rows, &v.meta, true, v.unit, start, range);
    }
    for v in table.integers {
        let start = if v.meta.kind.has_start() {
            v.get(&defaults).to_string()
        } else {
            String::new()
        };
        row(
            &mut rows,
            &v.meta,
            false,
            "",
            start,
            format!("[{}, {}]", opt(v.min), opt(v.max)),
        );
    }
    for v in table.booleans {
        let start = if v.meta.kind.has_start() {
            v.get(&defaults).to_string()
        } else {
            String::new()
        };
        row(&mut rows, &v.meta, false, "", start, String::new());
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style>
</head><body>
<h1>{name} <small>(modelIdentifier <code>{id}</code>)</small></h1>
<p>{description}</p>
<p>FMI 2.0 Co-Simulation. Default communication step {step} s; variable steps are accepted.
Inputs are held constant over each step. SI units throughout; angles in rad (shown in deg).</p>
<h2>Equations (spec {cited}, <code>docs/spec/equations.md</code>)</h2>
{equations}
<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>[min, max]</th><th>direct feed-through</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        name = escape(info.model_name),
        id = info.model_identifier,
        description = escape(info.description),
        step = info.default_step,
        cited = info
            .spec_sections
            .iter()
            .map(|n| format!("§{n}"))
            .collect::<Vec<_>>()
            .join(", "),
        equations = equations_html(info.spec_sections),
        rows = rows
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_section_runs_to_the_next_heading_of_its_level() {
        let car = spec_section("1").expect("spec §1");
        assert!(car.starts_with("## 1. Car"), "{car:.40}");
        assert!(car.contains("### 1.1 "), "§1 includes its subsections");
        assert!(!car.contains("## 2. Trailer"));
        let sub = spec_section("1.1").expect("spec §1.1");
        assert!(sub.starts_with("### 1.1 ") && !sub.contains("## 2."));
        assert_eq!(spec_section("99"), None);
    }

    #[test]
    fn the_rendered_section_is_html_with_its_table() {
        let html = equations_html(&["4"]);
        assert!(html.starts_with("<h3>4. Hitch"), "{html:.60}");
        assert!(html.contains("<table>") && html.contains("<td>tau_lc, sigma_lc, bias, seed</td>"));
        assert!(html.contains("<h4>4.1 Sampling"));
    }
}
