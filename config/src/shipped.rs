//! The agreements shipped with the team, built into the library with `include_str!` so that
//! binaries find them wherever they run. The files are `config/agreements/<name>.toml`.

use std::path::PathBuf;

/// The name of the team's default agreement.
pub const DEFAULT: &str = "default";

/// Every shipped agreement: (name, TOML text).
const SHIPPED: &[(&str, &str)] = &[
    ("default", include_str!("../agreements/default.toml")),
    ("attacking", include_str!("../agreements/attacking.toml")),
];

/// Every shipped agreement as (name, TOML text), the default first.
pub fn shipped() -> &'static [(&'static str, &'static str)] {
    SHIPPED
}

/// The text of the shipped agreement `name`.
pub fn shipped_text(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The name diagnostics give a shipped agreement: its path in the repository.
pub fn shipped_origin(name: &str) -> String {
    format!("config/agreements/{name}.toml")
}

/// The folder of the shipped agreement files in the source tree this library was built
/// from. For tools run from a checkout; a deployed binary should use [`shipped`].
pub fn agreements_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/agreements"))
}

/// The default agreement's file in the source tree (see [`agreements_dir`]).
pub fn default_agreement_path() -> PathBuf {
    agreements_dir().join(format!("{DEFAULT}.toml"))
}
