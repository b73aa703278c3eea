//! From per-cell predictions to bird's-eye cells in the map, through the depth image and the floor
//! plane. Each image column is read from the bottom (nearest floor) up, seed 000's rule: the first
//! cell predicted a hazard marks where the hazard meets the floor, at the point where its ray
//! meets the floor plane (right even when depth has no return, as on glass or past a ledge).
//! Above it in that column only cells with depth readings are placed (at their measured points:
//! the obstacle's body, the floor seen over a low obstacle, the lower floor of a drop); cells
//! without readings there are behind the hazard and are not placed.

use super::features::{CellGeometry, FrameFeatures, FLOOR_BAND};
use super::head::CellPrediction;
use crate::geometry::{Point2, TraversabilityCell, TraversabilityObservation};

/// Hazard probability at which a cell blocks its column.
pub const CONTACT_PROBABILITY: f32 = 0.5;

/// The map point a cell's label is read at when training: where its depth points stand above the
/// floor (an obstacle), else where its points are (the floor or a lower floor), else where its ray
/// meets the floor.
pub fn label_point(g: &CellGeometry) -> Option<(f64, f64)> {
    g.above_xy.or(g.mean_xy).or(g.floor_xy)
}

/// The bird's-eye observation of a frame's predictions (`preds`: one per cell, row-major).
pub fn project(frame: &FrameFeatures, preds: &[CellPrediction]) -> TraversabilityObservation {
    let mut cells = Vec::new();
    let push = |cells: &mut Vec<TraversabilityCell>, (x, y): (f64, f64), p: &CellPrediction| {
        cells.push(TraversabilityCell { x, y, hazard: p.hazard, slow: p.slow })
    };
    for col in 0..frame.cols {
        let mut blocked = false;
        for row in (0..frame.rows).rev() {
            let i = row * frame.cols + col;
            let (Some(p), Some(g)) = (preds.get(i), frame.geometry.get(i)) else { continue };
            let floor_level = g.mean_xy.is_some() && g.h_mean.abs() < 2.0 * FLOOR_BAND;
            if p.hazard >= CONTACT_PROBABILITY {
                if !blocked {
                    if let Some(f) = g.floor_xy {
                        push(&mut cells, f, p);
                    }
                    blocked = true;
                }
                if let Some(a) = g.above_xy {
                    push(&mut cells, a, p);
                } else if let (Some(m), true) = (g.mean_xy, g.h_mean < -FLOOR_BAND) {
                    push(&mut cells, m, p);
                }
            } else if floor_level {
                push(&mut cells, g.mean_xy.unwrap_or_default(), p);
            } else if !blocked && g.points == 0 {
                if let Some(f) = g.floor_xy {
                    push(&mut cells, f, p);
                }
            }
        }
    }
    TraversabilityObservation { stamp: frame.stamp, origin: Point2::new(frame.camera_xy.0, frame.camera_xy.1), cells }
}
