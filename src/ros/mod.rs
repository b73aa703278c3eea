//! The ROS 1 bridge (feature `ros1`): ferrobase as a wire-compatible `move_base` node.
//!
//! ferrobase owns its ROS 1 transport rather than wrapping rosrust (see ARCHITECTURE.md, "ROS 1
//! bridge"): every path rosrust 0.9.12 gets wrong against real peers — persistent service
//! connections, unchecked wire array lengths, handshakes in the accept thread, one stalled
//! subscriber stalling a topic, no re-registration after a master restart, no getBusInfo, silently
//! dropped malformed messages — is a path this module implements itself.
//!
//! - [`wire`]: bounded little-endian (de)serialisation primitives; no length is trusted.
//! - [`xmlrpc`]: XML-RPC values, client calls and a server, over HTTP/1.x with timeouts.
//! - [`master`]: the ROS master and parameter-server API.
//! - [`slave`]: the node's slave API server (requestTopic, publisherUpdate, getBusInfo, shutdown…).
//! - [`message`]: the `RosMessage` / `RosService` traits.
//! - [`msgs`]: the message types used, with md5sums computed from the vendored `msg/` definitions.
//! - [`tcpros`]: connection headers, publishers, subscribers, service servers and clients.
//! - [`tf`]: a tf2 buffer over `/tf` and `/tf_static`.
//! - [`reconfigure`]: dynamic_reconfigure servers with the navigation `.cfg` descriptions.
//! - [`time`]: ROS time, wall or simulated (`/use_sim_time`, `/clock`), and waits on it.
//! - [`action`]: the actionlib server state machine.
//! - [`cmd_vel`]: the velocity output (watchdog, zero on drop and flushed); [`freshness`]:
//!   arrival-time staleness of sensors, odometry and tf.
//! - [`fetch_server`], [`fetch_params`], [`camera`]: the fetch mission's `~fetch` action and
//!   `~command` topic in the move_base node, its parameters, RGB-D camera input.

pub mod action;
pub mod amcl;
pub mod camera;
pub mod cmd_vel;
pub mod fetch_params;
pub mod fetch_server;
pub mod freshness;
pub mod gate;
pub mod map_server;
pub mod master;
pub mod message;
pub mod move_base;
pub mod msgs;
pub mod nav_reconfigure;
pub mod node;
pub mod reconfigure;
pub mod slam_node;
pub mod slave;
pub mod static_maps;
pub mod subscriber;
pub mod tcpros;
pub mod tf;
pub mod time;
pub mod wire;
pub mod xmlrpc;
