//! Inner-loop solvers on the shipped sequences (benches/data, n = 9): one
//! criterion group per sequence (`pf`: P and f change every step; `f-only`;
//! `rows6`: six general rows), one function per solver name, each solve
//! warm-started from the previous step as in the control loop. The group
//! `kernels` compares 9 x 9 Cholesky factor-and-solve implementations.
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use aphri::linalg::cholesky;
use aphri::qp::{
    InputQp, InputSolver, Solution, Solver, SolverKind, SolverSettings, read_sequence,
};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

fn load(name: &str) -> Vec<InputQp> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("benches/data")
        .join(name);
    read_sequence(path).unwrap()
}

fn sequences(c: &mut Criterion) {
    for (group, file) in [
        ("pf", "qp_pf.jsonl"),
        ("f-only", "qp_f_only.jsonl"),
        ("rows6", "qp_rows6.jsonl"),
    ] {
        let seq = load(file);
        let n = seq[0].n();
        let cap = seq.iter().map(|q| q.m()).max().unwrap();
        let mut g = c.benchmark_group(group);
        g.warm_up_time(Duration::from_millis(500));
        g.measurement_time(Duration::from_secs(2));
        g.sample_size(50);
        for kind in SolverKind::ALL.into_iter().filter(|k| k.available()) {
            if kind == SolverKind::Psfl && cap > 0 {
                // PSFL ignores rows; its time is the box-only time.
                continue;
            }
            let mut solver = Solver::with_setup(kind, &SolverSettings::default(), n, cap).unwrap();
            let mut sol = Solution::new(n, cap);
            let mut k = 0;
            g.bench_function(kind.name(), |b| {
                b.iter(|| {
                    solver.solve(black_box(&seq[k]), &mut sol).unwrap();
                    k = (k + 1) % seq.len();
                })
            });
        }
        g.finish();
    }
}

fn kernels(c: &mut Criterion) {
    let seq = load("qp_pf.jsonl");
    let p = seq[0].p().clone();
    let f = seq[0].f().clone();
    let mut g = c.benchmark_group("kernels");
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(2));
    g.sample_size(50);
    // The project's kernels as PSFL uses them: the size-fixed factorization,
    // its unit form and the fused solve.
    let all: Vec<usize> = (0..9).collect();
    let (mut l, mut dinv) = (vec![0.0; 81], vec![0.0; 9]);
    let (mut m, mut d2) = (vec![0.0; 81], vec![0.0; 9]);
    let mut x = vec![0.0; 9];
    g.bench_function("own-9x9", |b| {
        b.iter(|| {
            let p = black_box(p.as_slice());
            cholesky::factor_gathered(p, 9, &all, &mut l, 9, &mut dinv).unwrap();
            cholesky::unit_form(&l, 9, &dinv, 9, &mut m, &mut d2).unwrap();
            cholesky::solve_gathered_neg(&m, 9, &d2, &all, f.as_slice(), &mut x).unwrap();
            black_box(&x);
        })
    });
    let ps: SMatrix<f64, 9, 9> = SMatrix::from_column_slice(p.as_slice());
    let fs: SVector<f64, 9> = SVector::from_column_slice(f.as_slice());
    g.bench_function("nalgebra-fixed-9x9", |b| {
        b.iter(|| black_box(black_box(ps).cholesky().unwrap().solve(&fs)))
    });
    let pd: DMatrix<f64> = p.clone();
    let fd: DVector<f64> = f.clone();
    // `cholesky` consumes its matrix: the copy is made outside the timing.
    g.bench_function("nalgebra-dynamic-9x9", |b| {
        b.iter_batched(
            || pd.clone(),
            |p| black_box(p.cholesky().unwrap().solve(&fd)),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, sequences, kernels);
criterion_main!(benches);
