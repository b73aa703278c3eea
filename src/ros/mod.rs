//! The ROS 1 bridge (feature `ros1`): ferrobase as a wire-compatible `move_base` node.
//!
//! ferrobase owns its ROS 1 transport rather than wrapping rosrust (see ARCHITECTURE.md, "ROS 1
//! bridge"): every path rosrust 0.9.12 gets wrong against real peers — persistent service
//! connections, unchecked wire array lengths, handshakes in the accept thread, one stalled
//! subscriber stalling a topic, no re-registration after a master restart, no getBusInfo, silently
//! dropped malformed messages — is a path this module implements itself.
//!
//! The node programs are public modules, each with its `run`: [`move_base`], [`amcl`],
//! [`slam_node`] (`slam_gmapping`), [`map_server`] and [`people_tracker`]; so are the protocol namespaces [`msgs`]
//! (the message types by package) and [`xmlrpc`]. Everything else lives in private rooms and
//! what others use is re-exported here:
//!
//! - the node ([`Node`], [`RosArgs`], [`NodeError`]) over its own transport: the master and
//!   parameter-server API ([`MasterClient`]), the slave API ([`SlaveServer`]), TCPROS
//!   connections ([`Publisher`], [`Header`]), bounded wire (de)serialisation ([`Reader`],
//!   [`Writer`]) behind the [`RosMessage`] / [`RosService`] traits;
//! - ROS time, wall or simulated ([`RosClock`]); a tf2 buffer over `/tf` and `/tf_static`
//!   ([`TfBuffer`]);
//! - the actionlib server state machine ([`SimpleActionServerCore`]); dynamic_reconfigure
//!   servers with the navigation `.cfg` descriptions ([`ConfigSpec`], [`ReconfigureServer`]);
//! - the velocity output ([`CmdVel`]: watchdog, zero on drop and flushed), the fetch mission's
//!   parameters ([`FetchParams`]).
//!
//! Private rooms: `wire`, `master`, `slave`, `message`, `tcpros`, `subscriber`, `node`, `time`,
//! `tf`, `action`, `reconfigure` and `nav_reconfigure`, `people` (the tracker on ROS scans and its
//! messages, shared by `people_tracker` and move_base), `cmd_vel`, `freshness` (arrival-time
//! staleness of sensors, odometry and tf), `gate`, `static_maps`, and the fetch mission's `~fetch`
//! action and `~command` topic in the move_base node (`fetch_server`, `fetch_params`, `camera`).

mod action;
pub mod amcl;
mod camera;
mod cmd_vel;
mod fetch_params;
mod fetch_server;
mod freshness;
mod gate;
pub mod map_server;
mod master;
mod message;
pub mod move_base;
pub mod msgs;
mod nav_reconfigure;
mod node;
mod people;
pub mod people_tracker;
mod reconfigure;
pub mod slam_node;
mod slave;
mod static_maps;
mod subscriber;
mod tcpros;
mod tf;
mod time;
mod wire;
pub mod xmlrpc;

pub use self::action::{
    Accepted, ActionError, ActionEvent, GoalId, GoalState, SimpleActionServerCore, StatusEntry,
    DEFAULT_STATUS_LIST_TIMEOUT, MAX_TRACKERS, TEXT_ACCEPTED, TEXT_CANCELED_BY_NEW_GOAL, TEXT_CANCELED_BY_STAMP,
};
pub use self::cmd_vel::CmdVel;
pub use self::fetch_params::FetchParams;
pub use self::master::{
    from_yaml, master_uri_from_env, to_yaml, MasterClient, MasterError, SystemState, DEFAULT_TIMEOUT as MASTER_TIMEOUT,
    WAIT_LOG_INTERVAL, WAIT_RETRY_INTERVAL,
};
pub use self::message::{RosMessage, RosService};
pub use self::node::{request_topic, Node, NodeError, RosArgs, MAX_PUBLISHERS_PER_TOPIC};
pub use self::reconfigure::{ConfigSpec, ParamValue, ReconfigureServer};
pub use self::slave::{SlaveHandler, SlaveServer};
pub use self::subscriber::{max_frame_for, SubStats, MAX_INBOUND_BYTES};
pub use self::tcpros::{
    read_frame, ConnectionInfo, Header, Publisher, TcprosError, HANDSHAKE_TIMEOUT, MAX_FRAME, MAX_PENDING_HANDSHAKES,
    MAX_PENDING_HANDSHAKES_PER_HOST, WRITE_TIMEOUT,
};
pub use self::tf::{
    planar, ExtrapolationDirection, StampedTransform, TfBuffer, TfError, DEFAULT_CACHE_TIME,
    MAX_FUTURE_STAMP as TF_MAX_FUTURE_STAMP,
};
pub use self::time::{RosClock, Wait};
pub use self::wire::{Reader, WireError, Writer};
