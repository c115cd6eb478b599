//! Helpers shared by the basin tests.
#![allow(dead_code)]

use pendulab::basins::{compute_basins, BasinMap, BasinSettings, Grid, Window};
use pendulab::integrate::{Rk4, Section};
use pendulab::model::{Model, Params};
use pendulab::preset::Preset;

/// Body with a = (j22 − j33)/j11 = 0.8, no products of inertia, no vibration, no modulation:
/// the relative equilibria of docs/model.md §4, heavily damped.
pub fn spinning_equilibria(rho: f64, c: f64) -> Rk4 {
    let params = Params {
        j11: 1.0,
        j22: 1.0,
        j33: 0.2,
        j12: 0.0,
        j13: 0.0,
        j23: 0.0,
        c,
        rho,
        d: 0.0,
        eta: 2.0,
        eta_s: 2.0,
        gamma: 0.0,
    };
    Rk4::new(Model::new(params).unwrap(), Section::Eta, 60, 0.0)
}

/// The stepper of the bundled `basins-coexisting` preset.
pub fn coexisting() -> Rk4 {
    Preset::bundled("basins-coexisting").unwrap().rk4().unwrap()
}

pub fn grid(n_beta: usize, n_v: usize) -> Grid {
    Grid { n_beta, n_v }
}

/// MICM on a full turn × v ∈ [−4, 4].
pub fn full_map(rk: &Rk4, n: usize) -> BasinMap {
    let s = BasinSettings::new(Window::full_turn(-4.0, 4.0), grid(n, n));
    compute_basins(rk, Section::Eta, &s).unwrap()
}
