//! C4.5 (Quinlan, *C4.5: Programs for Machine Learning*, 1993), Release 8's way with
//! continuous attributes (Quinlan, "Improved use of continuous attributes in C4.5",
//! JAIR 4, 1996), with its default parameters. Written from those descriptions; the
//! numerical conventions (the 1e-6 comparisons, the 0.1 slack in pruning, the threshold
//! moved to a value seen in training) are the ones Weka's J48 documents for Release 8,
//! so a tree here can be checked against J48's on the same data (`scripts/j48-compare.sh`).
//!
//! - **Tests.** A discrete attribute splits many ways, one branch per value; a continuous
//!   one splits in two at a threshold `A <= t`. A split is only admissible when at least
//!   two branches hold [`C45Params::min_cases`] (2) cases.
//! - **Choice** (book, ch. 2): the gain ratio, among the tests whose information gain is
//!   at least the average gain of the admissible tests (the average-gain condition).
//! - **Continuous thresholds** (Release 8): a cut between two distinct sorted values,
//!   each side with at least `min(25, max(min_cases, 0.1 * known / classes))` cases;
//!   the best cut by gain, whose gain is then charged `log2(cuts tried) / cases` (the
//!   MDL correction); a test whose corrected gain is not positive is not admissible.
//!   The threshold becomes the largest training value not above the cut's midpoint.
//! - **Missing values** (book, ch. 3): the gain is computed on the cases whose value is
//!   known and scaled by their fraction; the split information counts the unknown ones
//!   as one more branch; such cases go down every branch with a fraction of their weight
//!   (the branch's share of the known cases), in training and in classification.
//! - **Pruning** (book, ch. 4): the tree is collapsed where a subtree does not reduce the
//!   training errors, then pruned bottom up by the pessimistic error estimate at
//!   confidence level CF = 0.25 (the upper limit of the binomial with
//!   [`added_errors`]): a subtree is replaced by a leaf, or by its largest branch
//!   (subtree raising, the branch then re-fitted to all the node's cases), when that
//!   does not estimate more errors.
//! - **Leaf confidence.** A leaf's class probabilities are its class frequencies; its
//!   *confidence* in a class is the frequency corrected as pruning corrects it:
//!   `1 - U_CF(N - n_c, N) / N`, the pessimistic lower limit of the class's share. The
//!   majority class's is what L2 reports as O2's magnitude (Stone's "confidence factor").

use serde::{Deserialize, Serialize};

/// Comparisons within this are ties (Release 8's and J48's convention).
const EPS: f64 = 1e-6;

fn gr(a: f64, b: f64) -> bool {
    a - b > EPS
}
fn sm_or_eq(a: f64, b: f64) -> bool {
    a - b < EPS
}
fn gr_or_eq(a: f64, b: f64) -> bool {
    b - a < EPS
}
fn eq(a: f64, b: f64) -> bool {
    (a - b).abs() < EPS
}

/// What kind of values an attribute takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AttrKind {
    /// A real number (ordinal counts are continuous too: C4.5 cuts them the same way).
    Continuous,
    /// One of these values; a case holds its index.
    Discrete(Vec<String>),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attribute {
    pub name: String,
    pub kind: AttrKind,
}

impl Attribute {
    pub fn continuous(name: &str) -> Attribute {
        Attribute {
            name: name.into(),
            kind: AttrKind::Continuous,
        }
    }
}

/// One training case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// One per attribute; `None` is unknown; a discrete value is its index as f64.
    pub values: Vec<Option<f64>>,
    pub class: usize,
    pub weight: f64,
}

/// A data set: attributes, the class's values and the cases.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub relation: Option<String>,
    pub attributes: Vec<Attribute>,
    pub class_name: String,
    pub classes: Vec<String>,
    pub cases: Vec<Case>,
}

/// Why a table cannot be learned from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum C45Error {
    #[error("no cases to learn from")]
    Empty,
    #[error("case {case}: {problem}")]
    BadCase { case: usize, problem: String },
    #[error("parameters: {0}")]
    Params(String),
}

impl Table {
    /// Every case has one value per attribute, discrete values in range, finite
    /// numbers, a class in range and a positive weight.
    pub fn check(&self) -> Result<(), C45Error> {
        if self.classes.is_empty() {
            return Err(C45Error::Params("no class values".into()));
        }
        for (i, c) in self.cases.iter().enumerate() {
            let bad = |problem: String| C45Error::BadCase { case: i, problem };
            if c.values.len() != self.attributes.len() {
                return Err(bad(format!(
                    "{} values for {} attributes",
                    c.values.len(),
                    self.attributes.len()
                )));
            }
            if c.class >= self.classes.len() {
                return Err(bad(format!("class index {}", c.class)));
            }
            if !(c.weight.is_finite() && c.weight > 0.0) {
                return Err(bad(format!("weight {}", c.weight)));
            }
            for (v, a) in c.values.iter().zip(&self.attributes) {
                match (v, &a.kind) {
                    (None, _) => {}
                    (Some(x), _) if !x.is_finite() => {
                        return Err(bad(format!("{}: {x}", a.name)));
                    }
                    (Some(x), AttrKind::Discrete(vs))
                        if x.fract() != 0.0 || *x < 0.0 || *x as usize >= vs.len() =>
                    {
                        return Err(bad(format!("{}: value index {x}", a.name)));
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }
}

/// The method's parameters; [`Default`] is C4.5's (and J48's): `-C 0.25 -M 2`, subtree
/// raising and collapsing on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct C45Params {
    /// The pruning confidence level CF (0, 0.5].
    pub cf: f64,
    /// The fewest cases in at least two branches of a split.
    pub min_cases: f64,
    pub subtree_raising: bool,
    /// Collapse subtrees that do not reduce the training errors, before pruning.
    pub collapse: bool,
    pub prune: bool,
}

impl Default for C45Params {
    fn default() -> Self {
        C45Params {
            cf: 0.25,
            min_cases: 2.0,
            subtree_raising: true,
            collapse: true,
            prune: true,
        }
    }
}

impl C45Params {
    pub fn check(&self) -> Result<(), C45Error> {
        if !(self.cf > 0.0 && self.cf <= 0.5) {
            return Err(C45Error::Params(format!("cf {} (0 < cf <= 0.5)", self.cf)));
        }
        if !(self.min_cases.is_finite() && self.min_cases >= 1.0) {
            return Err(C45Error::Params(format!(
                "min_cases {} (at least 1)",
                self.min_cases
            )));
        }
        Ok(())
    }
}

/// A node's test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Test {
    /// `value <= cut` goes to branch 0, above it to branch 1.
    Cut { attr: usize, cut: f64 },
    /// Branch `i` for the discrete value `i`.
    Values { attr: usize },
}

impl Test {
    pub fn attr(&self) -> usize {
        match self {
            Test::Cut { attr, .. } | Test::Values { attr } => *attr,
        }
    }

    /// The branch a known value takes (`None`: out of the test's range).
    fn branch(&self, v: f64, branches: usize) -> Option<usize> {
        match self {
            Test::Cut { cut, .. } => Some(if v <= *cut { 0 } else { 1 }),
            Test::Values { .. } => {
                let k = v as usize;
                (v >= 0.0 && k < branches).then_some(k)
            }
        }
    }
}

/// One node of a tree, in a flat list (children after their parent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Node {
    /// The training cases' weight per class that reached the node.
    pub dist: Vec<f64>,
    /// The leaf's class probabilities (its frequencies; an empty leaf's are its
    /// parent's), `None` at an inner node.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prob: Option<Vec<f64>>,
    /// The leaf's confidence per class (see the module doc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conf: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test: Option<Test>,
    /// The branches' share of the known training cases (for unknown values).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub weights: Vec<f64>,
    /// The children's indices in the list.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub children: Vec<u32>,
}

impl Node {
    pub fn is_leaf(&self) -> bool {
        self.test.is_none()
    }
}

/// A trained tree over named attributes and classes. Node 0 is the root.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tree {
    pub attributes: Vec<Attribute>,
    pub classes: Vec<String>,
    pub nodes: Vec<Node>,
}

/// The tree while it grows and is pruned.
#[derive(Debug, Clone)]
enum BNode {
    Leaf {
        dist: Vec<f64>,
    },
    Split {
        dist: Vec<f64>,
        test: Test,
        /// Known cases' weight per branch, then scaled to the node's total (unknowns
        /// added in proportion).
        bags: Vec<f64>,
        children: Vec<BNode>,
    },
}

type Data = Vec<(usize, f64)>;

fn class_dist(t: &Table, data: &Data) -> Vec<f64> {
    let mut d = vec![0.0; t.classes.len()];
    for &(i, w) in data {
        d[t.cases[i].class] += w;
    }
    d
}

fn total(d: &[f64]) -> f64 {
    d.iter().sum()
}

/// The first class with the most weight.
fn max_class(d: &[f64]) -> usize {
    let mut best = 0;
    for (c, &v) in d.iter().enumerate() {
        if v > d[best] {
            best = c;
        }
    }
    best
}

fn errors(d: &[f64]) -> f64 {
    total(d) - d[max_class(d)]
}

/// `x log2 x`, 0 at 0.
fn xlog(x: f64) -> f64 {
    if x <= 0.0 { 0.0 } else { x * x.log2() }
}

/// N * H over class weights (bits times cases), as C4.5 accumulates it.
fn ent_of(d: &[f64]) -> f64 {
    xlog(total(d)) - d.iter().map(|&v| xlog(v)).sum::<f64>()
}

/// Sum over branches of N_i * H_i.
fn ent_after(bags: &[Vec<f64>]) -> f64 {
    bags.iter().map(|b| ent_of(b)).sum()
}

/// The information gain per case of branch class weights over the known cases, with
/// `all` the node's total weight (unknowns included: the known fraction scales it).
fn gain_of(bags: &[Vec<f64>], before: f64, all: f64) -> f64 {
    let g = before - ent_after(bags);
    if eq(g, 0.0) { 0.0 } else { g / all }
}

/// The split information, the unknown cases counted as one more branch.
fn split_info(bag_totals: &[f64], all: f64) -> f64 {
    let known: f64 = bag_totals.iter().sum();
    if !gr(known, 0.0) {
        return 0.0;
    }
    let s = xlog(all) - bag_totals.iter().map(|&b| xlog(b)).sum::<f64>() - xlog(all - known);
    s / all
}

fn gain_ratio(gain: f64, bag_totals: &[f64], all: f64) -> f64 {
    let s = split_info(bag_totals, all);
    if eq(s, 0.0) { 0.0 } else { gain / s }
}

/// A candidate test at a node.
struct Candidate {
    test: Test,
    gain: f64,
    ratio: f64,
    /// Known weight per branch.
    bags: Vec<f64>,
}

struct Builder<'a> {
    t: &'a Table,
    p: &'a C45Params,
    /// Which discrete attributes may be tested (J48 skips those with values for 30% of
    /// the cases or more unless all are such).
    usable: Vec<bool>,
    /// Every attribute's known training values, sorted (for the threshold's move to a
    /// seen value).
    seen: Vec<Vec<f64>>,
}

impl Builder<'_> {
    fn discrete(&self, data: &Data, attr: usize, n_values: usize, all: f64) -> Option<Candidate> {
        let k = self.t.classes.len();
        let mut bags = vec![vec![0.0; k]; n_values];
        for &(i, w) in data {
            let c = &self.t.cases[i];
            if let Some(v) = c.values[attr] {
                bags[v as usize][c.class] += w;
            }
        }
        let totals: Vec<f64> = bags.iter().map(|b| total(b)).collect();
        let big = totals
            .iter()
            .filter(|&&b| gr_or_eq(b, self.p.min_cases))
            .count();
        if big < 2 {
            return None;
        }
        let mut known = vec![0.0; k];
        for b in &bags {
            for (c, v) in b.iter().enumerate() {
                known[c] += v;
            }
        }
        let gain = gain_of(&bags, ent_of(&known), all);
        let ratio = gain_ratio(gain, &totals, all);
        Some(Candidate {
            test: Test::Values { attr },
            gain,
            ratio,
            bags: totals,
        })
    }

    fn continuous(&self, data: &Data, attr: usize, all: f64) -> Option<Candidate> {
        let k = self.t.classes.len();
        let mut known: Vec<(f64, usize, f64)> = data
            .iter()
            .filter_map(|&(i, w)| {
                let c = &self.t.cases[i];
                c.values[attr].map(|v| (v, c.class, w))
            })
            .collect();
        let n_known = known.len();
        known.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut right = vec![0.0; k];
        for &(_, c, w) in &known {
            right[c] += w;
        }
        let known_w = total(&right);
        // Release 8's minimum branch size for a cut.
        let min_split = (0.1 * known_w / k as f64).clamp(self.p.min_cases, 25.0);
        if (n_known as f64) < 2.0 * min_split - EPS {
            return None;
        }
        let before = ent_of(&right);
        if sm_or_eq(before, 0.0) {
            return None;
        }
        let mut left = vec![0.0; k];
        let mut best: Option<(f64, usize)> = None;
        let mut tries = 0usize;
        for i in 1..n_known {
            let (v, c, w) = known[i - 1];
            left[c] += w;
            right[c] -= w;
            if v + 1e-5 >= known[i].0 {
                continue;
            }
            let (lw, rw) = (total(&left), total(&right));
            if !(gr_or_eq(lw, min_split) && gr_or_eq(rw, min_split)) {
                continue;
            }
            tries += 1;
            let g = gain_of(&[left.clone(), right.clone()], before, all);
            if gr(g, best.map_or(0.0, |b| b.0)) {
                best = Some((g, i - 1));
            }
        }
        if tries == 0 {
            return None;
        }
        let (g, at) = best?;
        // The MDL charge for choosing among `tries` cuts (Quinlan 1996).
        let gain = g - (tries as f64).log2() / all;
        if sm_or_eq(gain, 0.0) {
            return None;
        }
        let mid = 0.5 * (known[at].0 + known[at + 1].0);
        let mid = if mid == known[at + 1].0 {
            known[at].0
        } else {
            mid
        };
        // The largest value in the whole training set not above the midpoint.
        let seen = &self.seen[attr];
        let cut = match seen.partition_point(|&x| x <= mid) {
            0 => mid,
            n => seen[n - 1],
        };
        let lw: f64 = known[..=at].iter().map(|x| x.2).sum();
        let totals = vec![lw, known_w - lw];
        let ratio = gain_ratio(gain, &totals, all);
        Some(Candidate {
            test: Test::Cut { attr, cut },
            gain,
            ratio,
            bags: totals,
        })
    }

    fn build(&self, data: &Data) -> BNode {
        let dist = class_dist(self.t, data);
        let all = total(&dist);
        if all < 2.0 * self.p.min_cases - EPS || eq(dist[max_class(&dist)], all) {
            return BNode::Leaf { dist };
        }
        let mut cands = Vec::new();
        for (a, attr) in self.t.attributes.iter().enumerate() {
            let c = match &attr.kind {
                AttrKind::Continuous => self.continuous(data, a, all),
                AttrKind::Discrete(vs) if self.usable[a] => self.discrete(data, a, vs.len(), all),
                AttrKind::Discrete(_) => None,
            };
            cands.extend(c);
        }
        if cands.is_empty() {
            return BNode::Leaf { dist };
        }
        let avg = cands.iter().map(|c| c.gain).sum::<f64>() / cands.len() as f64;
        let mut best: Option<&Candidate> = None;
        for c in &cands {
            if c.gain >= avg - 1e-3 && gr(c.ratio, best.map_or(0.0, |b| b.ratio)) {
                best = Some(c);
            }
        }
        let Some(best) = best else {
            return BNode::Leaf { dist };
        };
        let bags = scale_bags(&best.bags, all);
        let parts = split(self.t, &best.test, &bags, data);
        let children = parts
            .iter()
            .map(|d| {
                if d.is_empty() {
                    BNode::Leaf {
                        dist: vec![0.0; self.t.classes.len()],
                    }
                } else {
                    self.build(d)
                }
            })
            .collect();
        BNode::Split {
            dist,
            test: best.test.clone(),
            bags,
            children,
        }
    }
}

/// Known branch weights scaled so they sum to the node's total (unknown cases added
/// in proportion, as C4.5 records them).
fn scale_bags(known: &[f64], all: f64) -> Vec<f64> {
    let k: f64 = known.iter().sum();
    if k <= 0.0 {
        return known.to_vec();
    }
    known.iter().map(|b| b * all / k).collect()
}

/// The cases of `data` per branch: a known value goes to its branch whole, an unknown
/// one to every branch with the branch's share of its weight.
fn split(t: &Table, test: &Test, bags: &[f64], data: &Data) -> Vec<Data> {
    let n = bags.len();
    let sum: f64 = bags.iter().sum();
    let mut out = vec![Vec::new(); n];
    for &(i, w) in data {
        match t.cases[i].values[test.attr()] {
            Some(v) => {
                if let Some(b) = test.branch(v, n) {
                    out[b].push((i, w));
                }
            }
            None => {
                for (b, part) in out.iter_mut().enumerate() {
                    let f = if sum > 0.0 { bags[b] / sum } else { 0.0 };
                    if gr(f, 0.0) {
                        part.push((i, w * f));
                    }
                }
            }
        }
    }
    out
}

/// The errors C4.5 adds to `e` observed errors among `n` cases: the upper limit of
/// the binomial at confidence `cf`, less `e` (book, ch. 4; the normal approximation
/// with the continuity correction, and the exact limit below one error).
pub fn added_errors(n: f64, e: f64, cf: f64) -> f64 {
    if n <= 0.0 {
        return 0.0;
    }
    if e < 1.0 {
        // The exact upper limit for no errors, interpolated linearly up to one error.
        let base = n * (1.0 - cf.powf(1.0 / n));
        if e == 0.0 {
            return base;
        }
        return base + e * (added_errors(n, 1.0, cf) - base);
    }
    if e + 0.5 >= n {
        return (n - e).max(0.0);
    }
    let z = normal_quantile(1.0 - cf);
    let f = (e + 0.5) / n;
    let r = (f + z * z / (2.0 * n) + z * (f / n - f * f / n + z * z / (4.0 * n * n)).sqrt())
        / (1.0 + z * z / n);
    r * n - e
}

/// The standard normal's CDF, from the complementary error function
/// (the Chebyshev fit of Numerical Recipes' `erfcc`, fractional error < 1.2e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = (x / std::f64::consts::SQRT_2).abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

/// The standard normal quantile by bisection on [`normal_cdf`] (once per tree: speed
/// does not matter, and it needs no table).
pub fn normal_quantile(p: f64) -> f64 {
    let (mut lo, mut hi) = (-10.0_f64, 10.0_f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if normal_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn leaf_estimate(d: &[f64], cf: f64) -> f64 {
    let n = total(d);
    if eq(n, 0.0) {
        return 0.0;
    }
    let e = errors(d);
    e + added_errors(n, e, cf)
}

fn node_dist(n: &BNode) -> &[f64] {
    match n {
        BNode::Leaf { dist } | BNode::Split { dist, .. } => dist,
    }
}

fn training_errors(n: &BNode) -> f64 {
    match n {
        BNode::Leaf { dist } => errors(dist),
        BNode::Split { children, .. } => children.iter().map(training_errors).sum(),
    }
}

fn estimated_errors(n: &BNode, cf: f64) -> f64 {
    match n {
        BNode::Leaf { dist } => leaf_estimate(dist, cf),
        BNode::Split { children, .. } => children.iter().map(|c| estimated_errors(c, cf)).sum(),
    }
}

/// The estimated errors if `data` went through `n` (subtree raising's question).
fn branch_errors(t: &Table, n: &BNode, data: &Data, cf: f64) -> f64 {
    match n {
        BNode::Leaf { .. } => leaf_estimate(&class_dist(t, data), cf),
        BNode::Split {
            test,
            bags,
            children,
            ..
        } => split(t, test, bags, data)
            .iter()
            .zip(children)
            .map(|(d, c)| branch_errors(t, c, d, cf))
            .sum(),
    }
}

/// Re-fits a (raised) subtree to `data`: every node's class weights and branch weights.
fn refit(t: &Table, n: &mut BNode, data: &Data) {
    match n {
        BNode::Leaf { dist } => *dist = class_dist(t, data),
        BNode::Split {
            dist,
            test,
            bags,
            children,
        } => {
            *dist = class_dist(t, data);
            let mut known = vec![0.0; bags.len()];
            for &(i, w) in data {
                if let Some(v) = t.cases[i].values[test.attr()]
                    && let Some(b) = test.branch(v, known.len())
                {
                    known[b] += w;
                }
            }
            *bags = scale_bags(&known, total(dist));
            let parts = split(t, test, bags, data);
            for (c, d) in children.iter_mut().zip(&parts) {
                refit(t, c, d);
            }
        }
    }
}

fn collapse(n: &mut BNode) {
    if let BNode::Split { .. } = n {
        if training_errors(n) >= errors(node_dist(n)) - 1e-3 {
            *n = BNode::Leaf {
                dist: node_dist(n).to_vec(),
            };
        } else if let BNode::Split { children, .. } = n {
            for c in children {
                collapse(c);
            }
        }
    }
}

fn prune(t: &Table, n: &mut BNode, data: &Data, p: &C45Params) {
    let BNode::Split {
        dist,
        test,
        bags,
        children,
    } = n
    else {
        return;
    };
    let parts = split(t, test, bags, data);
    for (c, d) in children.iter_mut().zip(&parts) {
        prune(t, c, d, p);
    }
    // The largest branch: the first with the most training weight.
    let mut largest = 0;
    for (i, &b) in bags.iter().enumerate() {
        if b > bags[largest] {
            largest = i;
        }
    }
    let e_largest = if p.subtree_raising {
        branch_errors(t, &children[largest], data, p.cf)
    } else {
        f64::MAX
    };
    let e_leaf = leaf_estimate(dist, p.cf);
    let e_tree: f64 = children.iter().map(|c| estimated_errors(c, p.cf)).sum();
    if sm_or_eq(e_leaf, e_tree + 0.1) && sm_or_eq(e_leaf, e_largest + 0.1) {
        *n = BNode::Leaf { dist: dist.clone() };
        return;
    }
    if sm_or_eq(e_largest, e_tree + 0.1) {
        let mut raised = children.swap_remove(largest);
        refit(t, &mut raised, data);
        *n = raised;
        prune(t, n, data, p);
    }
}

/// Grows and prunes a tree on `t` (C4.5's default procedure with `p`).
pub fn train(t: &Table, p: &C45Params) -> Result<Tree, C45Error> {
    p.check()?;
    t.check()?;
    if t.cases.is_empty() {
        return Err(C45Error::Empty);
    }
    let n = t.cases.len() as f64;
    let all_many = t.attributes.iter().all(|a| match &a.kind {
        AttrKind::Discrete(vs) => vs.len() as f64 >= 0.3 * n - EPS,
        AttrKind::Continuous => false,
    });
    let usable = t
        .attributes
        .iter()
        .map(|a| match &a.kind {
            AttrKind::Discrete(vs) => all_many || (vs.len() as f64) < 0.3 * n - EPS,
            AttrKind::Continuous => true,
        })
        .collect();
    let seen = (0..t.attributes.len())
        .map(|a| {
            let mut v: Vec<f64> = t.cases.iter().filter_map(|c| c.values[a]).collect();
            v.sort_by(f64::total_cmp);
            v
        })
        .collect();
    let b = Builder { t, p, usable, seen };
    let data: Data = t
        .cases
        .iter()
        .enumerate()
        .map(|(i, c)| (i, c.weight))
        .collect();
    let mut root = b.build(&data);
    if p.collapse {
        collapse(&mut root);
    }
    if p.prune {
        prune(t, &mut root, &data, p);
    }
    let mut nodes = Vec::new();
    let uniform = vec![1.0 / t.classes.len() as f64; t.classes.len()];
    flatten(&root, &uniform, p.cf, &mut nodes);
    Ok(Tree {
        attributes: t.attributes.clone(),
        classes: t.classes.clone(),
        nodes,
    })
}

fn normalized(d: &[f64], fallback: &[f64]) -> Vec<f64> {
    let n = total(d);
    if gr(n, 0.0) {
        d.iter().map(|v| v / n).collect()
    } else {
        fallback.to_vec()
    }
}

/// The leaf's confidence per class: `1 - U_CF(N - n_c, N) / N`; an empty leaf has
/// none (0).
pub fn leaf_confidence(d: &[f64], cf: f64) -> Vec<f64> {
    let n = total(d);
    d.iter()
        .map(|&nc| {
            if !gr(n, 0.0) {
                0.0
            } else {
                let e = (n - nc).max(0.0);
                (1.0 - (e + added_errors(n, e, cf)) / n).clamp(0.0, 1.0)
            }
        })
        .collect()
}

fn flatten(n: &BNode, parent_prob: &[f64], cf: f64, out: &mut Vec<Node>) -> u32 {
    let me = out.len();
    match n {
        BNode::Leaf { dist } => out.push(Node {
            dist: dist.clone(),
            prob: Some(normalized(dist, parent_prob)),
            conf: Some(leaf_confidence(dist, cf)),
            test: None,
            weights: Vec::new(),
            children: Vec::new(),
        }),
        BNode::Split {
            dist,
            test,
            bags,
            children,
        } => {
            out.push(Node {
                dist: dist.clone(),
                prob: None,
                conf: None,
                test: Some(test.clone()),
                weights: normalized(bags, &vec![1.0 / bags.len() as f64; bags.len()]),
                children: Vec::new(),
            });
            let p = normalized(dist, parent_prob);
            let ids: Vec<u32> = children.iter().map(|c| flatten(c, &p, cf, out)).collect();
            out[me].children = ids;
        }
    }
    me as u32
}

/// What the tree says about one case.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The class with the highest probability (the first on a tie).
    pub class: usize,
    /// Class probabilities (leaf frequencies, mixed over branches for unknown values).
    pub prob: Vec<f64>,
    /// The confidence in `class` (mixed likewise).
    pub confidence: f64,
}

impl Tree {
    /// Classifies a case given as one value per attribute (`None` unknown). Adds into
    /// `prob` and `conf` (length: the classes), weighted by `w`.
    fn walk(&self, node: usize, x: &[Option<f64>], w: f64, prob: &mut [f64], conf: &mut [f64]) {
        let n = &self.nodes[node];
        match &n.test {
            None => {
                if let (Some(p), Some(c)) = (&n.prob, &n.conf) {
                    for k in 0..prob.len() {
                        prob[k] += w * p[k];
                        conf[k] += w * c[k];
                    }
                }
            }
            Some(test) => {
                let v = x.get(test.attr()).copied().flatten();
                match v.and_then(|v| test.branch(v, n.children.len())) {
                    Some(b) => self.walk(n.children[b] as usize, x, w, prob, conf),
                    None => {
                        for (b, &c) in n.children.iter().enumerate() {
                            let f = n.weights.get(b).copied().unwrap_or(0.0);
                            if f > 0.0 {
                                self.walk(c as usize, x, w * f, prob, conf);
                            }
                        }
                    }
                }
            }
        }
    }

    pub fn classify(&self, x: &[Option<f64>]) -> Verdict {
        let k = self.classes.len();
        let mut prob = vec![0.0; k];
        let mut conf = vec![0.0; k];
        self.walk(0, x, 1.0, &mut prob, &mut conf);
        let class = max_class(&prob);
        Verdict {
            class,
            confidence: conf[class],
            prob,
        }
    }

    /// As [`Tree::classify`] for all-known values, with no allocation: the class and
    /// the confidence (a known value never splits the walk).
    pub fn classify_known(&self, x: &[f64]) -> (usize, f64) {
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            match &n.test {
                None => {
                    let p = n.prob.as_deref().unwrap_or(&[]);
                    let c = max_class(p);
                    return (
                        c,
                        n.conf
                            .as_ref()
                            .and_then(|v| v.get(c))
                            .copied()
                            .unwrap_or(0.0),
                    );
                }
                Some(t) => {
                    let v = x.get(t.attr()).copied().unwrap_or(f64::NAN);
                    match t.branch(v, n.children.len()) {
                        Some(b) if !v.is_nan() => node = n.children[b] as usize,
                        _ => {
                            let opt: Vec<Option<f64>> =
                                x.iter().map(|v| (!v.is_nan()).then_some(*v)).collect();
                            let r = self.classify(&opt);
                            return (r.class, r.confidence);
                        }
                    }
                }
            }
        }
    }

    /// As [`Tree::classify_known`], reading each tested value from `get` only when the
    /// walk reaches its test (so a caller can compute features lazily). `None` when a
    /// value is missing (NaN) or out of its test's range: such a walk splits, and needs
    /// the whole vector ([`Tree::classify_known`] on it gives the verdict).
    pub fn classify_known_by(&self, mut get: impl FnMut(usize) -> f64) -> Option<(usize, f64)> {
        let mut node = 0usize;
        loop {
            let n = self.nodes.get(node)?;
            match &n.test {
                None => {
                    let p = n.prob.as_deref().unwrap_or(&[]);
                    let c = max_class(p);
                    let conf = n.conf.as_ref().and_then(|v| v.get(c)).copied();
                    return Some((c, conf.unwrap_or(0.0)));
                }
                Some(t) => {
                    let v = get(t.attr());
                    match t.branch(v, n.children.len()) {
                        Some(b) if !v.is_nan() => node = *n.children.get(b)? as usize,
                        _ => return None,
                    }
                }
            }
        }
    }

    pub fn leaves(&self) -> usize {
        self.nodes.iter().filter(|n| n.is_leaf()).count()
    }

    /// Nodes (J48's "size of the tree").
    pub fn size(&self) -> usize {
        self.nodes.len()
    }

    /// The tree as J48 prints it (`attr <= cut: class (N/E)`).
    pub fn dump(&self) -> String {
        let mut s = String::new();
        if self.nodes.first().is_some_and(Node::is_leaf) {
            s.push_str(&format!(": {}\n", self.leaf_label(0)));
        } else {
            self.dump_node(0, 0, &mut s);
        }
        s
    }

    fn leaf_label(&self, i: usize) -> String {
        let n = &self.nodes[i];
        let class = n.prob.as_deref().map(max_class).unwrap_or(0);
        let name = self.classes.get(class).map_or("?", String::as_str);
        let tot = total(&n.dist);
        let err = if gr(tot, 0.0) {
            tot - n.dist[class.min(n.dist.len().saturating_sub(1))]
        } else {
            0.0
        };
        if gr(err, 0.0) {
            format!("{name} ({}/{})", num2(tot), num2(err))
        } else {
            format!("{name} ({})", num2(tot))
        }
    }

    fn dump_node(&self, i: usize, depth: usize, s: &mut String) {
        let n = &self.nodes[i];
        let Some(test) = &n.test else { return };
        let attr = &self.attributes[test.attr()];
        for (b, &c) in n.children.iter().enumerate() {
            for _ in 0..depth {
                s.push_str("|   ");
            }
            match (test, &attr.kind) {
                (Test::Cut { cut, .. }, _) => {
                    let op = if b == 0 { "<=" } else { ">" };
                    s.push_str(&format!("{} {op} {}", attr.name, num6(*cut)));
                }
                (Test::Values { .. }, AttrKind::Discrete(vs)) => {
                    s.push_str(&format!(
                        "{} = {}",
                        attr.name,
                        vs.get(b).map_or("?", String::as_str)
                    ));
                }
                (Test::Values { .. }, AttrKind::Continuous) => {
                    s.push_str(&format!("{} = #{b}", attr.name));
                }
            }
            if self.nodes[c as usize].is_leaf() {
                s.push_str(&format!(": {}\n", self.leaf_label(c as usize)));
            } else {
                s.push('\n');
                self.dump_node(c as usize, depth + 1, s);
            }
        }
    }
}

/// A number as J48 prints counts: rounded to 2 decimals, at least one shown.
fn num2(x: f64) -> String {
    let r = (x * 100.0).round() / 100.0;
    if r.fract() == 0.0 {
        format!("{r:.1}")
    } else {
        format!("{r}")
    }
}

/// A threshold as J48 prints it (up to 6 decimals, no trailing zeros).
fn num6(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_owned()
}

/// Stratified `k`-fold cross-validation, folds drawn from `seed`: the accuracy
/// (percent) over all cases, and the mean tree size and leaves.
#[derive(Debug, Clone, PartialEq)]
pub struct CvReport {
    pub folds: usize,
    pub correct: f64,
    pub total: f64,
    pub mean_size: f64,
    pub mean_leaves: f64,
}

impl CvReport {
    pub fn accuracy(&self) -> f64 {
        if self.total > 0.0 {
            100.0 * self.correct / self.total
        } else {
            0.0
        }
    }
}

/// The folds: case indices per fold, stratified by class (cases of each class dealt
/// round the folds in a seeded shuffled order).
pub fn folds(t: &Table, k: usize, seed: u64) -> Vec<Vec<usize>> {
    let mut rng = crate::rng::Rng::new(seed);
    let mut idx: Vec<usize> = (0..t.cases.len()).collect();
    rng.shuffle(&mut idx);
    idx.sort_by_key(|&i| t.cases[i].class);
    let mut out = vec![Vec::new(); k.max(1)];
    for (j, i) in idx.into_iter().enumerate() {
        out[j % k.max(1)].push(i);
    }
    out
}

/// Cross-validates C4.5 with `p` on `t` over the given folds.
pub fn cross_validate(
    t: &Table,
    folds: &[Vec<usize>],
    p: &C45Params,
) -> Result<CvReport, C45Error> {
    let mut correct = 0.0;
    let mut all = 0.0;
    let mut size = 0.0;
    let mut leaves = 0.0;
    for (f, test) in folds.iter().enumerate() {
        let train_t = subset(t, folds, |g| g != f);
        let tree = train(&train_t, p)?;
        size += tree.size() as f64;
        leaves += tree.leaves() as f64;
        for &i in test {
            let c = &t.cases[i];
            if tree.classify(&c.values).class == c.class {
                correct += c.weight;
            }
            all += c.weight;
        }
    }
    let n = folds.len().max(1) as f64;
    Ok(CvReport {
        folds: folds.len(),
        correct,
        total: all,
        mean_size: size / n,
        mean_leaves: leaves / n,
    })
}

/// The cases of the folds `keep` accepts, in fold order.
pub fn subset(t: &Table, folds: &[Vec<usize>], keep: impl Fn(usize) -> bool) -> Table {
    let mut cases = Vec::new();
    for (g, fold) in folds.iter().enumerate() {
        if keep(g) {
            cases.extend(fold.iter().map(|&i| t.cases[i].clone()));
        }
    }
    Table {
        relation: t.relation.clone(),
        attributes: t.attributes.clone(),
        class_name: t.class_name.clone(),
        classes: t.classes.clone(),
        cases,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn added_errors_match_the_binomial_limits() {
        // No errors: the exact limit n(1 - cf^(1/n)).
        let a = added_errors(6.0, 0.0, 0.25);
        assert!((a - 6.0 * (1.0 - 0.25f64.powf(1.0 / 6.0))).abs() < 1e-12);
        // z at 0.75 is 0.6745 (to 4 places).
        assert!((normal_quantile(0.75) - 0.674_49).abs() < 1e-4);
        // More errors add more, and never below 0.
        let b = added_errors(20.0, 3.0, 0.25);
        let c = added_errors(20.0, 6.0, 0.25);
        assert!(b > 0.0 && c > b, "{b} {c}");
        assert_eq!(added_errors(4.0, 4.0, 0.25), 0.0);
    }

    #[test]
    fn a_pure_table_is_one_leaf_and_a_separable_one_splits() {
        let mk = |x: f64, c: usize| Case {
            values: vec![Some(x)],
            class: c,
            weight: 1.0,
        };
        let mut t = Table {
            relation: None,
            attributes: vec![Attribute::continuous("x")],
            class_name: "c".into(),
            classes: vec!["a".into(), "b".into()],
            cases: (0..10).map(|i| mk(i as f64, 0)).collect(),
        };
        let tree = train(&t, &C45Params::default()).unwrap();
        assert_eq!(tree.size(), 1);
        t.cases.extend((10..20).map(|i| mk(i as f64, 1)));
        let tree = train(&t, &C45Params::default()).unwrap();
        assert_eq!(tree.dump(), "x <= 9: a (10.0)\nx > 9: b (10.0)\n");
        assert_eq!(tree.classify(&[Some(3.0)]).class, 0);
        assert_eq!(tree.classify(&[Some(30.0)]).class, 1);
        // Unknown: half each way.
        let v = tree.classify(&[None]);
        assert!((v.prob[0] - 0.5).abs() < 1e-12);
        assert_eq!(tree.classify_known(&[12.0]).0, 1);
    }
}
