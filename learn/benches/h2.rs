//! h2 for one candidate pass, F2 included: the passer asks it for each receiver when it
//! has the ball (target: <= 5 us per candidate).

use learn::l2::{H2, Known, PassView};

fn main() {
    divan::main();
}

/// A full field as the passer sees it: 10 teammates and 11 opponents around it.
fn view() -> PassView {
    let at = |k: usize, r: f64| {
        let a = (k as f64 * 37.0).to_radians();
        (r * a.cos(), r * a.sin())
    };
    PassView {
        passer: (0.0, 0.0),
        body: 10.0,
        teammates: (0..10)
            .map(|k| Known {
                pos: at(k, 6.0 + k as f64 * 2.5),
                age: (k % 3) as f64,
            })
            .collect(),
        opponents: (0..11)
            .map(|k| Known {
                pos: at(k + 20, 4.0 + k as f64 * 2.0),
                age: (k % 4) as f64,
            })
            .collect(),
    }
}

#[divan::bench]
fn h2_one_candidate(b: divan::Bencher) {
    let h = H2::shipped().expect("the shipped tree loads");
    let v = view();
    let mut k = 0usize;
    b.bench_local(|| {
        k = (k + 1) % 10;
        divan::black_box(h.evaluate(divan::black_box(&v), k, 70.0))
    });
}

#[divan::bench]
fn f2_features_only(b: divan::Bencher) {
    let v = view();
    let mut x = [0.0; learn::l2::N_FEATURES];
    let mut k = 0usize;
    b.bench_local(|| {
        k = (k + 1) % 10;
        learn::l2::f2(divan::black_box(&v), k, 70.0, &mut x);
        divan::black_box(x[0])
    });
}
