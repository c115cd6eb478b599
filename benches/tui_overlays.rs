//! What the dashboard's `o`, `O` and `a` keys compute: the IHB orbit overlay on its thread
//! (`periodic::ihb_overlay`, simulation guess + Newton + Floquet, q = 1, 2, 8 at the chaos
//! preset's γ = 1.9 period-2 state) and the analysis popup's `analytic::summary` (once per
//! parameter change while it is open, on the UI thread: it must stay a few ms).
//! `cargo bench --bench tui_overlays`

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::analytic::summary;
use pendulab::periodic::ihb_overlay;
use pendulab::preset::Preset;
use pendulab::tui::orbit::circle_count;

fn preset(name: &str, sets: &[&str]) -> Preset {
    let mut p = Preset::load(name).unwrap();
    p.apply_overrides(sets).unwrap();
    p
}

fn bench(c: &mut Criterion) {
    let p = preset("chaos", &["gamma=1.9"]);
    for q in [1, 2, 8] {
        c.bench_function(&format!("o: ihb_overlay chaos gamma=1.9, q = {q}"), |b| {
            b.iter(|| ihb_overlay(&p.params, p.x0, q, 0, circle_count(q)).unwrap())
        });
    }
    for (name, sets) in [
        ("upright-spin", &[][..]),
        ("chaos", &["d=0"][..]),
        ("chaos", &[][..]),
    ] {
        let p = preset(name, sets);
        c.bench_function(&format!("a: analytic::summary {name} {sets:?}"), |b| {
            b.iter(|| summary(&p.params).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
