//! The house style: one colour per name in every figure, line widths, the
//! dash of limit lines, fonts and sizes.
//!
//! The schemes compared by the experiments and the roles of a tracked
//! signal (desired, reference, actual) have fixed colours; any other name
//! gets a colour from the same palette by a hash of the name (FNV-1a), so
//! it too is the same in every figure. In one figure, a hashed name whose
//! colour is already taken moves to the next free colour of the palette;
//! when the figure has more names than colours, to one free in its panel.
//! The targets of a tracked signal (desired, reference) are drawn dashed,
//! above the actual signal, so that both show where they coincide.

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Colour {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

impl Colour {
    /// The colour from its `0xRRGGBB` value.
    pub const fn from_hex(rgb: u32) -> Self {
        Self {
            r: (rgb >> 16) as u8,
            g: (rgb >> 8) as u8,
            b: rgb as u8,
        }
    }

    /// `#RRGGBB`, as the SVG files write it.
    pub fn hex(&self) -> String {
        format!("#{:02X}{:02X}{:02X}", self.r, self.g, self.b)
    }

    pub(crate) fn rgb(&self) -> plotters::style::RGBColor {
        plotters::style::RGBColor(self.r, self.g, self.b)
    }
}

/// The palette (Tableau 10), in slot order.
pub const PALETTE: [Colour; 10] = [
    Colour::from_hex(0x1f77b4), // blue
    Colour::from_hex(0xff7f0e), // orange
    Colour::from_hex(0x2ca02c), // green
    Colour::from_hex(0xd62728), // red
    Colour::from_hex(0x9467bd), // purple
    Colour::from_hex(0x8c564b), // brown
    Colour::from_hex(0xe377c2), // pink
    Colour::from_hex(0x7f7f7f), // grey
    Colour::from_hex(0xbcbd22), // olive
    Colour::from_hex(0x17becf), // cyan
];

/// Names with a fixed palette slot: the schemes, then the roles of a
/// tracked signal.
pub const FIXED: [(&str, usize); 9] = [
    ("psfl", 3),
    ("joint-space", 0),
    ("weighted-joint-space", 9),
    ("task-space", 2),
    ("prioritized", 4),
    ("thrust-vectoring", 1),
    ("desired", 7),
    ("reference", 1),
    ("actual", 0),
];

/// Names drawn dashed, with their dash (drawn and skipped lengths, px):
/// the targets of a tracked signal, drawn above the solid lines.
pub const DASHED: [(&str, (u32, u32)); 2] = [("desired", (10, 6)), ("reference", (4, 4))];

/// The dash of `name`'s line ([`DASHED`]); none for a solid line.
pub fn dash(name: &str) -> Option<(u32, u32)> {
    DASHED.iter().find(|(n, _)| *n == name).map(|&(_, d)| d)
}

/// Colour of limit lines (thrust bounds, joint limits, the region's edge).
pub const LIMIT_COLOUR: Colour = Colour::from_hex(0x333333);
/// Dash of limit lines: drawn and skipped lengths, px.
pub const LIMIT_DASH: (u32, u32) = (6, 4);
/// Stroke width of a series, px.
pub const SERIES_WIDTH: u32 = 2;
/// Stroke width of a limit line, px.
pub const LIMIT_WIDTH: u32 = 1;
/// Opacity of a phase's shading.
pub const PHASE_OPACITY: f64 = 0.12;
/// Font family.
pub const FONT: &str = "sans-serif";
/// Font size of a figure's title, px.
pub const TITLE_SIZE: u32 = 22;
/// Font size of axis labels, legends and phase names, px.
pub const LABEL_SIZE: u32 = 14;

/// The palette slot of `name`: fixed for the names of [`FIXED`], the
/// FNV-1a hash of the name otherwise.
pub fn slot(name: &str) -> usize {
    fixed_slot(name).unwrap_or_else(|| hashed_slot(name))
}

/// The colour of `name` (see [`slot`]).
pub fn colour(name: &str) -> Colour {
    PALETTE[slot(name)]
}

fn fixed_slot(name: &str) -> Option<usize> {
    FIXED.iter().find(|(n, _)| *n == name).map(|&(_, s)| s)
}

fn hashed_slot(name: &str) -> usize {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    (h % PALETTE.len() as u64) as usize
}

/// Colours of the series of one figure, in order: fixed names keep theirs;
/// a hashed name whose colour is taken moves to the next free slot (when
/// every slot is taken, it keeps its own); a name that comes again gets the
/// colour it got first.
pub fn assign(names: &[&str]) -> Vec<Colour> {
    assign_panels(&[names]).concat()
}

/// Colours of the series of a figure of panels (`panels[k]`: the names of
/// panel `k`, in order), as [`assign`] over all of them, except that when
/// every slot is taken in the figure a hashed name moves to the next slot
/// free in its panel: no two names of a panel share a colour while the
/// panel has at most [`PALETTE`]`.len()` of them (fixed names aside).
pub fn assign_panels(panels: &[&[&str]]) -> Vec<Vec<Colour>> {
    let mut taken = [false; PALETTE.len()];
    for name in panels.iter().flat_map(|p| p.iter()) {
        if let Some(s) = fixed_slot(name) {
            taken[s] = true;
        }
    }
    let mut given: Vec<(&str, usize)> = Vec::new();
    panels
        .iter()
        .map(|names| {
            let mut here = [false; PALETTE.len()];
            for name in names.iter() {
                let known = fixed_slot(name)
                    .or_else(|| given.iter().find(|(n, _)| n == name).map(|&(_, s)| s));
                if let Some(s) = known {
                    here[s] = true;
                }
            }
            names
                .iter()
                .map(|&name| {
                    if let Some(s) = fixed_slot(name) {
                        return PALETTE[s];
                    }
                    if let Some(&(_, s)) = given.iter().find(|(n, _)| *n == name) {
                        return PALETTE[s];
                    }
                    let own = hashed_slot(name);
                    let from_own = |free: &dyn Fn(usize) -> bool| {
                        (0..PALETTE.len())
                            .map(|k| (own + k) % PALETTE.len())
                            .find(|&k| free(k))
                    };
                    let slot = from_own(&|k| !taken[k] && !here[k])
                        .or_else(|| from_own(&|k| !here[k]))
                        .unwrap_or(own);
                    taken[slot] = true;
                    here[slot] = true;
                    given.push((name, slot));
                    PALETTE[slot]
                })
                .collect()
        })
        .collect()
}
