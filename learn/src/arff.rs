//! ARFF, Weka's attribute-relation file format (dense form), read and written so the
//! C4.5 learner ([`crate::c45`]) and Weka's J48 can be run on the very same data.
//!
//! ```text
//! % a comment
//! @relation weather
//! @attribute outlook {sunny, overcast, rainy}
//! @attribute temperature numeric
//! @attribute play {yes, no}
//! @data
//! sunny,85,no
//! ?,70,yes          (? is a missing value)
//! ```
//!
//! Numeric (`numeric`, `real`, `integer`) and nominal (`{a, b, ...}`) attributes are
//! read; `string`, `date`, relational attributes and the sparse `{i v, ...}` rows are
//! refused with the line that has them. The class is the last attribute (Weka's
//! default) and must be nominal. Reading never panics: every problem is an
//! [`ArffError`] naming the file and the line.

use std::fmt;
use std::path::Path;

use crate::c45::{AttrKind, Attribute, Case, Table};

/// Why an ARFF text was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ArffError {
    pub origin: String,
    /// 1-based line.
    pub line: Option<usize>,
    pub problem: String,
}

impl fmt::Display for ArffError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {}", self.problem)
    }
}

/// Splits a comma-separated list, honouring single and double quotes (with `\`
/// escapes inside them); every item is trimmed. `None` on an unterminated quote.
fn split_list(s: &str) -> Option<Vec<(String, bool)>> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = s.chars().peekable();
    loop {
        // Skip leading space.
        while chars.peek().is_some_and(|c| c.is_whitespace()) {
            chars.next();
        }
        match chars.peek().copied() {
            Some(q @ ('\'' | '"')) => {
                chars.next();
                loop {
                    match chars.next() {
                        None => return None,
                        Some('\\') => cur.push(chars.next()?),
                        Some(c) if c == q => break,
                        Some(c) => cur.push(c),
                    }
                }
                while chars.peek().is_some_and(|c| c.is_whitespace()) {
                    chars.next();
                }
                match chars.next() {
                    None => {
                        out.push((std::mem::take(&mut cur), true));
                        return Some(out);
                    }
                    Some(',') => {
                        out.push((std::mem::take(&mut cur), true));
                    }
                    Some(_) => return None,
                }
            }
            _ => {
                let mut raw = String::new();
                let mut ended = true;
                for c in chars.by_ref() {
                    if c == ',' {
                        ended = false;
                        break;
                    }
                    raw.push(c);
                }
                out.push((raw.trim().to_owned(), false));
                if ended {
                    return Some(out);
                }
            }
        }
    }
}

/// The first word of a header line and the rest (a name may be quoted).
fn name_and_rest(s: &str) -> Option<(String, &str)> {
    let s = s.trim_start();
    let first = s.chars().next()?;
    if first == '\'' || first == '"' {
        let mut name = String::new();
        let mut it = s.char_indices().skip(1);
        while let Some((i, c)) = it.next() {
            if c == '\\' {
                name.push(it.next()?.1);
            } else if c == first {
                return Some((name, &s[i + c.len_utf8()..]));
            } else {
                name.push(c);
            }
        }
        None
    } else {
        let end = s.find(char::is_whitespace).unwrap_or(s.len());
        Some((s[..end].to_owned(), &s[end..]))
    }
}

/// Reads an ARFF file.
pub fn read(path: &Path) -> Result<Table, ArffError> {
    let origin = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| ArffError {
        origin: origin.clone(),
        line: None,
        problem: e.to_string(),
    })?;
    let text = String::from_utf8(bytes).map_err(|e| ArffError {
        origin: origin.clone(),
        line: None,
        problem: format!("not UTF-8 ({e})"),
    })?;
    parse(&text, &origin)
}

/// Parses an ARFF text; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<Table, ArffError> {
    let fail = |line: usize, problem: String| ArffError {
        origin: origin.to_owned(),
        line: Some(line),
        problem,
    };
    let mut attributes: Vec<Attribute> = Vec::new();
    let mut in_data = false;
    let mut rows: Vec<(usize, Vec<Option<f64>>)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with('%') {
            continue;
        }
        if !in_data {
            let lower = l.to_ascii_lowercase();
            if lower.starts_with("@relation") {
                continue;
            }
            if lower.starts_with("@data") {
                in_data = true;
                if attributes.len() < 2 {
                    return Err(fail(
                        line,
                        format!(
                            "@data after {} attribute(s): at least one attribute and the class",
                            attributes.len()
                        ),
                    ));
                }
                continue;
            }
            if !lower.starts_with("@attribute") {
                return Err(fail(
                    line,
                    format!("{l:?}: expected @relation, @attribute or @data"),
                ));
            }
            let (name, rest) = name_and_rest(&l["@attribute".len()..])
                .ok_or_else(|| fail(line, "@attribute without a (closed) name".into()))?;
            if name.is_empty() {
                return Err(fail(line, "@attribute with an empty name".into()));
            }
            if attributes.iter().any(|a| a.name == name) {
                return Err(fail(line, format!("attribute {name:?} is declared twice")));
            }
            let ty = rest.trim();
            let kind = if let Some(inner) = ty.strip_prefix('{') {
                let inner = inner
                    .strip_suffix('}')
                    .ok_or_else(|| fail(line, format!("{name}: nominal values without '}}'")))?;
                let values: Vec<String> = split_list(inner)
                    .ok_or_else(|| fail(line, format!("{name}: an unterminated quote")))?
                    .into_iter()
                    .map(|(v, _)| v)
                    .collect();
                if values.iter().any(String::is_empty) {
                    return Err(fail(line, format!("{name}: an empty nominal value")));
                }
                for (k, v) in values.iter().enumerate() {
                    if values[..k].contains(v) {
                        return Err(fail(line, format!("{name}: value {v:?} listed twice")));
                    }
                }
                AttrKind::Discrete(values)
            } else {
                match ty.to_ascii_lowercase().as_str() {
                    "numeric" | "real" | "integer" => AttrKind::Continuous,
                    other => {
                        return Err(fail(
                            line,
                            format!(
                                "{name}: type {other:?} is not read here (numeric, real, integer or {{nominal values}})"
                            ),
                        ));
                    }
                }
            };
            attributes.push(Attribute { name, kind });
            continue;
        }
        if l.starts_with('{') {
            return Err(fail(line, "sparse rows are not read here".into()));
        }
        let cells =
            split_list(l).ok_or_else(|| fail(line, "an unterminated quote in the row".into()))?;
        if cells.len() != attributes.len() {
            return Err(fail(
                line,
                format!("{} values, expected {}", cells.len(), attributes.len()),
            ));
        }
        let mut values = Vec::with_capacity(cells.len());
        for ((cell, quoted), a) in cells.iter().zip(&attributes) {
            if cell == "?" && !quoted {
                values.push(None);
                continue;
            }
            match &a.kind {
                AttrKind::Continuous => {
                    let v: f64 = cell
                        .parse()
                        .map_err(|_| fail(line, format!("{}: {cell:?} is not a number", a.name)))?;
                    if !v.is_finite() {
                        return Err(fail(line, format!("{}: {cell:?} is not finite", a.name)));
                    }
                    values.push(Some(v));
                }
                AttrKind::Discrete(vs) => {
                    let k = vs.iter().position(|v| v == cell).ok_or_else(|| {
                        fail(line, format!("{}: {cell:?} is not one of {:?}", a.name, vs))
                    })?;
                    values.push(Some(k as f64));
                }
            }
        }
        rows.push((line, values));
    }
    if !in_data {
        return Err(ArffError {
            origin: origin.to_owned(),
            line: None,
            problem: "no @data section".into(),
        });
    }
    let Some(class_attr) = attributes.pop() else {
        return Err(ArffError {
            origin: origin.to_owned(),
            line: None,
            problem: "no attributes".into(),
        });
    };
    let AttrKind::Discrete(classes) = class_attr.kind else {
        return Err(ArffError {
            origin: origin.to_owned(),
            line: None,
            problem: format!(
                "the class (the last attribute, {:?}) is numeric; C4.5 needs a nominal class",
                class_attr.name
            ),
        });
    };
    let mut cases = Vec::with_capacity(rows.len());
    for (line, mut v) in rows {
        // A case with no class teaches nothing (C4.5 and Weka drop it).
        match v.pop().flatten() {
            Some(c) => cases.push(Case {
                values: v,
                class: c as usize,
                weight: 1.0,
            }),
            None => tracing::debug!(line, "a case without a class, dropped"),
        }
    }
    Ok(Table {
        relation: None,
        attributes,
        class_name: class_attr.name,
        classes,
        cases,
    })
}

fn quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '+'));
    if plain {
        s.to_owned()
    } else {
        let mut q = String::from("'");
        for c in s.chars() {
            if c == '\'' || c == '\\' {
                q.push('\\');
            }
            q.push(c);
        }
        q.push('\'');
        q
    }
}

/// The ARFF text of a table (numbers in Rust's shortest round-trip form, so a value
/// reads back bit for bit).
pub fn write(t: &Table, relation: &str) -> String {
    let mut out = format!("@relation {}\n\n", quote(relation));
    let class = Attribute {
        name: t.class_name.clone(),
        kind: AttrKind::Discrete(t.classes.clone()),
    };
    for a in t.attributes.iter().chain(std::iter::once(&class)) {
        out.push_str("@attribute ");
        out.push_str(&quote(&a.name));
        match &a.kind {
            AttrKind::Continuous => out.push_str(" numeric\n"),
            AttrKind::Discrete(vs) => {
                let vs: Vec<String> = vs.iter().map(|v| quote(v)).collect();
                out.push_str(&format!(" {{{}}}\n", vs.join(",")));
            }
        }
    }
    out.push_str("\n@data\n");
    for c in &t.cases {
        let mut cells: Vec<String> = Vec::with_capacity(c.values.len() + 1);
        for (v, a) in c.values.iter().zip(&t.attributes) {
            cells.push(match (v, &a.kind) {
                (None, _) => "?".into(),
                (Some(x), AttrKind::Continuous) => format!("{x}"),
                (Some(x), AttrKind::Discrete(vs)) => {
                    quote(vs.get(*x as usize).map_or("?", String::as_str))
                }
            });
        }
        cells.push(quote(t.classes.get(c.class).map_or("?", String::as_str)));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_quotes_missing_and_comments() {
        let t = parse(
            "% c\n@relation r\n@attribute 'a b' {x, 'y z'}\n@attribute n real\n@attribute c {p,q}\n@data\n'y z', 1.5, q\nx,?,p\n?,2,?\n",
            "t.arff",
        )
        .unwrap();
        assert_eq!(t.attributes[0].name, "a b");
        assert_eq!(t.cases.len(), 2, "the case without a class is dropped");
        assert_eq!(t.cases[0].values, vec![Some(1.0), Some(1.5)]);
        assert_eq!(t.cases[1].values, vec![Some(0.0), None]);
        assert_eq!(t.cases[1].class, 0);
        let back = parse(&write(&t, "r"), "w.arff").unwrap();
        assert_eq!(back, t);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(
            "@relation r\n@attribute a numeric\n@attribute c {p,q}\n@data\n1,p\nx,q\n",
            "t.arff",
        )
        .unwrap_err();
        assert_eq!(e.line, Some(6));
        assert!(e.to_string().starts_with("t.arff:6: a:"), "{e}");
        let e = parse("@relation r\n@attribute a string\n", "s.arff").unwrap_err();
        assert_eq!(e.line, Some(2));
        let e = parse(
            "@attribute a numeric\n@attribute c numeric\n@data\n1,2\n",
            "n.arff",
        )
        .unwrap_err();
        assert!(e.problem.contains("nominal class"), "{e}");
    }
}
