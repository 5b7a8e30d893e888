//! The loader never panics, whatever it is given: random text, and the shipped and test
//! agreements with random edits. Diagnostics always point inside the text.

use config::Agreement;
use proptest::prelude::*;

const MINIMAL: &str = include_str!("good/minimal.toml");

fn default_text() -> &'static str {
    config::shipped::shipped_text("default").unwrap_or_default()
}

/// Loads `text` and checks the diagnostics are well-formed; panics only on a loader bug.
fn load_checked(text: &str) {
    let lines = text.lines().count() + 1;
    if let Err(errors) = Agreement::from_str(text, "fuzz.toml") {
        assert!(!errors.is_empty());
        for d in &errors {
            if let Some(at) = d.at {
                assert!(
                    at.line >= 1 && at.line <= lines,
                    "{d} (text has {lines} lines)"
                );
            }
            assert!(d.to_string().starts_with("fuzz.toml:"), "{d}");
        }
    }
}

#[derive(Debug, Clone)]
enum Edit {
    Delete {
        at: prop::sample::Index,
        len: usize,
    },
    Insert {
        at: prop::sample::Index,
        text: String,
    },
    DuplicateLine {
        at: prop::sample::Index,
    },
}

/// What an insertion inserts: TOML punctuation, words, and numbers no field can hold.
const INSERTS: &str = r##"[\[\]{}=,."#\n a-z0-9_\-+]{1,12}|nan|inf|-1e400|99999999999999999999"##;

/// Lines that look like TOML: keys with values of every type, and table headers.
const TOML_LIKE: &str = r##"([a-z_]{1,8} = (\[|\{|"[a-z]*"|[0-9.\-]+|true|nan)[ ,\]\}]*\n|\[\[?[a-z_.]{1,20}\]\]?\n){0,30}"##;

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<prop::sample::Index>(), 1usize..40).prop_map(|(at, len)| Edit::Delete { at, len }),
        (any::<prop::sample::Index>(), INSERTS).prop_map(|(at, text)| Edit::Insert { at, text }),
        any::<prop::sample::Index>().prop_map(|at| Edit::DuplicateLine { at }),
    ]
}

fn apply(base: &str, edits: &[Edit]) -> String {
    let mut bytes = base.as_bytes().to_vec();
    for e in edits {
        match e {
            Edit::Delete { at, len } if !bytes.is_empty() => {
                let i = at.index(bytes.len());
                let end = (i + len).min(bytes.len());
                bytes.drain(i..end);
            }
            Edit::Insert { at, text } => {
                let i = at.index(bytes.len() + 1);
                bytes.splice(i..i, text.bytes());
            }
            Edit::DuplicateLine { at } => {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                let lines: Vec<&str> = text.split_inclusive('\n').collect();
                if !lines.is_empty() {
                    let i = at.index(lines.len());
                    let mut out: Vec<&str> = lines.clone();
                    out.insert(i, lines[i]);
                    bytes = out.concat().into_bytes();
                }
            }
            Edit::Delete { .. } => {}
        }
    }
    // Edits cut through multi-byte characters sometimes; the loader takes &str.
    String::from_utf8_lossy(&bytes).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_text_never_panics(text in "\\PC{0,400}") {
        load_checked(&text);
    }

    #[test]
    fn random_toml_like_text_never_panics(text in TOML_LIKE) {
        load_checked(&text);
    }

    #[test]
    fn edited_minimal_agreement_never_panics(edits in prop::collection::vec(edit(), 1..6)) {
        load_checked(&apply(MINIMAL, &edits));
    }

    #[test]
    fn edited_default_agreement_never_panics(edits in prop::collection::vec(edit(), 1..4)) {
        load_checked(&apply(default_text(), &edits));
    }
}

#[test]
fn deleting_any_one_line_never_panics_and_comments_do_not_matter() {
    let lines: Vec<&str> = MINIMAL.split_inclusive('\n').collect();
    let mut rejected = 0;
    for i in 0..lines.len() {
        let text: String = lines
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, l)| *l)
            .collect();
        load_checked(&text);
        let ok = Agreement::from_str(&text, "x").is_ok();
        let line = lines[i].trim();
        if line.is_empty() || line.starts_with('#') {
            assert!(
                ok,
                "deleting comment or blank line {} broke the agreement",
                i + 1
            );
        }
        rejected += usize::from(!ok);
    }
    assert!(
        rejected > lines.len() / 2,
        "most lines matter: {rejected} of {}",
        lines.len()
    );
}

#[test]
fn every_truncation_never_panics() {
    for (i, _) in MINIMAL.char_indices().step_by(7) {
        load_checked(&MINIMAL[..i]);
    }
}
