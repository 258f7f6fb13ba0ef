//! Per-stage benchmarks of `swc synth` on the paper's examples: check, abstract, solve, encode,
//! and the whole in-process pipeline. Run with `cargo bench --bench pipeline`; whole-process
//! wall time and peak RSS are measured by `bench/run.py`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use swc::syntax::ast::Semantics;
use swc::{abstraction, driver, emit, synthesis};

fn spec(name: &str) -> String {
    std::fs::read_to_string(format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn stages(c: &mut Criterion) {
    for name in ["boost.sw", "dwell.sw"] {
        let text = spec(name);
        let certified = driver::check(&text).unwrap();
        let a = abstraction::build(&certified);
        let ctl = synthesis::solve(&certified, &a, Semantics::Adversarial, 0);
        let mut g = c.benchmark_group(name.trim_end_matches(".sw"));
        g.sample_size(10);
        g.bench_function("check", |b| {
            b.iter(|| driver::check(black_box(&text)).unwrap())
        });
        g.bench_function("abstract", |b| {
            b.iter(|| abstraction::build(black_box(&certified)))
        });
        g.bench_function("solve", |b| {
            b.iter(|| synthesis::solve(&certified, black_box(&a), Semantics::Adversarial, 0))
        });
        g.bench_function("encode", |b| b.iter(|| emit::bin::encode(black_box(&ctl))));
        g.bench_function("end_to_end", |b| {
            b.iter(|| {
                let s = driver::synthesize(black_box(&text), None, u128::MAX, &mut |_| {}).unwrap();
                emit::bin::encode(&s.controller)
            })
        });
        g.finish();
    }
}

criterion_group!(benches, stages);
criterion_main!(benches);
