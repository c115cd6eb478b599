//! The period-doubling cascade by repeated branch switching: four successive doublings on the
//! `period-doubling` preset and on a set without the body's symmetry (j12, j13, j23 ≠ 0), each
//! value agreeing between Hill's test function and the RK4 monodromy, and each confirmed by
//! simulated attractors of period q just below and 2q just above it.

use pendulab::periodic::cascade::{cascade, follow_to, simulated_period, CascadeConfig};
use pendulab::periodic::continuation::with_param;
use pendulab::periodic::{guess_from_simulation, HarmonicBalance, HbConfig};
use pendulab::preset::Preset;
use pendulab::Model;

fn check_cascade(sets: &[(&str, f64)]) {
    let mut p = Preset::load("period-doubling").unwrap();
    for (k, v) in sets {
        *p.params.get_mut(k).unwrap() = *v;
    }
    // the unstable rotating period-1 orbit at γ = 2.02, from the simulated period-8 attractor
    let model = Model::new(p.params).unwrap();
    let mut cfg = HbConfig::default();
    let (g, r) = guess_from_simulation(&model, p.x0, &cfg, 300, 400).unwrap();
    cfg.rotation = r;
    let p1 = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &g)
        .unwrap();
    let start = follow_to(&p1, "gamma", 1.4).unwrap();
    let mut cc = CascadeConfig::new("gamma", 1.4, 2.1);
    cc.max_subharmonic = 8;
    let c = cascade(&start, &cc, |_| {}).unwrap();
    let values: Vec<f64> = c.doublings.iter().map(|d| d.param).collect();
    assert_eq!(c.doublings.len(), 4, "{values:?}: {}", c.stop_reason);
    for (i, d) in c.doublings.iter().enumerate() {
        assert_eq!(d.q, 1 << i);
        // two methods: Newton on Hill's bordered test function, regula falsi on det(Φ + I)
        assert!(
            (d.param - d.floquet_param).abs() < 1e-6,
            "q = {}: {} vs {}",
            d.q,
            d.param,
            d.floquet_param
        );
    }
    assert!(values.windows(2).all(|w| w[1] > w[0]), "{values:?}");
    // the ratios head for Feigenbaum's δ (4.67) from above
    let ratios = c.ratios();
    assert!(
        ratios.iter().all(|&r| (3.5..8.0).contains(&r)),
        "{ratios:?}"
    );
    // simulated attractors: period q at 30% of the interval below, 2q at 30% above
    for (i, d) in c.doublings.iter().enumerate() {
        let below = if i > 0 {
            values[i] - values[i - 1]
        } else {
            values[1] - values[0]
        };
        let above = if i + 1 < values.len() {
            values[i + 1] - values[i]
        } else {
            below / 4.67
        };
        for (offset, expect) in [(-0.3 * below, d.q), (0.3 * above, 2 * d.q)] {
            let m = Model::new(with_param(&d.orbit.params, "gamma", d.param + offset).unwrap())
                .unwrap();
            let period =
                simulated_period(&m, d.orbit.state(0.0), 3000, 64 * d.q.max(4), 400, 4 * d.q)
                    .unwrap();
            assert_eq!(
                period,
                Some(expect),
                "gamma = {} (doubling {} at {})",
                d.param + offset,
                i + 1,
                d.param
            );
        }
    }
    eprintln!("doublings {values:?}, ratios {ratios:?}");
}

#[test]
fn four_doublings_on_the_period_doubling_preset() {
    check_cascade(&[]);
}

#[test]
fn four_doublings_without_the_symmetry() {
    check_cascade(&[("j12", 0.05), ("j13", 0.04), ("j23", 0.03)]);
}
