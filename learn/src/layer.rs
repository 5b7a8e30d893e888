//! The paper's layer, L_i = (F_i, O_i, T_i, M_i, h_i), as types.
//!
//! - F_i, the features, and O_i, the outputs: named columns ([`Layer::FEATURES`],
//!   [`Layer::OUTPUTS`]), computed from the agent's own state by a
//!   [`FeatureExtractor`] over whatever state type the agent keeps (`learn` does not
//!   know the player's world state; the player implements the extractor).
//! - T_i, the training-set generator: the layer's [`Layer::Example`] records (from a
//!   scenario the command line runs) and [`Layer::training_set`], which picks the
//!   examples to learn from.
//! - M_i, the method: [`crate::mlp::MlpParams`] here. L2's method is C4.5
//!   ([`crate::c45::C45Params`]), and its h2 is [`crate::l2::H2`] over a tree model
//!   ([`crate::tree_model`]) rather than a [`Hypothesis`], which holds a net; TPOT-RL
//!   for L3 comes later.
//! - h_i, the trained hypothesis: a [`Hypothesis`], usable by players as a behaviour and
//!   by the next layer as its training behaviour, its features, or its action filter.

use std::marker::PhantomData;
use std::path::Path;

use crate::mlp::{MlpParams, TrainError, TrainReport, train};
use crate::model::{Expect, Model, ModelError, Provenance};

/// One learned layer.
pub trait Layer {
    /// The name in model files and datasets.
    const NAME: &'static str;
    /// F_i's names, in input order.
    const FEATURES: &'static [&'static str];
    /// O_i's names.
    const OUTPUTS: &'static [&'static str];
    /// A record T_i produces (one trial of the scenario).
    type Example;

    /// T_i: the (features, outputs) pairs to learn from.
    fn training_set(examples: &[Self::Example]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>);

    /// How many training examples these records are, as the paper counts them (a
    /// layer whose T_i makes more than one row of a record, as L1's mirror does,
    /// says so here). By default, the rows.
    fn example_count(examples: &[Self::Example]) -> usize {
        Self::training_set(examples).0.len()
    }

    /// What a model file must be for this layer.
    fn expect() -> Expect<'static> {
        Expect {
            layer: Self::NAME,
            features: Self::FEATURES,
            outputs: Self::OUTPUTS,
        }
    }
}

/// F_i over an agent state `S`: `None` when the state does not yet know enough.
pub trait FeatureExtractor<S> {
    fn features(&self, state: &S) -> Option<Vec<f64>>;
}

/// h_i: a trained model checked for layer `L`.
#[derive(Debug, Clone, PartialEq)]
pub struct Hypothesis<L: Layer> {
    model: Model,
    _layer: PhantomData<fn() -> L>,
}

impl<L: Layer> Hypothesis<L> {
    /// A model already checked against `L` (as [`Model::load`] with [`Layer::expect`]
    /// does).
    pub fn from_model(model: Model) -> Result<Hypothesis<L>, ModelError> {
        if model.layer != L::NAME
            || model.features != L::FEATURES
            || model.outputs != L::OUTPUTS
            || model.net.inputs() != L::FEATURES.len()
            || model.net.outputs() != L::OUTPUTS.len()
            || !model.net.is_consistent()
        {
            return Err(ModelError {
                origin: "<model>".into(),
                line: None,
                field: Some("layer".into()),
                problem: format!("not a consistent model for the {} layer", L::NAME),
            });
        }
        Ok(Hypothesis {
            model,
            _layer: PhantomData,
        })
    }

    /// Loads and checks a model file for `L`.
    pub fn load(path: &Path) -> Result<Hypothesis<L>, ModelError> {
        Hypothesis::from_model(Model::load(path, L::expect())?)
    }

    /// Parses and checks a model's text for `L`.
    pub fn from_json(text: &str, origin: &str) -> Result<Hypothesis<L>, ModelError> {
        Hypothesis::from_model(Model::from_json(text, origin, L::expect())?)
    }

    /// The first output for features in [`Layer::FEATURES`] order (no allocation).
    pub fn output(&self, features: &[f64]) -> f64 {
        self.model.net.predict1(features)
    }

    pub fn model(&self) -> &Model {
        &self.model
    }
}

/// M_i: trains `L`'s net on examples; the model records the dataset hash, the method
/// and the seed.
pub fn fit<L: Layer>(
    examples: &[L::Example],
    dataset_hash: &str,
    method: &MlpParams,
    seed: u64,
    lockerroom_version: &str,
) -> Result<(Hypothesis<L>, TrainReport), TrainError> {
    let (xs, ys) = L::training_set(examples);
    let (net, report) = train(&xs, &ys, method, seed)?;
    let model = Model {
        layer: L::NAME.into(),
        features: L::FEATURES.iter().map(|s| s.to_string()).collect(),
        outputs: L::OUTPUTS.iter().map(|s| s.to_string()).collect(),
        provenance: Provenance {
            dataset_hash: dataset_hash.to_owned(),
            examples: L::example_count(examples) as u64,
            seed,
            method: method.clone(),
            lockerroom_version: lockerroom_version.to_owned(),
            rmse: report.rmse,
        },
        net,
    };
    // A net that trained to non-finite weights is caught by `train`; this only fails
    // if the layer's names and the data disagree in width.
    let h = Hypothesis::from_model(model).map_err(|_| TrainError::Width {
        row: 0,
        got: xs.first().map_or(0, Vec::len),
        expected: L::FEATURES.len(),
    })?;
    Ok((h, report))
}
