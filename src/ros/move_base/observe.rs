//! Sensor readings into the costmaps: each queued scan and point cloud becomes an observation in
//! every costmap that has its source, at the sensor's pose from tf at the reading's stamp; new
//! footprints go to the costmaps' layers and the controller.

use super::super::freshness::Freshness;
use super::super::msgs::{geometry_msgs as gm, sensor_msgs as sm};
use super::super::tf::TfBuffer;
use crate::costmap::config::{CostmapConfig, DataType, PluginConfig};
use crate::costmap::observation::{LaserScan as CmScan, Observation, SensorPose};
use crate::costmap::LayeredCostmap;
use crate::geometry::{Footprint, Point2};
use crate::navigation::Executive;
use crate::sync::LockExt;
use nalgebra::{Isometry3, Point3};
use std::sync::Mutex;

/// An observation source of the costmaps, subscribed once per topic.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Source {
    pub name: String,
    pub topic: String,
    pub data_type: DataType,
    pub expected_update_rate: f64,
}

/// The observation sources of both costmaps, one per topic (the global costmap's name wins).
pub(super) fn sources(global: &CostmapConfig, local: &CostmapConfig) -> Vec<Source> {
    let mut out: Vec<Source> = Vec::new();
    for cfg in [global, local] {
        for p in &cfg.plugins {
            let PluginConfig::Obstacle(_, o) = p else { continue };
            for s in &o.sources {
                let topic = if s.topic.is_empty() { s.name.clone() } else { s.topic.clone() };
                if !out.iter().any(|a| a.topic == topic) {
                    let (data_type, expected_update_rate) = (s.data_type, s.expected_update_rate);
                    out.push(Source { name: s.name.clone(), topic, data_type, expected_update_rate });
                }
            }
        }
    }
    out
}

/// Where the readings go: both costmaps, the tf buffer, the frame and tolerance of the look-ups,
/// and the freshness record of each source used.
pub(super) struct Sink<'a> {
    pub costmaps: [&'a mut LayeredCostmap; 2],
    pub tf: &'a Mutex<TfBuffer>,
    pub frame: &'a str,
    pub tolerance: f64,
    pub fresh: &'a mut Freshness,
}

impl Sink<'_> {
    /// The frame an observation source's readings are in: its `sensor_frame` if set (costmap_2d's
    /// override), else the message's own frame.
    fn sensor_frame(&mut self, source: &str, header_frame: &str) -> String {
        let [g, l] = &mut self.costmaps;
        match g.source_config(source).or_else(|| l.source_config(source)).map(|c| c.sensor_frame) {
            Some(f) if !f.trim().is_empty() => f.trim_start_matches('/').to_string(),
            _ => header_frame.to_string(),
        }
    }

    /// The sensor's pose at `stamp`, or `None` when tf cannot say (the reading is dropped, as
    /// costmap_2d's message filter drops it).
    fn sensor_pose(&mut self, source: &str, header_frame: &str, stamp: f64) -> Option<Isometry3<f64>> {
        let frame = self.sensor_frame(source, header_frame);
        let tf = self.tf.locked();
        tf.lookup_with_tolerance(self.frame, &frame, Some(stamp), self.tolerance).ok()
    }

    /// Adds a laser scan to every costmap observing its source.
    pub fn scan(&mut self, source: &str, scan: sm::LaserScan, arrival: f64) {
        let stamp = scan.header.stamp.to_secs_f64();
        let Some(iso) = self.sensor_pose(source, &scan.header.frame_id, stamp) else { return };
        let t = iso.translation.vector;
        let (_, _, yaw) = iso.rotation.euler_angles();
        let cs = CmScan::from(scan);
        let sp = SensorPose { x: t.x, y: t.y, z: t.z, yaw };
        for cm in self.costmaps.iter_mut() {
            if let Some(cfg) = cm.source_config(source) {
                if cm.add_observation(source, stamp, Observation::from_scan(&cs, sp, &cfg)).is_ok() {
                    self.fresh.source_used(source, arrival);
                }
            }
        }
    }

    /// Adds a point cloud's points within each costmap's obstacle heights.
    pub fn cloud(&mut self, source: &str, cloud: sm::PointCloud2, arrival: f64) {
        let stamp = cloud.header.stamp.to_secs_f64();
        let Some(iso) = self.sensor_pose(source, &cloud.header.frame_id, stamp) else { return };
        let pts = match cloud_points(&cloud) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("ferrobase move_base: ignoring a PointCloud2 on {source}: {e}");
                return;
            }
        };
        let o = iso.translation.vector;
        for cm in self.costmaps.iter_mut() {
            let Some(cfg) = cm.source_config(source) else { continue };
            let points = pts
                .iter()
                .map(|p| iso * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64))
                .filter(|p| p.z >= cfg.min_obstacle_height && p.z <= cfg.max_obstacle_height)
                .map(|p| [p.x, p.y, p.z])
                .collect();
            let obs = Observation {
                origin: [o.x, o.y, o.z],
                points,
                obstacle_range: cfg.obstacle_range,
                raytrace_range: cfg.raytrace_range,
            };
            if cm.add_observation(source, stamp, obs).is_ok() {
                self.fresh.source_used(source, arrival);
            }
        }
    }
}

/// A new unpadded footprint for the global (`k` = 0) or local (1) costmap: padded, into the
/// costmap's layers (inflation recomputes its radii) and, for the local costmap, the controller's
/// collision checks, from this cycle on.
pub(super) fn set_footprint(
    node: &str,
    k: usize,
    polygon: &gm::Polygon,
    cm: &mut LayeredCostmap,
    padding: f64,
    exec: &mut Executive,
) {
    let name = if k == 0 { "global" } else { "local" };
    let points: Vec<Point2> = polygon.points.iter().map(|p| Point2::new(p.x as f64, p.y as f64)).collect();
    match Footprint::from_polygon(&points, padding) {
        Ok(fp) => {
            let r = fp.inscribed_radius();
            eprintln!(
                "ferrobase {node}: {name}_costmap footprint of {} points (inscribed radius {r:.3} m)",
                points.len()
            );
            if k == 1 {
                exec.set_footprint(fp.clone());
            }
            cm.set_footprint(fp);
        }
        Err(e) => eprintln!("ferrobase {node}: ignoring a {name}_costmap footprint: {e}"),
    }
}

/// Why a `sensor_msgs/PointCloud2` cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CloudError {
    /// `is_bigendian` is set.
    #[error("big-endian clouds are not supported")]
    BigEndian,
    /// No field of that name.
    #[error("no {0} field")]
    NoField(&'static str),
    /// The field is not FLOAT32.
    #[error("field {0} is not float32")]
    NotFloat32(&'static str),
    /// The fields do not fit in a point.
    #[error("point_step {0} too small for its fields")]
    PointStep(usize),
    /// Fewer data bytes than the shape says.
    #[error("{bytes} data bytes for {rows}x{cols} points of {step} bytes (row_step {row_step})")]
    Truncated {
        /// Bytes present.
        bytes: usize,
        /// `height`.
        rows: usize,
        /// `width`.
        cols: usize,
        /// `point_step`.
        step: usize,
        /// `row_step`.
        row_step: usize,
    },
}

/// The finite (x, y, z) points of a little-endian PointCloud2 with float32 x, y, z fields.
pub fn cloud_points(c: &sm::PointCloud2) -> Result<Vec<[f32; 3]>, CloudError> {
    if c.is_bigendian {
        return Err(CloudError::BigEndian);
    }
    let off = |name: &'static str| -> Result<usize, CloudError> {
        let f = c.fields.iter().find(|f| f.name == name).ok_or(CloudError::NoField(name))?;
        if f.datatype != sm::PointField::FLOAT32 {
            return Err(CloudError::NotFloat32(name));
        }
        Ok(f.offset as usize)
    };
    let (ox, oy, oz) = (off("x")?, off("y")?, off("z")?);
    let (step, row_step) = (c.point_step as usize, c.row_step as usize);
    if step < 12 || ox.max(oy).max(oz).saturating_add(4) > step {
        return Err(CloudError::PointStep(step));
    }
    let (rows, cols) = (c.height as usize, c.width as usize);
    if rows == 0 || cols == 0 {
        return Ok(Vec::new());
    }
    let needed = rows.saturating_sub(1).saturating_mul(row_step).saturating_add(cols.saturating_mul(step));
    if row_step < cols.saturating_mul(step) || c.data.len() < needed {
        return Err(CloudError::Truncated { bytes: c.data.len(), rows, cols, step, row_step });
    }
    let f = |b: &[u8], o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
    let mut out = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for k in 0..cols {
            let p = &c.data[r * row_step + k * step..][..step];
            let v = [f(p, ox), f(p, oy), f(p, oz)];
            if v.iter().all(|x| x.is_finite()) {
                out.push(v);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_clouds_are_read_and_bad_ones_refused() {
        let field = |name: &str, offset| sm::PointField {
            name: name.into(),
            offset,
            datatype: sm::PointField::FLOAT32,
            count: 1,
        };
        let mut data = Vec::new();
        for p in [[1.0f32, 2.0, 0.5, 9.0], [f32::NAN, 0.0, 0.0, 0.0], [3.0, -1.0, 0.1, 0.0]] {
            for v in p {
                data.extend_from_slice(&v.to_le_bytes());
            }
        }
        let mut c = sm::PointCloud2 {
            height: 1,
            width: 3,
            fields: vec![field("x", 0), field("y", 4), field("z", 8)],
            point_step: 16,
            row_step: 48,
            data,
            ..Default::default()
        };
        assert_eq!(cloud_points(&c).unwrap(), vec![[1.0, 2.0, 0.5], [3.0, -1.0, 0.1]]);
        c.width = 4;
        assert!(matches!(cloud_points(&c), Err(CloudError::Truncated { bytes: 48, cols: 4, .. })));
        c.width = 3;
        c.fields[0].offset = u32::MAX;
        assert_eq!(cloud_points(&c), Err(CloudError::PointStep(16)));
        c.fields.pop();
        assert_eq!(cloud_points(&c).unwrap_err().to_string(), "no z field");
        // An empty cloud has no points; a shape whose byte count overflows is refused, not
        // computed modulo 2^64.
        c.fields = vec![field("x", 0), field("y", 4), field("z", 8)];
        let empty = sm::PointCloud2 { height: 0, ..c.clone() };
        assert_eq!(cloud_points(&empty), Ok(Vec::new()));
        let huge = sm::PointCloud2 { height: u32::MAX, width: u32::MAX, row_step: u32::MAX, ..c.clone() };
        assert!(cloud_points(&huge).is_err());
    }

    #[test]
    fn each_topic_is_one_source() {
        let cfg = |yaml: &str| {
            let v: crate::params::Value = crate::params::from_str(yaml).unwrap();
            crate::costmap::params::costmap_config_from_yaml(&v, "costmap").unwrap()
        };
        let g = cfg("{plugins: [{name: o, type: 'costmap_2d::ObstacleLayer'}], o: {observation_sources: laser, laser: {data_type: LaserScan, topic: scan}}}");
        let l = cfg("{plugins: [{name: o, type: 'costmap_2d::ObstacleLayer'}], o: {observation_sources: a b, a: {data_type: LaserScan, topic: scan}, b: {data_type: PointCloud2, topic: cloud}}}");
        let s = sources(&g, &l);
        assert_eq!(
            s.iter().map(|s| (s.name.as_str(), s.topic.as_str())).collect::<Vec<_>>(),
            [("laser", "scan"), ("b", "cloud")]
        );
    }
}
