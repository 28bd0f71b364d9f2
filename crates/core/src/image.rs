//! 8-bit sRGB images, owned and borrowed.

use crate::EmbedError;

/// An owned 8-bit sRGB image, row-major, `width * height` pixels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row by row from the top-left corner, `[r, g, b]` each.
    pub pixels: Vec<[u8; 3]>,
}

impl RgbImage {
    /// An image of one colour.
    pub fn filled(width: u32, height: u32, rgb: [u8; 3]) -> Self {
        Self {
            width,
            height,
            pixels: vec![rgb; width as usize * height as usize],
        }
    }

    /// A borrowed view of this image.
    pub fn view(&self) -> RgbImageRef<'_> {
        RgbImageRef {
            width: self.width,
            height: self.height,
            pixels: &self.pixels,
        }
    }
}

/// A borrowed 8-bit sRGB image, row-major, `width * height` pixels: what
/// [`crate::ImageEncoder::encode_images`] takes, so callers need not copy their buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RgbImageRef<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row by row from the top-left corner, `[r, g, b]` each.
    pub pixels: &'a [[u8; 3]],
}

impl RgbImageRef<'_> {
    /// Its width and height, or an [`EmbedError::Image`] when it is empty or its pixel
    /// buffer does not match its size.
    pub fn checked_size(&self) -> Result<(usize, usize), EmbedError> {
        let (w, h) = (self.width as usize, self.height as usize);
        if w == 0 || h == 0 {
            return Err(EmbedError::Image(format!("empty image ({w}x{h})")));
        }
        if self.pixels.len() != w * h {
            return Err(EmbedError::Image(format!(
                "a {w}x{h} image needs {} pixels, got {}",
                w * h,
                self.pixels.len()
            )));
        }
        Ok((w, h))
    }
}
