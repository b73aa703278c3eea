//! The map inputs of a move_base node's static layers: each StaticLayer reads its own
//! `map_topic` (resolved in the node's namespace, as costmap_2d's StaticLayer subscribes with the
//! node's global handle) and, with `subscribe_to_updates`, `<map_topic>_updates`. One subscription
//! per resolved topic serves every layer of both costmaps that reads it; the control loop hands
//! what arrived to those layers ([`StaticMaps::apply`]). An update that does not fit its layer's
//! map is refused with a logged error, as is anything sent before that layer's first map.

use super::msgs::{map_msgs, nav_msgs as nm};
use super::node::{Node, NodeError};
use crate::costmap::{LayeredCostmap, MapReception, MapUpdate};
use crate::geometry::Pose2;
use crate::map::{MapInfo, OccupancyGrid};
use crate::sync::LockExt;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

/// Updates kept per topic between two control cycles; older ones are dropped (and counted).
const MAX_PENDING_UPDATES: usize = 256;

/// Which of the node's two costmaps a layer belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// `global_costmap`.
    Global,
    /// `local_costmap`.
    Local,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Which::Global => "global_costmap",
            Which::Local => "local_costmap",
        }
    }
}

/// A static layer that reads a topic.
#[derive(Debug, Clone)]
struct Reader {
    costmap: Which,
    layer: String,
    updates: bool,
}

#[derive(Default)]
struct Pending {
    map: Option<nm::OccupancyGrid>,
    updates: VecDeque<map_msgs::OccupancyGridUpdate>,
    dropped: usize,
}

struct Topic {
    name: String,
    readers: Vec<Reader>,
    pending: Arc<Mutex<Pending>>,
}

/// Every static layer's map subscriptions.
pub struct StaticMaps {
    topics: Vec<Topic>,
}

/// A received `nav_msgs/OccupancyGrid` as the costmap takes it.
pub fn to_grid(m: &nm::OccupancyGrid) -> OccupancyGrid {
    let o = &m.info.origin;
    OccupancyGrid {
        info: MapInfo {
            width: m.info.width,
            height: m.info.height,
            resolution: m.info.resolution,
            origin: Pose2::new(o.position.x, o.position.y, o.orientation.yaw()),
        },
        data: m.data.clone(),
    }
}

/// A received `map_msgs/OccupancyGridUpdate` as the costmap takes it; a negative offset is an error.
pub fn to_update(u: map_msgs::OccupancyGridUpdate) -> Result<MapUpdate, String> {
    let x = u32::try_from(u.x).map_err(|_| format!("negative column offset x = {}", u.x))?;
    let y = u32::try_from(u.y).map_err(|_| format!("negative row offset y = {}", u.y))?;
    Ok(MapUpdate { x, y, width: u.width, height: u.height, data: u.data })
}

impl StaticMaps {
    /// Subscribes to the topics the static layers of both costmaps read.
    pub fn subscribe(
        node: &Arc<Node>,
        global: &mut LayeredCostmap,
        local: &mut LayeredCostmap,
    ) -> Result<Self, NodeError> {
        let mut topics: Vec<Topic> = Vec::new();
        for (which, cm) in [(Which::Global, global), (Which::Local, local)] {
            for (layer, cfg) in cm.static_layers().into_iter().filter(|(_, c)| c.enabled) {
                let name = node.resolve(&cfg.map_topic);
                let reader = Reader { costmap: which, layer, updates: cfg.subscribe_to_updates };
                match topics.iter_mut().find(|t| t.name == name) {
                    Some(t) => t.readers.push(reader),
                    None => topics.push(Topic { name, readers: vec![reader], pending: Default::default() }),
                }
            }
        }
        for t in &topics {
            let p = t.pending.clone();
            node.subscribe::<nm::OccupancyGrid>(&t.name, move |m| {
                p.locked().map = Some(m);
            })?;
            if t.readers.iter().any(|r| r.updates) {
                let p = t.pending.clone();
                node.subscribe::<map_msgs::OccupancyGridUpdate>(&format!("{}_updates", t.name), move |u| {
                    let mut p = p.locked();
                    if p.updates.len() >= MAX_PENDING_UPDATES {
                        p.updates.pop_front();
                        p.dropped += 1;
                    }
                    p.updates.push_back(u);
                })?;
            }
        }
        Ok(Self { topics })
    }

    /// The resolved topics and the layers reading each, for the start-up log.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        for t in &self.topics {
            let readers: Vec<String> = t.readers.iter().map(|r| format!("{}/{}", r.costmap.name(), r.layer)).collect();
            parts.push(format!("{} → {}", t.name, readers.join(", ")));
        }
        parts.join("; ")
    }

    /// Hands every map and update that arrived since the last call to the layers reading its
    /// topic (a map before the updates of the same topic); logs what is refused. Returns whether
    /// a layer took a new map.
    pub fn apply(&self, global: &mut LayeredCostmap, local: &mut LayeredCostmap) -> bool {
        let mut took_map = false;
        for t in &self.topics {
            let Pending { map, updates, dropped } = std::mem::take(&mut *t.pending.locked());
            if dropped > 0 {
                eprintln!(
                    "ferrobase move_base: {}_updates: {dropped} updates dropped (more than {MAX_PENDING_UPDATES} in one cycle)",
                    t.name
                );
            }
            if let Some(m) = map {
                let grid = to_grid(&m);
                for r in &t.readers {
                    let cm = if r.costmap == Which::Global { &mut *global } else { &mut *local };
                    match cm.set_layer_map(&r.layer, &grid) {
                        Ok(MapReception::Applied) => {
                            took_map = true;
                            eprintln!(
                                "ferrobase move_base: {}/{}: map {}x{} at {} m from {}",
                                r.costmap.name(),
                                r.layer,
                                grid.info.width,
                                grid.info.height,
                                grid.info.resolution,
                                t.name
                            );
                        }
                        Ok(MapReception::IgnoredFirstMapOnly) => {}
                        Err(e) => eprintln!(
                            "ferrobase move_base: {}/{}: refusing the map on {}: {e}",
                            r.costmap.name(),
                            r.layer,
                            t.name
                        ),
                    }
                }
            }
            for u in updates {
                let update = match to_update(u) {
                    Ok(u) => u,
                    Err(e) => {
                        eprintln!("ferrobase move_base: refusing a map update on {}_updates: {e}", t.name);
                        continue;
                    }
                };
                for r in t.readers.iter().filter(|r| r.updates) {
                    let cm = if r.costmap == Which::Global { &mut *global } else { &mut *local };
                    if let Err(e) = cm.apply_layer_map_update(&r.layer, &update) {
                        eprintln!(
                            "ferrobase move_base: {}/{}: refusing a map update on {}_updates: {e}",
                            r.costmap.name(),
                            r.layer,
                            t.name
                        );
                    }
                }
            }
        }
        took_map
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_update_offsets_are_refused_not_wrapped() {
        let u = |x, y| map_msgs::OccupancyGridUpdate {
            x,
            y,
            width: 2,
            height: 1,
            data: vec![100, 0],
            ..Default::default()
        };
        assert_eq!(to_update(u(3, 4)).unwrap(), MapUpdate { x: 3, y: 4, width: 2, height: 1, data: vec![100, 0] });
        assert!(to_update(u(-1, 4)).unwrap_err().contains("x = -1"));
        assert!(to_update(u(0, i32::MIN)).unwrap_err().contains("y = -2147483648"));
    }
}
