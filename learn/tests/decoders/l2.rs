//! (L2) The ARFF reader and the tree model loader never panic, whatever the bytes, and what
//! they accept they accept whole; a loaded tree classifies any values without panicking.

use std::path::Path;

use learn::c45::{C45Params, Tree, train};
use learn::tree_model::{TreeExpect, TreeModel, TreeProvenance, check_tree};
use proptest::prelude::*;

fn text(file: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(file),
    )
    .expect("a test data file")
}

fn iris_model() -> (TreeModel, Vec<String>) {
    let t = learn::arff::parse(&text("iris.arff"), "iris.arff").unwrap();
    let tree = train(&t, &C45Params::default()).unwrap();
    let names = t.attributes.iter().map(|a| a.name.clone()).collect();
    (
        TreeModel {
            layer: "iris".into(),
            provenance: TreeProvenance {
                dataset_hash: "sha256:00".into(),
                examples: 150,
                method: C45Params::default(),
                lockerroom_version: learn::VERSION.into(),
                training_accuracy: 98.0,
            },
            tree,
        },
        names,
    )
}

const CLASSES: [&str; 3] = ["Iris-setosa", "Iris-versicolor", "Iris-virginica"];

fn classify_anything(t: &Tree, xs: &[f64]) {
    let opt: Vec<Option<f64>> = xs.iter().map(|v| (!v.is_nan()).then_some(*v)).collect();
    let v = t.classify(&opt);
    assert!(v.class < t.classes.len());
    let _ = t.classify_known(xs);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arff_mutations_never_panic(file in 0usize..3, at in 0usize..10_000, byte in 0u8..128, cut in 0usize..3000) {
        let name = ["weather.numeric.arff", "labor.arff", "weather.nominal.arff"][file];
        let mut bytes = text(name).into_bytes();
        let i = at % bytes.len();
        bytes[i] = byte;
        bytes.truncate(bytes.len() - cut.min(bytes.len()));
        let s = String::from_utf8_lossy(&bytes);
        match learn::arff::parse(&s, "m.arff") {
            // Accepted: a consistent table, and it writes and reads back the same.
            Ok(t) => {
                prop_assert!(t.check().is_ok());
                let back = learn::arff::parse(&learn::arff::write(&t, "r"), "w.arff").unwrap();
                prop_assert_eq!(back.cases, t.cases);
            }
            Err(e) => prop_assert!(e.to_string().starts_with("m.arff"), "{}", e),
        }
    }

    #[test]
    fn arff_arbitrary_text_never_panics(s in "(@relation r\n@attribute a (numeric|\\{x,y\\})\n@attribute c \\{p,q\\}\n@data\n)?[ -~\n]{0,200}") {
        if let Err(e) = learn::arff::parse(&s, "a.arff") {
            prop_assert!(e.to_string().starts_with("a.arff"));
        }
    }

    #[test]
    fn tree_model_mutations_never_panic(at in 0usize..20_000, byte in 0u8..128, cut in 0usize..5000, xs in proptest::collection::vec(prop_oneof![Just(f64::NAN), -10.0f64..10.0], 4)) {
        let (m, names) = iris_model();
        let expect = TreeExpect { layer: "iris", attributes: &names, classes: &CLASSES };
        let mut bytes = m.to_json().into_bytes();
        let i = at % bytes.len();
        bytes[i] = byte;
        bytes.truncate(bytes.len() - cut.min(bytes.len()));
        let s = String::from_utf8_lossy(&bytes);
        match TreeModel::from_json(&s, "t.json", &expect) {
            Ok(loaded) => {
                prop_assert!(check_tree(&loaded.tree).is_ok());
                classify_anything(&loaded.tree, &xs);
            }
            Err(e) => prop_assert!(e.to_string().starts_with("t.json"), "{}", e),
        }
    }

    #[test]
    fn trees_classify_any_values(xs in proptest::collection::vec(prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(-1e300), -10.0f64..10.0], 4)) {
        let (m, _) = iris_model();
        classify_anything(&m.tree, &xs);
    }
}

#[test]
fn tree_model_round_trips_and_refuses_edits() {
    let (m, names) = iris_model();
    let expect = TreeExpect {
        layer: "iris",
        attributes: &names,
        classes: &CLASSES,
    };
    let back = TreeModel::from_json(&m.to_json(), "t.json", &expect).unwrap();
    assert_eq!(back, m);
    // A hand-edited threshold: the checksum catches it.
    let edited = m.to_json().replacen("\"cut\": 0.6", "\"cut\": 0.7", 1);
    assert_ne!(edited, m.to_json(), "the root's cut is 0.6");
    let e = TreeModel::from_json(&edited, "t.json", &expect).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("checksum"), "{e}");
    // Another layer's attributes.
    let other = vec!["a".to_string(); 4];
    let e = TreeModel::from_json(
        &m.to_json(),
        "t.json",
        &TreeExpect {
            layer: "iris",
            attributes: &other,
            classes: &CLASSES,
        },
    )
    .unwrap_err();
    assert_eq!(e.field.as_deref(), Some("tree.attributes"), "{e}");
}

#[test]
fn the_shipped_pass_tree_loads_and_evaluates() {
    let h = learn::l2::H2::shipped().unwrap_or_else(|e| panic!("{e}"));
    assert!(h.tree().leaves() > 1);
    let view = learn::l2::PassView {
        passer: (0.0, 0.0),
        body: 0.0,
        teammates: vec![learn::l2::Known {
            pos: (10.0, 0.0),
            age: 0.0,
        }],
        opponents: vec![],
    };
    let o2 = h.evaluate(&view, 0, 70.0);
    assert!((-1.0..=1.0).contains(&o2), "{o2}");
}
