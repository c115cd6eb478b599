//! The transient-chaos onset of `melnikov --compare` (docs/analytic.md): no finite-time λ1
//! above the threshold below the Melnikov γ_crit, and long chaotic transients between γ_crit
//! and the chaotic attractor's onset (η = 1.5, c = 0.2: γ_crit = 0.594, attractor from 0.96).

use pendulab::analytic::melnikov::{default_dtau, homoclinic_orbits, threshold_curves};
use pendulab::analytic::onset::{separatrix_box, transient_onset, TransientOnsetOptions};
use pendulab::analytic::Unperturbed;
use pendulab::preset::Preset;

#[test]
fn transient_chaos_sets_in_above_the_melnikov_threshold() {
    let mut p = Preset::bundled("chaos").unwrap().params;
    p.d = 0.0;
    let eta = 1.5;
    let gamma_crit = p.c * threshold_curves(&p, &[eta]).unwrap().min_ratio[0];
    let u = Unperturbed::from_params(&p).unwrap();
    let orbits = homoclinic_orbits(&u, default_dtau(&u, 1.0)).unwrap();
    let gammas = vec![0.3, 0.5, 0.58, 0.9];
    let opts = TransientOnsetOptions {
        gammas: gammas.clone(),
        transient: separatrix_box(&orbits[0], 5, 200, 100),
        lambda_min: 0.01,
    };
    let s = &transient_onset(&p, &[eta], &opts, &|| {}).unwrap()[0];
    eprintln!("γ_crit {gamma_crit}: {s:?}");
    for (g, l) in gammas.iter().zip(&s.lambda1) {
        if *g < gamma_crit {
            assert!(*l < opts.lambda_min, "γ = {g} < γ_crit: finite-time λ1 {l}");
        }
    }
    let onset = s.onset.expect("transient chaos below the attractor onset");
    assert!(onset >= gamma_crit && onset < 0.96, "onset {onset}");
}
