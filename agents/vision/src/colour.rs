//! Colour classes, their threshold boxes and the look-up table built from them.
//!
//! A colour class is a box `[lo, hi]` per channel (Y, Cb/U, Cr/V) in the camera's colour
//! space. The look-up table quantises each channel to [`LUT_BITS`] bits (2^18 cells of one
//! class id each). Box bounds must lie on cell boundaries (`lo` a multiple of
//! [`CELL`], `hi` one less than a multiple), so the table classifies every 8-bit colour
//! exactly as the boxes do. Where boxes overlap, the first class in [`ColourClass::PRIORITY`]
//! wins.

use camera::ColourSpace;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Bits per channel in the look-up table.
pub const LUT_BITS: u32 = 6;
/// Width of one quantisation cell per channel, in 8-bit levels.
pub const CELL: u8 = 1 << (8 - LUT_BITS);
/// Number of cells in the look-up table.
pub const LUT_LEN: usize = 1 << (3 * LUT_BITS);

/// The committed default tables (see the crate docs for the command that derives them).
pub const DEFAULT_TABLES_TOML: &str = include_str!("../data/colour-tables.toml");

/// A colour class. `None` (id 0) is every colour in no box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum ColourClass {
    /// No class.
    None = 0,
    /// Carpet green.
    Green = 1,
    /// Lines, beacon bases, white posts.
    White = 2,
    /// Goal and beacon yellow.
    Yellow = 3,
    /// Goal and beacon sky-blue.
    SkyBlue = 4,
    /// Ball orange.
    Orange = 5,
}

/// Number of class ids (including `None`).
pub const N_CLASSES: usize = 6;

impl ColourClass {
    /// Every class by id.
    pub const ALL: [ColourClass; N_CLASSES] = [
        ColourClass::None,
        ColourClass::Green,
        ColourClass::White,
        ColourClass::Yellow,
        ColourClass::SkyBlue,
        ColourClass::Orange,
    ];

    /// Order in which overlapping boxes are resolved: the first match wins.
    pub const PRIORITY: [ColourClass; 5] = [
        ColourClass::Orange,
        ColourClass::Yellow,
        ColourClass::SkyBlue,
        ColourClass::White,
        ColourClass::Green,
    ];

    /// The class of an id (ids ≥ [`N_CLASSES`] map to `None`).
    #[inline]
    pub fn from_id(id: u8) -> ColourClass {
        *Self::ALL.get(id as usize).unwrap_or(&ColourClass::None)
    }

    /// Name used in files.
    pub fn name(self) -> &'static str {
        match self {
            ColourClass::None => "none",
            ColourClass::Green => "green",
            ColourClass::White => "white",
            ColourClass::Yellow => "yellow",
            ColourClass::SkyBlue => "sky-blue",
            ColourClass::Orange => "orange",
        }
    }

    /// The class a material is detected as under nominal light (beacon bands included:
    /// yellow / sky-blue / white), `None` for materials no detector looks for.
    pub fn of_material(m: field::material::Material) -> ColourClass {
        use field::material::Material as M;
        match m {
            M::Carpet => ColourClass::Green,
            M::Line | M::White => ColourClass::White,
            M::Yellow => ColourClass::Yellow,
            M::SkyBlue => ColourClass::SkyBlue,
            M::Orange => ColourClass::Orange,
            _ => ColourClass::None,
        }
    }
}

/// Why a colour table was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ColourError {
    /// The TOML did not parse.
    #[error("colour tables: {0}")]
    Parse(String),
    /// A bound is not on a look-up-table cell boundary, or `lo > hi`.
    #[error(
        "colour table {space}, class {class}, channel {channel}: bounds [{lo}, {hi}] must have lo ≤ hi, lo a multiple of {cell} and hi + 1 a multiple of {cell}"
    )]
    Bounds {
        /// Colour space.
        space: &'static str,
        /// Class name.
        class: &'static str,
        /// Channel index.
        channel: usize,
        /// Lower bound.
        lo: u8,
        /// Upper bound.
        hi: u8,
        /// Cell width.
        cell: u8,
    },
}

/// Inclusive bounds per channel (Y, Cb/U, Cr/V).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChannelBox {
    /// Luma bounds.
    pub y: [u8; 2],
    /// Blue-difference (Cb or U) bounds.
    pub u: [u8; 2],
    /// Red-difference (Cr or V) bounds.
    pub v: [u8; 2],
}

impl ChannelBox {
    /// Whether a pixel lies in the box.
    #[inline]
    pub fn contains(&self, px: [u8; 3]) -> bool {
        (self.y[0]..=self.y[1]).contains(&px[0])
            && (self.u[0]..=self.u[1]).contains(&px[1])
            && (self.v[0]..=self.v[1]).contains(&px[2])
    }

    /// The three channels' bounds in order.
    pub fn channels(&self) -> [[u8; 2]; 3] {
        [self.y, self.u, self.v]
    }
}

/// One threshold box per colour class, for one colour space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub struct ColourTable {
    /// Carpet green.
    pub green: ChannelBox,
    /// White.
    pub white: ChannelBox,
    /// Yellow.
    pub yellow: ChannelBox,
    /// Sky-blue.
    pub sky_blue: ChannelBox,
    /// Orange.
    pub orange: ChannelBox,
}

impl ColourTable {
    /// The box of a class (`None` has no box).
    pub fn get(&self, c: ColourClass) -> Option<&ChannelBox> {
        match c {
            ColourClass::None => None,
            ColourClass::Green => Some(&self.green),
            ColourClass::White => Some(&self.white),
            ColourClass::Yellow => Some(&self.yellow),
            ColourClass::SkyBlue => Some(&self.sky_blue),
            ColourClass::Orange => Some(&self.orange),
        }
    }

    /// The class of a pixel by the boxes themselves (the reference the table must match).
    pub fn classify(&self, px: [u8; 3]) -> ColourClass {
        for c in ColourClass::PRIORITY {
            if self.get(c).is_some_and(|b| b.contains(px)) {
                return c;
            }
        }
        ColourClass::None
    }

    /// Checks that every bound lies on a cell boundary.
    pub fn validate(&self, space: &'static str) -> Result<(), ColourError> {
        for c in ColourClass::PRIORITY {
            let b = self.get(c).expect("classes in PRIORITY have boxes");
            for (channel, [lo, hi]) in b.channels().into_iter().enumerate() {
                let ok = lo <= hi
                    && lo.is_multiple_of(CELL)
                    && (hi as u16 + 1).is_multiple_of(CELL as u16);
                if !ok {
                    return Err(ColourError::Bounds {
                        space,
                        class: c.name(),
                        channel,
                        lo,
                        hi,
                        cell: CELL,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The tables of both colour spaces, as committed in `data/colour-tables.toml`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ColourTables {
    /// BT.601 studio range (AIBO).
    pub ycbcr: ColourTable,
    /// BT.601 full range (NAO).
    pub yuv: ColourTable,
}

impl ColourTables {
    /// Parses and validates tables.
    pub fn parse(text: &str) -> Result<ColourTables, ColourError> {
        let t: ColourTables =
            toml::from_str(text).map_err(|e| ColourError::Parse(e.to_string()))?;
        t.ycbcr.validate("ycbcr")?;
        t.yuv.validate("yuv")?;
        Ok(t)
    }

    /// The committed default tables.
    pub fn defaults() -> ColourTables {
        Self::parse(DEFAULT_TABLES_TOML).expect("the committed colour tables are valid (tested)")
    }

    /// The table for a colour space.
    pub fn for_space(&self, cs: ColourSpace) -> &ColourTable {
        match cs {
            ColourSpace::YCbCr => &self.ycbcr,
            ColourSpace::Yuv => &self.yuv,
        }
    }
}

/// A 3-D look-up table: [`LUT_BITS`] bits per channel → class id.
#[derive(Clone, PartialEq, Eq)]
pub struct Lut {
    cells: Vec<u8>,
}

impl std::fmt::Debug for Lut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Lut({} cells)", self.cells.len())
    }
}

impl Lut {
    /// Builds the table from a colour table's boxes (each cell classified at its lowest
    /// colour; exact because the bounds lie on cell boundaries).
    pub fn build(table: &ColourTable) -> Lut {
        let mut cells = vec![0u8; LUT_LEN];
        let n = 1u32 << LUT_BITS;
        let s = 8 - LUT_BITS;
        for y in 0..n {
            for u in 0..n {
                for v in 0..n {
                    let px = [(y << s) as u8, (u << s) as u8, (v << s) as u8];
                    cells[Self::index(px)] = table.classify(px) as u8;
                }
            }
        }
        Lut { cells }
    }

    /// Cell index of a pixel.
    #[inline(always)]
    pub fn index(px: [u8; 3]) -> usize {
        let s = 8 - LUT_BITS;
        ((px[0] as usize >> s) << (2 * LUT_BITS))
            | ((px[1] as usize >> s) << LUT_BITS)
            | (px[2] as usize >> s)
    }

    /// Class id of a pixel.
    #[inline(always)]
    pub fn id(&self, px: [u8; 3]) -> u8 {
        // the index is < LUT_LEN by construction; the mask lets the compiler drop the check
        self.cells[Self::index(px) & (LUT_LEN - 1)]
    }

    /// Class of a pixel.
    #[inline]
    pub fn class(&self, px: [u8; 3]) -> ColourClass {
        ColourClass::from_id(self.id(px))
    }
}
