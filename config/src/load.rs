//! Loading an agreement from TOML text, with every problem located by line and column.
//!
//! Three passes, none of which stops at the first problem:
//! 1. **Syntax.** `toml`'s recoverable parser reports every syntax error it can. If there is
//!    any, the later passes are skipped: checking a half-parsed document would only report
//!    echoes of the syntax errors.
//! 2. **Schema.** The document is deserialized into [`AgreementDoc`] (which denies unknown
//!    fields). On an error the offending entry is removed from the parsed tree and
//!    deserialization runs again, so that every unknown field (a typo, usually), wrong type
//!    and missing field is reported, not just the first. A wrong value goes with its key; a
//!    table that lacks a required field goes as a whole; a "missing field" that a removal
//!    caused is an echo and is not reported.
//! 3. **Content.** If the document deserialized with at most unknown fields removed (any
//!    other removal leaves a document that is not the one written), validation runs
//!    over it and reports findings by field path, which are then given the line and column
//!    of that field through the spans the parser kept ([`toml::Spanned`] on every key and
//!    value of the [`toml::de::DeTable`] tree).

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeArray, DeTable, DeValue};

use crate::agreement::{Agreement, AgreementDoc};
use crate::error::{AgreementErrors, Diagnostic, FieldPath, LineCol, Problem, Related, Segment};

/// How many schema errors one file may report before the pass gives up. Each costs a
/// re-deserialization, so a pathological file (thousands of typos) stays cheap.
const MAX_SCHEMA_ERRORS: usize = 64;

pub(crate) fn from_toml(text: &str, origin: &str) -> Result<Agreement, AgreementErrors> {
    let at = |offset: usize| Some(LineCol::of_offset(text, offset));
    let (root, syntax) = DeTable::parse_recoverable(text);
    if !syntax.is_empty() {
        let diagnostics = syntax
            .iter()
            .map(|e| {
                let offset = e.span().map_or(0, |s| s.start);
                Diagnostic {
                    origin: origin.to_owned(),
                    at: at(offset),
                    // A half-parsed tree gives misleading paths; the line says where.
                    field: FieldPath::root(),
                    problem: Problem::Syntax(e.message().trim().to_owned()),
                    see_also: None,
                }
            })
            .collect();
        return Err(AgreementErrors::new(diagnostics).unwrap_or_else(|| unreachable_empty(origin)));
    }

    let mut diagnostics = Vec::new();
    let mut work = root.clone();
    let root_span = root.span();
    // Keys removed to get past a schema error: (span of the table they were in, key).
    let mut removed: Vec<(Range<usize>, String)> = Vec::new();
    // Whether a removal took away something the schema knows (rather than an unknown
    // field): the document that deserializes afterwards is then not the one written, and
    // its content is not checked, lest the removal itself be reported.
    let mut mutilated = false;
    let mut steps = 0;
    let doc = loop {
        steps += 1;
        match AgreementDoc::deserialize(toml::de::Deserializer::from(work.clone())) {
            Ok(doc) => break Some(doc),
            Err(_) if steps > 4 * MAX_SCHEMA_ERRORS || diagnostics.len() >= MAX_SCHEMA_ERRORS => {
                break None;
            }
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                let message = e.message().trim().to_owned();
                let missing = missing_field(&message).map(str::to_owned);
                let echo = missing
                    .as_ref()
                    .is_some_and(|field| removed.iter().any(|(s, k)| *s == span && k == field));
                let step = if let Some(name) = &missing {
                    if !echo {
                        let field = if span == root_span {
                            FieldPath::root()
                        } else {
                            path_at(&root, &span)
                        };
                        diagnostics.push(schema_diagnostic(
                            origin,
                            at(span.start),
                            field.key(name.clone()),
                            message,
                        ));
                    }
                    // A table that lacks a required field goes as a whole.
                    mutilated = true;
                    if span == root_span {
                        None
                    } else {
                        remove_table_with_span(&mut work, &span)
                    }
                } else {
                    diagnostics.push(schema_diagnostic(
                        origin,
                        at(span.start),
                        path_at(&root, &span),
                        message.clone(),
                    ));
                    mutilated |= !message.starts_with("unknown field");
                    remove_entry_at(&mut work, &span)
                };
                match step {
                    Some(Removal::Key { table, key }) => removed.push((table, key)),
                    Some(Removal::Element) => {}
                    None => break None,
                }
            }
        }
    };
    let doc = doc.filter(|_| !mutilated);

    if let Some(doc) = &doc {
        for f in doc.check().0 {
            let locate =
                |p: &FieldPath| span_of(&root, p).map(|s| LineCol::of_offset(text, s.start));
            diagnostics.push(Diagnostic {
                origin: origin.to_owned(),
                at: locate(&f.path),
                see_also: f.see_also.map(|field| Related {
                    at: locate(&field),
                    field,
                }),
                field: f.path,
                problem: f.problem,
            });
        }
    }
    match (AgreementErrors::new(diagnostics), doc) {
        (Some(errors), _) => Err(errors),
        (None, Some(doc)) => Agreement::sealed(doc, origin),
        // The loop only yields no document after recording a diagnostic.
        (None, None) => Err(unreachable_empty(origin)),
    }
}

fn schema_diagnostic(
    origin: &str,
    at: Option<LineCol>,
    field: FieldPath,
    message: String,
) -> Diagnostic {
    Diagnostic {
        origin: origin.to_owned(),
        at,
        field,
        problem: Problem::Schema(message),
        see_also: None,
    }
}

/// A fallback for "failed without saying why", which the passes above never produce; kept
/// so that the loader stays total without a panic.
fn unreachable_empty(origin: &str) -> AgreementErrors {
    AgreementErrors::one(Diagnostic {
        origin: origin.to_owned(),
        at: None,
        field: FieldPath::root(),
        problem: Problem::Schema("the agreement could not be read".into()),
        see_also: None,
    })
}

/// serde's "missing field `name`" message -> `name`.
fn missing_field(message: &str) -> Option<&str> {
    message.strip_prefix("missing field `")?.split('`').next()
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end
}

/// The path of the innermost key or value whose span holds `span`. Table values parsed
/// from a `[header]` span only the header, so children are searched before their parent.
fn path_at(root: &Spanned<DeTable<'_>>, span: &Range<usize>) -> FieldPath {
    let mut segs = Vec::new();
    for (k, v) in root.get_ref().iter() {
        segs.push(Segment::Key(k.get_ref().to_string().into()));
        if contains(&k.span(), span) || locate(v, span, &mut segs) {
            break;
        }
        segs.pop();
    }
    FieldPath::from_segments(segs)
}

/// Pushes the path below `v` to `span` onto `out`; true if `span` is in `v`'s subtree.
fn locate(v: &Spanned<DeValue<'_>>, span: &Range<usize>, out: &mut Vec<Segment>) -> bool {
    match v.get_ref() {
        DeValue::Table(t) => {
            for (k, c) in t.iter() {
                out.push(Segment::Key(k.get_ref().to_string().into()));
                if contains(&k.span(), span) || locate(c, span, out) {
                    return true;
                }
                out.pop();
            }
        }
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                out.push(Segment::Index(i));
                if locate(e, span, out) {
                    return true;
                }
                out.pop();
            }
        }
        _ => {}
    }
    contains(&v.span(), span)
}

fn has_descendant_at(v: &Spanned<DeValue<'_>>, span: &Range<usize>) -> bool {
    locate(v, span, &mut Vec::new())
}

/// The span of the value at `path`, or of its deepest ancestor that is present (a field
/// left to its default has no text of its own).
fn span_of(root: &Spanned<DeTable<'_>>, path: &FieldPath) -> Option<Range<usize>> {
    let mut best = None;
    let mut table = root.get_ref();
    let mut value: Option<&Spanned<DeValue<'_>>> = None;
    for seg in path.segments() {
        let next = match (seg, value.map(|v| v.get_ref())) {
            (Segment::Key(k), None) => table
                .iter()
                .find(|(key, _)| key.get_ref() == k)
                .map(|(_, v)| v),
            (Segment::Key(k), Some(DeValue::Table(t))) => {
                t.iter().find(|(key, _)| key.get_ref() == k).map(|(_, v)| v)
            }
            (Segment::Index(i), Some(DeValue::Array(a))) => a.get(*i),
            _ => None,
        };
        match next {
            Some(v) => {
                best = Some(v.span());
                value = Some(v);
            }
            None => break,
        }
        if let Some(DeValue::Table(t)) = value.map(|v| v.get_ref()) {
            table = t;
        }
    }
    best
}

/// What a recovery step removed from the tree.
enum Removal {
    /// Table entry `key` of the table spanning `table`.
    Key { table: Range<usize>, key: String },
    /// An element of an array.
    Element,
}

/// Removes the innermost table entry whose key or value holds `span`.
fn remove_entry_at(root: &mut Spanned<DeTable<'_>>, span: &Range<usize>) -> Option<Removal> {
    let table_span = root.span();
    remove_in_table(root.get_mut(), table_span, span)
}

fn remove_in_table(
    t: &mut DeTable<'_>,
    t_span: Range<usize>,
    span: &Range<usize>,
) -> Option<Removal> {
    let key = t
        .iter()
        .find(|(k, v)| contains(&k.span(), span) || has_descendant_at(v, span))
        .map(|(k, _)| k.get_ref().to_string())?;
    let entry = t.get_mut(key.as_str())?;
    let v_span = entry.span();
    let deeper = match entry.get_mut() {
        DeValue::Table(inner) => remove_in_table(inner, v_span, span),
        DeValue::Array(a) => a.iter_mut().find_map(|e| {
            let e_span = e.span();
            match e.get_mut() {
                DeValue::Table(inner) => remove_in_table(inner, e_span, span),
                _ => None,
            }
        }),
        _ => None,
    };
    if deeper.is_some() {
        return deeper;
    }
    t.remove(key.as_str());
    Some(Removal::Key { table: t_span, key })
}

/// Removes the table whose own span is `target` (the one a "missing field" error names)
/// from its parent table or array.
fn remove_table_with_span(
    root: &mut Spanned<DeTable<'_>>,
    target: &Range<usize>,
) -> Option<Removal> {
    let root_span = root.span();
    remove_table_in(root.get_mut(), root_span, target)
}

fn remove_table_in(
    t: &mut DeTable<'_>,
    t_span: Range<usize>,
    target: &Range<usize>,
) -> Option<Removal> {
    let hit = t
        .iter()
        .find(|(_, v)| v.span() == *target && matches!(v.get_ref(), DeValue::Table(_)))
        .map(|(k, _)| k.get_ref().to_string());
    if let Some(key) = hit {
        t.remove(key.as_str());
        return Some(Removal::Key { table: t_span, key });
    }
    for (_, v) in t.iter_mut() {
        let v_span = v.span();
        match v.get_mut() {
            DeValue::Table(inner) => {
                if let Some(r) = remove_table_in(inner, v_span, target) {
                    return Some(r);
                }
            }
            DeValue::Array(a) => {
                if let Some(i) = a
                    .iter()
                    .position(|e| e.span() == *target && matches!(e.get_ref(), DeValue::Table(_)))
                {
                    let old = std::mem::replace(a, DeArray::new());
                    *a = old
                        .into_iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, e)| e)
                        .collect();
                    return Some(Removal::Element);
                }
                for e in a.iter_mut() {
                    let e_span = e.span();
                    if let DeValue::Table(inner) = e.get_mut()
                        && let Some(r) = remove_table_in(inner, e_span, target)
                    {
                        return Some(r);
                    }
                }
            }
            _ => {}
        }
    }
    None
}
