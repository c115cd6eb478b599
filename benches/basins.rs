//! Basins: the whole MICM of the `basins-coexisting` preset on a 400×400 grid (target < 3 s on
//! 2 cores), and brute-force labelling of 400 cells by direct integration (multiply by 400 for
//! the 160 000 cells of the same grid). `pendulab basins --bench` measures MICM and the
//! brute force of every cell in one run.

use criterion::{criterion_group, criterion_main, Criterion};

use pendulab::basins::{
    brute_force_labels, compute_basins, BasinSettings, CaptureSettings, Grid, Window,
};
use pendulab::preset::Preset;

fn micm(c: &mut Criterion) {
    let p = Preset::bundled("basins-coexisting").unwrap();
    let rk = p.rk4().unwrap();
    let settings = BasinSettings::new(
        Window::full_turn(-4.0, 4.0),
        Grid {
            n_beta: 400,
            n_v: 400,
        },
    );
    let mut g = c.benchmark_group("basins");
    g.sample_size(10);
    g.bench_function("micm_400x400", |b| {
        b.iter(|| compute_basins(&rk, p.run.section, &settings).unwrap())
    });
    // brute force on a 20×20 grid over the same window: 400 cells
    let small = BasinSettings::new(
        Window::full_turn(-4.0, 4.0),
        Grid {
            n_beta: 20,
            n_v: 20,
        },
    );
    let map = compute_basins(&rk, p.run.section, &small).unwrap();
    g.bench_function("brute_force_400_cells", |b| {
        b.iter(|| brute_force_labels(&rk, &map, &CaptureSettings::default()))
    });
    g.finish();
}

criterion_group!(benches, micm);
criterion_main!(benches);
