//! What amcl's subscriptions and services hand to the node's loop (the latest of each), and the
//! `static_map` call when the map does not come on a topic.

use super::super::msgs::{geometry_msgs as gm, nav_msgs as nm, sensor_msgs as sm, std_srvs};
use super::super::node::{Node, NodeError};
use super::super::tcpros::call_service;
use crate::sync::LockExt;
use std::sync::{Arc, Mutex, MutexGuard};

/// The latest of each input since the last step.
#[derive(Default)]
pub(super) struct Inbox {
    pub scan: Option<sm::LaserScan>,
    pub initial: Option<gm::PoseWithCovarianceStamped>,
    pub map: Option<nm::OccupancyGrid>,
    /// `global_localization` was called.
    pub global: bool,
    /// `request_nomotion_update` was called.
    pub nomotion: bool,
}

/// The inbox the callbacks fill and the loop empties.
pub(super) type SharedInbox = Arc<Mutex<Inbox>>;

fn lock(ib: &SharedInbox) -> MutexGuard<'_, Inbox> {
    ib.locked()
}

impl Inbox {
    /// Empties the shared inbox for one step.
    pub fn take(shared: &SharedInbox) -> Inbox {
        std::mem::take(&mut *lock(shared))
    }
}

/// Subscribes `scan`, `initialpose` and (with `use_map_topic`) `map`, and serves
/// `global_localization`, `request_nomotion_update` and `set_map`.
pub(super) fn subscribe(node: &Arc<Node>, use_map_topic: bool) -> Result<SharedInbox, NodeError> {
    let inbox = SharedInbox::default();
    let ib = inbox.clone();
    node.subscribe::<sm::LaserScan>("scan", move |m| lock(&ib).scan = Some(m))?;
    let ib = inbox.clone();
    node.subscribe::<gm::PoseWithCovarianceStamped>("initialpose", move |m| lock(&ib).initial = Some(m))?;
    if use_map_topic {
        let ib = inbox.clone();
        node.subscribe::<nm::OccupancyGrid>("map", move |m| lock(&ib).map = Some(m))?;
    }
    let ib = inbox.clone();
    node.advertise_service::<std_srvs::Empty>("global_localization", move |_| {
        lock(&ib).global = true;
        Ok(std_srvs::EmptyResponse {})
    })?;
    let ib = inbox.clone();
    node.advertise_service::<std_srvs::Empty>("request_nomotion_update", move |_| {
        lock(&ib).nomotion = true;
        Ok(std_srvs::EmptyResponse {})
    })?;
    let ib = inbox.clone();
    node.advertise_service::<nm::SetMap>("set_map", move |req| {
        let mut i = lock(&ib);
        i.map = Some(req.map);
        i.initial = Some(req.initial_pose);
        Ok(nm::SetMapResponse { success: true })
    })?;
    Ok(inbox)
}

/// The map from the `static_map` service, or `None` (saying why) while it does not answer.
pub(super) fn static_map(node: &Node) -> Option<nm::OccupancyGrid> {
    let name = node.resolve("static_map");
    let Ok(uri) = node.master().lookup_service(&name) else {
        eprintln!("ferrobase amcl: waiting for the {name} service");
        return None;
    };
    match call_service::<nm::GetMap>(&uri, &node.name, &name, &nm::GetMapRequest {}) {
        Ok(r) => Some(r.map),
        Err(e) => {
            eprintln!("ferrobase amcl: {name}: {e}");
            None
        }
    }
}
