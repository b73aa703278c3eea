//! Target projection from depth (Yuan et al. §3.4, eq. 5–11, Fig. 3): a colour-image box of a
//! matched object → the depth pixels that register into it → a robust (median) depth → a 3-D
//! point in the depth camera's optical frame (pinhole back-projection, eq. 6–8) → the robot base
//! frame (camera mount, incl. height and tilt) → the map frame (robot pose; the planar rotation
//! of eq. 9–11 generalised to a full rigid transform).
//!
//! Conventions:
//! * Pixel coordinates `(u, v)`: `u` right, `v` down, pixel `(i, j)` has its centre at
//!   `(i, j)` (OpenCV / ROS `CameraInfo` convention), so a centred principal point is
//!   `((w − 1)/2, (h − 1)/2)`. Boxes `[x0, y0, x1, y1]` are in the same continuous coordinates.
//! * Camera optical frame: `z` forward, `x` right, `y` down (REP-103 `*_optical_frame`).
//! * Robot base frame: `x` forward, `y` left, `z` up; map frame: `z` up, pose `(x, y, yaw)`.
//! * Depth is the optical-frame `z` of the surface point (what Kinect v2 / `16UC1` reports), not
//!   the range along the ray.
//!
//! Registration direction: every valid depth pixel is back-projected with its *own* depth,
//! moved into the colour camera with the depth→colour extrinsic, and projected with the colour
//! intrinsics; the depth pixels that land inside the colour box are the object's samples. The
//! opposite direction (colour pixel → depth pixel) would need the depth at the colour pixel,
//! which is exactly what is unknown.
//!
//! Back-projection choice: the point back-projected is (median `u`, median `v`) of the kept
//! depth pixels, in the depth image, at the median kept depth — not the colour box centre's ray.
//! Reasons: (1) the depth value is a depth-camera `z`, so back-projecting it through a
//! depth-camera pixel keeps everything in one frame (the colour-box centre's ray is a colour
//! camera ray; putting a depth-camera `z` on it mixes frames and errs by the baseline
//! parallax); (2) detector boxes are loose and not centred on the object (partial occlusion,
//! clipping at the image border), while the kept pixels are where the object's surface was
//! actually measured; (3) medians of `u`, `v` ignore the background slivers in the box corners
//! and holes in the depth map just as the median depth ignores outlier depths.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Why a target could not be projected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProjectionError {
    /// The box has zero or negative width or height (or is inverted).
    #[error("empty colour box {bbox:?}")]
    EmptyBox {
        /// The box given.
        bbox: [f64; 4],
    },
    /// The box does not overlap the colour image.
    #[error("colour box {bbox:?} lies outside the {width}x{height} colour image")]
    BoxOutsideImage {
        /// The box given.
        bbox: [f64; 4],
        /// Colour image width.
        width: usize,
        /// Colour image height.
        height: usize,
    },
    /// An input that must be finite was NaN or infinite.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// Intrinsics with a non-positive focal length or zero image size.
    #[error("invalid {which} camera intrinsics")]
    InvalidIntrinsics {
        /// `"depth"` or `"colour"`.
        which: &'static str,
    },
    /// The depth image's size disagrees with the depth intrinsics, or its data length with
    /// its size.
    #[error("depth image {width}x{height} ({len} values) does not match {expected_width}x{expected_height}")]
    DepthSizeMismatch {
        /// Depth image width.
        width: usize,
        /// Depth image height.
        height: usize,
        /// Number of values in the depth data.
        len: usize,
        /// Expected width.
        expected_width: usize,
        /// Expected height.
        expected_height: usize,
    },
    /// The configuration is inconsistent (range not `0 ≤ min < max`, fraction outside `[0, 1]`).
    #[error("invalid projection config: {reason}")]
    InvalidConfig {
        /// What is wrong.
        reason: &'static str,
    },
    /// Too few depth pixels with an in-range reading registered into the box (transparent or
    /// black objects, objects out of the sensor range).
    #[error("too few valid depth pixels in the box: {valid} < {needed}")]
    TooFewDepthPixels {
        /// Depth pixels in the box with an in-range reading.
        valid: usize,
        /// How many were needed.
        needed: usize,
    },
}

/// Pinhole intrinsics (no distortion), pixel centres at integer coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraIntrinsics {
    /// Focal length in pixels along `u`.
    pub fx: f64,
    /// Focal length in pixels along `v`.
    pub fy: f64,
    /// Principal point `u`.
    pub cx: f64,
    /// Principal point `v`.
    pub cy: f64,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
}

impl CameraIntrinsics {
    /// Intrinsics of a `width`×`height` image with the given full horizontal and vertical fields
    /// of view (degrees), principal point at the image centre:
    /// `fx = (w/2) / tan(hfov/2)`, `fy = (h/2) / tan(vfov/2)`.
    pub fn from_fov(width: usize, height: usize, hfov_deg: f64, vfov_deg: f64) -> Self {
        let (w, h) = (width as f64, height as f64);
        Self {
            fx: 0.5 * w / (0.5 * hfov_deg.to_radians()).tan(),
            fy: 0.5 * h / (0.5 * vfov_deg.to_radians()).tan(),
            cx: 0.5 * (w - 1.0),
            cy: 0.5 * (h - 1.0),
            width,
            height,
        }
    }

    /// Kinect v2 colour camera at `width`×`height` with the paper's 70°×60° field of view
    /// (Table 1). At 1920×1080 this gives non-square pixels (`fx ≈ 1371`, `fy ≈ 935`), as the
    /// FOV figure is nominal; use calibrated intrinsics on a real sensor.
    pub fn kinect_v2_color(width: usize, height: usize) -> Self {
        Self::from_fov(width, height, 70.0, 60.0)
    }

    /// Kinect v2 depth (IR) camera: 512×424, 70.6°×60° (`fx ≈ 362`, `fy ≈ 367`).
    pub fn kinect_v2_depth() -> Self {
        Self::from_fov(512, 424, 70.6, 60.0)
    }

    /// Pinhole back-projection (eq. 6–8): pixel `(u, v)` at optical-frame depth `depth` →
    /// `((u − cx)·depth/fx, (v − cy)·depth/fy, depth)` in the optical frame.
    pub fn back_project(&self, u: f64, v: f64, depth: f64) -> Point3<f64> {
        Point3::new((u - self.cx) * depth / self.fx, (v - self.cy) * depth / self.fy, depth)
    }

    /// Pinhole projection of an optical-frame point; `None` if it is not in front of the camera.
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        if p.z > 0.0 && p.z.is_finite() {
            Some((self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
        } else {
            None
        }
    }

    fn is_valid(&self) -> bool {
        self.fx.is_finite()
            && self.fy.is_finite()
            && self.cx.is_finite()
            && self.cy.is_finite()
            && self.fx > 0.0
            && self.fy > 0.0
            && self.width > 0
            && self.height > 0
    }

    fn check(&self, which: &'static str) -> Result<(), ProjectionError> {
        if self.is_valid() {
            Ok(())
        } else {
            Err(ProjectionError::InvalidIntrinsics { which })
        }
    }
}

/// Rotation taking optical-frame vectors (`z` forward, `x` right, `y` down) to body-frame
/// vectors (`x` forward, `y` left, `z` up) of an unrotated camera: optical `x` → body `−y`,
/// optical `y` → body `−z`, optical `z` → body `x` (the columns below).
pub fn optical_to_body() -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ))
}

/// Pose of a camera on the robot base (base frame: `x` forward, `y` left, `z` up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CameraMount {
    /// Forward offset of the optical centre from the base origin, metres.
    pub x: f64,
    /// Left offset, metres.
    pub y: f64,
    /// Height of the optical centre above the base origin (the floor), metres.
    pub z: f64,
    /// Pan about base `z`, radians, positive = turned left.
    pub yaw: f64,
    /// Tilt about the (yawed) `y` axis, radians, positive = looking down.
    pub pitch: f64,
    /// Roll about the camera's forward axis, radians.
    pub roll: f64,
}

impl CameraMount {
    /// Transform taking camera optical-frame points to base-frame points:
    /// `t + Rz(yaw)·Ry(pitch)·Rx(roll)·R_opt`, with `R_opt` = [`optical_to_body`]. With the
    /// right-handed `Ry`, a positive pitch turns the forward axis towards `−z` (down).
    pub fn base_from_optical(&self) -> Isometry3<f64> {
        let body = Rotation3::from_euler_angles(self.roll, self.pitch, self.yaw);
        let rot = body * optical_to_body();
        Isometry3::from_parts(Translation3::new(self.x, self.y, self.z), UnitQuaternion::from_rotation_matrix(&rot))
    }

    pub(crate) fn is_finite(&self) -> bool {
        [self.x, self.y, self.z, self.yaw, self.pitch, self.roll].iter().all(|v| v.is_finite())
    }
}

/// Transform taking robot base-frame points to map-frame points for a planar pose
/// `(x, y, yaw)` (eq. 9–11: `X = x + cos·X_b − sin·Y_b`, `Y = y + sin·X_b + cos·Y_b`, `Z = Z_b`).
pub fn map_from_base(pose: (f64, f64, f64)) -> Isometry3<f64> {
    Isometry3::new(Vector3::new(pose.0, pose.1, 0.0), Vector3::z() * pose.2)
}

/// A depth image in metres, row-major; NaN, ±∞, 0 or negative = no reading.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width·height` depths in metres, row-major.
    pub data: Vec<f32>,
}

impl DepthImage {
    /// From a `16UC1` image in millimetres (0 = no reading). Errors if `data.len()` is not
    /// `width·height`.
    pub fn from_u16_mm(width: usize, height: usize, data: &[u16]) -> Result<Self, ProjectionError> {
        if width.checked_mul(height) != Some(data.len()) {
            return Err(ProjectionError::DepthSizeMismatch {
                width,
                height,
                len: data.len(),
                expected_width: width,
                expected_height: height,
            });
        }
        let data = data.iter().map(|&mm| if mm == 0 { f32::NAN } else { f32::from(mm) * 1e-3 }).collect();
        Ok(Self { width, height, data })
    }

    /// The reading at `(u, v)` in metres, `None` if out of the image or no reading.
    pub fn get(&self, u: usize, v: usize) -> Option<f64> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let d = *self.data.get(v * self.width + u)?;
        (d.is_finite() && d > 0.0).then_some(f64::from(d))
    }
}

/// One depth pixel registered into the colour image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthSample {
    /// Depth-image column.
    pub u: usize,
    /// Depth-image row.
    pub v: usize,
    /// Depth (optical `z`) in metres.
    pub depth: f64,
}

/// A depth sample and where it lands in the colour image (pixels).
pub type RegisteredSample = (DepthSample, (f64, f64));

/// Registration of a separate depth camera to a colour camera (Kinect v2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthToColor {
    /// Depth camera intrinsics.
    pub depth: CameraIntrinsics,
    /// Colour camera intrinsics.
    pub color: CameraIntrinsics,
    /// Transform taking depth optical-frame points to colour optical-frame points.
    pub color_from_depth: Isometry3<f64>,
}

impl DepthToColor {
    /// Registration from the two intrinsics and the depth→colour extrinsic.
    pub fn new(depth: CameraIntrinsics, color: CameraIntrinsics, color_from_depth: Isometry3<f64>) -> Self {
        Self { depth, color, color_from_depth }
    }

    /// Every depth pixel with a reading, back-projected at its own depth, moved into the colour
    /// camera and projected: those landing in `bbox` (half-open `[x0, x1) × [y0, y1)` colour
    /// pixels). No z-buffering: a background pixel hidden from the colour camera can still land
    /// in the box; the caller's range filter and median deal with such stragglers.
    pub fn samples_in_box(&self, depth: &DepthImage, bbox: [f64; 4]) -> Result<Vec<DepthSample>, ProjectionError> {
        Ok(self.registered_in_box(depth, bbox)?.into_iter().map(|(s, _)| s).collect())
    }

    /// [`DepthToColor::samples_in_box`] with each sample's colour-image position.
    pub fn registered_in_box(
        &self,
        depth: &DepthImage,
        bbox: [f64; 4],
    ) -> Result<Vec<RegisteredSample>, ProjectionError> {
        self.depth.check("depth")?;
        self.color.check("colour")?;
        check_depth_size(depth, &self.depth)?;
        check_isometry(&self.color_from_depth)?;
        let bbox = clip_box(bbox, &self.color)?;
        let mut out = Vec::new();
        for v in 0..depth.height {
            for u in 0..depth.width {
                let Some(d) = depth.get(u, v) else { continue };
                let p_d = self.depth.back_project(u as f64, v as f64, d);
                let p_c = self.color_from_depth * p_d;
                if let Some((x, y)) = self.color.project(&p_c) {
                    if x >= bbox[0] && x < bbox[2] && y >= bbox[1] && y < bbox[3] {
                        out.push((DepthSample { u, v, depth: d }, (x, y)));
                    }
                }
            }
        }
        Ok(out)
    }

    /// Approximate number of depth pixels covering a colour box: its area scaled by the ratio of
    /// pixel densities per unit solid angle, `(fx_d·fy_d)/(fx_c·fy_c)` (exact for coincident
    /// optical centres near the optical axis). The box is clipped to the colour image first.
    pub fn expected_depth_pixels(&self, bbox: [f64; 4]) -> Result<f64, ProjectionError> {
        self.color.check("colour")?;
        self.depth.check("depth")?;
        let b = clip_box(bbox, &self.color)?;
        let area = (b[2] - b[0]) * (b[3] - b[1]);
        Ok(area * (self.depth.fx * self.depth.fy) / (self.color.fx * self.color.fy))
    }
}

/// Thresholds of [`project_target`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionConfig {
    /// Nearest usable depth, metres (Kinect v2: 0.5).
    pub min_depth: f64,
    /// Farthest usable depth, metres (Kinect v2: 4.5).
    pub max_depth: f64,
    /// Minimum number of in-range depth pixels in the box.
    pub min_valid_pixels: usize,
    /// Minimum in-range depth pixels as a fraction of the depth pixels expected to cover the
    /// box ([`DepthToColor::expected_depth_pixels`]).
    pub min_valid_fraction: f64,
}

impl Default for ProjectionConfig {
    fn default() -> Self {
        Self { min_depth: 0.5, max_depth: 4.5, min_valid_pixels: 30, min_valid_fraction: 0.05 }
    }
}

/// Where the target is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetEstimate {
    /// Target point in the map frame, metres.
    pub map_xy: (f64, f64),
    /// Height of the target point above the floor (map `z`), metres.
    pub z: f64,
    /// Median depth of the kept pixels (eq. 5), metres.
    pub depth_m: f64,
    /// Number of in-range depth pixels used.
    pub valid_pixels: usize,
}

/// Projects a colour-image box of a detected object to a map point (§3.4).
///
/// Depth pixels registered into `color_box` ([`DepthToColor::samples_in_box`]) with depths in
/// `[min_depth, max_depth]` are kept; there must be at least
/// `max(min_valid_pixels, ⌈min_valid_fraction · expected⌉)` of them. The depth is their median
/// (eq. 5, `M₀` = median); the pixel position is (median `u`, median `v`) of the kept pixels
/// whose depth is within `max(3·1.4826·MAD, 3 cm)` of that median (the object's surface, not
/// background in the box corners). That pixel is back-projected at the median depth (eq. 6–8)
/// and taken camera → base (`depth_mount`) → map (`robot_pose_in_map` = `(x, y, yaw)`).
#[allow(clippy::too_many_arguments)] // the signature mirrors the pipeline's inputs one to one
pub fn project_target(
    color_box: [f64; 4],
    depth: &DepthImage,
    depth_intr: &CameraIntrinsics,
    color_intr: &CameraIntrinsics,
    depth_to_color: &Isometry3<f64>,
    depth_mount: &CameraMount,
    robot_pose_in_map: (f64, f64, f64),
    cfg: &ProjectionConfig,
) -> Result<TargetEstimate, ProjectionError> {
    check_config(cfg)?;
    if !depth_mount.is_finite() {
        return Err(ProjectionError::NonFinite { what: "depth camera mount" });
    }
    let (px, py, pyaw) = robot_pose_in_map;
    if !(px.is_finite() && py.is_finite() && pyaw.is_finite()) {
        return Err(ProjectionError::NonFinite { what: "robot pose" });
    }
    let reg = DepthToColor::new(*depth_intr, *color_intr, *depth_to_color);
    let samples = reg.samples_in_box(depth, color_box)?;
    let expected = reg.expected_depth_pixels(color_box)?;

    let kept: Vec<DepthSample> =
        samples.into_iter().filter(|s| s.depth >= cfg.min_depth && s.depth <= cfg.max_depth).collect();
    let by_fraction = (cfg.min_valid_fraction * expected).ceil();
    let by_fraction = if by_fraction.is_finite() && by_fraction > 0.0 { by_fraction as usize } else { 0 };
    let needed = cfg.min_valid_pixels.max(by_fraction).max(1);
    if kept.len() < needed {
        return Err(ProjectionError::TooFewDepthPixels { valid: kept.len(), needed });
    }

    let mut ds: Vec<f64> = kept.iter().map(|s| s.depth).collect();
    let d = median(&mut ds);
    // Depth inliers (the object's surface) for the pixel-position median: background in the
    // box corners or seen past the object's edge would otherwise pull (median u, median v).
    let mut dev: Vec<f64> = ds.iter().map(|x| (x - d).abs()).collect();
    let band = (INLIER_MADS * MAD_TO_SIGMA * median(&mut dev)).max(MIN_INLIER_BAND_M);
    let inliers = kept.iter().filter(|s| (s.depth - d).abs() <= band);
    let (mut us, mut vs): (Vec<f64>, Vec<f64>) = inliers.map(|s| (s.u as f64, s.v as f64)).unzip();
    // Never empty: the sample at the median depth itself is within any band ≥ 0.
    let u = median(&mut us);
    let v = median(&mut vs);

    let p_cam = depth_intr.back_project(u, v, d);
    let p_map = map_from_base(robot_pose_in_map) * (depth_mount.base_from_optical() * p_cam);
    if !(p_map.x.is_finite() && p_map.y.is_finite() && p_map.z.is_finite()) {
        return Err(ProjectionError::NonFinite { what: "projected point" });
    }
    Ok(TargetEstimate { map_xy: (p_map.x, p_map.y), z: p_map.z, depth_m: d, valid_pixels: kept.len() })
}

/// Depth inliers are within this many (σ-scaled) median absolute deviations of the median depth.
const INLIER_MADS: f64 = 3.0;
/// MAD → σ for Gaussian noise.
const MAD_TO_SIGMA: f64 = 1.4826;
/// Lower bound of the inlier band, metres (sensor noise at a few metres).
const MIN_INLIER_BAND_M: f64 = 0.03;

/// Median of a non-empty slice (mean of the two middle values for even lengths); reorders it.
fn median(xs: &mut [f64]) -> f64 {
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    let mid = n / 2;
    let (lower, m, _) = xs.select_nth_unstable_by(mid, f64::total_cmp);
    let m = *m;
    if n % 2 == 1 {
        m
    } else {
        let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + m)
    }
}

pub(crate) fn check_config(cfg: &ProjectionConfig) -> Result<(), ProjectionError> {
    if !(cfg.min_depth.is_finite() && cfg.max_depth.is_finite()) {
        return Err(ProjectionError::NonFinite { what: "depth range" });
    }
    if !(cfg.min_depth >= 0.0 && cfg.min_depth < cfg.max_depth) {
        return Err(ProjectionError::InvalidConfig { reason: "depth range must satisfy 0 <= min_depth < max_depth" });
    }
    if !(0.0..=1.0).contains(&cfg.min_valid_fraction) {
        return Err(ProjectionError::InvalidConfig { reason: "min_valid_fraction must lie in [0, 1]" });
    }
    Ok(())
}

fn check_depth_size(depth: &DepthImage, intr: &CameraIntrinsics) -> Result<(), ProjectionError> {
    if depth.width != intr.width
        || depth.height != intr.height
        || depth.width.checked_mul(depth.height) != Some(depth.data.len())
    {
        return Err(ProjectionError::DepthSizeMismatch {
            width: depth.width,
            height: depth.height,
            len: depth.data.len(),
            expected_width: intr.width,
            expected_height: intr.height,
        });
    }
    Ok(())
}

fn check_isometry(iso: &Isometry3<f64>) -> Result<(), ProjectionError> {
    let t = iso.translation.vector;
    let q = iso.rotation.coords;
    if t.iter().chain(q.iter()).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ProjectionError::NonFinite { what: "depth-to-colour extrinsic" })
    }
}

/// Validates a box and clips it to the image's continuous extent `[-0.5, w-0.5] × [-0.5, h-0.5]`.
fn clip_box(bbox: [f64; 4], intr: &CameraIntrinsics) -> Result<[f64; 4], ProjectionError> {
    if bbox.iter().any(|v| !v.is_finite()) {
        return Err(ProjectionError::NonFinite { what: "colour box" });
    }
    let [x0, y0, x1, y1] = bbox;
    if x1 <= x0 || y1 <= y0 {
        return Err(ProjectionError::EmptyBox { bbox });
    }
    let (w, h) = (intr.width as f64, intr.height as f64);
    let c = [x0.max(-0.5), y0.max(-0.5), x1.min(w - 0.5), y1.min(h - 0.5)];
    if c[2] <= c[0] || c[3] <= c[1] {
        return Err(ProjectionError::BoxOutsideImage { bbox, width: intr.width, height: intr.height });
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROBOT: (f64, f64, f64) = (2.0, 3.0, 0.7);
    const HALF: f64 = 0.15; // patch half-size, metres
    const PATCH_Z: f64 = 0.30; // patch centre height
    const RANGE: f64 = 2.5; // horizontal distance camera → patch centre

    fn mount() -> CameraMount {
        CameraMount { x: 0.1, y: 0.0, z: 1.0, yaw: 0.0, pitch: 20f64.to_radians(), roll: 0.0 }
    }

    fn color_from_depth() -> Isometry3<f64> {
        // The colour camera's centre sits at (0.05, 0, 0) in the depth optical frame.
        Isometry3::translation(-0.05, 0.0, 0.0)
    }

    fn map_from_depth_cam() -> Isometry3<f64> {
        map_from_base(ROBOT) * mount().base_from_optical()
    }

    /// Patch centre in the map: `RANGE` m ahead of the camera (horizontally, along the heading
    /// plus a small bearing offset so it is not on the optical axis), at height `PATCH_Z`.
    fn patch_centre() -> Point3<f64> {
        let cam = map_from_depth_cam().translation.vector;
        let bearing = ROBOT.2 + 0.1;
        Point3::new(cam.x + RANGE * bearing.cos(), cam.y + RANGE * bearing.sin(), PATCH_Z)
    }

    /// Unit normal of the patch (horizontal, towards the camera) and its horizontal in-plane axis.
    fn patch_axes() -> (Vector3<f64>, Vector3<f64>) {
        let cam = map_from_depth_cam().translation.vector;
        let c = patch_centre();
        let n = Vector3::new(cam.x - c.x, cam.y - c.y, 0.0).normalize();
        (n, Vector3::new(-n.y, n.x, 0.0))
    }

    #[derive(Clone, Copy, PartialEq)]
    enum Hit {
        Patch(f64),
        Floor(f64),
        Nothing,
    }

    /// Ray cast through depth pixel `(u, v)`: optical-frame depth of the patch, else the floor.
    fn cast(u: usize, v: usize) -> Hit {
        let intr = CameraIntrinsics::kinect_v2_depth();
        let t = map_from_depth_cam();
        // Optical-frame ray with z = 1, so the ray parameter is the optical depth.
        let dir = t.rotation * intr.back_project(u as f64, v as f64, 1.0).coords;
        let o = t.translation.vector;
        let c = patch_centre().coords;
        let (n, a) = patch_axes();
        let denom = n.dot(&dir);
        if denom.abs() > 1e-12 {
            let s = n.dot(&(c - o)) / denom;
            if s > 0.0 {
                let h = o + dir * s - c;
                if a.dot(&h).abs() <= HALF && h.z.abs() <= HALF {
                    return Hit::Patch(s);
                }
            }
        }
        if dir.z < 0.0 {
            return Hit::Floor(-o.z / dir.z);
        }
        Hit::Nothing
    }

    /// Renders the scene; `patch` maps the true patch depth (and pixel index) to the reading.
    fn render(patch: impl Fn(f64, usize) -> f32) -> DepthImage {
        let intr = CameraIntrinsics::kinect_v2_depth();
        let mut data = Vec::with_capacity(intr.width * intr.height);
        for v in 0..intr.height {
            for u in 0..intr.width {
                data.push(match cast(u, v) {
                    Hit::Patch(s) => patch(s, v * intr.width + u),
                    Hit::Floor(s) => s as f32,
                    Hit::Nothing => f32::NAN,
                });
            }
        }
        DepthImage { width: intr.width, height: intr.height, data }
    }

    /// Deterministic pseudo-random in [0, 1) for pixel index `i` (splitmix64).
    fn rand01(i: usize, seed: u64) -> f64 {
        let mut z = (i as u64).wrapping_add(seed).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn color_intr() -> CameraIntrinsics {
        CameraIntrinsics::kinect_v2_color(1920, 1080)
    }

    /// Bounding box of the patch's corners in the colour image.
    fn color_box() -> [f64; 4] {
        color_box_with(&color_from_depth())
    }

    fn color_box_with(extr: &Isometry3<f64>) -> [f64; 4] {
        let map_from_color = map_from_depth_cam() * extr.inverse();
        let color_from_map = map_from_color.inverse();
        let c = patch_centre();
        let (_, a) = patch_axes();
        let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for (sa, sz) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            let p = c + a * (sa * HALF) + Vector3::z() * (sz * HALF);
            let (x, y) = color_intr().project(&(color_from_map * p)).unwrap();
            b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
        }
        b
    }

    fn run(depth: &DepthImage, bbox: [f64; 4]) -> Result<TargetEstimate, ProjectionError> {
        project_target(
            bbox,
            depth,
            &CameraIntrinsics::kinect_v2_depth(),
            &color_intr(),
            &color_from_depth(),
            &mount(),
            ROBOT,
            &ProjectionConfig::default(),
        )
    }

    fn assert_near_centre(est: &TargetEstimate) {
        let c = patch_centre();
        let err = ((est.map_xy.0 - c.x).powi(2) + (est.map_xy.1 - c.y).powi(2)).sqrt();
        eprintln!("xy error {err:.4} m, z error {:.4} m", est.z - c.z);
        assert!(err < 0.02, "xy error {err} m, estimate {est:?}, centre {c:?}");
        assert!((est.z - c.z).abs() < 0.03, "z {} vs {}", est.z, c.z);
    }

    #[test]
    fn intrinsics_from_fov() {
        let d = CameraIntrinsics::kinect_v2_depth();
        assert!((d.fx - 256.0 / 35.3f64.to_radians().tan()).abs() < 1e-9);
        assert!((d.fy - 212.0 / 30f64.to_radians().tan()).abs() < 1e-9);
        assert_eq!((d.cx, d.cy, d.width, d.height), (255.5, 211.5, 512, 424));
        let c = CameraIntrinsics::kinect_v2_color(1920, 1080);
        assert!((c.fx - 960.0 / 35f64.to_radians().tan()).abs() < 1e-9);
        // The image edge is at half the field of view.
        let p = c.back_project(-0.5, c.cy, 1.0);
        assert!((p.x.atan() + 35f64.to_radians()).abs() < 1e-9);
    }

    #[test]
    fn pinhole_back_projection() {
        let k = CameraIntrinsics { fx: 500.0, fy: 400.0, cx: 320.0, cy: 240.0, width: 640, height: 480 };
        let p = k.back_project(370.0, 200.0, 2.0); // 50 px right, 40 px up
        assert!((p - Point3::new(0.2, -0.2, 2.0)).norm() < 1e-12);
        let (u, v) = k.project(&p).unwrap();
        assert!((u - 370.0).abs() < 1e-9 && (v - 200.0).abs() < 1e-9);
        assert!(k.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn optical_frame_rotation() {
        let (d, h) = (2.0, 1.3);
        let m = CameraMount { z: h, ..CameraMount::default() };
        let t = m.base_from_optical();
        let ahead = t * Point3::new(0.0, 0.0, d);
        assert!((ahead - Point3::new(d, 0.0, h)).norm() < 1e-12, "{ahead:?}");
        // Optical x (right) → base −y, optical y (down) → base −z.
        let right = t * Point3::new(1.0, 0.0, 0.0);
        assert!((right - Point3::new(0.0, -1.0, h)).norm() < 1e-12, "{right:?}");
        let down = t * Point3::new(0.0, 1.0, 0.0);
        assert!((down - Point3::new(0.0, 0.0, h - 1.0)).norm() < 1e-12, "{down:?}");
        // Positive pitch looks down.
        let tilt = 20f64.to_radians();
        let tilted = CameraMount { pitch: tilt, ..m }.base_from_optical() * Point3::new(0.0, 0.0, d);
        let want = Point3::new(d * tilt.cos(), 0.0, h - d * tilt.sin());
        assert!((tilted - want).norm() < 1e-12, "{tilted:?}");
        // Yaw turns left, and the map transform applies the robot pose.
        let yawed =
            CameraMount { yaw: std::f64::consts::FRAC_PI_2, ..m }.base_from_optical() * Point3::new(0.0, 0.0, d);
        assert!((yawed - Point3::new(0.0, d, h)).norm() < 1e-12, "{yawed:?}");
        let p = map_from_base((2.0, 3.0, std::f64::consts::FRAC_PI_2)) * Point3::new(1.0, 0.0, 0.5);
        assert!((p - Point3::new(2.0, 4.0, 0.5)).norm() < 1e-12, "{p:?}");
    }

    #[test]
    fn from_u16_mm_converts_and_marks_holes() {
        let img = DepthImage::from_u16_mm(2, 1, &[0, 1500]).unwrap();
        assert_eq!(img.get(0, 0), None);
        assert!((img.get(1, 0).unwrap() - 1.5).abs() < 1e-6);
        assert_eq!(img.get(2, 0), None);
        assert!(matches!(DepthImage::from_u16_mm(2, 2, &[1, 2, 3]), Err(ProjectionError::DepthSizeMismatch { .. })));
    }

    #[test]
    fn median_odd_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }

    #[test]
    fn synthetic_scene_projects_to_patch_centre() {
        let depth = render(|s, _| s as f32);
        let bbox = color_box();
        let est = run(&depth, bbox).unwrap();
        assert_near_centre(&est);
        assert!(est.valid_pixels > 500, "{est:?}");
        // The median depth is the patch's optical depth (≈ RANGE / cos(tilt) near the centre).
        assert!((est.depth_m - 2.6).abs() < 0.2, "{est:?}");
    }

    #[test]
    fn rotated_extrinsic_is_used_for_registration() {
        // Colour camera also turned 3° about its y axis and 1° about z: a box computed with this
        // extrinsic must register correctly only when the same extrinsic is passed in.
        let extr = Isometry3::from_parts(
            Translation3::new(-0.05, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 3f64.to_radians(), 1f64.to_radians()),
        );
        let depth = render(|s, _| s as f32);
        let bbox = color_box_with(&extr);
        let est = project_target(
            bbox,
            &depth,
            &CameraIntrinsics::kinect_v2_depth(),
            &color_intr(),
            &extr,
            &mount(),
            ROBOT,
            &ProjectionConfig::default(),
        )
        .unwrap();
        assert_near_centre(&est);
    }

    #[test]
    fn holes_do_not_move_the_estimate() {
        let depth = render(|s, _| s as f32);
        let holes = DepthImage {
            data: depth.data.iter().enumerate().map(|(i, &d)| if rand01(i, 7) < 0.3 { f32::NAN } else { d }).collect(),
            ..depth.clone()
        };
        let full = run(&depth, color_box()).unwrap();
        let est = run(&holes, color_box()).unwrap();
        assert_near_centre(&est);
        assert!(est.valid_pixels < full.valid_pixels);
    }

    #[test]
    fn glass_gives_too_few_depth_pixels() {
        // A glass returns no reading anywhere in the box: blank every depth pixel that registers
        // into it (patch and the background in the box corners).
        let mut depth = render(|s, _| s as f32);
        let reg = DepthToColor::new(CameraIntrinsics::kinect_v2_depth(), color_intr(), color_from_depth());
        for s in reg.samples_in_box(&depth, color_box()).unwrap() {
            depth.data[s.v * depth.width + s.u] = f32::NAN;
        }
        match run(&depth, color_box()) {
            Err(ProjectionError::TooFewDepthPixels { valid, needed }) => assert!(valid < needed),
            other => panic!("expected TooFewDepthPixels, got {other:?}"),
        }
    }

    #[test]
    fn depths_beyond_max_are_ignored() {
        // 60 % of the patch reads 6 m (beyond 4.5): unfiltered, the median would be 6 m.
        let depth = render(|s, i| if rand01(i, 11) < 0.6 { 6.0 } else { s as f32 });
        let est = run(&depth, color_box()).unwrap();
        assert!(est.depth_m < 4.5, "{est:?}");
        assert_near_centre(&est);
        // Everything that registers into the box reads 6 m (out of range) → too few pixels.
        let mut far = render(|s, _| s as f32);
        let reg = DepthToColor::new(CameraIntrinsics::kinect_v2_depth(), color_intr(), color_from_depth());
        for s in reg.samples_in_box(&far, color_box()).unwrap() {
            far.data[s.v * far.width + s.u] = 6.0;
        }
        assert!(matches!(run(&far, color_box()), Err(ProjectionError::TooFewDepthPixels { .. })));
    }

    #[test]
    fn bad_boxes_and_inputs_are_typed_errors() {
        let depth = render(|s, _| s as f32);
        assert!(matches!(run(&depth, [3000.0, 100.0, 3100.0, 200.0]), Err(ProjectionError::BoxOutsideImage { .. })));
        assert!(matches!(run(&depth, [-300.0, -300.0, -100.0, -100.0]), Err(ProjectionError::BoxOutsideImage { .. })));
        assert!(matches!(run(&depth, [100.0, 100.0, 100.0, 200.0]), Err(ProjectionError::EmptyBox { .. })));
        assert!(matches!(run(&depth, [f64::NAN, 100.0, 200.0, 200.0]), Err(ProjectionError::NonFinite { .. })));
        let small = DepthImage { width: 2, height: 2, data: vec![1.0; 4] };
        assert!(matches!(run(&small, color_box()), Err(ProjectionError::DepthSizeMismatch { .. })));
        let bad_pose = project_target(
            color_box(),
            &depth,
            &CameraIntrinsics::kinect_v2_depth(),
            &color_intr(),
            &color_from_depth(),
            &mount(),
            (f64::INFINITY, 0.0, 0.0),
            &ProjectionConfig::default(),
        );
        assert!(matches!(bad_pose, Err(ProjectionError::NonFinite { .. })));
        let bad_intr = CameraIntrinsics { fx: 0.0, ..color_intr() };
        let r = project_target(
            color_box(),
            &depth,
            &CameraIntrinsics::kinect_v2_depth(),
            &bad_intr,
            &color_from_depth(),
            &mount(),
            ROBOT,
            &ProjectionConfig::default(),
        );
        assert!(matches!(r, Err(ProjectionError::InvalidIntrinsics { .. })));
    }
}
