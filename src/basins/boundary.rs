//! Basin boundaries on the cell grid and their fractal dimension.
//!
//! A boundary cell has a differently labelled 4-neighbour (β wraps on a full turn). Two
//! dimension estimates make "fractal" a number:
//! - box counting: the boundary seen with boxes of s × s cells (s = 1, 2, 4, …) is covered by
//!   N(s) boxes; N(s) ∝ s^(−D) (the boundary at grid resolution N/s), D from a least-squares
//!   fit of ln N against ln(1/s);
//! - the uncertainty exponent of Grebogi, McDonald, Ott & Yorke (1983): the fraction f(ε) of
//!   cells whose label differs from that of the cell ε = k cells away along β (either side)
//!   scales as ε^α, and the boundary dimension is D = 2 − α.
//!
//! A smooth boundary gives D = 1; a fractal one 1 < D < 2.

use crate::basins::Grid;

/// Cells with a differently labelled 4-neighbour (β wraps when `wrap_beta`).
pub fn boundary_cells(labels: &[u32], grid: Grid, wrap_beta: bool) -> Vec<bool> {
    let (nb, nv) = (grid.n_beta, grid.n_v);
    let mut out = vec![false; labels.len()];
    for j in 0..nv {
        for i in 0..nb {
            let c = j * nb + i;
            let l = labels[c];
            let right = if i + 1 < nb {
                Some(c + 1)
            } else if wrap_beta {
                Some(j * nb)
            } else {
                None
            };
            let up = (j + 1 < nv).then_some(c + nb);
            for d in [right, up].into_iter().flatten() {
                if labels[d] != l {
                    out[c] = true;
                    out[d] = true;
                }
            }
        }
    }
    out
}

/// A power-law fit: the measured (scale, value) pairs and the dimension they give.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DimensionFit {
    /// (scale in cells, measured count or fraction) per resolution.
    pub points: Vec<(usize, f64)>,
    /// The fitted slope of ln value against ln scale.
    pub slope: f64,
    /// The boundary dimension the slope gives.
    pub dimension: f64,
    /// Standard error of the slope (and so of the dimension) from the fit's residuals (NaN
    /// with fewer than three points).
    pub error: f64,
}

/// Least-squares slope of ln y against ln x over the points with y > 0, and its standard
/// error sqrt(Σ r² / ((n − 2) Sxx)).
fn log_log_slope(points: &[(usize, f64)]) -> (f64, f64) {
    let xy: Vec<(f64, f64)> = points
        .iter()
        .filter(|(_, y)| *y > 0.0)
        .map(|&(x, y)| ((x as f64).ln(), y.ln()))
        .collect();
    let n = xy.len() as f64;
    if xy.len() < 2 {
        return (f64::NAN, f64::NAN);
    }
    let mx = xy.iter().map(|p| p.0).sum::<f64>() / n;
    let my = xy.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let slope = sxy / sxx;
    let error = if xy.len() > 2 {
        let r2: f64 = xy
            .iter()
            .map(|p| {
                let r = p.1 - my - slope * (p.0 - mx);
                r * r
            })
            .sum();
        (r2 / ((n - 2.0) * sxx)).sqrt()
    } else {
        f64::NAN
    };
    (slope, error)
}

/// Box sizes 1, 2, 4, … cells while at least 8 boxes fit along the shorter axis.
fn scales(grid: Grid) -> Vec<usize> {
    let shorter = grid.n_beta.min(grid.n_v);
    (0..)
        .map(|k| 1usize << k)
        .take_while(|&s| shorter / s >= 8)
        .collect()
}

/// Box-counting dimension of the basin boundary: the boundary is marked once per cell edge it
/// crosses (on the cell left of or below the edge, so it is not counted twice as by
/// [`boundary_cells`]); N(s) boxes of s × s cells (s = 1, 2, 4, …) hold a mark, and
/// D = −slope of ln N(s) against ln s.
pub fn box_counting_dimension(labels: &[u32], grid: Grid, wrap_beta: bool) -> DimensionFit {
    let (nb, nv) = (grid.n_beta, grid.n_v);
    let marked: Vec<bool> = (0..nb * nv)
        .map(|c| {
            let (i, j) = (c % nb, c / nb);
            let right = if i + 1 < nb {
                Some(c + 1)
            } else if wrap_beta {
                Some(j * nb)
            } else {
                None
            };
            let up = (j + 1 < nv).then_some(c + nb);
            [right, up]
                .into_iter()
                .flatten()
                .any(|d| labels[d] != labels[c])
        })
        .collect();
    let points: Vec<(usize, f64)> = scales(grid)
        .into_iter()
        .map(|s| {
            let bb = nb.div_ceil(s);
            let mut hit = vec![false; bb * nv.div_ceil(s)];
            for (c, _) in marked.iter().enumerate().filter(|(_, &m)| m) {
                hit[(c / nb / s) * bb + (c % nb) / s] = true;
            }
            (s, hit.iter().filter(|&&h| h).count() as f64)
        })
        .collect();
    let (slope, error) = log_log_slope(&points);
    DimensionFit {
        points,
        slope,
        dimension: -slope,
        error,
    }
}

/// Uncertainty dimension: f(k) = fraction of cells whose label differs from the cell k to the
/// left or to the right along β; f ∝ k^α, D = 2 − α.
pub fn uncertainty_dimension(labels: &[u32], grid: Grid, wrap_beta: bool) -> DimensionFit {
    let nb = grid.n_beta;
    let points: Vec<(usize, f64)> = scales(grid)
        .into_iter()
        .map(|k| {
            let (mut uncertain, mut total) = (0usize, 0usize);
            for j in 0..grid.n_v {
                for i in 0..nb {
                    let (left, right) = if wrap_beta {
                        ((i + nb - k % nb) % nb, (i + k) % nb)
                    } else if i >= k && i + k < nb {
                        (i - k, i + k)
                    } else {
                        continue;
                    };
                    let l = labels[j * nb + i];
                    total += 1;
                    if labels[j * nb + left] != l || labels[j * nb + right] != l {
                        uncertain += 1;
                    }
                }
            }
            (k, uncertain as f64 / total.max(1) as f64)
        })
        .collect();
    let (slope, error) = log_log_slope(&points);
    DimensionFit {
        points,
        slope,
        dimension: 2.0 - slope,
        error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight boundary has dimension 1 by both estimates.
    #[test]
    fn straight_boundary_is_one_dimensional() {
        let grid = Grid {
            n_beta: 256,
            n_v: 256,
        };
        // label by the side of the oblique line v = 0.3 β + 40 (cells)
        let labels: Vec<u32> = (0..grid.cells())
            .map(|c| {
                let (i, j) = ((c % 256) as f64, (c / 256) as f64);
                u32::from(j > 0.3 * i + 40.0)
            })
            .collect();
        let b = box_counting_dimension(&labels, grid, false);
        assert!((b.dimension - 1.0).abs() < 0.05, "{b:?}");
        let u = uncertainty_dimension(&labels, grid, false);
        assert!((u.dimension - 1.0).abs() < 0.05, "{u:?}");
    }

    /// A boundary crossing the β seam is continuous there: no extra boundary cells appear at
    /// the seam when β wraps, a whole column appears when it does not.
    #[test]
    fn seam_is_not_a_boundary_on_a_full_turn() {
        let grid = Grid { n_beta: 8, n_v: 4 };
        let labels: Vec<u32> = (0..32).map(|c| u32::from(c / 8 >= 2)).collect();
        let wrapped = boundary_cells(&labels, grid, true);
        assert_eq!(wrapped.iter().filter(|&&b| b).count(), 16);
        let mut split = labels.clone();
        for j in 0..4 {
            split[j * 8] = 7; // a column of its own at i = 0
        }
        let w = boundary_cells(&split, grid, true);
        assert!(w[7] && w[8 + 7], "the seam neighbour of column 0 is i = 7");
    }
}
