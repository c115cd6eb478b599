//! Two-parameter continuation of period doublings: every point of the curve is a period
//! doubling that one-parameter continuation at its second parameter finds again, and the curve
//! is the boundary between period-2 and period-4 cells of a simulated regime map.

use pendulab::analysis::regime::{regime_map, CellClass, Colouring, RegimeAxis};
use pendulab::periodic::bifurcation_curve::{continue_curve, CurveConfig, CurveKind};
use pendulab::periodic::{
    continue_branch, guess_from_simulation, ContinuationConfig, EventKind, HarmonicBalance,
    HbConfig, HbOrbit,
};
use pendulab::preset::Preset;
use pendulab::Model;

/// The chaos preset's orbit of period q at γ, by harmonic balance from the simulated attractor.
fn orbit(gamma: f64, q: usize) -> (Preset, HbOrbit) {
    let mut p = Preset::load("chaos").unwrap();
    p.params.gamma = gamma;
    let model = Model::new(p.params).unwrap();
    let mut cfg = HbConfig {
        harmonics: 12 * q,
        subharmonic: q,
        ..HbConfig::default()
    };
    let (g, r) = guess_from_simulation(&model, p.x0, &cfg, 300, 400).unwrap();
    cfg.rotation = r;
    let o = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &g)
        .unwrap();
    (p, o)
}

/// The first period doubling on the branch of `o` continued in γ from `from` to `to`.
fn first_pd(o: &HbOrbit, from: f64, to: f64) -> pendulab::periodic::BifurcationEvent {
    let mut cc = ContinuationConfig::new("gamma", from, to);
    cc.stop_at = Some(EventKind::PeriodDoubling);
    continue_branch(o, &cc)
        .unwrap()
        .events
        .into_iter()
        .find(|e| e.kind == EventKind::PeriodDoubling)
        .expect("a period doubling on the branch")
}

#[test]
fn every_point_of_the_pd_curve_is_found_again_by_continuation_in_gamma() {
    // the rotating period-1 orbit doubles at γ = 1.5738 (d = 0.2); follow that point in d
    let (_, p1) = orbit(1.9, 1);
    let pd = first_pd(&p1, 1.9, 1.4);
    let curve = continue_curve(
        &pd.orbit,
        CurveKind::PeriodDoubling,
        &CurveConfig::new("gamma", "d", 0.0, 0.5),
        |_| {},
    )
    .unwrap();
    assert!(curve.points.len() >= 15, "{} points", curve.points.len());
    let (lo, hi) = curve.points.iter().fold((1.0f64, 0.0f64), |(l, h), p| {
        (l.min(p.second), h.max(p.second))
    });
    assert!(lo <= 1e-9 && hi >= 0.5 - 1e-9, "d covers [{lo}, {hi}]");
    // the RK4 monodromy along every point's series has a multiplier −1
    assert!(
        curve.max_multiplier_error() < 1e-6,
        "{:e}",
        curve.max_multiplier_error()
    );
    let mut worst: f64 = 0.0;
    for p in &curve.points {
        // at this d, start 0.02 above the curve's γ and continue across it
        let model = Model::new(
            pendulab::periodic::continuation::with_param(&p.orbit.params, "gamma", p.first + 0.02)
                .unwrap(),
        )
        .unwrap();
        let o = HarmonicBalance::new(p.orbit.config)
            .unwrap()
            .solve(&model, &p.orbit.coeffs)
            .unwrap();
        let ev = first_pd(&o, p.first + 0.02, p.first - 0.02);
        worst = worst.max((ev.param - p.first).abs());
        assert!(
            (ev.param - p.first).abs() < 1e-6,
            "d = {}: curve gamma {} vs continuation {}",
            p.second,
            p.first,
            ev.param
        );
    }
    eprintln!("largest |gamma_curve - gamma_continuation| = {worst:.2e}");
}

#[test]
fn the_pd_curve_separates_period_two_from_period_four_cells() {
    // the period-2 orbit doubles to period 4 near γ = 1.95 (d = 0.2)
    let (p, p2) = orbit(1.9, 2);
    let pd = first_pd(&p2, 1.9, 2.0);
    let mut cfg = CurveConfig::new("gamma", "d", 0.0, 0.5);
    cfg.ds_max = 0.01;
    let curve = continue_curve(&pd.orbit, CurveKind::PeriodDoubling, &cfg, |_| {}).unwrap();
    let pts = curve.parameter_points();
    // γ on the curve at d, by linear interpolation between the curve's points
    let gamma_at = |d: f64| {
        pts.windows(2)
            .find(|w| (w[0].1 - d) * (w[1].1 - d) <= 0.0)
            .map(|w| w[0].0 + (d - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
            .expect("the curve crosses the row")
    };
    let x = RegimeAxis::parse("gamma:1.9:2.0:21").unwrap();
    let y = RegimeAxis::parse("d:0.1:0.4:4").unwrap();
    let mut base = p.clone();
    base.run.periods = pendulab::analysis::bifurcation::DEFAULT_SWEEP_PERIODS;
    let map = regime_map(&base, x, y, Colouring::Period, |_| {}, None).unwrap();
    // below the curve no cell is period 4 and above it none is period 2; a cell may hold
    // another attractor that coexists there (the map starts every cell from one state)
    let (mut below, mut above) = ((0, 0), (0, 0));
    for (j, &d) in map.y.values.iter().enumerate() {
        let g = gamma_at(d);
        for (i, &gx) in map.x.values.iter().enumerate() {
            let class = map.cell(i, j).class;
            let period = |p| class == CellClass::Periodic { period: p };
            // cells within a cell width of the curve converge too slowly to classify
            if gx < g - 0.006 && gx > g - 0.04 {
                assert!(
                    !period(4),
                    "period 4 at gamma {gx}, d {d}, below the curve {g}"
                );
                below = (below.0 + usize::from(period(2)), below.1 + 1);
            } else if gx > g + 0.006 && gx < g + 0.02 {
                assert!(
                    !period(2),
                    "period 2 at gamma {gx}, d {d}, above the curve {g}"
                );
                above = (above.0 + usize::from(period(4)), above.1 + 1);
            }
        }
    }
    assert!(below.1 >= 20 && above.1 >= 8, "{below:?} {above:?}");
    assert!(
        10 * below.0 >= 8 * below.1,
        "period 2 below the curve: {below:?}"
    );
    assert!(
        10 * above.0 >= 8 * above.1,
        "period 4 above the curve: {above:?}"
    );
    let checked = below.1 + above.1;
    assert!(checked >= 30, "{checked} cells checked");
    eprintln!("period 2 below: {below:?}, period 4 above: {above:?}");
}

/// The forced swing with two folds in η (docs/periodic.md) at damping c, started at η = 1.3.
fn swing_branch(c: f64) -> pendulab::periodic::Branch {
    let mut p = Preset::load("chaos").unwrap();
    p.params.j13 = 0.4;
    p.params.c = c;
    p.params.d = 0.6;
    p.params.gamma = 0.0;
    p.params.eta = 1.3;
    p.params.eta_s = 1.3;
    p.x0 = [std::f64::consts::PI - 2.7e-6, 0.0];
    let model = Model::new(p.params).unwrap();
    let mut cfg = HbConfig::default();
    let (g, r) = guess_from_simulation(&model, p.x0, &cfg, 300, 400).unwrap();
    cfg.rotation = r;
    let o = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &g)
        .unwrap();
    continue_branch(&o, &ContinuationConfig::new("eta", 1.3, 0.5)).unwrap()
}

#[test]
fn the_fold_curve_has_a_cusp_where_the_two_folds_meet() {
    let branch = swing_branch(0.05);
    let fold = branch
        .events
        .iter()
        .find(|e| e.kind == EventKind::Fold)
        .expect("a fold");
    let curve = continue_curve(
        &fold.orbit,
        CurveKind::Fold,
        &CurveConfig::new("eta", "c", 0.02, 0.2),
        |_| {},
    )
    .unwrap();
    assert!(
        curve.max_multiplier_error() < 1e-5,
        "{:e}",
        curve.max_multiplier_error()
    );
    assert_eq!(curve.codim2.len(), 1, "{:?}", curve.codim2);
    let cusp = &curve.codim2[0];
    // independently: continuation in η finds two folds a little below the cusp's damping and
    // none a little above it
    let folds = |c: f64| {
        swing_branch(c)
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Fold)
            .count()
    };
    assert_eq!(
        folds(cusp.second - 0.003),
        2,
        "below the cusp at c = {}",
        cusp.second
    );
    assert_eq!(
        folds(cusp.second + 0.003),
        0,
        "above the cusp at c = {}",
        cusp.second
    );
}
