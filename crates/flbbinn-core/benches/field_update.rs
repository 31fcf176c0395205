//! Criterion benchmark of one synchronous field update (the Python benchmark
//! `flbbinn.bench.field_update` prints the same beside numpy and memory bandwidth).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use flbbinn_core::{Field, FieldParams, Grid};

fn field_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("field_update");
    group.sample_size(10);
    for n in [70usize, 512, 2048] {
        let g = Grid::new(n, n, 1.0, (0.0, 0.0)).unwrap();
        let mut f = Field::new(&g, FieldParams::default()).unwrap();
        f.set_targets(&[(n / 2, n / 2)]).unwrap();
        f.solve_steady(0.0, 2).unwrap();
        group.throughput(Throughput::Elements((n * n) as u64));
        group.bench_with_input(BenchmarkId::from_parameter(format!("{n}x{n}")), &n, |b, _| {
            b.iter(|| f.step(0.1).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, field_update);
criterion_main!(benches);
