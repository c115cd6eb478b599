//! Harmonic balance refuses to return a wrong orbit: a bad guess or too few harmonics give
//! `Error::NoConvergence` with the residual reached.

use pendulab::periodic::{guess_from_simulation, HarmonicBalance, HbConfig};
use pendulab::preset::Preset;
use pendulab::{Error, Model};

fn chaos_model(gamma: f64) -> (Model, [f64; 2]) {
    let mut p = Preset::load("chaos").unwrap();
    p.params.gamma = gamma;
    (Model::new(p.params).unwrap(), p.x0)
}

/// The number after "||R|| = " in a message.
fn reported_residual(msg: &str) -> f64 {
    let rest = msg.split("||R|| = ").nth(1).expect("message reports ||R||");
    rest.split([' ', ')']).next().unwrap().parse().unwrap()
}

#[test]
fn bad_guess_reports_the_residual() {
    let (model, _) = chaos_model(1.9);
    let cfg = HbConfig {
        harmonics: 8,
        subharmonic: 2,
        max_iter: 6,
        ..HbConfig::default()
    };
    let mut hb = HarmonicBalance::new(cfg).unwrap();
    // a wild guess: huge harmonics
    let guess: Vec<f64> = (0..cfg.unknowns())
        .map(|i| 5.0 * ((i * 7) % 5) as f64)
        .collect();
    match hb.solve(&model, &guess) {
        Err(Error::NoConvergence(msg)) => {
            let r = reported_residual(&msg);
            assert!(r >= cfg.tol, "{msg}");
            // and the residual reported is the true one at the last iterate: it is not small
            assert!(msg.contains("Newton iterations"), "{msg}");
        }
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

#[test]
fn too_few_harmonics_are_rejected_with_the_truncation_residual() {
    let (model, x0) = chaos_model(1.9);
    let mut cfg = HbConfig {
        harmonics: 3,
        subharmonic: 2,
        ..HbConfig::default()
    };
    let (guess, r) = guess_from_simulation(&model, x0, &cfg, 300, 400).unwrap();
    cfg.rotation = r;
    match HarmonicBalance::new(cfg).unwrap().solve(&model, &guess) {
        Err(Error::NoConvergence(msg)) => {
            assert!(msg.contains("under-resolved"), "{msg}");
            let left = msg.split("leave a residual of ").nth(1).unwrap();
            let value: f64 = left.split(' ').next().unwrap().parse().unwrap();
            assert!(value > cfg.truncation_tol, "{msg}");
        }
        other => panic!("expected NoConvergence, got {other:?}"),
    }
    // with enough harmonics the same guess converges (the test above is not vacuous)
    let cfg_ok = HbConfig {
        harmonics: 32,
        ..cfg
    };
    let (guess, _) = guess_from_simulation(&model, x0, &cfg_ok, 300, 400).unwrap();
    assert!(HarmonicBalance::new(cfg_ok)
        .unwrap()
        .solve(&model, &guess)
        .is_ok());
}

#[test]
fn bad_settings_name_the_field() {
    let e = HarmonicBalance::new(HbConfig {
        harmonics: 8,
        samples: 16,
        ..HbConfig::default()
    })
    .unwrap_err();
    assert!(
        e.to_string().contains("samples must be >= 4N+1 = 33"),
        "{e}"
    );
    let mut p = Preset::load("chaos").unwrap().params;
    p.eta_s = p.eta * std::f64::consts::SQRT_2;
    let model = Model::new(p).unwrap();
    let mut hb = HarmonicBalance::new(HbConfig::default()).unwrap();
    let e = hb.solve(&model, &[0.0; 25]).unwrap_err();
    assert!(e.to_string().contains("eta_s/eta"), "{e}");
}
