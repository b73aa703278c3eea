//! Image decoding for maps: PGM (P5 binary, P2 ASCII) by hand, PNG through the `image` crate.
//! Pixels are presented as SDL_image presents them to map_server: gray as one channel, gray+alpha
//! expanded to RGBA, RGB as three channels, RGBA as four. Sizes are checked before allocating.

use super::MapError;
use std::path::Path;

/// The largest image accepted, in pixels (20000 × 20000); larger is refused before allocation.
pub const MAX_MAP_CELLS: u64 = 400_000_000;
/// What the PNG decoder may allocate beyond the decoded image (row buffers, ancillary chunks).
pub const PNG_DECODER_MARGIN: u64 = 64 << 20;
/// The largest image file read, in bytes: a binary PGM of [`MAX_MAP_CELLS`] pixels and its header.
pub const MAX_IMAGE_FILE_BYTES: u64 = MAX_MAP_CELLS + (1 << 20);
/// zlib's deflate expands at most 1032:1; a PNG whose pixels need more than this many times its
/// size cannot hold them, and is refused before its image buffer is allocated.
const PNG_MAX_EXPANSION: u64 = 1100;

/// Decoded 8-bit pixels, row-major from the image's top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Pixels {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Bytes per pixel: 1 (gray), 3 (RGB) or 4 (RGBA, also gray+alpha expanded).
    pub channels: u8,
    /// Whether the last channel is an alpha channel.
    pub has_alpha: bool,
    /// `width * height * channels` bytes.
    pub data: Vec<u8>,
}

fn check_size(path: &Path, width: u64, height: u64) -> Result<(), MapError> {
    if width == 0 || height == 0 || width.saturating_mul(height) > MAX_MAP_CELLS {
        return Err(MapError::BadSize { path: path.to_path_buf(), width, height, max: MAX_MAP_CELLS });
    }
    Ok(())
}

/// Reads an image file by its content (PGM magic `P5`/`P2`, or PNG signature).
pub fn decode_image(path: &Path) -> Result<Pixels, MapError> {
    let bytes = crate::files::read_limited(path, MAX_IMAGE_FILE_BYTES)?;
    decode_image_bytes(path, &bytes)
}

/// Decodes an image file's bytes by their content (PGM magic `P5`/`P2`, or PNG signature);
/// `path` only names the file in errors.
pub fn decode_image_bytes(path: &Path, bytes: &[u8]) -> Result<Pixels, MapError> {
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        decode_pgm(path, bytes)
    } else if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        decode_png(path, bytes)
    } else {
        Err(MapError::Image { path: path.to_path_buf(), reason: "not a PGM (P5/P2) or PNG file".into() })
    }
}

struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Tokens<'_> {
    /// The next whitespace-separated token, skipping `#` comments.
    fn next(&mut self) -> Option<&[u8]> {
        loop {
            while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.pos < self.bytes.len() && self.bytes[self.pos] == b'#' {
                while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            break;
        }
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() && self.bytes[self.pos] != b'#'
        {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.bytes[start..self.pos])
    }

    fn number(&mut self, path: &Path, what: &str) -> Result<u64, MapError> {
        let tok = self.next().ok_or_else(|| MapError::Image {
            path: path.to_path_buf(),
            reason: format!("PGM header ends before its {what}"),
        })?;
        std::str::from_utf8(tok).ok().and_then(|s| s.parse::<u64>().ok()).ok_or_else(|| MapError::Image {
            path: path.to_path_buf(),
            reason: format!("PGM {what} {:?} is not a number", String::from_utf8_lossy(tok)),
        })
    }
}

fn decode_pgm(path: &Path, bytes: &[u8]) -> Result<Pixels, MapError> {
    let ascii = bytes[1] == b'2';
    let mut t = Tokens { bytes, pos: 2 };
    let width = t.number(path, "width")?;
    let height = t.number(path, "height")?;
    let maxval = t.number(path, "maximum value")?;
    if maxval > 255 {
        return Err(MapError::SixteenBit { path: path.to_path_buf() });
    }
    if maxval == 0 {
        return Err(MapError::Image { path: path.to_path_buf(), reason: "PGM maximum value is 0".into() });
    }
    check_size(path, width, height)?;
    let n = (width * height) as usize;
    let scale = |v: u64| {
        if maxval == 255 {
            v as u8
        } else {
            (v * 255 / maxval) as u8
        }
    };
    let data = if ascii {
        // Each pixel takes at least two bytes of text ("0 "): what the header claims beyond
        // that is not reserved before it is read.
        let mut data = Vec::with_capacity(n.min(bytes.len() / 2 + 1));
        for i in 0..n {
            let v = match t.next() {
                Some(tok) => std::str::from_utf8(tok).ok().and_then(|s| s.parse::<u64>().ok()).ok_or_else(|| {
                    MapError::Image { path: path.to_path_buf(), reason: format!("pixel {i} is not a number") }
                })?,
                None => return Err(MapError::Truncated { path: path.to_path_buf(), expected: n, found: i }),
            };
            if v > maxval {
                return Err(MapError::Image {
                    path: path.to_path_buf(),
                    reason: format!("pixel {i} value {v} exceeds the maximum value {maxval}"),
                });
            }
            data.push(scale(v));
        }
        data
    } else {
        // Exactly one whitespace byte separates the header from binary data.
        let start = t.pos + 1;
        let found = bytes.len().saturating_sub(start);
        if found < n {
            return Err(MapError::Truncated { path: path.to_path_buf(), expected: n, found });
        }
        let raw = &bytes[start..start + n];
        if maxval == 255 {
            raw.to_vec()
        } else {
            raw.iter().map(|&v| scale(v.min(maxval as u8) as u64)).collect()
        }
    };
    Ok(Pixels { width: width as u32, height: height as u32, channels: 1, has_alpha: false, data })
}

fn decode_png(path: &Path, bytes: &[u8]) -> Result<Pixels, MapError> {
    use image::{ColorType, ImageDecoder};
    let bad = |e: image::ImageError| MapError::Image { path: path.to_path_buf(), reason: e.to_string() };
    let mut decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(bytes)).map_err(bad)?;
    let (width, height) = decoder.dimensions();
    check_size(path, width as u64, height as u64)?;
    if decoder.total_bytes() > PNG_MAX_EXPANSION.saturating_mul(bytes.len() as u64) {
        return Err(MapError::Truncated {
            path: path.to_path_buf(),
            expected: decoder.total_bytes() as usize,
            found: bytes.len(),
        });
    }
    let color = decoder.color_type();
    let (channels, has_alpha) = match color {
        ColorType::L8 => (1, false),
        ColorType::La8 => (2, true),
        ColorType::Rgb8 => (3, false),
        ColorType::Rgba8 => (4, true),
        ColorType::L16 | ColorType::La16 | ColorType::Rgb16 | ColorType::Rgba16 => {
            return Err(MapError::SixteenBit { path: path.to_path_buf() })
        }
        other => {
            return Err(MapError::Image {
                path: path.to_path_buf(),
                reason: format!("unsupported PNG colour type {other:?}"),
            })
        }
    };
    // The image's own buffer (its size checked above) and what the decoder needs beside it
    // (rows, ancillary chunks), no more: a small file cannot make the decoder allocate without
    // bound.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(decoder.total_bytes().saturating_add(PNG_DECODER_MARGIN));
    decoder.set_limits(limits).map_err(bad)?;
    let mut data = vec![0u8; decoder.total_bytes() as usize];
    decoder.read_image(&mut data).map_err(bad)?;
    if channels == 2 {
        // SDL_image expands gray+alpha to RGBA (png_set_gray_to_rgb); map_server sees four channels.
        let rgba = data.chunks_exact(2).flat_map(|ga| [ga[0], ga[0], ga[0], ga[1]]).collect();
        return Ok(Pixels { width, height, channels: 4, has_alpha: true, data: rgba });
    }
    Ok(Pixels { width, height, channels, has_alpha, data })
}
