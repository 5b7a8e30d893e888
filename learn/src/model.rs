//! Model files: a trained hypothesis with its training provenance, as versioned JSON.
//!
//! ```text
//! { "format": "lockerroom-model", "version": 1, "layer": "interception",
//!   "features": [...], "outputs": [...],
//!   "provenance": { "dataset_hash", "examples", "seed", "method", "lockerroom_version", "rmse" },
//!   "net": { "w1": [[...]], "b1": [...], "w2": [[...]], "b2": [...], "input": {...}, "output": {...} },
//!   "checksum": "sha256:..." }
//! ```
//!
//! Loading checks everything before it hands out a net: the format and version, the
//! layer and its feature and output names (a model for another layer, or with another
//! feature count, is refused), every shape, every number finite, the scales positive,
//! and the checksum over the net (a hand-edited weight is caught). A file that fails
//! any check is an error naming the file and the field; it is never half-loaded.

use std::fmt;
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::dataset::sha256_hex;
use crate::mlp::{Mlp, MlpParams, Scaler};

pub const FORMAT: &str = "lockerroom-model";
pub const VERSION: u32 = 1;

/// Where a model came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The training set's content hash (its CSV's SHA-256).
    pub dataset_hash: String,
    /// Training examples used.
    pub examples: u64,
    pub seed: u64,
    pub method: MlpParams,
    pub lockerroom_version: String,
    /// Training-set RMSE at the end, in the output's units.
    pub rmse: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NetDoc {
    w1: Vec<Vec<f64>>,
    b1: Vec<f64>,
    w2: Vec<Vec<f64>>,
    b2: Vec<f64>,
    input: Scaler,
    output: Scaler,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelDoc {
    format: String,
    version: u32,
    layer: String,
    features: Vec<String>,
    outputs: Vec<String>,
    provenance: Provenance,
    net: NetDoc,
    checksum: String,
}

/// A loaded, checked model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub layer: String,
    pub features: Vec<String>,
    pub outputs: Vec<String>,
    pub provenance: Provenance,
    pub net: Mlp,
}

/// What a model must be to be used for a layer.
#[derive(Debug, Clone, Copy)]
pub struct Expect<'a> {
    pub layer: &'a str,
    pub features: &'a [&'a str],
    pub outputs: &'a [&'a str],
}

/// Why a model file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ModelError {
    pub origin: String,
    /// 1-based line in the file, for syntax errors.
    pub line: Option<usize>,
    /// The field at fault (`version`, `net.w1[2][0]`, ...).
    pub field: Option<String>,
    pub problem: String,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some(c) = &self.field {
            write!(f, ": {c}")?;
        }
        write!(f, ": {}", self.problem)
    }
}

/// A model file's text, for `load`: an I/O error is named by the path. Returns
/// (origin, text).
pub(crate) fn read_file(path: &Path) -> Result<(String, String), ModelError> {
    let origin = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((origin, text)),
        Err(e) => Err(ModelError {
            origin,
            line: None,
            field: None,
            problem: e.to_string(),
        }),
    }
}

/// Parses a model file's JSON and checks its `format` and `version` first, so a newer
/// or a foreign file says so rather than "unknown field". Shared by every model kind
/// (the net's [`FORMAT`], the tree's `tree_model::FORMAT`).
pub(crate) fn read_header(
    text: &str,
    origin: &str,
    format: &str,
    version: u32,
) -> Result<serde_json::Value, ModelError> {
    let fail = |field: &str, problem: String| ModelError {
        origin: origin.to_owned(),
        line: None,
        field: Some(field.to_owned()),
        problem,
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| ModelError {
        origin: origin.to_owned(),
        line: Some(e.line()),
        field: None,
        problem: format!("column {}: {e}", e.column()),
    })?;
    match value.get("format").and_then(|v| v.as_str()) {
        Some(f) if f == format => {}
        Some(other) => return Err(fail("format", format!("{other:?}, expected {format:?}"))),
        None => return Err(fail("format", format!("missing (not a {format} file)"))),
    }
    match value.get("version").and_then(|v| v.as_u64()) {
        Some(v) if v == u64::from(version) => {}
        Some(v) => {
            return Err(fail(
                "version",
                format!("{v} (this build reads version {version})"),
            ));
        }
        None => return Err(fail("version", "missing or not a whole number".into())),
    }
    Ok(value)
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

fn net_doc(net: &Mlp) -> NetDoc {
    NetDoc {
        w1: rows(&net.w1),
        b1: net.b1.iter().copied().collect(),
        w2: rows(&net.w2),
        b2: net.b2.iter().copied().collect(),
        input: net.input.clone(),
        output: net.output.clone(),
    }
}

/// The checksum over the net: its canonical JSON's SHA-256.
fn checksum(net: &NetDoc) -> String {
    sha256_hex(serde_json::to_string(net).unwrap_or_default().as_bytes())
}

impl Model {
    /// The file's text.
    pub fn to_json(&self) -> String {
        let net = net_doc(&self.net);
        let doc = ModelDoc {
            format: FORMAT.into(),
            version: VERSION,
            layer: self.layer.clone(),
            features: self.features.clone(),
            outputs: self.outputs.clone(),
            provenance: self.provenance.clone(),
            checksum: checksum(&net),
            net,
        };
        serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
    }

    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        std::fs::write(path, self.to_json()).map_err(|e| ModelError {
            origin: path.display().to_string(),
            line: None,
            field: None,
            problem: e.to_string(),
        })
    }

    /// Reads and checks a model file for `expect`'s layer.
    pub fn load(path: &Path, expect: Expect<'_>) -> Result<Model, ModelError> {
        let (origin, text) = read_file(path)?;
        Model::from_json(&text, &origin, expect)
    }

    /// Parses and checks a model's text; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &str, expect: Expect<'_>) -> Result<Model, ModelError> {
        let fail = |field: &str, problem: String| ModelError {
            origin: origin.to_owned(),
            line: None,
            field: Some(field.to_owned()),
            problem,
        };
        let value = read_header(text, origin, FORMAT, VERSION)?;
        let doc: ModelDoc =
            serde_json::from_value(value).map_err(|e| fail("(document)", e.to_string()))?;
        if doc.layer != expect.layer {
            return Err(fail(
                "layer",
                format!(
                    "{:?}: a model for another layer (expected {:?})",
                    doc.layer, expect.layer
                ),
            ));
        }
        if doc.features != expect.features {
            return Err(fail(
                "features",
                format!(
                    "{} features {:?}; the {} layer takes {} {:?}",
                    doc.features.len(),
                    doc.features,
                    expect.layer,
                    expect.features.len(),
                    expect.features
                ),
            ));
        }
        if doc.outputs != expect.outputs {
            return Err(fail(
                "outputs",
                format!(
                    "{:?}; the {} layer gives {:?}",
                    doc.outputs, expect.layer, expect.outputs
                ),
            ));
        }
        let n = doc.features.len();
        let m = doc.outputs.len();
        let h = doc.net.b1.len();
        if h == 0 {
            return Err(fail("net.b1", "no hidden units".into()));
        }
        let matrix =
            |name: &str, v: &[Vec<f64>], r: usize, c: usize| -> Result<DMatrix<f64>, ModelError> {
                if v.len() != r {
                    return Err(fail(
                        &format!("net.{name}"),
                        format!("{} rows, expected {r}", v.len()),
                    ));
                }
                for (i, row) in v.iter().enumerate() {
                    if row.len() != c {
                        return Err(fail(
                            &format!("net.{name}[{i}]"),
                            format!("{} values, expected {c}", row.len()),
                        ));
                    }
                    if let Some(j) = row.iter().position(|x| !x.is_finite()) {
                        return Err(fail(
                            &format!("net.{name}[{i}][{j}]"),
                            format!("{} is not finite", row[j]),
                        ));
                    }
                }
                Ok(DMatrix::from_fn(r, c, |i, j| v[i][j]))
            };
        let vector = |name: &str,
                      v: &[f64],
                      len: usize,
                      positive: bool|
         -> Result<DVector<f64>, ModelError> {
            if v.len() != len {
                return Err(fail(
                    &format!("net.{name}"),
                    format!("{} values, expected {len}", v.len()),
                ));
            }
            if let Some(j) = v
                .iter()
                .position(|x| !x.is_finite() || (positive && *x <= 0.0))
            {
                let why = if positive {
                    "is not a positive number"
                } else {
                    "is not finite"
                };
                return Err(fail(&format!("net.{name}[{j}]"), format!("{} {why}", v[j])));
            }
            Ok(DVector::from_column_slice(v))
        };
        let w1 = matrix("w1", &doc.net.w1, h, n)?;
        let b1 = vector("b1", &doc.net.b1, h, false)?;
        let w2 = matrix("w2", &doc.net.w2, m, h)?;
        let b2 = vector("b2", &doc.net.b2, m, false)?;
        vector("input.mean", &doc.net.input.mean, n, false)?;
        vector("input.std", &doc.net.input.std, n, true)?;
        vector("output.mean", &doc.net.output.mean, m, false)?;
        vector("output.std", &doc.net.output.std, m, true)?;
        let sum = checksum(&doc.net);
        if sum != doc.checksum {
            return Err(fail(
                "checksum",
                format!(
                    "{} but the net hashes to {sum} (edited or damaged)",
                    doc.checksum
                ),
            ));
        }
        let net = Mlp {
            w1,
            b1,
            w2,
            b2,
            input: doc.net.input,
            output: doc.net.output,
        };
        Ok(Model {
            layer: doc.layer,
            features: doc.features,
            outputs: doc.outputs,
            provenance: doc.provenance,
            net,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    const EXPECT: Expect<'static> = Expect {
        layer: "interception",
        features: &["ball_dist", "ball_ang", "ball_dist_prev"],
        outputs: &["turn_ang"],
    };

    pub(crate) fn sample() -> Model {
        let mut rng = Rng::new(1);
        let mut net = Mlp::random(3, 4, 1, 0.5, &mut rng);
        net.input = Scaler {
            mean: vec![10.0, 0.0, 12.0],
            std: vec![4.0, 20.0, 4.0],
        };
        Model {
            layer: "interception".into(),
            features: EXPECT.features.iter().map(|s| s.to_string()).collect(),
            outputs: vec!["turn_ang".into()],
            provenance: Provenance {
                dataset_hash: "sha256:ab".into(),
                examples: 750,
                seed: 1,
                method: MlpParams::paper(),
                lockerroom_version: "0.1.0".into(),
                rmse: 3.5,
            },
            net,
        }
    }

    #[test]
    fn round_trips() {
        let m = sample();
        let back = Model::from_json(&m.to_json(), "m.json", EXPECT).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn bad_files_are_refused_naming_the_field() {
        let text = sample().to_json();
        let check = |t: &str, field: Option<&str>, needle: &str| {
            let e = Model::from_json(t, "m.json", EXPECT).unwrap_err();
            assert_eq!(e.field.as_deref(), field, "{e}");
            assert!(e.to_string().contains(needle), "{e}");
            assert!(e.to_string().starts_with("m.json"), "{e}");
        };
        check(
            &text.replace("\"version\": 1", "\"version\": 2"),
            Some("version"),
            "reads version 1",
        );
        check(&text[..text.len() / 2], None, "EOF");
        check(
            &text.replace("\"ball_dist_prev\"", "\"ball_dist_prev\", \"x\""),
            Some("features"),
            "4 features",
        );
        check(
            &text.replace("\"interception\"", "\"pass\""),
            Some("layer"),
            "another layer",
        );
        check(
            &text.replace("lockerroom-model", "nonsense"),
            Some("format"),
            "expected",
        );
        // A weight changed by hand: the checksum catches it.
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let w = v["net"]["w1"][0][0].as_f64().unwrap();
        let edited = text.replacen(&format!("{w}"), &format!("{}", w + 1.0), 1);
        check(&edited, Some("checksum"), "edited");
        // NaN is not JSON; a null weight is a type error, an absurd one is named.
        let mut v2 = v.clone();
        v2["net"]["w2"][0] = serde_json::json!([1.0, 2.0]);
        check(
            &serde_json::to_string(&v2).unwrap(),
            Some("net.w2[0]"),
            "2 values, expected 4",
        );
        let mut v3 = v;
        v3["net"]["input"]["std"][1] = serde_json::json!(0.0);
        check(
            &serde_json::to_string(&v3).unwrap(),
            Some("net.input.std[1]"),
            "positive",
        );
    }
}
