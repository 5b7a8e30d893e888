//! Tree model files: a C4.5 tree with its training provenance, as versioned JSON.
//!
//! ```text
//! { "format": "lockerroom-tree", "version": 1, "layer": "pass",
//!   "provenance": { "dataset_hash", "examples", "method", "lockerroom_version",
//!                   "training_accuracy", "leaves", "size" },
//!   "tree": { "attributes": [...], "classes": [...], "nodes": [...] },
//!   "checksum": "sha256:..." }
//! ```
//!
//! The tree is a flat node list (node 0 the root, every child after its parent), so a
//! deep tree does not nest deep in JSON. Loading checks everything before it hands out a
//! tree: the format and version, the layer, the attribute and class names it must have,
//! every node (its test's attribute in range, a cut finite, the branch count the test
//! implies, every child after its node and reached exactly once, the weights and
//! distributions finite and not negative, a leaf's probabilities and confidences in
//! [0, 1]), and the checksum over the tree (a hand-edited threshold is caught). A file
//! that fails is an error naming the file and the field; it is never half-loaded.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::c45::{AttrKind, C45Params, Tree};
use crate::dataset::sha256_hex;

pub const FORMAT: &str = "lockerroom-tree";
pub const VERSION: u32 = 1;
/// The deepest tree a file may hold (C4.5 on thousands of cases grows a few dozen).
pub const MAX_DEPTH: usize = 1000;

/// Where a tree came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TreeProvenance {
    /// The training set's content hash (its CSV's SHA-256).
    pub dataset_hash: String,
    pub examples: u64,
    pub method: C45Params,
    pub lockerroom_version: String,
    /// Percent of the training cases the tree classifies right.
    pub training_accuracy: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TreeDoc {
    format: String,
    version: u32,
    layer: String,
    provenance: TreeProvenance,
    tree: Tree,
    checksum: String,
}

/// A loaded, checked tree model.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeModel {
    pub layer: String,
    pub provenance: TreeProvenance,
    pub tree: Tree,
}

/// What a tree model must be for a layer.
#[derive(Debug, Clone)]
pub struct TreeExpect<'a> {
    pub layer: &'a str,
    pub attributes: &'a [String],
    pub classes: &'a [&'a str],
}

/// Why a tree model was refused: the same file, line, field and problem as a net's.
pub type TreeModelError = crate::model::ModelError;

fn checksum(tree: &Tree) -> String {
    sha256_hex(serde_json::to_string(tree).unwrap_or_default().as_bytes())
}

/// The structural checks of a tree (see the module doc); the error is `(field, why)`.
pub fn check_tree(t: &Tree) -> Result<(), (String, String)> {
    let k = t.classes.len();
    if k == 0 {
        return Err(("tree.classes".into(), "no classes".into()));
    }
    if t.nodes.is_empty() {
        return Err(("tree.nodes".into(), "no nodes".into()));
    }
    let mut reached = vec![false; t.nodes.len()];
    reached[0] = true;
    // Depth bounds the recursion of the walks over a tree (a loaded file is not trusted).
    let mut depth = vec![0usize; t.nodes.len()];
    let frac = |v: &[f64]| {
        v.iter()
            .all(|x| x.is_finite() && (0.0..=1.0 + 1e-9).contains(x))
    };
    for (i, n) in t.nodes.iter().enumerate() {
        let f = |what: &str| format!("tree.nodes[{i}].{what}");
        if n.dist.len() != k || n.dist.iter().any(|x| !x.is_finite() || *x < 0.0) {
            return Err((f("dist"), format!("must be {k} finite weights >= 0")));
        }
        match &n.test {
            None => {
                if !n.children.is_empty() || !n.weights.is_empty() {
                    return Err((f("children"), "a leaf has no branches".into()));
                }
                match (&n.prob, &n.conf) {
                    (Some(p), Some(c)) if p.len() == k && c.len() == k && frac(p) && frac(c) => {}
                    _ => {
                        return Err((
                            f("prob"),
                            format!("a leaf needs {k} probabilities and {k} confidences in [0, 1]"),
                        ));
                    }
                }
            }
            Some(test) => {
                if n.prob.is_some() || n.conf.is_some() {
                    return Err((f("prob"), "an inner node has no class probabilities".into()));
                }
                let a = test.attr();
                let Some(attr) = t.attributes.get(a) else {
                    return Err((f("test.attr"), format!("{a}: no such attribute")));
                };
                let branches = match (test, &attr.kind) {
                    (crate::c45::Test::Cut { cut, .. }, AttrKind::Continuous) => {
                        if !cut.is_finite() {
                            return Err((f("test.cut"), format!("{cut} is not finite")));
                        }
                        2
                    }
                    (crate::c45::Test::Values { .. }, AttrKind::Discrete(vs)) => vs.len(),
                    _ => {
                        return Err((
                            f("test"),
                            format!("the test does not fit attribute {:?}", attr.name),
                        ));
                    }
                };
                if n.children.len() != branches || n.weights.len() != branches {
                    return Err((
                        f("children"),
                        format!("{branches} branches expected (children and weights)"),
                    ));
                }
                if !frac(&n.weights) {
                    return Err((f("weights"), "branch weights must be in [0, 1]".into()));
                }
                for &c in &n.children {
                    let c = c as usize;
                    if c <= i || c >= t.nodes.len() {
                        return Err((
                            f("children"),
                            format!("child {c} is not after node {i} in the list"),
                        ));
                    }
                    if reached[c] {
                        return Err((f("children"), format!("node {c} has two parents")));
                    }
                    reached[c] = true;
                    depth[c] = depth[i] + 1;
                    if depth[c] > MAX_DEPTH {
                        return Err((f("children"), format!("deeper than {MAX_DEPTH} levels")));
                    }
                }
            }
        }
    }
    if let Some(i) = reached.iter().position(|r| !r) {
        return Err((
            format!("tree.nodes[{i}]"),
            "not reached from the root".into(),
        ));
    }
    Ok(())
}

impl TreeModel {
    pub fn to_json(&self) -> String {
        let doc = TreeDoc {
            format: FORMAT.into(),
            version: VERSION,
            layer: self.layer.clone(),
            provenance: self.provenance.clone(),
            checksum: checksum(&self.tree),
            tree: self.tree.clone(),
        };
        serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
    }

    pub fn save(&self, path: &Path) -> Result<(), TreeModelError> {
        std::fs::write(path, self.to_json()).map_err(|e| TreeModelError {
            origin: path.display().to_string(),
            line: None,
            field: None,
            problem: e.to_string(),
        })
    }

    pub fn load(path: &Path, expect: &TreeExpect<'_>) -> Result<TreeModel, TreeModelError> {
        let (origin, text) = crate::model::read_file(path)?;
        TreeModel::from_json(&text, &origin, expect)
    }

    pub fn from_json(
        text: &str,
        origin: &str,
        expect: &TreeExpect<'_>,
    ) -> Result<TreeModel, TreeModelError> {
        let fail = |field: &str, problem: String| TreeModelError {
            origin: origin.to_owned(),
            line: None,
            field: Some(field.to_owned()),
            problem,
        };
        let value = crate::model::read_header(text, origin, FORMAT, VERSION)?;
        let doc: TreeDoc =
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
        let names: Vec<&str> = doc
            .tree
            .attributes
            .iter()
            .map(|a| a.name.as_str())
            .collect();
        let want: Vec<&str> = expect.attributes.iter().map(String::as_str).collect();
        if names != want {
            return Err(fail(
                "tree.attributes",
                format!(
                    "{} attributes; the {} layer takes {} ({})",
                    names.len(),
                    expect.layer,
                    want.len(),
                    match names.iter().zip(&want).position(|(a, b)| a != b) {
                        Some(i) => format!(
                            "the first difference at {i}: {:?} for {:?}",
                            names[i], want[i]
                        ),
                        None => "one is a prefix of the other".into(),
                    }
                ),
            ));
        }
        if doc.tree.classes != expect.classes {
            return Err(fail(
                "tree.classes",
                format!(
                    "{:?}; the {} layer has {:?}",
                    doc.tree.classes, expect.layer, expect.classes
                ),
            ));
        }
        check_tree(&doc.tree).map_err(|(field, why)| fail(&field, why))?;
        if checksum(&doc.tree) != doc.checksum {
            return Err(fail(
                "checksum",
                "does not match the tree (the file was edited or damaged)".into(),
            ));
        }
        Ok(TreeModel {
            layer: doc.layer,
            provenance: doc.provenance,
            tree: doc.tree,
        })
    }
}
