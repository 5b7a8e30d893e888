//! C4.5 against Weka's J48 (C4.5 Release 8, default options `-C 0.25 -M 2`) on data
//! sets that ship with Weka: the trees J48 printed (Weka 3.6.14, Debian's `weka`
//! package; `java -cp /usr/share/java/weka.jar weka.classifiers.trees.J48 -t FILE`)
//! are written down here, and ours must be the same tree: structure, thresholds, and
//! every leaf's cases and errors.

use std::path::Path;

use learn::c45::{C45Params, train};

fn tree_of(file: &str) -> learn::c45::Tree {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file);
    let t = learn::arff::read(&path).unwrap_or_else(|e| panic!("{e}"));
    train(&t, &C45Params::default()).unwrap()
}

#[test]
fn weather_numeric_is_j48s_tree() {
    // Gain ratio over a discrete and a continuous attribute, and a discrete root.
    let j48 = "\
outlook = sunny
|   humidity <= 75: yes (2.0)
|   humidity > 75: no (3.0)
outlook = overcast: yes (4.0)
outlook = rainy
|   windy = TRUE: no (2.0)
|   windy = FALSE: yes (3.0)
";
    let t = tree_of("weather.numeric.arff");
    assert_eq!(t.dump(), j48);
    assert_eq!((t.leaves(), t.size()), (5, 8));
}

#[test]
fn weather_nominal_is_j48s_tree() {
    let j48 = "\
outlook = sunny
|   humidity = high: no (3.0)
|   humidity = normal: yes (2.0)
outlook = overcast: yes (4.0)
outlook = rainy
|   windy = TRUE: no (2.0)
|   windy = FALSE: yes (3.0)
";
    assert_eq!(tree_of("weather.nominal.arff").dump(), j48);
}

#[test]
fn iris_is_j48s_tree() {
    // Continuous cuts with the MDL charge, pruning (48.0/1.0 and 46.0/1.0 are leaves
    // where the unpruned tree splits further).
    let j48 = "\
petalwidth <= 0.6: Iris-setosa (50.0)
petalwidth > 0.6
|   petalwidth <= 1.7
|   |   petallength <= 4.9: Iris-versicolor (48.0/1.0)
|   |   petallength > 4.9
|   |   |   petalwidth <= 1.5: Iris-virginica (3.0)
|   |   |   petalwidth > 1.5: Iris-versicolor (3.0/1.0)
|   petalwidth > 1.7: Iris-virginica (46.0/1.0)
";
    let t = tree_of("iris.arff");
    assert_eq!(t.dump(), j48);
    assert_eq!((t.leaves(), t.size()), (5, 9));
}

#[test]
fn labor_is_j48s_tree() {
    // Many unknown values: fractional cases in the leaves' counts.
    let j48 = "\
wage-increase-first-year <= 2.5: bad (15.27/2.27)
wage-increase-first-year > 2.5
|   statutory-holidays <= 10: bad (10.77/4.77)
|   statutory-holidays > 10: good (30.96/1.0)
";
    let t = tree_of("labor.arff");
    assert_eq!(t.dump(), j48);
}
