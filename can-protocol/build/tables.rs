//! The DBC's named value tables (`VAL_TABLE_`) and which signal uses which.
//!
//! Every signal with value descriptions (`VAL_`) must carry exactly the content of one
//! named table: that name becomes the Rust enum in `can_protocol::vocab`. Shared by the
//! build script and by `tests/vocab.rs`, which checks the refusals below.

use can_dbc::{Dbc, Message, NumericValue, Signal, ValDescription, ValueType};

/// One `VAL_TABLE_` and the signals that use it.
#[derive(Debug)]
pub struct Table {
    /// Its name in the DBC, and the name of its Rust enum.
    pub name: String,
    /// Raw value and description, in raw order.
    pub values: Vec<(u8, String)>,
    /// `(message, signal)` of every signal whose `VAL_` lines are this table.
    pub users: Vec<(String, String)>,
}

impl Table {
    /// Whether `signal` of `message` uses this table.
    pub fn is_used_by(&self, message: &str, signal: &str) -> bool {
        self.users.iter().any(|(m, s)| m == message && s == signal)
    }
}

/// The named tables of `dbc` with their users, or why a signal's `VAL_` lines do not
/// name exactly one of them.
pub fn named_tables(dbc: &Dbc) -> Result<Vec<Table>, String> {
    let mut tables = Vec::new();
    for t in &dbc.value_tables {
        if tables.iter().any(|x: &Table| x.name == t.name) {
            return Err(format!("VAL_TABLE_ {} is defined twice", t.name));
        }
        tables.push(Table {
            values: checked_values(&t.name, &t.descriptions)?,
            name: checked_ident("VAL_TABLE_", &t.name)?.to_string(),
            users: Vec::new(),
        });
    }
    for m in &dbc.messages {
        for s in &m.signals {
            if let Some(vs) = dbc.value_descriptions_for_signal(m.id, &s.name) {
                let i = table_of(&tables, m, s, vs)?;
                check_signal(m, s, &tables[i])?;
                tables[i].users.push((m.name.clone(), s.name.clone()));
            }
        }
    }
    Ok(tables)
}

/// The one table whose content equals the `VAL_` lines `vs` of signal `s`.
fn table_of(
    tables: &[Table],
    m: &Message,
    s: &Signal,
    vs: &[ValDescription],
) -> Result<usize, String> {
    let mut want: Vec<(i64, &str)> = vs.iter().map(|v| (v.id, v.description.as_str())).collect();
    want.sort_unstable();
    let same = |t: &Table| {
        t.values.len() == want.len()
            && t.values
                .iter()
                .zip(&want)
                .all(|((r, n), (id, d))| i64::from(*r) == *id && n == d)
    };
    let hits: Vec<usize> = (0..tables.len()).filter(|&i| same(&tables[i])).collect();
    match hits[..] {
        [i] => Ok(i),
        [] => {
            let body: Vec<String> = want.iter().map(|(id, d)| format!("{id} {d:?}")).collect();
            Err(format!(
                "{}.{} has value descriptions (VAL_) that match no VAL_TABLE_; name them by \
                 adding (under any name: it becomes the enum in can_protocol::vocab)\n  \
                 VAL_TABLE_ {}{} {} ;",
                m.name,
                s.name,
                m.name,
                s.name,
                body.join(" ")
            ))
        }
        _ => {
            let names: Vec<&str> = hits.iter().map(|&i| tables[i].name.as_str()).collect();
            Err(format!(
                "{}.{}: its value descriptions (VAL_) match VAL_TABLE_ {} alike; remove all \
                 but one of them",
                m.name,
                s.name,
                names.join(" and ")
            ))
        }
    }
}

/// A table's values in raw order, each fitting the `u8` of `ValueTable::raw`, each raw
/// value and each name once.
fn checked_values(
    table: &str,
    descriptions: &[ValDescription],
) -> Result<Vec<(u8, String)>, String> {
    let mut values = Vec::new();
    for v in descriptions {
        let raw = u8::try_from(v.id)
            .map_err(|_| format!("VAL_TABLE_ {table}: raw value {} does not fit in u8", v.id))?;
        let name = checked_ident(&format!("VAL_TABLE_ {table}: value {raw}"), &v.description)?;
        if values.iter().any(|(r, n)| *r == raw || n == name) {
            return Err(format!(
                "VAL_TABLE_ {table}: raw value {raw} or name {name:?} appears twice"
            ));
        }
        values.push((raw, name.to_string()));
    }
    values.sort_unstable();
    Ok(values)
}

/// `name` if it can stand as a Rust type or variant name as it is (`CommandInvalid`).
fn checked_ident<'a>(what: &str, name: &'a str) -> Result<&'a str, String> {
    let mut chars = name.chars();
    let upper = chars.next().is_some_and(|c| c.is_ascii_uppercase());
    if upper && chars.all(|c| c.is_ascii_alphanumeric()) && name != "Self" {
        Ok(name)
    } else {
        Err(format!(
            "{what}: {name:?} must be an UpperCamelCase identifier (A-Z, a-z, 0-9)"
        ))
    }
}

/// A table signal's raw value is its physical value and a `u8`, and every named value
/// lies inside its DBC range, so the typed builders can never refuse one.
fn check_signal(m: &Message, s: &Signal, t: &Table) -> Result<(), String> {
    let (min, max) = (num(&s.min), num(&s.max));
    let plain = s.factor == 1.0 && s.offset == 0.0 && matches!(s.value_type, ValueType::Unsigned);
    if !plain || s.size > 8 {
        return Err(format!(
            "{}.{} uses VAL_TABLE_ {}: it must be unsigned, at most 8 bits, with factor 1 \
             and offset 0",
            m.name, s.name, t.name
        ));
    }
    match t
        .values
        .iter()
        .find(|(r, _)| !(min..=max).contains(&f64::from(*r)))
    {
        Some((r, n)) => Err(format!(
            "{}.{}: value {r} ({n}) of VAL_TABLE_ {} lies outside its range [{min}, {max}]",
            m.name, s.name, t.name
        )),
        None => Ok(()),
    }
}

/// A DBC number as `f64`.
pub fn num(v: &NumericValue) -> f64 {
    match v {
        NumericValue::Uint(u) => *u as f64,
        NumericValue::Int(i) => *i as f64,
        NumericValue::Double(d) => *d,
    }
}
