//! Region proposals: the boxes of an image whose features are matched — sliding windows at
//! several scales, non-maximum suppression, and the crop views of crop-then-match.

use super::encoder::BoxPx;

/// A scored region.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Scored {
    /// Box in the original image's pixels.
    pub bbox: BoxPx,
    /// Cosine similarity to the prototype.
    pub score: f32,
}

/// Region proposals for an image.
pub trait RegionProposer {
    /// Candidate boxes for a `w × h` image.
    fn propose(&self, w: u32, h: u32) -> Vec<BoxPx>;
}

/// Multi-scale sliding windows: square and 1:2 / 2:1 windows whose side is a fraction of the
/// image's shorter side, at half-window steps.
#[derive(Debug, Clone)]
pub struct SlidingWindows {
    /// Window sides as fractions of the shorter image side.
    pub scales: Vec<f32>,
    /// Aspect ratios (width / height).
    pub aspects: Vec<f32>,
    /// Step as a fraction of the window size.
    pub step: f32,
}

impl Default for SlidingWindows {
    fn default() -> Self {
        Self { scales: vec![0.2, 0.3, 0.42, 0.58, 0.78, 1.0], aspects: vec![0.5, 1.0, 2.0], step: 0.5 }
    }
}

impl SlidingWindows {
    /// Few, coarse square windows (a fifth and two fifths of the shorter side, one window apart,
    /// and the whole image): the image-only proposer beside RGB-D proposals for an encoder that
    /// embeds each box with its own backbone pass (about 37 boxes on a 640 × 480 frame).
    pub fn coarse() -> Self {
        Self { scales: vec![0.2, 0.4], aspects: vec![1.0], step: 1.0 }
    }
}

impl RegionProposer for SlidingWindows {
    fn propose(&self, w: u32, h: u32) -> Vec<BoxPx> {
        let (wf, hf) = (w as f32, h as f32);
        let short = wf.min(hf);
        let mut out = vec![[0.0, 0.0, wf, hf]];
        for &s in &self.scales {
            for &a in &self.aspects {
                let bw = (short * s * a.sqrt()).min(wf);
                let bh = (short * s / a.sqrt()).min(hf);
                let positions = |len: f32, b: f32| -> Vec<f32> {
                    let n = ((len - b) / (b * self.step)).floor().max(0.0) as usize;
                    // spread so the last window touches the far edge
                    (0..=n).map(|i| if n == 0 { (len - b) / 2.0 } else { (len - b) * i as f32 / n as f32 }).collect()
                };
                for y in positions(hf, bh) {
                    for x in positions(wf, bw) {
                        out.push([x, y, x + bw, y + bh]);
                    }
                }
            }
        }
        out
    }
}

/// Intersection over union of two boxes.
pub fn iou(a: BoxPx, b: BoxPx) -> f32 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let area = |r: BoxPx| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    let union = area(a) + area(b) - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

/// Greedy non-maximum suppression on score.
pub fn nms(mut scored: Vec<Scored>, max: usize, thr: f32) -> Vec<Scored> {
    scored.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut keep: Vec<Scored> = Vec::new();
    for s in scored {
        if keep.len() >= max {
            break;
        }
        if keep.iter().all(|k| iou(k.bbox, s.bbox) < thr) {
            keep.push(s);
        }
    }
    keep
}

/// The six crop-then-match views of a `w × h` image as pixel rectangles `[x0, y0, x1, y1]`: the
/// original, its centre crop (half width and height), then the four quadrants top-left,
/// top-right, bottom-left, bottom-right.
pub fn crop_views(w: u32, h: u32) -> [[u32; 4]; 6] {
    let (hw, hh) = (w / 2, h / 2);
    [
        [0, 0, w, h],
        [w / 4, h / 4, w / 4 + hw, h / 4 + hh],
        [0, 0, hw, hh],
        [hw, 0, w, hh],
        [0, hh, hw, h],
        [hw, hh, w, h],
    ]
}

/// Maps a box found in a crop `[cx0, cy0, cx1, cy1]` back to the original image's pixels.
pub fn uncrop(b: BoxPx, crop: [u32; 4]) -> BoxPx {
    [b[0] + crop[0] as f32, b[1] + crop[1] as f32, b[2] + crop[0] as f32, b[3] + crop[1] as f32]
}

/// The square view of [`Matcher::zoom`]: three times the box's longer side (at least 96 pixels,
/// at most the image's shorter side), centred on the box and shifted inside the image. `None`
/// for a box that is not finite or has no area.
pub fn zoom_view(w: u32, h: u32, b: BoxPx) -> Option<[u32; 4]> {
    if !b.iter().all(|v| v.is_finite()) || b[2] <= b[0] || b[3] <= b[1] || w == 0 || h == 0 {
        return None;
    }
    let short = w.min(h) as f32;
    let side = (3.0 * (b[2] - b[0]).max(b[3] - b[1])).clamp(96.0f32.min(short), short);
    let (cx, cy) = (0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]));
    let x0 = (cx - 0.5 * side).clamp(0.0, w as f32 - side).round() as u32;
    let y0 = (cy - 0.5 * side).clamp(0.0, h as f32 - side).round() as u32;
    let s = side.round() as u32;
    Some([x0, y0, (x0 + s).min(w), (y0 + s).min(h)])
}
