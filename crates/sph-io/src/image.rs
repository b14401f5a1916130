//! An in-memory RGB image and its PNG encoding.

use crate::{IoError, atomic_write};
use std::path::Path;

/// An 8-bit RGB image, rows top to bottom, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl RgbImage {
    /// A `width × height` image filled with `colour`.
    pub fn new(width: u32, height: u32, colour: [u8; 3]) -> Self {
        let n = width as usize * height as usize;
        let mut data = Vec::with_capacity(3 * n);
        for _ in 0..n {
            data.extend_from_slice(&colour);
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The raw RGB bytes, row-major from the top-left pixel.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// Mutable raw bytes (for drawing backends).
    pub(crate) fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Colour of pixel `(x, y)` (`y = 0` is the top row). Panics if out of bounds.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) out of bounds"
        );
        let k = 3 * (y as usize * self.width as usize + x as usize);
        [self.data[k], self.data[k + 1], self.data[k + 2]]
    }

    /// Set pixel `(x, y)`; out-of-bounds writes are ignored (clipping).
    pub fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let k = 3 * (y as usize * self.width as usize + x as usize);
        self.data[k..k + 3].copy_from_slice(&c);
    }

    /// Encode as PNG (8-bit RGB, default compression).
    pub fn to_png(&self) -> Result<Vec<u8>, IoError> {
        let mut out = Vec::new();
        encode_png(self, &mut out).map_err(|e| IoError::Draw(format!("PNG encoding: {e}")))?;
        Ok(out)
    }

    /// Write as a PNG file (atomically).
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        let bytes = self.to_png()?;
        atomic_write(path, |w| std::io::Write::write_all(w, &bytes))
    }
}

fn encode_png(img: &RgbImage, out: &mut Vec<u8>) -> Result<(), png::EncodingError> {
    let mut enc = png::Encoder::new(out, img.width, img.height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header()?;
    w.write_image_data(&img.data)?;
    w.finish()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Decode a PNG with the `png` crate (independent of our encoder settings).
    pub(crate) fn decode(bytes: &[u8]) -> RgbImage {
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        RgbImage {
            width: info.width,
            height: info.height,
            data: buf,
        }
    }

    #[test]
    fn png_round_trip() {
        let mut img = RgbImage::new(7, 5, [1, 2, 3]);
        img.set(6, 4, [200, 100, 50]);
        img.set(-1, 0, [9, 9, 9]);
        let back = decode(&img.to_png().unwrap());
        assert_eq!(back, img);
        assert_eq!(back.pixel(6, 4), [200, 100, 50]);
    }
}
