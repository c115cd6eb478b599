//! Measures of how uncertain a basin boundary makes the final state.
//!
//! Basin entropy (Daza, Wagemakers, Georgeot, Guéry-Odelin & Sanjuán, "Basin entropy: a new
//! tool to analyze uncertainty in dynamical systems", Sci. Rep. 6, 31416 (2016)): the map is cut
//! into boxes of n × n cells; box i holds the labels j with frequencies p_ij and has the
//! Gibbs entropy S_i = Σ_j p_ij ln(1/p_ij). The basin entropy S_b is the mean of S_i over all
//! boxes, the boundary basin entropy S_bb its mean over the boxes with S_i > 0 (those on a
//! boundary). A smooth boundary between two basins cuts its boxes into two parts, so S_bb ≤ ln 2
//! and S_b → 0 as the grid refines; S_bb > ln 2 is a sufficient condition for a fractal
//! boundary (the paper's "log 2 criterion").
//!
//! Wada test by the grid method (Daza, Wagemakers, Sanjuán & Yorke, "Testing for basins of Wada",
//! Sci. Rep. 5, 16579 (2015)) on the map's own cells: every boundary cell (a differently labelled
//! 4-neighbour) is looked at through squares of (2q+1) × (2q+1) cells, q = 1, 2, …, and W_m(q)
//! is the fraction of boundary cells whose square holds exactly m of the N_A basins. The basins
//! have the Wada property when W_{N_A} → 1: every boundary point is on the boundary of all the
//! basins. Here the test passes when W_{N_A}(q_max) ≥ [`WADA_PASS`]; the paper's refinement of
//! the grid by new trajectories is the job of `--refine` / `--exact`, which give this test
//! sharper labels.

use crate::basins::boundary::boundary_cells;
use crate::basins::{Grid, SINK};

/// The fraction of boundary cells that must see every basin for the Wada test to pass.
pub const WADA_PASS: f64 = 0.95;

/// Basin entropy and boundary basin entropy with their standard errors.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BasinEntropy {
    /// Box side in cells.
    pub box_cells: usize,
    pub boxes: usize,
    pub boundary_boxes: usize,
    pub s_b: f64,
    pub s_b_error: f64,
    pub s_bb: f64,
    pub s_bb_error: f64,
    /// S_bb > ln 2: the boundary is fractal.
    pub fractal: bool,
}

/// Mean and standard error of the mean.
fn mean_error(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (0.0, 0.0);
    }
    let m = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (m, 0.0);
    }
    let var = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// The Gibbs entropy of the labels of one box.
fn box_entropy(labels: impl Iterator<Item = u32>) -> f64 {
    let mut counts: Vec<(u32, usize)> = Vec::new();
    let mut n = 0usize;
    for l in labels {
        n += 1;
        match counts.iter_mut().find(|(k, _)| *k == l) {
            Some(c) => c.1 += 1,
            None => counts.push((l, 1)),
        }
    }
    counts
        .iter()
        .map(|&(_, c)| {
            let p = c as f64 / n as f64;
            -p * p.ln()
        })
        .sum()
}

/// S_b and S_bb of `labels` (row-major on `grid`) with boxes of `n` × `n` cells (the cells
/// beyond the last whole box are left out). Sink cells count as one more outcome.
pub fn basin_entropy(labels: &[u32], grid: Grid, n: usize) -> BasinEntropy {
    let n = n.max(1);
    let (bb, bv) = (grid.n_beta / n, grid.n_v / n);
    let mut entropies = Vec::with_capacity(bb * bv);
    for bj in 0..bv {
        for bi in 0..bb {
            let cells = (0..n).flat_map(|dj| {
                (0..n).map(move |di| labels[(bj * n + dj) * grid.n_beta + bi * n + di])
            });
            entropies.push(box_entropy(cells));
        }
    }
    let boundary: Vec<f64> = entropies.iter().copied().filter(|&s| s > 0.0).collect();
    let (s_b, s_b_error) = mean_error(&entropies);
    let (s_bb, s_bb_error) = mean_error(&boundary);
    BasinEntropy {
        box_cells: n,
        boxes: entropies.len(),
        boundary_boxes: boundary.len(),
        s_b,
        s_b_error,
        s_bb,
        s_bb_error,
        fractal: s_bb > std::f64::consts::LN_2,
    }
}

/// The Wada test of a map with at least three basins.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WadaTest {
    /// Basins with at least one cell (N_A).
    pub basins: usize,
    pub boundary_cells: usize,
    /// Per q = 1, 2, …: W_m(q) for m = 1 … N_A (index m − 1).
    pub w: Vec<Vec<f64>>,
    /// W_{N_A}(q_max) ≥ [`WADA_PASS`].
    pub wada: bool,
}

/// The Wada test (see the module's header) with squares up to q = `q_max`; None with fewer
/// than three basins. Sink cells are not a basin and are not counted.
pub fn wada_test(labels: &[u32], grid: Grid, wrap_beta: bool, q_max: usize) -> Option<WadaTest> {
    let mut present: Vec<u32> = labels.iter().copied().filter(|&l| l != SINK).collect();
    present.sort_unstable();
    present.dedup();
    let na = present.len();
    if na < 3 {
        return None;
    }
    let index = |l: u32| present.binary_search(&l).ok();
    let boundary = boundary_cells(labels, grid, wrap_beta);
    let cells: Vec<usize> = (0..labels.len())
        .filter(|&c| boundary[c] && labels[c] != SINK)
        .collect();
    let (nb, nv) = (grid.n_beta as isize, grid.n_v as isize);
    let mut w = Vec::with_capacity(q_max);
    for q in 1..=q_max.max(1) as isize {
        let mut hist = vec![0usize; na];
        let mut seen = vec![false; na];
        for &c in &cells {
            seen.iter_mut().for_each(|s| *s = false);
            let (i, j) = ((c % grid.n_beta) as isize, (c / grid.n_beta) as isize);
            for dj in -q..=q {
                let y = j + dj;
                if y < 0 || y >= nv {
                    continue;
                }
                for di in -q..=q {
                    let mut x = i + di;
                    if wrap_beta {
                        x = x.rem_euclid(nb);
                    } else if x < 0 || x >= nb {
                        continue;
                    }
                    if let Some(k) = index(labels[(y * nb + x) as usize]) {
                        seen[k] = true;
                    }
                }
            }
            let m = seen.iter().filter(|&&s| s).count();
            hist[m.max(1) - 1] += 1;
        }
        let total = cells.len().max(1) as f64;
        w.push(hist.iter().map(|&h| h as f64 / total).collect::<Vec<f64>>());
    }
    let wada = w.last().is_some_and(|last| last[na - 1] >= WADA_PASS);
    Some(WadaTest {
        basins: na,
        boundary_cells: cells.len(),
        w,
        wada,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_label_has_no_entropy() {
        let grid = Grid {
            n_beta: 20,
            n_v: 20,
        };
        let e = basin_entropy(&[3; 400], grid, 5);
        assert_eq!((e.s_b, e.boundary_boxes), (0.0, 0));
        assert!(!e.fractal);
    }
}
