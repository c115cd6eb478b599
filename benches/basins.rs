//! Basins: the whole MICM of the `basins-coexisting` preset on a 400×400 grid (target < 3 s on
//! 2 cores), and brute-force labelling of 400 cells by direct integration (multiply by 400 for
//! the 160 000 cells of the same grid). `pendulab basins --bench` measures MICM and the
//! brute force of every cell in one run. `exact_200x200` labels every cell of a 200×200 map
//! of the preset on the SIMD ensemble (target < 30 s on 2 cores); `refine_200x200_c01` is the
//! adaptive refinement of the low-damping map (`--set c=0.1`) whose basins intermingle below
//! the cell size.

use criterion::{criterion_group, criterion_main, Criterion};

use pendulab::basins::{
    brute_force_labels, compute_basins, BasinSettings, CaptureSettings, Grid, Settle, Window,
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
        b.iter(|| brute_force_labels(&rk, &map, &CaptureSettings::default()).unwrap())
    });
    let mut exact = BasinSettings::new(
        Window::full_turn(-4.0, 4.0),
        Grid {
            n_beta: 200,
            n_v: 200,
        },
    );
    exact.settle = Settle::Exact;
    exact.sample = 0;
    g.bench_function("exact_200x200", |b| {
        b.iter(|| compute_basins(&rk, p.run.section, &exact).unwrap())
    });
    let mut low = Preset::bundled("basins-coexisting").unwrap();
    low.apply_overrides(&["c=0.1"]).unwrap();
    let low_rk = low.rk4().unwrap();
    let mut refine = exact.clone();
    refine.settle = Settle::Integrated;
    g.bench_function("refine_200x200_c01", |b| {
        b.iter(|| compute_basins(&low_rk, low.run.section, &refine).unwrap())
    });
    g.finish();
}

criterion_group!(benches, micm);
criterion_main!(benches);
