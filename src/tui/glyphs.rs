//! `--ascii`: after a frame is drawn, replace every non-ASCII glyph by a one-column ASCII
//! stand-in (box drawing by `+ - |`, Greek letters by their Latin initial, dots by `*`), for
//! terminals or fonts without Unicode. The plots already use plain dot markers in this mode.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;

/// The ASCII stand-in of one glyph.
pub fn ascii_for(c: char) -> char {
    match c {
        c if c.is_ascii() => c,
        '─' | '━' | '═' | '╌' | '┄' => '-',
        '│' | '┃' | '║' | '╎' | '┆' => '|',
        '┌' | '┐' | '└' | '┘' | '├' | '┤' | '┬' | '┴' | '┼' | '╭' | '╮' | '╰' | '╯' => {
            '+'
        }
        '•' | '⣿' => '*',
        '○' => 'o',
        '·' | '…' => '.',
        '−' | '–' | '—' => '-',
        '±' => '~',
        '×' => 'x',
        '²' => '2',
        '▶' | '→' => '>',
        '←' => '<',
        '↑' => '^',
        '↓' => 'v',
        'β' => 'b',
        'γ' => 'g',
        'η' => 'n',
        'λ' => 'L',
        'ρ' => 'r',
        'τ' => 't',
        'π' => 'p',
        'ω' => 'w',
        'μ' => 'u',
        'Σ' => 'S',
        'é' => 'e',
        _ => '?',
    }
}

/// Replace the non-ASCII glyphs of `area`.
pub fn asciify(area: Rect, buf: &mut Buffer) {
    let area = area.intersection(buf.area);
    for y in area.top()..area.bottom() {
        for x in area.left()..area.right() {
            if let Some(cell) = buf.cell_mut((x, y)) {
                let sym = cell.symbol();
                if !sym.is_ascii() {
                    let c = sym.chars().next().map_or(' ', ascii_for);
                    cell.set_char(c);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn everything_becomes_ascii() {
        for c in "┌─┐│└┘•○·−±×²▶←→↑↓βγηλμρτπωΣé⠿".chars()
        {
            assert!(ascii_for(c).is_ascii(), "{c}");
        }
    }
}
