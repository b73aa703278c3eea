//! `dynamic_reconfigure`: the configuration, its description and the `Reconfigure` service that
//! `rqt_reconfigure`, `dynparam` and `dynamic_reconfigure.client` speak.

message! {
    /// `dynamic_reconfigure/BoolParameter`.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct BoolParameter = "dynamic_reconfigure/BoolParameter" {
        /// Parameter name.
        pub name: String,
        /// Value.
        pub value: bool,
    }
}

message! {
    /// `dynamic_reconfigure/IntParameter`.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct IntParameter = "dynamic_reconfigure/IntParameter" {
        /// Parameter name.
        pub name: String,
        /// Value.
        pub value: i32,
    }
}

message! {
    /// `dynamic_reconfigure/StrParameter`.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct StrParameter = "dynamic_reconfigure/StrParameter" {
        /// Parameter name.
        pub name: String,
        /// Value.
        pub value: String,
    }
}

message! {
    /// `dynamic_reconfigure/DoubleParameter`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct DoubleParameter = "dynamic_reconfigure/DoubleParameter" {
        /// Parameter name.
        pub name: String,
        /// Value.
        pub value: f64,
    }
}

message! {
    /// `dynamic_reconfigure/GroupState`: whether a group is enabled.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct GroupState = "dynamic_reconfigure/GroupState" {
        /// Group name.
        pub name: String,
        /// Enabled.
        pub state: bool,
        /// Group id.
        pub id: i32,
        /// Parent group id.
        pub parent: i32,
    }
}

message! {
    /// `dynamic_reconfigure/Config`: a set of parameter values by type.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Config = "dynamic_reconfigure/Config" {
        /// `bool` parameters.
        pub bools: Vec<BoolParameter>,
        /// `int` parameters.
        pub ints: Vec<IntParameter>,
        /// `str` parameters.
        pub strs: Vec<StrParameter>,
        /// `double` parameters.
        pub doubles: Vec<DoubleParameter>,
        /// Group states.
        pub groups: Vec<GroupState>,
    }
}

message! {
    /// `dynamic_reconfigure/ParamDescription`: one parameter's name, type, level, description and
    /// edit method (the enum, as a Python-literal string, or empty).
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct ParamDescription = "dynamic_reconfigure/ParamDescription" {
        /// Name.
        pub name: String,
        /// `bool`, `int`, `str` or `double`.
        pub r#type: String,
        /// The level bits a change of it reports.
        pub level: u32,
        /// Description.
        pub description: String,
        /// Enum description (empty for none).
        pub edit_method: String,
    }
}

message! {
    /// `dynamic_reconfigure/Group`: a group of parameters.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct Group = "dynamic_reconfigure/Group" {
        /// Name (`Default` for the top group).
        pub name: String,
        /// Type (empty, `collapse`, `tab`, `hide`, `apply`).
        pub r#type: String,
        /// The parameters in it.
        pub parameters: Vec<ParamDescription>,
        /// Parent group id (0 for the top group).
        pub parent: i32,
        /// Group id.
        pub id: i32,
    }
}

message! {
    /// `dynamic_reconfigure/ConfigDescription`: the groups, and the maximum, minimum and default
    /// configurations.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct ConfigDescription = "dynamic_reconfigure/ConfigDescription" {
        /// Groups, the top (`Default`) first.
        pub groups: Vec<Group>,
        /// Maximum values.
        pub max: Config,
        /// Minimum values.
        pub min: Config,
        /// Defaults.
        pub dflt: Config,
    }
}

message! {
    /// Request of `dynamic_reconfigure/Reconfigure`: the values to change.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct ReconfigureRequest = "dynamic_reconfigure/ReconfigureRequest" {
        /// The values asked for.
        pub config: Config,
    }
}

message! {
    /// Response of `dynamic_reconfigure/Reconfigure`: the whole configuration as applied.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct ReconfigureResponse = "dynamic_reconfigure/ReconfigureResponse" {
        /// The configuration now in force.
        pub config: Config,
    }
}

service! {
    /// `dynamic_reconfigure/Reconfigure` (`~set_parameters`).
    pub struct Reconfigure = "dynamic_reconfigure/Reconfigure" (ReconfigureRequest, ReconfigureResponse);
}
