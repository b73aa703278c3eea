//! Locating a match in one capture: each matched region is cut out of the depth image
//! ([`crate::perception::segment`]) or, with segmentation off, projected by the box median (the paper's
//! rule), then checked against look-alikes on a closer look ([`ObjectMatcher::zoom`]).

use super::config::FetchConfig;
use super::env::{FetchEnv, ObjectMatcher};
use crate::mack::{MatchResult, Zoom};
use crate::perception::RgbdCapture;

/// The target found in one capture.
#[derive(Debug, Clone)]
pub(crate) struct Located {
    /// Map position and height.
    pub(crate) map_xy: (f64, f64),
    pub(crate) z: f64,
    pub(crate) depth_m: f64,
    /// Depth points used.
    pub(crate) points: usize,
    /// "segmented" or "box median".
    pub(crate) how: &'static str,
    /// The region's S_max.
    pub(crate) score: f32,
}

/// What the matched regions of one capture gave: the objects found (best region first), and
/// one line per region that was not taken.
pub(crate) fn locate_matches(
    cap: &RgbdCapture,
    matcher: &dyn ObjectMatcher,
    object: &str,
    m: &MatchResult,
    cfg: &FetchConfig,
) -> (Vec<Located>, Vec<String>) {
    let mut found: Vec<Located> = Vec::new();
    let mut notes = Vec::new();
    let regions: Vec<([f32; 4], f32)> = if m.regions.is_empty() {
        vec![(m.best, m.s_max)]
    } else {
        m.regions
            .iter()
            .filter(|r| r.score >= m.delta)
            .take(cfg.regions_per_look.max(1))
            .map(|r| (r.bbox, r.score))
            .collect()
    };
    for (bbox, score) in regions {
        let seg = cfg.segment.as_ref().map(|sc| cap.segment(bbox, &cfg.projection, sc));
        let (loc, look_box) = match seg {
            Some(Ok(sg)) => (
                Located { map_xy: sg.map_xy, z: sg.z, depth_m: sg.depth_m, points: sg.points, how: "segmented", score },
                sg.color_box.map(|v| v as f32),
            ),
            Some(Err(e)) => {
                // Objects to fetch stand on something: a region with nothing standing there (a
                // wall, a chair's back) or without depth (glass) is not the target.
                notes.push(format!("region S {score:.3}: no object there ({e})"));
                continue;
            }
            None => match cap.locate(bbox, &cfg.projection) {
                Ok(e) => (
                    Located {
                        map_xy: e.map_xy,
                        z: e.z,
                        depth_m: e.depth_m,
                        points: e.valid_pixels,
                        how: "box median",
                        score,
                    },
                    bbox,
                ),
                Err(e) => {
                    notes.push(format!("region S {score:.3}: cannot locate it: {e}"));
                    continue;
                }
            },
        };
        if found.iter().any(|f| (f.map_xy.0 - loc.map_xy.0).hypot(f.map_xy.1 - loc.map_xy.1) < 0.1) {
            continue; // the same object through another region
        }
        if cfg.reject_lookalikes {
            match matcher.zoom(object, &cap.color, look_box) {
                Ok(Some(z)) if !z.confirmed(cfg.lookalike_ratio) => {
                    notes.push(lookalike_note(&z, loc.map_xy));
                    continue;
                }
                Ok(_) => {}
                Err(e) => notes.push(format!("region S {score:.3}: no closer look ({e})")),
            }
        }
        found.push(loc);
    }
    (found, notes)
}

fn lookalike_note(z: &Zoom, at: (f64, f64)) -> String {
    let (w, f) = z.rival.clone().unwrap_or_default();
    format!(
        "the object at ({:.2}, {:.2}) fits '{w}' far better than '{}' on a closer look ({f:.2} vs {:.2}, rank {}); not it",
        at.0, at.1, z.word, z.fit, z.rank
    )
}

/// A fresh estimate of the target from where the robot stands (facing it): the confirmed match
/// nearest the previous estimate, if within `relocate_gate` of it.
pub(crate) fn relocate(
    env: &mut dyn FetchEnv,
    matcher: &dyn ObjectMatcher,
    object: &str,
    prior: (f64, f64),
    cfg: &FetchConfig,
) -> Option<Located> {
    let cap = env.capture().ok()?;
    let m = matcher.match_capture(object, &cap).ok()?;
    if !m.matched {
        return None;
    }
    let (found, _) = locate_matches(&cap, matcher, object, &m, cfg);
    let d = |l: &Located| (l.map_xy.0 - prior.0).hypot(l.map_xy.1 - prior.1);
    found.into_iter().filter(|l| d(l) <= cfg.relocate_gate).min_by(|a, b| d(a).total_cmp(&d(b)))
}
