//! Colour classes, their threshold boxes and the classifier compiled from them.
//!
//! A colour class is a box `[lo, hi]` per channel (Y, Cb/U, Cr/V) in the camera's colour
//! space. Where boxes overlap, the first class in [`ColourClass::PRIORITY`] wins. Box
//! bounds lie on [`CELL`]-level cells (`lo` a multiple of [`CELL`], `hi` one less than a
//! multiple), as the committed and calibration tables are derived; [`Lut`] itself
//! classifies every 8-bit colour exactly as the boxes do for any bounds.

use camera::ColourSpace;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Bits per channel of the cells box bounds lie on.
pub const LUT_BITS: u32 = 6;
/// Width of one cell per channel, in 8-bit levels.
pub const CELL: u8 = 1 << (8 - LUT_BITS);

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
    /// A bound is not on a cell boundary, or `lo > hi`.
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

    /// The committed default tables (parsed once per process).
    pub fn defaults() -> ColourTables {
        static TABLES: std::sync::OnceLock<ColourTables> = std::sync::OnceLock::new();
        *TABLES.get_or_init(|| {
            Self::parse(DEFAULT_TABLES_TOML)
                .expect("the committed colour tables are valid (tested)")
        })
    }

    /// The table for a colour space.
    pub fn for_space(&self, cs: ColourSpace) -> &ColourTable {
        match cs {
            ColourSpace::YCbCr => &self.ycbcr,
            ColourSpace::Yuv => &self.yuv,
        }
    }
}

/// A colour table compiled for classification (the name is historical: it was a 3-D
/// table of 2^18 cells).
///
/// Two exact forms of the same boxes, so that every 8-bit colour gets the class
/// [`ColourTable::classify`] gives it:
///
/// * per channel value a mask of the classes whose box contains that value in that
///   channel (bit `i` for `PRIORITY[i]`, 3 × 256 bytes, L1-resident); a pixel's class is
///   the first set bit of the three masks ANDed ([`id`](Self::id), one pixel at a time);
/// * per class its box as `lo` and `span = hi - lo` per channel, which
///   [`classify`](Self::classify) compares lane-wise on chunks of pixels: a pixel is in
///   the box when `(value - lo)` (wrapping) saturating-minus `span` is 0 in every channel.
#[derive(Clone, PartialEq, Eq)]
pub struct Lut {
    masks: [[u8; 256]; 3],
    first: [u8; 32],
    boxes: Boxes,
}

/// The boxes in [`ColourClass::PRIORITY`] order, for the lane-wise kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Boxes {
    /// Per class and channel, the box's lower bound (0 for an empty box).
    lo: [[u8; 3]; 5],
    /// Per class and channel, `hi - lo` (255 for an empty box).
    span: [[u8; 3]; 5],
    /// Per class, the channel excess that means "inside": 0, or 1 for an empty box (whose
    /// excess is always 0, so it matches nothing).
    inside: [u8; 5],
    /// Per class, its id.
    id: [u8; 5],
}

impl std::fmt::Debug for Lut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lut").field("boxes", &self.boxes).finish()
    }
}

/// How [`Lut::classify_with`] runs over a slice of pixels. Every kernel gives the same
/// ids (`tests/colour.rs` checks each one this machine can run over all 2^24 colours).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// One pixel at a time through the per-channel mask tables.
    Scalar,
    /// Chunks of [`CHUNK`] pixels, the boxes compared lane-wise, vectorised by the
    /// compiler for the build's target features (on x86-64 without `-C target-cpu` that is
    /// SSE2, which has no byte shuffle to split the channels: slower than `Scalar` there).
    Chunked,
    /// `Chunked` compiled for AVX2, with the rest of the x86-64-v3 level (FMA, BMI1/2,
    /// LZCNT, which every AVX2 CPU has; x86-64 only, detected at run time).
    Avx2,
    /// Chunks of 64 pixels compiled for AVX-512 F, BW, CD, DQ and VL (x86-64-v4: x86-64
    /// only, detected at run time).
    Avx512,
}

/// Pixels per chunk of the lane-wise kernels (one AVX2 vector of ids).
pub const CHUNK: usize = 32;

impl Kernel {
    /// Every kernel.
    pub const ALL: [Kernel; 4] = [
        Kernel::Scalar,
        Kernel::Chunked,
        Kernel::Avx2,
        Kernel::Avx512,
    ];

    /// Whether this machine can run the kernel.
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Scalar | Kernel::Chunked => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => pulp::x86::V3::is_available(),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => pulp::x86::V4::is_available(),
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 | Kernel::Avx512 => false,
        }
    }

    /// The fastest kernel this machine can run (what [`Lut::classify`] uses).
    pub fn best() -> Kernel {
        if cfg!(target_arch = "x86_64") {
            [Kernel::Avx512, Kernel::Avx2]
                .into_iter()
                .find(|k| k.is_available())
                .unwrap_or(Kernel::Scalar)
        } else {
            // elsewhere (e.g. aarch64's NEON, which splits channels in one load) the
            // compiler's vectorisation of the chunks is the fast path
            Kernel::Chunked
        }
    }
}

impl Lut {
    /// Compiles a colour table's boxes (exact for any bounds: a box with `lo > hi` in a
    /// channel contains nothing, as in [`ColourTable::classify`]).
    pub fn build(table: &ColourTable) -> Lut {
        let mut masks = [[0u8; 256]; 3];
        let mut boxes = Boxes {
            lo: [[0; 3]; 5],
            span: [[255; 3]; 5],
            inside: [1; 5],
            id: [0; 5],
        };
        for (i, c) in ColourClass::PRIORITY.into_iter().enumerate() {
            let b = table.get(c).expect("classes in PRIORITY have boxes");
            let channels = b.channels();
            for (ch, [lo, hi]) in channels.into_iter().enumerate() {
                for v in lo..=hi {
                    masks[ch][v as usize] |= 1 << i;
                }
            }
            boxes.id[i] = c as u8;
            if channels.iter().all(|[lo, hi]| lo <= hi) {
                boxes.lo[i] = channels.map(|[lo, _]| lo);
                boxes.span[i] = channels.map(|[lo, hi]| hi - lo);
                boxes.inside[i] = 0;
            }
        }
        let mut first = [0u8; 32];
        for (m, f) in first.iter_mut().enumerate().skip(1) {
            *f = ColourClass::PRIORITY[m.trailing_zeros() as usize] as u8;
        }
        Lut {
            masks,
            first,
            boxes,
        }
    }

    /// Class id of a pixel.
    #[inline(always)]
    pub fn id(&self, px: [u8; 3]) -> u8 {
        let m = self.masks[0][px[0] as usize]
            & self.masks[1][px[1] as usize]
            & self.masks[2][px[2] as usize];
        self.first[(m & 31) as usize]
    }

    /// Class of a pixel.
    #[inline]
    pub fn class(&self, px: [u8; 3]) -> ColourClass {
        ColourClass::from_id(self.id(px))
    }

    /// Class ids of packed pixels (3 bytes each) into `ids`, with [`Kernel::best`].
    ///
    /// # Panics
    /// When `pixels.len() != 3 * ids.len()`.
    pub fn classify(&self, pixels: &[u8], ids: &mut [u8]) {
        self.classify_with(Kernel::best(), pixels, ids);
    }

    /// [`classify`](Self::classify) with a given kernel.
    ///
    /// # Panics
    /// When `pixels.len() != 3 * ids.len()`, or the kernel is not
    /// [available](Kernel::is_available) on this machine.
    pub fn classify_with(&self, kernel: Kernel, pixels: &[u8], ids: &mut [u8]) {
        assert_eq!(pixels.len(), 3 * ids.len(), "3 bytes per pixel");
        let (px, _) = pixels.as_chunks::<3>();
        let unavailable = || panic!("{kernel:?} is not available here");
        let done = match kernel {
            Kernel::Scalar => 0,
            Kernel::Chunked => classify_chunks::<CHUNK>(&self.boxes, px, ids),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => x86::chunks_avx2(&self.boxes, px, ids).unwrap_or_else(unavailable),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => x86::chunks_avx512(&self.boxes, px, ids).unwrap_or_else(unavailable),
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 | Kernel::Avx512 => unavailable(),
        };
        for (d, p) in ids[done..].iter_mut().zip(&px[done..]) {
            *d = self.id(*p);
        }
    }
}

/// Ids of the whole chunks of `N` pixels of `px` into `ids`; returns the pixels done.
#[inline(always)]
fn classify_chunks<const N: usize>(b: &Boxes, px: &[[u8; 3]], ids: &mut [u8]) -> usize {
    let (pc, _) = px.as_chunks::<N>();
    let (ic, _) = ids.as_chunks_mut::<N>();
    for (p, o) in pc.iter().zip(ic.iter_mut()) {
        classify_chunk(b, p, o);
    }
    pc.len().min(ic.len()) * N
}

/// One chunk: the channels split into lanes, then each box in reverse priority order
/// overwrites the ids of the lanes inside it (so the first box in priority wins). Written
/// without branches so that every step is one vector operation.
#[inline(always)]
fn classify_chunk<const N: usize>(b: &Boxes, px: &[[u8; 3]; N], out: &mut [u8; N]) {
    let mut ch = [[0u8; N]; 3];
    for (i, p) in px.iter().enumerate() {
        ch[0][i] = p[0];
        ch[1][i] = p[1];
        ch[2][i] = p[2];
    }
    let mut ids = [0u8; N];
    for k in (0..5).rev() {
        let (lo, span, inside, id) = (b.lo[k], b.span[k], b.inside[k], b.id[k]);
        for i in 0..N {
            let excess = ch[0][i].wrapping_sub(lo[0]).saturating_sub(span[0])
                | ch[1][i].wrapping_sub(lo[1]).saturating_sub(span[1])
                | ch[2][i].wrapping_sub(lo[2]).saturating_sub(span[2]);
            ids[i] = if excess == inside { id } else { ids[i] };
        }
    }
    *out = ids;
}

/// The lane-wise kernel compiled for wider vector units, without `unsafe` of ours: a
/// `pulp` token exists only once run-time detection found its CPU features, and its
/// `vectorize` runs the closure (inlined) in a function compiled with those features.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Boxes, CHUNK, classify_chunks};
    use pulp::x86::{V3, V4};

    /// [`classify_chunks`] with AVX2 (x86-64-v3); `None` when the CPU lacks it.
    pub(super) fn chunks_avx2(b: &Boxes, px: &[[u8; 3]], ids: &mut [u8]) -> Option<usize> {
        let simd = V3::try_new()?;
        Some(simd.vectorize(|| classify_chunks::<CHUNK>(b, px, ids)))
    }

    /// [`classify_chunks`] with AVX-512 F/BW/CD/DQ/VL (x86-64-v4; 64 lanes: one zmm
    /// vector of ids); `None` when the CPU lacks them.
    pub(super) fn chunks_avx512(b: &Boxes, px: &[[u8; 3]], ids: &mut [u8]) -> Option<usize> {
        let simd = V4::try_new()?;
        Some(simd.vectorize(|| classify_chunks::<64>(b, px, ids)))
    }
}
