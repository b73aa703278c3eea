//! `std_srvs`: the `Empty` service (`move_base/clear_costmaps`, amcl's `global_localization`…).

message! {
    /// Request of `std_srvs/Empty`: no fields.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub struct EmptyRequest = "std_srvs/EmptyRequest" {}
}

message! {
    /// Response of `std_srvs/Empty`: no fields.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub struct EmptyResponse = "std_srvs/EmptyResponse" {}
}

service! {
    /// `std_srvs/Empty`.
    pub struct Empty = "std_srvs/Empty" (EmptyRequest, EmptyResponse);
}
