//! Region embeddings at the network's own scale: each box is cut from the full-resolution image
//! with a context margin (a square `context` times the box's longer side, shifted inside the
//! image), resized to the encoder's input (224 × 224 for EfficientNet-Lite0, the size it was
//! trained at), passed through the backbone, and the last feature map is average-pooled over the
//! box's part of the crop. A 30-pixel mug then spans about five feature cells instead of a fraction
//! of one. Knowledge built with [`CropEncoder`] embeds its annotated boxes the same way, so
//! prototypes and queries share one space; [`super::Matcher`] refuses knowledge of another encoder.

use super::encoder::{normalise, BoxPx, CnnEncoder, EncoderInfo, ImageFeatures, MackError, RegionEncoder};
use crate::vision::efficientnet::{preprocess, EfficientNetLite0, FEATURE_DIM};
use image::RgbImage;
use std::path::Path;

/// EfficientNet-Lite0 on one crop per box.
pub struct CropEncoder {
    net: EfficientNetLite0,
    input: u32,
    context: f32,
    /// For [`RegionEncoder::encode`] (the whole image, as [`CnnEncoder`] does): used by
    /// [`super::Matcher::zoom`].
    long_side: u32,
}

impl CropEncoder {
    /// Default input side (the network's training size).
    pub const DEFAULT_INPUT: u32 = 224;
    /// Default context: the crop's side over the box's longer side.
    pub const DEFAULT_CONTEXT: f32 = 1.5;

    /// Loads the weights.
    pub fn load(weights: &Path, input: u32, context: f32) -> Result<Self, MackError> {
        if !(context.is_finite() && context >= 1.0) || input < 32 {
            return Err(MackError::Knowledge(format!(
                "crop encoder: context {context} must be ≥ 1 and input {input} ≥ 32 pixels"
            )));
        }
        Ok(Self {
            net: EfficientNetLite0::load(weights)?,
            input: input / 32 * 32,
            context,
            long_side: CnnEncoder::DEFAULT_LONG_SIDE,
        })
    }

    /// The crop rectangle `[x0, y0, x1, y1]` (pixels) of a box in a `w × h` image: a square
    /// `context ×` the box's longer side (at least 16 pixels) centred on the box, shifted inside the
    /// image; clipped to the image where it is larger. `None` for a box that is not finite, has no
    /// area or lies off the image.
    pub fn crop_rect(&self, w: u32, h: u32, b: BoxPx) -> Option<[u32; 4]> {
        let (wf, hf) = (w as f32, h as f32);
        if !b.iter().all(|v| v.is_finite()) || b[2] <= b[0] || b[3] <= b[1] || b[2] <= 0.0 || b[3] <= 0.0 {
            return None;
        }
        if b[0] >= wf || b[1] >= hf || w < 8 || h < 8 {
            return None;
        }
        let side = ((b[2] - b[0]).max(b[3] - b[1]) * self.context).max(16.0);
        let (cx, cy) = (0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
        let place = |c: f32, len: f32| -> (f32, f32) {
            if side >= len {
                (0.0, len)
            } else {
                let x0 = (c - 0.5 * side).clamp(0.0, len - side);
                (x0, x0 + side)
            }
        };
        let (x0, x1) = place(cx, wf);
        let (y0, y1) = place(cy, hf);
        let r = [x0.floor() as u32, y0.floor() as u32, (x1.ceil() as u32).min(w), (y1.ceil() as u32).min(h)];
        (r[2] >= r[0] + 8 && r[3] >= r[1] + 8).then_some(r)
    }
}

impl RegionEncoder for CropEncoder {
    fn info(&self) -> EncoderInfo {
        EncoderInfo {
            name: "efficientnet-lite0/crop-avg".into(),
            version: format!(
                "v1 weights {:016x} input {} context {}",
                self.net.fingerprint(),
                self.input,
                self.context
            ),
            dim: FEATURE_DIM,
        }
    }

    fn encode(&self, img: &RgbImage) -> Result<ImageFeatures, MackError> {
        if img.width() < 8 || img.height() < 8 {
            return Err(MackError::BadImage {
                what: format!("of {}×{} pixels (too small)", img.width(), img.height()),
            });
        }
        let s = self.long_side as f32 / img.width().max(img.height()) as f32;
        let r = |v: u32| (((v as f32 * s) / 32.0).round().max(1.0) as u32) * 32;
        let f = self.net.features_of_input(&preprocess(img, r(img.width()), r(img.height())));
        if f.data.iter().any(|v| !v.is_finite()) {
            return Err(MackError::NonFinite("backbone output".into()));
        }
        Ok(ImageFeatures::new(&f, img.width(), img.height()))
    }

    fn embed(&self, img: &RgbImage, boxes: &[BoxPx]) -> Result<Vec<Vec<f32>>, MackError> {
        boxes
            .iter()
            .map(|&b| {
                let mut v = self.embed_mean(img, b)?;
                normalise(&mut v)?;
                Ok(v)
            })
            .collect()
    }

    fn embed_mean(&self, img: &RgbImage, b: BoxPx) -> Result<Vec<f32>, MackError> {
        let r = self.crop_rect(img.width(), img.height(), b).ok_or(MackError::BadBox(b))?;
        let crop = image::imageops::crop_imm(img, r[0], r[1], r[2] - r[0], r[3] - r[1]).to_image();
        let f = self.net.features_of_input(&preprocess(&crop, self.input, self.input));
        if f.data.iter().any(|v| !v.is_finite()) {
            return Err(MackError::NonFinite("backbone output".into()));
        }
        let feats = ImageFeatures::new(&f, crop.width(), crop.height());
        let (ox, oy) = (r[0] as f32, r[1] as f32);
        feats.region_mean([
            (b[0] - ox).max(0.0),
            (b[1] - oy).max(0.0),
            (b[2] - ox).min(crop.width() as f32),
            (b[3] - oy).min(crop.height() as f32),
        ])
    }

    fn crops_boxes(&self) -> bool {
        true
    }

    // No class distribution: look-alikes are told apart by the cosine in the crop space itself
    // (the ImageNet head put the office's mug nearer the knowledge's jug than its cups).
}

#[cfg(test)]
mod tests {
    use super::*;

    fn enc() -> Option<CropEncoder> {
        let w = crate::vision::default_weights();
        w.is_file().then(|| CropEncoder::load(&w, 224, 1.5).unwrap())
    }

    #[test]
    fn crops_hold_the_box_with_context_and_stay_inside_the_image() {
        let Some(e) = enc() else { return };
        let r = e.crop_rect(640, 480, [300.0, 200.0, 340.0, 230.0]).unwrap();
        assert_eq!((r[2] - r[0], r[3] - r[1]), (60, 60));
        assert!(r[0] <= 300 && r[2] >= 340 && r[1] <= 200 && r[3] >= 230);
        let r = e.crop_rect(640, 480, [0.0, 0.0, 30.0, 30.0]).unwrap();
        assert_eq!(r[..2], [0, 0]);
        let r = e.crop_rect(640, 480, [0.0, 0.0, 640.0, 480.0]).unwrap();
        assert_eq!(r, [0, 0, 640, 480]);
        assert!(e.crop_rect(640, 480, [700.0, 0.0, 720.0, 30.0]).is_none());
        assert!(e.crop_rect(640, 480, [f32::NAN, 0.0, 20.0, 30.0]).is_none());
        let img = RgbImage::from_pixel(64, 48, image::Rgb([120, 90, 60]));
        assert!(matches!(e.embed(&img, &[[10.0, 10.0, 10.0, 20.0]]), Err(MackError::BadBox(_))));
        let v = e.embed(&img, &[[10.0, 10.0, 30.0, 30.0]]).unwrap();
        assert_eq!(v[0].len(), FEATURE_DIM);
        assert!((v[0].iter().map(|x| x * x).sum::<f32>() - 1.0).abs() < 1e-3);
    }
}
