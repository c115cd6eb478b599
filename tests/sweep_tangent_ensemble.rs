//! The SIMD tangent ensemble (Benettin's method in lanes) against the scalar Benettin
//! (`lyapunov_spectrum`) lane by lane: to rounding-accumulation level on periodic orbits, within
//! the error bars on chaotic ones, λ1 + λ2 = −c, the same bits on every vector kernel, and the
//! same section points as the state-only ensemble.

use pendulab::analysis::bench_sweep::{bench_params, BENCH_X0};
use pendulab::analysis::lyapunov::{error_bar, lyapunov_spectrum};
use pendulab::integrate::ensemble::{ensemble_section_points, Kernel};
use pendulab::integrate::tangent_ensemble::{
    batch_lyapunov_spectra, ensemble_lyapunov_spectra, LaneSpectrum, TangentEnsemble,
};
use pendulab::integrate::{Rk4, Section};
use pendulab::model::{Model, Params};

const N: usize = 100;

fn model(gamma: f64, change: Option<(&str, f64)>) -> Model {
    let mut p: Params = bench_params(gamma);
    if let Some((name, value)) = change {
        *p.get_mut(name).unwrap() = value;
    }
    Model::new(p).unwrap()
}

fn spectra(models: &[Model], transient: usize, periods: usize) -> Vec<LaneSpectrum> {
    let x0 = vec![BENCH_X0; models.len()];
    ensemble_lyapunov_spectra(models, &x0, Section::Eta, N, 0.0, transient, periods)
        .unwrap()
        .into_iter()
        .map(|r| r.unwrap())
        .collect()
}

#[test]
fn periodic_orbits_match_scalar_benettin_to_rounding() {
    // γ = 1.8, 1.85 of the benchmark model are period-1/period-2 orbits; other lanes differ in
    // c, η (the step size), d and ρ
    let models = [
        model(1.8, None),
        model(1.85, None),
        model(1.8, Some(("c", 0.5))),
        model(1.8, Some(("eta", 2.3))),
        model(1.3, Some(("d", 0.35))),
        model(1.3, Some(("rho", 0.9))),
    ];
    let ens = spectra(&models, 200, 200);
    for (i, (m, e)) in models.iter().zip(&ens).enumerate() {
        let (est, pts) =
            lyapunov_spectrum(Rk4::new(*m, Section::Eta, N, 0.0), BENCH_X0, 200, 200).unwrap();
        let last = *e.running.last().unwrap();
        for (c, (ours, scalar)) in last.iter().zip(est.exponents).enumerate() {
            let d = (ours - scalar).abs();
            assert!(d < 1e-9, "lane {i} λ{}: {ours} vs {scalar} ({d:e})", c + 1);
        }
        assert!(
            last[0] < 0.0,
            "lane {i}: λ1 = {} on a periodic orbit",
            last[0]
        );
        let err = error_bar(&e.running);
        assert!((err[0] - est.error[0]).abs() < 1e-9, "lane {i} error bar");
        assert_eq!(e.running.len(), est.periods);
        let dev = e
            .points
            .iter()
            .zip(&pts)
            .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
            .fold(0.0, f64::max);
        assert!(dev < 1e-9, "lane {i} section points deviate by {dev:e}");
    }
}

#[test]
fn chaotic_orbits_agree_within_error_bars() {
    let models = [model(2.6, None), model(2.8, None), model(3.0, None)];
    let ens = spectra(&models, 100, 1500);
    for (i, (m, e)) in models.iter().zip(&ens).enumerate() {
        let (est, _) =
            lyapunov_spectrum(Rk4::new(*m, Section::Eta, N, 0.0), BENCH_X0, 100, 1500).unwrap();
        let last = *e.running.last().unwrap();
        let err = error_bar(&e.running);
        assert!(
            last[0] > 0.05,
            "lane {i}: λ1 = {} on a chaotic orbit",
            last[0]
        );
        let d = (last[0] - est.exponents[0]).abs();
        let bars = err[0] + est.error[0];
        assert!(
            d <= 2.0 * bars,
            "lane {i}: λ1 {} vs {}, difference {d:e}, error bars {} + {}",
            last[0],
            est.exponents[0],
            err[0],
            est.error[0]
        );
    }
}

#[test]
fn the_exponents_add_up_to_minus_c() {
    let models = [
        model(1.8, None),
        model(2.7, None),
        model(2.7, Some(("c", 0.45))),
        model(3.1, Some(("c", 0.1))),
    ];
    let ens = spectra(&models, 50, 300);
    for (i, (m, e)) in models.iter().zip(&ens).enumerate() {
        let last = *e.running.last().unwrap();
        let sum = last[0] + last[1];
        assert!(
            (sum + m.params.c).abs() < 1e-6,
            "lane {i}: λ1 + λ2 = {sum}, −c = {}",
            -m.params.c
        );
    }
}

#[test]
fn every_kernel_gives_the_same_spectra_and_the_ensemble_points() {
    let models: Vec<Model> = (0..40)
        .map(|i| model(1.8 + 0.035 * i as f64, None))
        .collect();
    let x0 = vec![BENCH_X0; 32];
    let run = |kernel: Kernel| {
        let e = TangentEnsemble::new(&models[..32], &x0, Section::Eta, 50, 0.0).unwrap();
        let mut e = e.with_kernel(kernel).unwrap();
        batch_lyapunov_spectra(&mut e, 20, 30)
            .into_iter()
            .map(|r| r.unwrap())
            .collect::<Vec<_>>()
    };
    let kernels: Vec<Kernel> = Kernel::ALL
        .into_iter()
        .filter(|k| k.is_available())
        .collect();
    let first = run(kernels[0]);
    for &k in &kernels[1..] {
        let other = run(k);
        if k == Kernel::Portable {
            // the portable kernel fuses multiply–adds only where the build target has FMA
            for (a, b) in first.iter().zip(&other) {
                let (la, lb) = (a.running.last().unwrap(), b.running.last().unwrap());
                assert!(
                    (la[0] - lb[0]).abs() < 1e-6,
                    "{} vs {}: {la:?} {lb:?}",
                    kernels[0].name(),
                    k.name()
                );
            }
        } else {
            assert_eq!(first, other, "{} vs {}", kernels[0].name(), k.name());
        }
    }
    // the section points are those of the state-only ensemble, bit for bit
    let pts = ensemble_section_points(&models[..32], &x0, Section::Eta, 50, 0.0, 20, 30).unwrap();
    for (i, (a, b)) in first.iter().zip(pts).enumerate() {
        assert_eq!(a.points, b.unwrap(), "lane {i}");
    }
    // grouping does not matter: 40 values in two batches, lane by lane as alone
    let all =
        ensemble_lyapunov_spectra(&models, &vec![BENCH_X0; 40], Section::Eta, 50, 0.0, 20, 30)
            .unwrap();
    let alone =
        ensemble_lyapunov_spectra(&models[35..36], &[BENCH_X0], Section::Eta, 50, 0.0, 20, 30)
            .unwrap();
    assert_eq!(all[35].as_ref().unwrap(), alone[0].as_ref().unwrap());
}

#[test]
fn a_diverging_lane_is_reported_and_the_others_are_untouched() {
    let wild = Model::new(Params {
        gamma: 1e7,
        ..bench_params(0.0)
    })
    .unwrap();
    let tame = model(1.8, None);
    let r = ensemble_lyapunov_spectra(&[wild, tame], &[BENCH_X0; 2], Section::Eta, 20, 0.0, 10, 40)
        .unwrap();
    assert!(r[0].is_err());
    let alone =
        ensemble_lyapunov_spectra(&[tame], &[BENCH_X0], Section::Eta, 20, 0.0, 10, 40).unwrap();
    assert_eq!(r[1].as_ref().unwrap(), alone[0].as_ref().unwrap());
}
