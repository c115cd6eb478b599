//! The axes zoom of a pane shown full screen: a magnification and a centre, both relative to
//! the ranges the pane picks for its data (so the view follows a growing axis, e.g. the periods
//! of the exponent pane), and the axis labels of a zoomed view.

use super::axis_label;

/// Largest magnification.
pub const MAX_FACTOR: f64 = 1024.0;
/// Zoom step of `+`/`-` and of one wheel notch.
pub const STEP: f64 = 1.5;
/// Pan step, a fraction of the visible width.
pub const PAN: f64 = 0.1;

/// A view of a pane's ranges: `factor` × magnified about `center`, the centre given as an
/// offset from the middle of the pane's own ranges in units of their widths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zoom {
    pub factor: f64,
    pub center: [f64; 2],
}

impl Default for Zoom {
    fn default() -> Self {
        Zoom {
            factor: 1.0,
            center: [0.0, 0.0],
        }
    }
}

impl Zoom {
    /// The pane's own ranges (no zoom, no pan).
    pub fn is_identity(&self) -> bool {
        *self == Zoom::default()
    }

    /// The ranges shown for the pane's own ranges `x`, `y`.
    pub fn apply(&self, x: [f64; 2], y: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        if self.is_identity() {
            // the pane's ranges to the bit
            return (x, y);
        }
        let f = |[lo, hi]: [f64; 2], c: f64| {
            let w = hi - lo;
            let mid = 0.5 * (lo + hi) + c * w;
            let half = 0.5 * w / self.factor;
            [mid - half, mid + half]
        };
        (f(x, self.center[0]), f(y, self.center[1]))
    }

    /// Magnify by `by` (> 1 in, < 1 out) keeping the point at fractions `at` (0–1 from the
    /// left and from the bottom of the graph) where it is.
    pub fn zoom_about(&mut self, by: f64, at: [f64; 2]) {
        let factor = (self.factor * by).clamp(1.0 / 4.0, MAX_FACTOR);
        for (i, &fx) in at.iter().enumerate() {
            let fx = fx.clamp(0.0, 1.0);
            let (w, w2) = (1.0 / self.factor, 1.0 / factor);
            let u = self.center[i] + (fx - 0.5) * w;
            self.center[i] = u - (fx - 0.5) * w2;
        }
        self.factor = factor;
    }

    /// Zoom about the centre.
    pub fn zoom(&mut self, by: f64) {
        self.zoom_about(by, [0.5, 0.5]);
    }

    /// Move the view by `steps` × [`PAN`] of its width (x) or height (y).
    pub fn pan(&mut self, steps: [f64; 2]) {
        for (c, s) in self.center.iter_mut().zip(steps) {
            *c += s * PAN / self.factor;
        }
    }

    /// Three labels (low, middle, high) of a zoomed range.
    pub fn labels([lo, hi]: [f64; 2]) -> Vec<String> {
        let span = (hi - lo).abs().max(1e-300);
        // enough digits to tell the three apart
        let digits = (-(span / 2.0).log10().floor()).clamp(0.0, 12.0) as i32 + 1;
        let round = |x: f64| {
            let p = 10f64.powi(digits);
            axis_label((x * p).round() / p)
        };
        vec![round(lo), round(0.5 * (lo + hi)), round(hi)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoom_about_a_point_keeps_it_in_place() {
        let (x, y) = ([-1.0, 3.0], [0.0, 10.0]);
        let mut z = Zoom::default();
        z.zoom_about(2.0, [0.25, 0.8]);
        let (xb, yb) = z.apply(x, y);
        assert!((xb[0] + 0.25 * (xb[1] - xb[0]) - 0.0).abs() < 1e-12);
        assert!((yb[0] + 0.8 * (yb[1] - yb[0]) - 8.0).abs() < 1e-12);
        assert!(((xb[1] - xb[0]) - 2.0).abs() < 1e-12);
        z.zoom_about(1.0 / 2.0, [0.25, 0.8]);
        assert!(z.is_identity() || (z.factor - 1.0).abs() < 1e-12);
    }
}
