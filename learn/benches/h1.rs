//! h1's inference: the player asks it every cycle it intercepts (target: <= 1 us).

use learn::l1::Interception;
use learn::layer::Hypothesis;

fn main() {
    divan::main();
}

fn shipped() -> Hypothesis<Interception> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/interception.json");
    Hypothesis::load(std::path::Path::new(path)).expect("the shipped model loads")
}

#[divan::bench]
fn h1_turn_ang(b: divan::Bencher) {
    let h = shipped();
    let mut x = [14.0, 3.0, 19.0];
    b.bench_local(|| {
        x[1] = -x[1];
        divan::black_box(h.output(divan::black_box(&x)))
    });
}
