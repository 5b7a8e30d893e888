#!/usr/bin/env bash
# C4.5 here (`lockerroom learn c45`) against Weka's J48 (C4.5 Release 8 in Java; Debian's
# `weka` package) on the same data: data sets that ship with Weka, and L2's pass data.
# Run by hand, not in CI (it installs a package and runs Java for minutes):
#
#   bash scripts/j48-compare.sh            # PASS_DATA=data/l2 (collected if missing)
#
# For each data set it prints one table row: the cases, the tree size on all the data
# (ours, J48's), 10-fold cross-validated accuracy on the same folds (ours, and J48 run
# on our folds written as ARFF pairs), and J48's own stratified 10-fold CV (its folds,
# -s 1). Both sides use C4.5's defaults: CF 0.25, 2 cases, subtree raising, collapse.
set -euo pipefail
cd "$(dirname "$0")/.."

JAR=/usr/share/java/weka.jar
EXAMPLES=/usr/share/doc/weka/examples
if [ ! -f "$JAR" ]; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "installing Debian's weka (for J48)" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq weka
fi
command -v java >/dev/null || { echo "error: java is missing (the weka package should bring it)" >&2; exit 1; }

cargo build --release --bin lockerroom >&2
BIN=target/release/lockerroom
PASS_DATA="${PASS_DATA:-data/l2}"
if [ ! -f "$PASS_DATA/pass.csv" ]; then
  echo "collecting the pass data set into $PASS_DATA (5000 trials, seed 1)" >&2
  $BIN learn collect pass --trials 5000 --out "$PASS_DATA" --seed 1 >&2
fi

TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

j48() { java -Xmx2g -cp "$JAR" weka.classifiers.trees.J48 "$@"; }

# The test section's "Correctly Classified Instances N pct %" of a J48 run.
test_correct() { awk '/=== Error on test data ===|=== Stratified cross-validation ===/{t=1} t && /^Correctly Classified Instances/{print $4; exit}'; }

echo "| data set | cases | tree size: ours | tree size: J48 | 10-fold CV, same folds: ours | J48 | difference | J48's own 10-fold CV |"
echo "|---|---|---|---|---|---|---|---|"
row() {
  local name="$1" src="$2" arff="$TMP/$1.arff" folds="$TMP/$1-folds"
  local out
  out="$($BIN learn c45 "$src" --cv 10 --seed 1 --folds-out "$folds" --arff-out "$arff")"
  local cases size acc
  cases="$(echo "$out" | sed -n 's/.*C45_TREE.* cases=\([0-9]*\).*/\1/p')"
  size="$(echo "$out" | sed -n 's/.*C45_TREE.* size=\([0-9]*\).*/\1/p')"
  acc="$(echo "$out" | sed -n 's/.*C45_CV.* accuracy=\([0-9.]*\)%.*/\1/p')"
  local jsize
  jsize="$(j48 -t "$arff" -no-cv 2>/dev/null | awk '/Size of the tree/{print $NF; exit}')"
  local correct=0 total=0 k c n
  for k in 0 1 2 3 4 5 6 7 8 9; do
    c="$(j48 -t "$folds/fold$k-train.arff" -T "$folds/fold$k-test.arff" 2>/dev/null | test_correct)"
    n="$(grep -c -v -e '^@' -e '^$' "$folds/fold$k-test.arff")"
    correct=$((correct + c)); total=$((total + n))
  done
  local jacc own
  jacc="$(awk -v c="$correct" -v n="$total" 'BEGIN{printf "%.2f", 100*c/n}')"
  own="$(j48 -t "$arff" -x 10 -s 1 2>/dev/null | awk '/=== Stratified cross-validation ===/{t=1} t && /^Correctly Classified Instances/{print $5; exit}')"
  local diff
  diff="$(awk -v a="$acc" -v b="$jacc" 'BEGIN{printf "%+.2f", a-b}')"
  echo "| $name | $cases | $size | $jsize | $acc % | $jacc % | $diff | $own % |"
}

for d in iris labor diabetes breast-cancer vote soybean glass credit-g; do
  row "$d" "$EXAMPLES/$d.arff"
done
row pass "$PASS_DATA"
