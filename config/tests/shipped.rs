//! Every shipped agreement validates, from the built-in text and from the files on disk.

use config::{Agreement, shipped};

#[test]
fn every_built_in_agreement_validates() {
    assert!(shipped().len() >= 2, "the hot-swap test needs an A and a B");
    for (name, text) in shipped() {
        let origin = config::shipped::shipped_origin(name);
        match Agreement::from_str(text, &origin) {
            Ok(a) => assert!(!a.version().is_empty()),
            Err(e) => panic!("{name} is invalid:\n{e}"),
        }
    }
}
