//! The agreement's `pass_evaluation` field: analytic unless the file says "learned";
//! any other word is refused with its line; leaving it out changes nothing (the
//! content hash of an agreement without it is what it was before the field existed).

use config::{Agreement, PassEvaluation};

const MINIMAL: &str = include_str!("good/minimal.toml");

#[test]
fn absent_is_analytic_and_learned_is_read() {
    let a = Agreement::from_str(MINIMAL, "minimal.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.doc().pass_evaluation, PassEvaluation::Analytic);
    let text = format!("pass_evaluation = \"learned\"\n{MINIMAL}");
    let b = Agreement::from_str(&text, "learned.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(b.doc().pass_evaluation, PassEvaluation::Learned);
    assert_ne!(
        a.hash(),
        b.hash(),
        "the choice is part of the agreement's content"
    );
    // Written out without the default, so an agreement that never named it hashes the
    // same as before.
    let c = Agreement::from_doc(a.clone().into_doc(), "again").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.hash(), c.hash());
}

#[test]
fn another_word_is_refused_with_its_line() {
    let text = format!("pass_evaluation = \"psychic\"\n{MINIMAL}");
    let e = Agreement::from_str(&text, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.toml:1"), "{e}");
    assert!(e.contains("psychic") || e.contains("variant"), "{e}");
}

#[test]
fn the_canonical_form_names_only_a_chosen_evaluation() {
    let a = Agreement::from_str(MINIMAL, "minimal.toml").unwrap_or_else(|e| panic!("{e}"));
    assert!(!a.canonical_toml().contains("pass_evaluation"));
    let text = format!("pass_evaluation = \"learned\"\n{MINIMAL}");
    let b = Agreement::from_str(&text, "learned.toml").unwrap_or_else(|e| panic!("{e}"));
    assert!(b.canonical_toml().contains("pass_evaluation = \"learned\""));
    // The canonical form reads back as the same agreement.
    let c = Agreement::from_str(&b.canonical_toml(), "canonical.toml")
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.hash(), b.hash());
}
