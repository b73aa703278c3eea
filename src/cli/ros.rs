//! The ROS 1 node subcommands: their arguments are ROS's, passed on as given.

use clap::Args;

/// ROS arguments of a node: `__name:=…`, `__ns:=…`, `_param:=value`, `from:=to` remappings (and,
/// for map_server, the map YAML).
#[derive(Args, Debug)]
pub(crate) struct NodeArgs {
    /// ROS arguments, passed to the node as given.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "ROS_ARGS")]
    pub(crate) args: Vec<String>,
}
