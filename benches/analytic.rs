//! Speed of the analytical methods: relative equilibria (grid + Newton), the separatrix orbits
//! by the adaptive integrator, and a whole Melnikov threshold curve.

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::analytic::melnikov::{default_dtau, homoclinic_orbits, threshold_curves};
use pendulab::analytic::{relative_equilibria, Unperturbed};
use pendulab::model::Params;

fn params(j23: f64, rho: f64) -> Params {
    Params {
        j11: 1.0,
        j22: 1.0,
        j33: 0.2,
        j12: 0.0,
        j13: 0.0,
        j23,
        c: 0.05,
        rho,
        d: 0.0,
        eta: 1.5,
        eta_s: 1.5,
        gamma: 0.0,
    }
}

fn bench(c: &mut Criterion) {
    let asym = params(0.1, 2.0);
    let u = Unperturbed::from_params(&asym).unwrap();
    c.bench_function("relative_equilibria (4096-point grid + Newton)", |b| {
        b.iter(|| relative_equilibria(std::hint::black_box(&u)))
    });
    c.bench_function("homoclinic_orbits (j23 = 0.1, rho = 2)", |b| {
        b.iter(|| homoclinic_orbits(&u, default_dtau(&u, 5.0)).unwrap())
    });
    let etas: Vec<f64> = (0..80).map(|i| 0.25 + i as f64 * 0.06).collect();
    let sym = params(0.0, 0.5);
    c.bench_function("threshold_curves (80 eta values, k = 0.2)", |b| {
        b.iter(|| threshold_curves(&sym, &etas).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
