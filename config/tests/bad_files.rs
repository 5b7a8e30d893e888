//! Every bad file in `tests/bad/` is rejected with the right problem at the right line and
//! field, and nothing else.
//!
//! The expectations live in the files: a trailing `# error: a.field, b.field` marks a line
//! the loader must report, with those fields; `# error` alone marks the line without naming
//! a field (syntax errors); a comment line `# ^ error...` refers to the line above it. The
//! loader must report every marked line and no unmarked one.

use std::collections::BTreeSet;
use std::path::PathBuf;

use config::comms::ShapingError;
use config::{Agreement, Problem};

fn bad_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad")
}

/// (line, fields) for every marker in `text`.
fn markers(text: &str) -> Vec<(usize, Vec<String>)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let (target, rest) = match line.trim_start().strip_prefix("# ^ error") {
            Some(rest) => (i, rest),
            None => match line.find("# error") {
                Some(at) if !line.trim_start().starts_with("# Each") => {
                    (i + 1, &line[at + "# error".len()..])
                }
                _ => continue,
            },
        };
        let fields = rest
            .trim_start_matches(':')
            .split(',')
            .map(|f| f.trim().to_owned())
            .filter(|f| !f.is_empty())
            .collect();
        out.push((target, fields));
    }
    out
}

/// Loads `name`, checks the markers, and returns the problems for the caller to inspect.
fn check(name: &str) -> Vec<Problem> {
    let path = bad_dir().join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let errors = match Agreement::load(&path) {
        Ok(_) => panic!("{name} was accepted"),
        Err(e) => e,
    };
    let rendered = errors.to_string();
    let marks = markers(&text);
    assert!(!marks.is_empty(), "{name} has no markers");

    let mut reported = BTreeSet::new();
    for d in &errors {
        let at = d.at.unwrap_or_else(|| panic!("{name}: no line for {d}"));
        reported.insert(at.line);
        let prefix = format!(
            "{}:{}:{}: {}: ",
            path.display(),
            at.line,
            at.column,
            d.field
        );
        assert!(
            d.to_string().starts_with(&prefix),
            "{name}: {d} does not start with {prefix}"
        );
        let mark = marks.iter().find(|(l, _)| *l == at.line);
        match mark {
            None => panic!("{name}: unexpected diagnostic\n{d}\nall:\n{rendered}"),
            Some((_, fields)) if !fields.is_empty() => assert!(
                fields.contains(&d.field.to_string()),
                "{name}: line {} reports field {}, expected one of {fields:?}\n{rendered}",
                at.line,
                d.field
            ),
            Some(_) => {}
        }
    }
    for (line, fields) in &marks {
        assert!(
            reported.contains(line),
            "{name}: nothing reported at line {line}\n{rendered}"
        );
        for f in fields {
            assert!(
                errors
                    .iter()
                    .any(|d| d.at.map(|a| a.line) == Some(*line) && d.field.to_string() == *f),
                "{name}: line {line} should report {f}\n{rendered}"
            );
        }
    }
    errors.into_iter().map(|d| d.problem).collect()
}

fn has(problems: &[Problem], pred: impl Fn(&Problem) -> bool) -> bool {
    problems.iter().any(pred)
}

#[test]
fn ten_positions() {
    let p = check("ten_positions");
    assert_eq!(p, vec![Problem::PositionCount(10)]);
}

#[test]
fn home_outside_max_range() {
    let p = check("home_outside_max_range");
    assert!(
        has(&p, |p| matches!(
            p,
            Problem::HomeOutsideMaxRange { unum: 10, .. }
        )),
        "{p:?}"
    );
}

#[test]
fn home_range_not_in_max_range() {
    let p = check("home_range_not_in_max_range");
    assert!(
        matches!(
            p.as_slice(),
            [Problem::HomeRangeOutsideMaxRange { unum: 2, .. }]
        ),
        "{p:?}"
    );
}

#[test]
fn captain_not_in_unit() {
    let p = check("captain_not_in_unit");
    assert!(
        matches!(p.as_slice(), [Problem::CaptainNotInUnit { captain, .. }] if captain == "left_mid"),
        "{p:?}"
    );
}

#[test]
fn unknown_unit_member() {
    let p = check("unknown_unit_member");
    assert!(
        matches!(p.as_slice(), [Problem::UnknownMember { role, .. }] if role == "left_midfielder"),
        "{p:?}"
    );
}

#[test]
fn unknown_set_play_role() {
    let p = check("unknown_set_play_role");
    assert!(
        matches!(p.as_slice(), [Problem::UnknownSetPlayRole { role, .. }] if role == "nearpost"),
        "{p:?}"
    );
}

#[test]
fn overlapping_switch_rule() {
    let path = bad_dir().join("overlapping_switch_rule.toml");
    let p = check("overlapping_switch_rule");
    assert_eq!(
        p,
        vec![Problem::OverlappingCases {
            goal_difference: -1,
            cycles_remaining: 0
        }]
    );
    // The diagnostic also points at the case it overlaps.
    let errors = Agreement::load(&path)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        errors.contains("(see switch_rule.cases[0] at line 22)"),
        "{errors}"
    );
}

#[test]
fn unknown_formation_in_switch_rule() {
    let p = check("unknown_formation_in_switch_rule");
    assert!(
        matches!(p.as_slice(), [Problem::UnknownFormation { name, .. }] if name == "3-4-3"),
        "{p:?}"
    );
}

#[test]
fn unknown_field() {
    let p = check("unknown_field");
    assert_eq!(p.len(), 2, "both typos are reported: {p:?}");
    assert!(
        p.iter()
            .all(|p| matches!(p, Problem::Schema(m) if m.starts_with("unknown field"))),
        "{p:?}"
    );
}

#[test]
fn syntax_error() {
    let p = check("syntax_error");
    assert!(
        p.len() >= 2 && p.iter().all(|p| matches!(p, Problem::Syntax(_))),
        "{p:?}"
    );
}

#[test]
fn inline_secret() {
    let p = check("inline_secret");
    assert_eq!(p, vec![Problem::InlineSecret]);
}

#[test]
fn duplicate_formation() {
    let p = check("duplicate_formation");
    assert!(
        has(
            &p,
            |p| matches!(p, Problem::DuplicateFormation(n) if n == "4-4-2")
        ),
        "{p:?}"
    );
}

#[test]
fn q_out_of_range() {
    let p = check("q_out_of_range");
    assert_eq!(
        p,
        vec![Problem::Shaping(ShapingError::ArrivalProbability(1.5))]
    );
}

#[test]
fn many_errors_are_all_reported() {
    let p = check("many_errors");
    assert_eq!(p.len(), 5, "{p:?}");
    assert!(has(&p, |p| matches!(p, Problem::BadVersion(_))));
    assert!(has(&p, |p| matches!(
        p,
        Problem::Shaping(ShapingError::PerCyclesZero)
    )));
    assert!(has(&p, |p| matches!(p, Problem::CaptainNotInUnit { .. })));
    assert!(has(&p, |p| matches!(p, Problem::TooCloseToBall { .. })));
    assert!(has(&p, |p| matches!(p, Problem::KickInTheirSetPlay)));
}

#[test]
fn wrong_types_are_all_reported() {
    let p = check("wrong_types");
    assert_eq!(p.len(), 2, "{p:?}");
    assert!(
        p.iter()
            .all(|p| matches!(p, Problem::Schema(m) if m.starts_with("invalid"))),
        "{p:?}"
    );
}

#[test]
fn every_bad_file_has_a_test() {
    // Keep this list in step with the tests above, so that a new bad file gets a test.
    let tested: BTreeSet<&str> = [
        "ten_positions",
        "home_outside_max_range",
        "home_range_not_in_max_range",
        "captain_not_in_unit",
        "unknown_unit_member",
        "unknown_set_play_role",
        "overlapping_switch_rule",
        "unknown_formation_in_switch_rule",
        "unknown_field",
        "syntax_error",
        "inline_secret",
        "duplicate_formation",
        "q_out_of_range",
        "many_errors",
        "wrong_types",
    ]
    .into_iter()
    .collect();
    let on_disk: BTreeSet<String> = std::fs::read_dir(bad_dir())
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter_map(|e| {
                    e.file_name()
                        .to_str()
                        .and_then(|n| n.strip_suffix(".toml"))
                        .map(str::to_owned)
                })
                .collect()
        })
        .unwrap_or_default();
    let on_disk: BTreeSet<&str> = on_disk.iter().map(String::as_str).collect();
    assert_eq!(on_disk, tested);
}

#[test]
fn a_missing_file_is_an_io_error_naming_the_file() {
    let path = bad_dir().join("does_not_exist.toml");
    let errors = Agreement::load(&path)
        .err()
        .map(|e| e.into_iter().collect::<Vec<_>>())
        .unwrap_or_default();
    assert_eq!(errors.len(), 1);
    assert!(matches!(errors[0].problem, Problem::Io(_)));
    assert!(
        errors[0]
            .to_string()
            .starts_with(&path.display().to_string())
    );
}
