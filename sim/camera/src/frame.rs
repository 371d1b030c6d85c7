//! The frame type: what the robot's camera delivers.

use serde::{Deserialize, Serialize};

/// Colour space of a frame. Both are BT.601; they differ in range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ColourSpace {
    /// BT.601 studio range: Y in 16..=235, Cb and Cr in 16..=240 (the AIBO's).
    #[serde(rename = "ycbcr")]
    YCbCr,
    /// BT.601 full range: Y, U, V in 0..=255 (the NAO's, as JPEG's YCbCr).
    #[serde(rename = "yuv")]
    Yuv,
}

impl ColourSpace {
    /// Converts gamma-encoded R'G'B' in `[0, 1]` to the three 8-bit channels.
    #[inline]
    pub fn from_rgb(self, r: f32, g: f32, b: f32) -> [u8; 3] {
        let y = 0.299 * r + 0.587 * g + 0.114 * b;
        let pb = (b - y) * 0.564_334_1; // 0.5 / (1 − 0.114)
        let pr = (r - y) * 0.713_266_3; // 0.5 / (1 − 0.299)
        let (yy, cb, cr) = match self {
            ColourSpace::YCbCr => (16.0 + 219.0 * y, 128.0 + 224.0 * pb, 128.0 + 224.0 * pr),
            ColourSpace::Yuv => (255.0 * y, 128.0 + 255.0 * pb, 128.0 + 255.0 * pr),
        };
        let q = |v: f32| (v + 0.5).clamp(0.0, 255.0) as u8;
        [q(yy), q(cb), q(cr)]
    }

    /// Converts the three 8-bit channels back to R'G'B' in `[0, 1]` (clamped).
    #[inline]
    pub fn to_rgb(self, px: [u8; 3]) -> [f32; 3] {
        let (y, pb, pr) = match self {
            ColourSpace::YCbCr => (
                (px[0] as f32 - 16.0) / 219.0,
                (px[1] as f32 - 128.0) / 224.0,
                (px[2] as f32 - 128.0) / 224.0,
            ),
            ColourSpace::Yuv => (
                px[0] as f32 / 255.0,
                (px[1] as f32 - 128.0) / 255.0,
                (px[2] as f32 - 128.0) / 255.0,
            ),
        };
        let r = y + 1.402 * pr;
        let b = y + 1.772 * pb;
        let g = (y - 0.299 * r - 0.114 * b) / 0.587;
        [r.clamp(0.0, 1.0), g.clamp(0.0, 1.0), b.clamp(0.0, 1.0)]
    }

    /// Name used in files.
    pub fn name(self) -> &'static str {
        match self {
            ColourSpace::YCbCr => "ycbcr",
            ColourSpace::Yuv => "yuv",
        }
    }
}

/// An 8-bit, three-channel image, row-major, channels interleaved (Y, Cb/U, Cr/V).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Colour space of `data`.
    pub colour_space: ColourSpace,
    /// `width × height × 3` bytes.
    pub data: Vec<u8>,
}

impl Frame {
    /// A black frame.
    pub fn new(width: u32, height: u32, colour_space: ColourSpace) -> Frame {
        let black = colour_space.from_rgb(0.0, 0.0, 0.0);
        let mut data = Vec::with_capacity(width as usize * height as usize * 3);
        for _ in 0..width as usize * height as usize {
            data.extend_from_slice(&black);
        }
        Frame {
            width,
            height,
            colour_space,
            data,
        }
    }

    /// The three channels of pixel (x, y).
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Writes pixel (x, y).
    #[inline]
    pub fn set_pixel(&mut self, x: u32, y: u32, px: [u8; 3]) {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        self.data[i..i + 3].copy_from_slice(&px);
    }

    /// The frame as 8-bit sRGB-like RGB (for PNG output and inspection).
    pub fn to_rgb8(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.data.len());
        for px in self.data.chunks_exact(3) {
            let rgb = self.colour_space.to_rgb([px[0], px[1], px[2]]);
            out.extend(rgb.iter().map(|c| (c * 255.0 + 0.5) as u8));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_close_in_both_spaces() {
        for cs in [ColourSpace::YCbCr, ColourSpace::Yuv] {
            for rgb in [
                [0.1, 0.5, 0.2],
                [0.9, 0.9, 0.1],
                [0.0, 0.3, 0.8],
                [1.0, 1.0, 1.0],
            ] {
                let px = cs.from_rgb(rgb[0], rgb[1], rgb[2]);
                let back = cs.to_rgb(px);
                for k in 0..3 {
                    assert!((back[k] - rgb[k]).abs() < 0.02, "{cs:?} {rgb:?} {back:?}");
                }
            }
        }
    }

    #[test]
    fn studio_range_limits() {
        assert_eq!(ColourSpace::YCbCr.from_rgb(0.0, 0.0, 0.0), [16, 128, 128]);
        assert_eq!(ColourSpace::YCbCr.from_rgb(1.0, 1.0, 1.0), [235, 128, 128]);
        assert_eq!(ColourSpace::Yuv.from_rgb(1.0, 1.0, 1.0), [255, 128, 128]);
    }
}
