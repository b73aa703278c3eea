//! RGB-D camera input for the fetch mission: `sensor_msgs/Image` + `CameraInfo` → the colour
//! image, the depth image in metres and pinhole intrinsics, and the camera mounts from tf, with a
//! typed error for everything a real camera driver can get wrong (encoding, size, stale data).
//!
//! Supported encodings: colour `rgb8` / `bgr8`; depth `16UC1` (millimetres, 0 = no reading) and
//! `32FC1` (metres, NaN / 0 = no reading), either byte order (`is_bigendian`). Images are in their
//! optical frame (REP 103: `z` forward, `x` right, `y` down), as camera drivers publish them.

use super::msgs::sensor_msgs as sm;
use crate::perception::projection::{optical_to_body, CameraIntrinsics, CameraMount, DepthImage};
use image::RgbImage;
use nalgebra::{Isometry3, UnitQuaternion};

/// Why a camera image cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CameraError {
    /// Nothing has arrived on a topic.
    #[error("no {what} received on {topic}")]
    Missing {
        /// `colour image`, `depth image`, `colour camera info`, `depth camera info`.
        what: &'static str,
        /// The topic.
        topic: String,
    },
    /// An encoding ferrobase does not read.
    #[error("{topic}: encoding '{encoding}' is not supported ({supported})")]
    Encoding {
        /// The topic.
        topic: String,
        /// The image's encoding.
        encoding: String,
        /// What is.
        supported: &'static str,
    },
    /// Width, height, step and data length disagree, or the image and its CameraInfo do.
    #[error("{topic}: {what}")]
    Size {
        /// The topic.
        topic: String,
        /// What disagrees.
        what: String,
    },
    /// The newest image is older than allowed.
    #[error("{topic}: the newest image is {age_s:.2} s old (limit {max_s:.2} s)")]
    Stale {
        /// The topic.
        topic: String,
        /// Its age, seconds.
        age_s: f64,
        /// The limit, seconds.
        max_s: f64,
    },
    /// The CameraInfo's K is not a usable pinhole.
    #[error("{topic}: camera matrix K {k:?} is not a pinhole with positive focal lengths")]
    Intrinsics {
        /// The camera info topic.
        topic: String,
        /// Its K.
        k: [f64; 9],
    },
    /// No transform from the robot base to the camera frame.
    #[error("no transform {base} → {frame}: {reason}")]
    Tf {
        /// The base frame.
        base: String,
        /// The image frame.
        frame: String,
        /// tf's words.
        reason: String,
    },
}

fn size(topic: &str, what: String) -> CameraError {
    CameraError::Size { topic: topic.into(), what }
}

/// Checks `height × step` against the data and `step` against `width × bytes per pixel`.
fn check_layout(img: &sm::Image, topic: &str, bpp: usize) -> Result<(), CameraError> {
    let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
    if w == 0 || h == 0 {
        return Err(size(topic, format!("empty {w}x{h} image")));
    }
    if step < w * bpp {
        return Err(size(topic, format!("step {step} < width {w} × {bpp} bytes")));
    }
    if img.data.len() < (h - 1) * step + w * bpp {
        return Err(size(topic, format!("{} data bytes for {h} rows of step {step}", img.data.len())));
    }
    Ok(())
}

/// A colour image (`rgb8` or `bgr8`) as RGB.
pub fn color_image(img: &sm::Image, topic: &str) -> Result<RgbImage, CameraError> {
    let swap = match img.encoding.as_str() {
        "rgb8" => false,
        "bgr8" => true,
        other => {
            return Err(CameraError::Encoding { topic: topic.into(), encoding: other.into(), supported: "rgb8, bgr8" })
        }
    };
    check_layout(img, topic, 3)?;
    let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
    let mut out = Vec::with_capacity(w * h * 3);
    for r in 0..h {
        let row = &img.data[r * step..r * step + w * 3];
        if swap {
            for p in row.chunks_exact(3) {
                out.extend_from_slice(&[p[2], p[1], p[0]]);
            }
        } else {
            out.extend_from_slice(row);
        }
    }
    RgbImage::from_raw(img.width, img.height, out).ok_or_else(|| size(topic, "pixel buffer".into()))
}

/// A depth image (`16UC1` millimetres or `32FC1` metres) in metres.
pub fn depth_image(img: &sm::Image, topic: &str) -> Result<DepthImage, CameraError> {
    let bpp = match img.encoding.as_str() {
        "16UC1" | "mono16" => 2,
        "32FC1" => 4,
        other => {
            return Err(CameraError::Encoding {
                topic: topic.into(),
                encoding: other.into(),
                supported: "16UC1 (mm), 32FC1 (m)",
            })
        }
    };
    check_layout(img, topic, bpp)?;
    let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
    let big = img.is_bigendian != 0;
    let mut data = Vec::with_capacity(w * h);
    for r in 0..h {
        let row = &img.data[r * step..r * step + w * bpp];
        for p in row.chunks_exact(bpp) {
            let m = if bpp == 2 {
                let v = if big { u16::from_be_bytes([p[0], p[1]]) } else { u16::from_le_bytes([p[0], p[1]]) };
                if v == 0 {
                    f32::NAN
                } else {
                    f32::from(v) * 1e-3
                }
            } else {
                let b = [p[0], p[1], p[2], p[3]];
                if big {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                }
            };
            data.push(m);
        }
    }
    Ok(DepthImage { width: w, height: h, data })
}

/// Pinhole intrinsics from a CameraInfo (K), checked against the image it describes.
pub fn intrinsics(
    info: &sm::CameraInfo,
    topic: &str,
    width: u32,
    height: u32,
) -> Result<CameraIntrinsics, CameraError> {
    if info.width != width || info.height != height {
        return Err(size(
            topic,
            format!("camera info is for {}x{} but the image is {width}x{height}", info.width, info.height),
        ));
    }
    let k = info.k;
    let (fx, fy, cx, cy) = (k[0], k[4], k[2], k[5]);
    if !(fx.is_finite() && fy.is_finite() && cx.is_finite() && cy.is_finite() && fx > 0.0 && fy > 0.0) {
        return Err(CameraError::Intrinsics { topic: topic.into(), k });
    }
    Ok(CameraIntrinsics { fx, fy, cx, cy, width: width as usize, height: height as usize })
}

/// The [`CameraMount`] whose `base_from_optical` is `base_from_optical` (the tf transform base →
/// optical frame): the body rotation is `R · R_opt⁻¹`, as roll, pitch, yaw.
pub fn mount_from_tf(base_from_optical: &Isometry3<f64>) -> CameraMount {
    let body = base_from_optical.rotation * UnitQuaternion::from_rotation_matrix(&optical_to_body()).inverse();
    let (roll, pitch, yaw) = body.euler_angles();
    let t = base_from_optical.translation.vector;
    CameraMount { x: t.x, y: t.y, z: t.z, yaw, pitch, roll }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(encoding: &str, w: u32, h: u32, bpp: u32, data: Vec<u8>) -> sm::Image {
        sm::Image { encoding: encoding.into(), width: w, height: h, step: w * bpp, data, ..Default::default() }
    }

    #[test]
    fn colour_encodings_and_bad_ones() {
        let bgr = image("bgr8", 2, 1, 3, vec![1, 2, 3, 4, 5, 6]);
        assert_eq!(color_image(&bgr, "c").unwrap().into_raw(), vec![3, 2, 1, 6, 5, 4]);
        let rgb = image("rgb8", 2, 1, 3, vec![1, 2, 3, 4, 5, 6]);
        assert_eq!(color_image(&rgb, "c").unwrap().into_raw(), vec![1, 2, 3, 4, 5, 6]);
        let e = color_image(&image("yuv422", 2, 1, 2, vec![0; 4]), "/cam").unwrap_err();
        assert!(e.to_string().contains("yuv422") && e.to_string().contains("/cam"), "{e}");
        let e = color_image(&image("rgb8", 2, 2, 3, vec![0; 6]), "c").unwrap_err();
        assert!(matches!(e, CameraError::Size { .. }), "{e}");
    }

    #[test]
    fn depth_in_millimetres_and_metres() {
        let mm = image("16UC1", 2, 1, 2, [1500u16.to_le_bytes(), 0u16.to_le_bytes()].concat());
        let d = depth_image(&mm, "d").unwrap();
        assert!((d.get(0, 0).unwrap() - 1.5).abs() < 1e-6);
        assert_eq!(d.get(1, 0), None);
        let m = image("32FC1", 1, 1, 4, 2.25f32.to_le_bytes().to_vec());
        assert_eq!(depth_image(&m, "d").unwrap().get(0, 0), Some(2.25));
        let mut be = image("32FC1", 1, 1, 4, 2.25f32.to_be_bytes().to_vec());
        be.is_bigendian = 1;
        assert_eq!(depth_image(&be, "d").unwrap().get(0, 0), Some(2.25));
        assert!(matches!(depth_image(&image("8UC1", 1, 1, 1, vec![0]), "d"), Err(CameraError::Encoding { .. })));
    }

    #[test]
    fn intrinsics_must_fit_the_image() {
        let info = sm::CameraInfo {
            width: 4,
            height: 3,
            k: [100.0, 0.0, 1.5, 0.0, 100.0, 1.0, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        let k = intrinsics(&info, "i", 4, 3).unwrap();
        assert_eq!((k.fx, k.cx, k.cy, k.width), (100.0, 1.5, 1.0, 4));
        assert!(matches!(intrinsics(&info, "i", 8, 6), Err(CameraError::Size { .. })));
        let zero = sm::CameraInfo { width: 4, height: 3, ..Default::default() };
        assert!(matches!(intrinsics(&zero, "i", 4, 3), Err(CameraError::Intrinsics { .. })));
    }

    #[test]
    fn a_tilted_optical_frame_gives_the_mount_back() {
        let m = CameraMount { x: 0.1, y: -0.02, z: 0.5, yaw: 0.2, pitch: 0.3, roll: 0.0 };
        let back = mount_from_tf(&m.base_from_optical());
        for (a, b) in [(m.x, back.x), (m.y, back.y), (m.z, back.z), (m.yaw, back.yaw), (m.pitch, back.pitch)] {
            assert!((a - b).abs() < 1e-9, "{m:?} vs {back:?}");
        }
        assert!(back.roll.abs() < 1e-9);
    }
}
