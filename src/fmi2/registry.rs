//! The value-reference registry `modelDescription/<id>.vrs`: every variable an FMU ever
//! had, with its value reference. Value references are derived from the declaration (see
//! `crate::decl`); the registry makes a change to one of them an error instead of a silent
//! renumbering. `fmu-pack --update-descriptions` appends new variables and marks removed ones
//! `retired` (their value reference stays taken); `tests/value_references.rs` checks that
//! the checked-in registry is what the tables give now.

use super::table::{Meta, Table};

const HEADER: &str = "# Value references: append-only. Written by `cargo run --release -p fmu-pack -- \
--update-descriptions`,\n# checked by tests/value_references.rs. A removed variable stays as `retired`: \
its value\n# reference is never given to another (declare it `retired` in its model).\n";

#[derive(Debug, Clone, PartialEq)]
struct Entry {
    ty: String,
    vr: u32,
    name: String,
    retired: bool,
}

fn parse(text: &str) -> Result<Vec<Entry>, String> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let bad = || format!("line {}: {line:?} is not `Type vr name [retired]`", i + 1);
        let f: Vec<&str> = line.split_whitespace().collect();
        let (ty, vr, name, retired) = match f[..] {
            [ty, vr, name] => (ty, vr, name, false),
            [ty, vr, name, "retired"] => (ty, vr, name, true),
            _ => return Err(bad()),
        };
        out.push(Entry {
            ty: ty.to_string(),
            vr: vr.parse().map_err(|_| bad())?,
            name: name.to_string(),
            retired,
        });
    }
    Ok(out)
}

fn current<M>(table: &Table<M>) -> Vec<(&'static str, &Meta)> {
    (table.reals.iter().map(|v| ("Real", &v.meta)))
        .chain(table.integers.iter().map(|v| ("Integer", &v.meta)))
        .chain(table.booleans.iter().map(|v| ("Boolean", &v.meta)))
        .collect()
}

/// The registry after `table`, given the previous one (`old`, possibly empty): the old
/// entries in their order (removed ones marked `retired`), then the new variables. Refuses a
/// variable whose value reference changed and a value reference given to a second variable.
pub fn update<M>(old: &str, table: &Table<M>) -> Result<String, String> {
    let mut entries = parse(old)?;
    let now = current(table);
    for e in &mut entries {
        match now.iter().find(|(ty, m)| *ty == e.ty && m.name == e.name) {
            Some((_, m)) if m.vr != e.vr => {
                return Err(format!(
                    "{} {} has value reference {} but had {}: value references never change; \
                     append new variables at the end of the declaration",
                    e.ty, e.name, m.vr, e.vr
                ))
            }
            Some(_) => e.retired = false,
            None => e.retired = true,
        }
    }
    for e in &entries {
        if let Some((_, m)) = now
            .iter()
            .find(|(ty, m)| *ty == e.ty && m.vr == e.vr && m.name != e.name)
        {
            return Err(format!(
                "{} {} takes value reference {}, which belongs to {} {}: declare {} `retired` \
                 instead of deleting it",
                e.ty, m.name, e.vr, e.ty, e.name, e.name
            ));
        }
    }
    for (ty, m) in &now {
        if !entries.iter().any(|e| e.ty == *ty && e.name == m.name) {
            entries.push(Entry {
                ty: ty.to_string(),
                vr: m.vr,
                name: m.name.to_string(),
                retired: false,
            });
        }
    }
    let mut text = String::from(HEADER);
    for e in &entries {
        let retired = if e.retired { " retired" } else { "" };
        text.push_str(&format!("{} {} {}{retired}\n", e.ty, e.vr, e.name));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decl::{Kind, Opts, Var};

    /// A row of a table whose holder is one f64 (the row's field, at offset 0).
    const fn var(vr: u32, name: &'static str) -> Var<f64, f64> {
        // SAFETY: an f64 holder is its own f64 field at offset 0.
        unsafe { Var::new(vr, name, Kind::Input, "1", "x", Opts::NONE, 0) }
    }

    fn table(vars: &'static [Var<f64, f64>]) -> Table<f64> {
        Table::new(vars, &[], &[])
    }

    #[test]
    fn appends_and_retires() {
        static V1: [Var<f64, f64>; 2] = [var(0, "a"), var(1, "b")];
        let first = update("", &table(&V1)).unwrap();
        assert!(first.ends_with("Real 0 a\nReal 1 b\n"), "{first}");
        // b removed, its slot kept; c appended.
        static V2: [Var<f64, f64>; 2] = [var(0, "a"), var(2, "c")];
        let second = update(&first, &table(&V2)).unwrap();
        assert!(
            second.ends_with("Real 0 a\nReal 1 b retired\nReal 2 c\n"),
            "{second}"
        );
        assert_eq!(update(&second, &table(&V2)).unwrap(), second);
    }

    #[test]
    fn refuses_a_renumbering_and_a_reused_slot() {
        static V1: [Var<f64, f64>; 2] = [var(0, "a"), var(1, "b")];
        let first = update("", &table(&V1)).unwrap();
        static MOVED: [Var<f64, f64>; 2] = [var(0, "b"), var(1, "a")];
        let e = update(&first, &table(&MOVED)).unwrap_err();
        assert!(e.contains("Real a has value reference 1 but had 0"), "{e}");
        static REUSED: [Var<f64, f64>; 2] = [var(0, "a"), var(1, "c")];
        let e = update(&first, &table(&REUSED)).unwrap_err();
        assert!(
            e.contains("Real c takes value reference 1, which belongs to Real b"),
            "{e}"
        );
    }
}
