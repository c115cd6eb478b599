//! The Melnikov threshold is a lower bound for the onset of chaos found by simulation (paper §5,
//! Figure 3): on a small comparison grid with small damping, no γ below γ_crit gives λ1 > 0, and
//! chaos is found above it.

use pendulab::analytic::melnikov::{default_dtau, homoclinic_orbits, threshold_curves};
use pendulab::analytic::onset::{chaos_onset, separatrix_initial_states, OnsetOptions};
use pendulab::analytic::Unperturbed;
use pendulab::model::Params;

#[test]
fn melnikov_threshold_is_below_the_simulated_onset_of_chaos() {
    // the chaos preset's body with constant spin (d = 0) and small damping
    let p = Params {
        j11: 1.0,
        j22: 1.0,
        j33: 0.2,
        j12: 0.0,
        j13: 0.0,
        j23: 0.0,
        c: 0.05,
        rho: 0.5,
        d: 0.0,
        eta: 1.0,
        eta_s: 1.0,
        gamma: 0.0,
    };
    let etas = [0.5, 1.5];
    let curves = threshold_curves(&p, &etas).unwrap();
    let u = Unperturbed::from_params(&p).unwrap();
    let orbits = homoclinic_orbits(&u, default_dtau(&u, 1.0)).unwrap();
    let gammas = vec![0.08, 0.12, 0.16, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0];
    let opts = OnsetOptions {
        gammas: gammas.clone(),
        initial_states: separatrix_initial_states(&orbits[0]),
        steps_per_period: 160,
        transient: 200,
        periods: 400,
        lambda_min: 0.01,
    };
    let scans = chaos_onset(&p, &etas, &opts).unwrap();
    let mut found = 0;
    for (i, s) in scans.iter().enumerate() {
        let gamma_crit = p.c * curves.min_ratio[i];
        // the scan straddles the threshold
        assert!(gammas[0] < gamma_crit && gamma_crit < gammas[gammas.len() - 1]);
        for (j, &g) in s.gammas.iter().enumerate() {
            if g < gamma_crit {
                assert!(
                    s.lambda1[j] < 0.0,
                    "η = {}: λ1 = {} at γ = {g} below the Melnikov γ_crit = {gamma_crit}",
                    s.eta,
                    s.lambda1[j]
                );
            }
        }
        if let Some(onset) = s.onset {
            found += 1;
            assert!(
                onset >= gamma_crit,
                "η = {}: onset {onset} < {gamma_crit}",
                s.eta
            );
        }
    }
    assert!(
        found >= 1,
        "no chaos found on the comparison grid: {scans:?}"
    );
}
