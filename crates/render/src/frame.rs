//! [`Frame`]: one rendered image, top row first, and its PNG file.

use std::io::BufWriter;
use std::path::Path;

use crate::error::RenderError;

/// One rendered image: RGBA, 8 bits per channel, rows from the top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// `4 · width · height` bytes: red, green, blue, alpha per pixel, rows
    /// from the top. Alpha is 255 except on a transparent background.
    pub rgba: Vec<u8>,
}

impl Frame {
    /// The pixels as packed RGB (what `ffmpeg -pix_fmt rgb24` reads).
    #[must_use]
    pub fn rgb(&self) -> Vec<u8> {
        self.rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    }

    /// The RGBA value of pixel (x, y), y from the top.
    ///
    /// # Panics
    /// If the pixel lies outside the image.
    #[must_use]
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 4] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside the image"
        );
        let i = 4 * (y * self.width + x);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Whether any pixel is not fully opaque (a transparent background).
    #[must_use]
    pub fn has_transparency(&self) -> bool {
        self.rgba.chunks_exact(4).any(|p| p[3] != 255)
    }

    /// Writes the frame as a PNG: RGBA if it has transparent pixels, RGB otherwise.
    ///
    /// # Errors
    /// [`RenderError::Png`] naming the file.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        let fail = |message: String| RenderError::Png {
            path: path.to_path_buf(),
            message,
        };
        // under a temporary sibling (the name implab's other outputs use, so
        // the next writer removes it if this process is killed), renamed
        // once complete: a full disk never leaves a truncated PNG
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let tmp = path.with_file_name(format!(".{name}.{}.tmp.png", std::process::id()));
        let written = self
            .encode_png(&tmp)
            .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
        written.map_err(|m| {
            let _ = std::fs::remove_file(&tmp);
            fail(m)
        })
    }

    /// Encodes the frame into `file`, every byte flushed (a write error,
    /// such as a full disk, is an error, not a short file).
    fn encode_png(&self, file: &Path) -> Result<(), String> {
        let f = std::fs::File::create(file).map_err(|e| e.to_string())?;
        let mut out = BufWriter::new(f);
        let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
        enc.set_depth(png::BitDepth::Eight);
        let alpha = self.has_transparency();
        enc.set_color(if alpha {
            png::ColorType::Rgba
        } else {
            png::ColorType::Rgb
        });
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        let data = if alpha { self.rgba.clone() } else { self.rgb() };
        w.write_image_data(&data).map_err(|e| e.to_string())?;
        w.finish().map_err(|e| e.to_string())?;
        out.into_inner()
            .map(drop)
            .map_err(|e| e.error().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgb_drops_alpha_in_pixel_order() {
        let f = Frame {
            width: 2,
            height: 1,
            rgba: vec![1, 2, 3, 255, 4, 5, 6, 0],
        };
        assert_eq!(f.rgb(), vec![1, 2, 3, 4, 5, 6]);
        assert_eq!(f.pixel(1, 0), [4, 5, 6, 0]);
        assert!(f.has_transparency());
    }
}
