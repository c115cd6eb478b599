//! A minimal dot grid for the heaviest pane (the phase portrait draws ~20 000 short line
//! segments a frame): 2×4 braille dots per cell (or one `*` per cell with `--ascii`), a colour
//! index per cell, painted without the per-dot dynamic dispatch of ratatui's canvas grid.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;

/// Bit of the braille pattern (U+2800 + bits) for the dot at column `c` (0–1), row `r` (0–3).
const BRAILLE_BIT: [[u8; 4]; 2] = [[0x01, 0x02, 0x04, 0x40], [0x08, 0x10, 0x20, 0x80]];

/// Dots over a rectangle of cells, with world coordinates mapped as ratatui's canvas does.
pub struct DotGrid {
    width: usize,
    height: usize,
    /// Dots per cell across and down: 2×4 braille, 1×1 plain.
    dots: (usize, usize),
    /// log2 of `dots`, so a dot's cell is found by shifts.
    shift: (u32, u32),
    bits: Vec<u8>,
    colors: Vec<u8>,
    /// Dots painted into each cell, repeats counted (the density of the trajectory there).
    hits: Vec<u32>,
    x_bounds: [f64; 2],
    y_bounds: [f64; 2],
}

impl DotGrid {
    /// A blank grid over `area`, braille unless `plain`.
    pub fn new(area: Rect, x_bounds: [f64; 2], y_bounds: [f64; 2], plain: bool) -> Self {
        let (width, height) = (area.width as usize, area.height as usize);
        DotGrid {
            width,
            height,
            dots: if plain { (1, 1) } else { (2, 4) },
            shift: if plain { (0, 0) } else { (1, 2) },
            bits: vec![0; width * height],
            colors: vec![0; width * height],
            hits: vec![0; width * height],
            x_bounds,
            y_bounds,
        }
    }

    /// The dot of world point (x, y), None outside the bounds or for non-finite input.
    #[inline]
    pub fn dot(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let [left, right] = self.x_bounds;
        let [bottom, top] = self.y_bounds;
        // written so that NaN fails every test
        if !(x >= left && x <= right && y >= bottom && y <= top) || right <= left || top <= bottom {
            return None;
        }
        let (rx, ry) = (
            (self.width * self.dots.0) as f64 - 1.0,
            (self.height * self.dots.1) as f64 - 1.0,
        );
        let gx = ((x - left) * rx / (right - left) + 0.5) as usize;
        let gy = ((top - y) * ry / (top - bottom) + 0.5) as usize;
        Some((gx, gy))
    }

    /// The cell (column, row from the top-left of the area) holding world point (x, y).
    #[inline]
    pub fn cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        self.dot(x, y)
            .map(|(gx, gy)| (gx >> self.shift.0, gy >> self.shift.1))
            .filter(|&(cx, cy)| cx < self.width && cy < self.height)
    }

    /// Set dot (gx, gy) with colour index `color` (the cell keeps the latest).
    #[inline]
    pub fn paint(&mut self, (gx, gy): (usize, usize), color: u8) {
        let (cx, cy) = (gx >> self.shift.0, gy >> self.shift.1);
        if cx >= self.width || cy >= self.height {
            return;
        }
        let i = cy * self.width + cx;
        self.bits[i] |= if self.shift.0 == 1 {
            BRAILLE_BIT[gx & 1][gy & 3]
        } else {
            1
        };
        self.colors[i] = color;
        self.hits[i] += 1;
    }

    /// Dots from `a` (already painted) to `b` (Bresenham's algorithm, integer only).
    #[inline]
    pub fn line(&mut self, a: (usize, usize), b: (usize, usize), color: u8) {
        let (mut x, mut y) = (a.0 as i64, a.1 as i64);
        let (x1, y1) = (b.0 as i64, b.1 as i64);
        let (dx, sx) = ((x1 - x).abs(), if x < x1 { 1 } else { -1 });
        let (dy, sy) = (-(y1 - y).abs(), if y < y1 { 1 } else { -1 });
        let mut err = dx + dy;
        while x != x1 || y != y1 {
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
            self.paint((x as usize, y as usize), color);
        }
    }

    /// Write the painted cells into `buf` at `area`, colour index k as `palette[k]`.
    pub fn render(&self, area: Rect, buf: &mut Buffer, palette: &[Color]) {
        for cy in 0..self.height.min(area.height as usize) {
            for cx in 0..self.width.min(area.width as usize) {
                let i = cy * self.width + cx;
                let bits = self.bits[i];
                if bits == 0 {
                    continue;
                }
                let ch = if self.dots.0 == 2 {
                    char::from_u32(0x2800 + bits as u32).unwrap_or('?')
                } else {
                    '*'
                };
                let color = palette
                    .get(self.colors[i] as usize)
                    .copied()
                    .unwrap_or(Color::Reset);
                buf[(area.x + cx as u16, area.y + cy as u16)]
                    .set_char(ch)
                    .set_fg(color);
            }
        }
    }
}

/// The glyphs of the density levels 1–4 of a full cell: braille of 2, 4, 6 and 8 dots spread
/// over the cell, and with `--ascii` `.` `:` `*` `#` (the weight of the glyph is the density,
/// readable without colour).
const DENSITY_BRAILLE: [char; 4] = ['⢁', '⢕', '⢷', '⣿'];
const DENSITY_ASCII: [char; 4] = ['.', ':', '*', '#'];

impl DotGrid {
    /// The density level (1–4) of a cell painted `hits` times, against `mean`, the mean over
    /// the painted cells: below half the mean, below the mean, below twice the mean, above.
    fn level(hits: u32, mean: f64) -> usize {
        let h = hits as f64;
        if h < 0.5 * mean {
            0
        } else if h < mean {
            1
        } else if h < 2.0 * mean {
            2
        } else {
            3
        }
    }

    /// [`DotGrid::render`] with density shading: a cell whose every dot is painted (braille
    /// `⣿`, or any painted cell with `--ascii`), where the trajectory fills the plot, shows how
    /// often it was crossed — its dots painted counted against the mean of such cells — by the
    /// weight of its glyph ([`DENSITY_BRAILLE`], [`DENSITY_ASCII`]); the other cells keep
    /// their dots, so thin lines stay lines.
    pub fn render_density(&self, area: Rect, buf: &mut Buffer, palette: &[Color]) {
        let full = |bits: u8| {
            if self.dots.0 == 2 {
                bits == 0xff
            } else {
                bits != 0
            }
        };
        let (sum, n) = self
            .bits
            .iter()
            .zip(&self.hits)
            .filter(|(b, _)| full(**b))
            .fold((0u64, 0u64), |(s, n), (_, h)| (s + u64::from(*h), n + 1));
        let mean = if n == 0 { 1.0 } else { sum as f64 / n as f64 };
        for cy in 0..self.height.min(area.height as usize) {
            for cx in 0..self.width.min(area.width as usize) {
                let i = cy * self.width + cx;
                let bits = self.bits[i];
                if bits == 0 {
                    continue;
                }
                let ch = match (self.dots.0 == 2, full(bits)) {
                    (true, true) => DENSITY_BRAILLE[Self::level(self.hits[i], mean)],
                    (true, false) => char::from_u32(0x2800 + bits as u32).unwrap_or('?'),
                    (false, _) => DENSITY_ASCII[Self::level(self.hits[i], mean)],
                };
                let color = palette
                    .get(self.colors[i] as usize)
                    .copied()
                    .unwrap_or(Color::Reset);
                buf[(area.x + cx as u16, area.y + cy as u16)]
                    .set_char(ch)
                    .set_fg(color);
            }
        }
    }

    /// Write the painted cells into `buf` at `area` as marks: colour index k as `marks[k]` in
    /// `palette[k]` (one mark per cell, whatever the dots: build the grid `plain`).
    pub fn render_marks(&self, area: Rect, buf: &mut Buffer, marks: &[char], palette: &[Color]) {
        for cy in 0..self.height.min(area.height as usize) {
            for cx in 0..self.width.min(area.width as usize) {
                let i = cy * self.width + cx;
                if self.bits[i] == 0 {
                    continue;
                }
                let k = self.colors[i] as usize;
                buf[(area.x + cx as u16, area.y + cy as u16)]
                    .set_char(marks.get(k).copied().unwrap_or('*'))
                    .set_fg(palette.get(k).copied().unwrap_or(Color::Reset));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_map_to_corner_dots_and_nan_nowhere() {
        let g = DotGrid::new(Rect::new(0, 0, 10, 5), [0.0, 1.0], [0.0, 1.0], false);
        assert_eq!(g.dot(0.0, 1.0), Some((0, 0)));
        assert_eq!(g.dot(1.0, 0.0), Some((19, 19)));
        assert_eq!(g.dot(f64::NAN, 0.5), None);
        assert_eq!(g.dot(0.5, f64::NAN), None);
        assert_eq!(g.dot(1.5, 0.5), None);
    }

    #[test]
    fn braille_cell_collects_its_eight_dots() {
        let mut g = DotGrid::new(Rect::new(0, 0, 1, 1), [0.0, 1.0], [0.0, 1.0], false);
        g.line((0, 0), (1, 3), 0);
        for x in 0..2 {
            for y in 0..4 {
                g.paint((x, y), 0);
            }
        }
        let mut buf = Buffer::empty(Rect::new(0, 0, 1, 1));
        g.render(Rect::new(0, 0, 1, 1), &mut buf, &[Color::White]);
        assert_eq!(buf[(0, 0)].symbol(), "⣿");
    }
}
