//! `ferrobase::PeopleLayer`: a social cost around each tracked person (social_navigation_layers'
//! proxemic Gaussian, same parameter names), made time-aware: the person's position is
//! extrapolated to the update's time, and a walking person's cost runs along the path predicted
//! for the next `prediction_time` seconds (fading to three quarters), besides the proxemic shape
//! stretched ahead by `factor`. Outside a
//! person's own disc the cost stays below the inscribed value; people not refreshed within
//! `keep_time` — tracks that died — are cleared at the next update.

use super::config::{PeopleLayerConfig, PluginConfig};
use super::cost::{LETHAL_OBSTACLE, NO_INFORMATION};
use super::{Bounds, Costmap, Layer, UpdateContext, Window};
use crate::geometry::{PersonEstimate, Point2};

/// Most people one update takes (the rest are ignored: memory and time stay bounded).
pub const MAX_LAYER_PEOPLE: usize = 256;

/// Highest cost the layer writes outside a person's disc (one below inscribed).
const MAX_SOCIAL_COST: f64 = 252.0;

/// The people layer.
pub struct PeopleLayer {
    name: String,
    cfg: PeopleLayerConfig,
    people: Vec<PersonEstimate>,
    stamp: f64,
    /// People as of the current update (extrapolated to its time).
    now_people: Vec<PersonEstimate>,
    last_bounds: Bounds,
}

impl PeopleLayer {
    /// A layer with no people yet.
    pub fn new(name: &str, cfg: PeopleLayerConfig) -> Self {
        Self {
            name: name.into(),
            cfg,
            people: Vec::new(),
            stamp: 0.0,
            now_people: Vec::new(),
            last_bounds: Bounds::empty(),
        }
    }

    /// The settings.
    pub fn config(&self) -> &PeopleLayerConfig {
        &self.cfg
    }
}

/// Variance of a person's Gaussian: the layer's `covariance` plus the track's own uncertainty.
fn variance(cfg: &PeopleLayerConfig, p: &PersonEstimate) -> f64 {
    let track = ((p.covariance[0] + p.covariance[2]) / 2.0).clamp(0.0, 1.0);
    cfg.covariance + track
}

/// How far from its path a person's cost reaches, metres (where the stretched Gaussian falls to
/// `cutoff`).
fn reach(cfg: &PeopleLayerConfig, p: &PersonEstimate) -> f64 {
    let a = cfg.amplitude.min(MAX_SOCIAL_COST);
    if cfg.cutoff >= a {
        return 0.0;
    }
    let var = variance(cfg, p) * (1.0 + p.speed() * cfg.factor);
    (2.0 * var * (a / cfg.cutoff.max(1e-3)).ln()).sqrt()
}

/// The social cost of person `p` at point `q` (before the cutoff), `p` already at the update's
/// time: the larger of the proxemic Gaussian (stretched ahead by `factor`) and, for a walking
/// person, a Gaussian across the path predicted for `prediction_time` seconds, its amplitude fading
/// to three quarters at the end (where the person is less sure to be).
pub fn person_cost(cfg: &PeopleLayerConfig, p: &PersonEstimate, q: Point2) -> f64 {
    let a = cfg.amplitude.min(MAX_SOCIAL_COST);
    let var = variance(cfg, p);
    let (dx, dy) = (q.x - p.position.x, q.y - p.position.y);
    let s = p.speed();
    if s < 0.05 {
        return a * (-(dx * dx + dy * dy) / (2.0 * var)).exp();
    }
    let (ux, uy) = (p.velocity.x / s, p.velocity.y / s);
    let along = dx * ux + dy * uy;
    let lat = -dx * uy + dy * ux;
    let proxemic = if along < 0.0 {
        a * (-(along * along + lat * lat) / (2.0 * var)).exp()
    } else {
        let front = var * (1.0 + s * cfg.factor);
        a * (-(along * along / front + lat * lat / var) / 2.0).exp()
    };
    let horizon = s * cfg.prediction_time;
    if horizon <= 0.0 || along < 0.0 {
        return proxemic;
    }
    let t = along.min(horizon);
    let beyond = along - t;
    let path = a * (1.0 - 0.25 * t / horizon) * (-(beyond * beyond + lat * lat) / (2.0 * var)).exp();
    proxemic.max(path)
}

/// World bounds of person `p`'s cost.
fn person_bounds(cfg: &PeopleLayerConfig, p: &PersonEstimate) -> Bounds {
    let mut b = Bounds::empty();
    b.touch(p.position.x, p.position.y);
    let end = p.predict(cfg.prediction_time);
    b.touch(end.x, end.y);
    b.grow(reach(cfg, p).max(p.radius) + 1e-6);
    b
}

/// Writes `people`'s costs into `master` within `window` (max with what is there; unknown cells
/// untouched). A person's disc is lethal unless `mark_footprint` is off or the disc is within
/// `robot_clear` metres of `robot`.
pub fn write_people(
    cfg: &PeopleLayerConfig,
    people: &[PersonEstimate],
    master: &mut Costmap,
    window: Window,
    robot: Point2,
    robot_clear: f64,
) {
    let window = master.clip(window);
    for p in people {
        let (x0, y0, x1, y1) = person_bounds(cfg, p).extent();
        let (cx0, cy0) = master.world_to_map_clamped(x0, y0);
        let (cx1, cy1) = master.world_to_map_clamped(x1, y1);
        let (xa, xb) = (cx0.max(window.x0), (cx1 + 1).min(window.xn));
        let (ya, yb) = (cy0.max(window.y0), (cy1 + 1).min(window.yn));
        let touching = (p.position.x - robot.x).hypot(p.position.y - robot.y) < robot_clear + p.radius;
        let lethal = cfg.mark_footprint && !touching;
        for my in ya..yb {
            for mx in xa..xb {
                let i = master.index(mx, my);
                let old = master.data()[i];
                if old == NO_INFORMATION || old == LETHAL_OBSTACLE {
                    continue;
                }
                let (wx, wy) = master.map_to_world(mx, my);
                let inside = (wx - p.position.x).hypot(wy - p.position.y) <= p.radius;
                let c = if lethal && inside {
                    LETHAL_OBSTACLE
                } else {
                    let c = person_cost(cfg, p, Point2::new(wx, wy));
                    if c < cfg.cutoff {
                        continue;
                    }
                    c as u8
                };
                master.data_mut()[i] = old.max(c);
            }
        }
    }
}

/// The people of `people` still alive at `now` (refreshed within `keep_time`), extrapolated there.
fn current(cfg: &PeopleLayerConfig, people: &[PersonEstimate], stamp: f64, now: f64) -> Vec<PersonEstimate> {
    let age = now - stamp;
    if age.is_nan() || age > cfg.keep_time {
        return Vec::new();
    }
    let dt = age.max(0.0);
    people.iter().map(|p| PersonEstimate { position: p.predict(dt), ..*p }).collect()
}

impl Layer for PeopleLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn update_bounds(&mut self, ctx: &UpdateContext<'_>, bounds: &mut Bounds) {
        // What was written last cycle must be rewritten (a person moved or left).
        bounds.include(&self.last_bounds);
        self.now_people =
            if self.cfg.enabled { current(&self.cfg, &self.people, self.stamp, ctx.now) } else { Vec::new() };
        let mut b = Bounds::empty();
        for p in &self.now_people {
            b.include(&person_bounds(&self.cfg, p));
        }
        bounds.include(&b);
        self.last_bounds = b;
    }

    fn update_costs(&mut self, ctx: &UpdateContext<'_>, master: &mut Costmap, window: Window) {
        let robot = Point2::new(ctx.robot.x, ctx.robot.y);
        let clear = ctx.footprint.iter().map(|q| (q.x - robot.x).hypot(q.y - robot.y)).fold(0.0, f64::max);
        write_people(&self.cfg, &self.now_people, master, window, robot, clear);
    }

    fn enabled(&self) -> bool {
        self.cfg.enabled
    }

    fn reset(&mut self) {
        self.people.clear();
    }

    fn takes_people(&self) -> bool {
        true
    }

    fn set_people(&mut self, people: &[PersonEstimate], stamp: f64) {
        self.people =
            people.iter().filter(|p| p.is_finite() && p.radius >= 0.0).take(MAX_LAYER_PEOPLE).copied().collect();
        self.stamp = stamp;
    }

    fn reconfigure(&mut self, cfg: &PluginConfig) -> bool {
        let PluginConfig::People(_, c) = cfg else { return false };
        self.cfg = c.clone();
        true
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

#[cfg(test)]
#[path = "people_tests.rs"]
mod tests;
