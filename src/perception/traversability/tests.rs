use super::features::{CNN_DIM, GEO_NAMES};
use super::*;
use crate::geometry::Pose2;
use crate::perception::projection::{CameraIntrinsics, CameraMount, DepthImage};
use image::{Rgb, RgbImage};
use nalgebra::Vector3;

/// A box standing on the floor: [x0, y0, x1, y1], height.
const BOX: ([f64; 4], f64) = ([1.8, -0.25, 2.1, 0.25], 0.12);
/// Beyond this x the floor drops by `DROP`.
const LEDGE_X: f64 = 2.8;
/// How far the floor drops past the ledge.
const DROP: f64 = 0.3;

fn channel(name: &str) -> usize {
    CNN_DIM + GEO_NAMES.iter().position(|n| *n == name).unwrap()
}

/// Distance along `dir` from `o` to the first thing of the synthetic scene.
fn cast(o: Vector3<f64>, dir: Vector3<f64>) -> Option<f64> {
    let mut best = f64::INFINITY;
    // The box (slab test).
    let ([x0, y0, x1, y1], h) = BOX;
    let (lo, hi) = (Vector3::new(x0, y0, 0.0), Vector3::new(x1, y1, h));
    let (mut tmin, mut tmax) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if dir[k].abs() < 1e-12 {
            if o[k] < lo[k] || o[k] > hi[k] {
                tmin = f64::INFINITY;
            }
        } else {
            let (a, b) = ((lo[k] - o[k]) / dir[k], (hi[k] - o[k]) / dir[k]);
            tmin = tmin.max(a.min(b));
            tmax = tmax.min(a.max(b));
        }
    }
    if tmin <= tmax {
        best = tmin;
    }
    // The floor, and the lower floor past the ledge (its face at x = LEDGE_X).
    if dir.z < 0.0 {
        let t = -o.z / dir.z;
        let p = o + dir * t;
        if p.x < LEDGE_X {
            best = best.min(t);
        } else {
            let t_face = (LEDGE_X - o.x) / dir.x;
            let q = o + dir * t_face;
            if dir.x > 0.0 && q.z < 0.0 && q.z > -DROP {
                best = best.min(t_face);
            } else {
                best = best.min((-DROP - o.z) / dir.z);
            }
        }
    }
    best.is_finite().then_some(best)
}

fn capture() -> RgbdCapture {
    let color_mount = CameraMount { x: 0.1, y: 0.0, z: 1.1, yaw: 0.0, pitch: 15f64.to_radians(), roll: 0.0 };
    let depth_mount = CameraMount { y: -0.052, ..color_mount };
    let ci = CameraIntrinsics::from_fov(320, 240, 70.0, 60.0);
    let di = CameraIntrinsics::from_fov(256, 212, 70.6, 60.0);
    let (bc, bd) = (color_mount.base_from_optical(), depth_mount.base_from_optical());
    let mut depth = vec![f32::NAN; di.width * di.height];
    for v in 0..di.height {
        for u in 0..di.width {
            let ray = di.back_project(u as f64, v as f64, 1.0);
            let dir = bd.rotation * ray.coords;
            if let Some(t) = cast(bd.translation.vector, dir) {
                // Optical z of the hit (the ray has unit optical z).
                if t <= 4.5 {
                    depth[v * di.width + u] = t as f32;
                }
            }
        }
    }
    let mut color = RgbImage::new(320, 240);
    for (u, v, px) in color.enumerate_pixels_mut() {
        let dir = bc.rotation * ci.back_project(u as f64, v as f64, 1.0).coords;
        let o = bc.translation.vector;
        *px = match cast(o, dir) {
            Some(t) => {
                let p = o + dir * t;
                if p.z > 0.005 {
                    Rgb([200, 40, 30])
                } else if p.z < -0.005 {
                    Rgb([60, 60, 60])
                } else {
                    Rgb([150, 150, 140])
                }
            }
            None => Rgb([230, 230, 230]),
        };
    }
    RgbdCapture {
        color,
        color_intrinsics: ci,
        depth: DepthImage { width: di.width, height: di.height, data: depth },
        depth_intrinsics: di,
        depth_to_color: bc.inverse() * bd,
        depth_mount,
        color_mount,
        robot_pose: Pose2::new(0.0, 0.0, 0.0),
        stamp: 3.0,
    }
}

fn geo_only() -> FeatureConfig {
    FeatureConfig { cnn: false, ..FeatureConfig::default() }
}

fn near_box(x: f64, y: f64, margin: f64) -> bool {
    let ([x0, y0, x1, y1], _) = BOX;
    x >= x0 - margin && x <= x1 + margin && y >= y0 - margin && y <= y1 + margin
}

fn on_box(x: f64, y: f64) -> bool {
    near_box(x, y, 0.05)
}

#[test]
fn depth_channels_tell_the_box_the_floor_and_the_drop_apart() {
    let f = frame_features(&capture(), None, &geo_only()).unwrap();
    assert_eq!((f.cols, f.rows), (20, 15));
    let (mut boxes, mut floors, mut drops) = (0, 0, 0);
    for row in 0..f.rows {
        for col in 0..f.cols {
            let g = f.geometry[row * f.cols + col];
            let x = f.cell(col, row);
            let Some((px, py)) = label_point(&g) else { continue };
            if g.points < 5 {
                continue;
            }
            if g.above_xy.is_some() && x[channel("frac_above")] > 0.8 {
                assert!(on_box(px, py), "above-floor cell at ({px:.2}, {py:.2}) off the box");
                assert!((x[channel("h_max")] - 0.12).abs() < 0.03, "{}", x[channel("h_max")]);
                assert!(x[channel("log_range_ratio")] < -0.02);
                boxes += 1;
            } else if x[channel("frac_below")] > 0.8 {
                assert!(px > LEDGE_X - 0.05, "below-floor cell at x {px:.2} before the ledge");
                assert!(x[channel("log_range_ratio")] > 0.02);
                drops += 1;
            } else if x[channel("h_mean")].abs() < 0.01 {
                assert!(!on_box(px, py) && px < LEDGE_X + 0.05);
                floors += 1;
            }
        }
    }
    assert!(boxes >= 2 && drops >= 4 && floors >= 50, "box {boxes}, drop {drops}, floor {floors}");
    // The bottom row sees the floor about 1.2 m ahead.
    let g = f.geometry[(f.rows - 1) * f.cols + f.cols / 2];
    let (fx, _) = g.floor_xy.unwrap();
    assert!((fx - 1.2).abs() < 0.15, "{fx}");
}

#[test]
fn projection_places_the_box_at_its_foot_and_hides_what_is_behind_it() {
    let f = frame_features(&capture(), None, &geo_only()).unwrap();
    // An oracle head: hazard where the depth stands off the floor.
    let preds: Vec<CellPrediction> = f
        .values
        .chunks_exact(FEATURE_DIM)
        .map(|x| {
            let hazard = if x[channel("frac_above")] > 0.5 || x[channel("frac_below")] > 0.5 { 0.95 } else { 0.05 };
            CellPrediction { hazard, slow: 0.0, hazard_spread: 0.0 }
        })
        .collect();
    let obs = project(&f, &preds);
    assert_eq!(obs.stamp, 3.0);
    let hazards: Vec<_> = obs.cells.iter().filter(|c| c.hazard > 0.5).collect();
    assert!(!hazards.is_empty());
    for c in &hazards {
        // Within a cell's footprint of the box (a cell mixing its top and the floor behind can
        // be the column's first hazard), or past the ledge.
        assert!(near_box(c.x, c.y, 0.1) || c.x > LEDGE_X - 0.15, "hazard at ({:.2}, {:.2})", c.x, c.y);
    }
    // The box's front face is found within a cell of where it stands.
    let nearest = hazards.iter().filter(|c| c.y.abs() < 0.2).map(|c| c.x).fold(f64::INFINITY, f64::min);
    assert!((nearest - BOX.0[0]).abs() < 0.12, "box front at {nearest:.2}");
    // Free floor is placed, and nothing free is placed on the box.
    let free: Vec<_> = obs.cells.iter().filter(|c| c.hazard < 0.5).collect();
    assert!(free.len() > 50);
    assert!(free.iter().all(|c| !(c.x > BOX.0[0] + 0.05 && c.x < BOX.0[2] - 0.05 && c.y.abs() < 0.2)));
}

#[test]
fn bad_captures_and_bad_models_are_refused_with_a_reason() {
    let mut c = capture();
    c.color_intrinsics.width = 640;
    assert!(matches!(frame_features(&c, None, &geo_only()), Err(TraversabilityError::Capture(_))));
    let mut c = capture();
    c.robot_pose.yaw = f64::NAN;
    assert!(matches!(frame_features(&c, None, &geo_only()), Err(TraversabilityError::Capture(_))));
    // The CNN channels without an encoder.
    assert!(matches!(frame_features(&capture(), None, &FeatureConfig::default()), Err(TraversabilityError::Config(_))));

    let dir = std::env::temp_dir().join(format!("ferrobase-trav-{}", std::process::id()));
    let samples: Vec<Sample> =
        (0..50).map(|i| Sample { x: vec![i as f32; FEATURE_DIM], hazard: Some(i > 25), slow: None }).collect();
    let model = TraversabilityModel {
        format: MODEL_FORMAT.into(),
        encoder: "none".into(),
        cell_px: 16,
        max_depth: 4.5,
        depth_step: 2,
        features: FEATURE_DIM,
        provenance: Provenance::default(),
        head: Ensemble::train(&samples, FEATURE_DIM, &TrainConfig { epochs: 1, members: 1, ..TrainConfig::default() }),
    };
    let path = dir.join("m.json");
    model.save(&path).unwrap();
    assert_eq!(TraversabilityModel::load(&path, None).unwrap(), model);
    let other = TraversabilityModel { encoder: "00000000deadbeef".into(), ..model.clone() };
    other.save(&path).unwrap();
    assert!(matches!(TraversabilityModel::load(&path, None), Err(TraversabilityError::EncoderMismatch { .. })));
    let mut short = model.clone();
    short.head.mean.pop();
    short.save(&path).unwrap();
    assert!(matches!(TraversabilityModel::load(&path, None), Err(TraversabilityError::Model { .. })));
    std::fs::write(&path, "{not json").unwrap();
    assert!(matches!(TraversabilityModel::load(&path, None), Err(TraversabilityError::Model { .. })));
    assert!(matches!(
        TraversabilityModel::load(&dir.join("missing.json"), None),
        Err(TraversabilityError::Read { .. })
    ));
    // A geometric-only model runs end to end on a frame.
    let (f, preds, obs) = model.observe(&capture(), None).unwrap();
    assert_eq!(preds.len(), f.cols * f.rows);
    assert!(obs.cells.iter().all(|c| c.x.is_finite() && (0.0..=1.0).contains(&c.hazard)));
    let _ = std::fs::remove_dir_all(&dir);
}
