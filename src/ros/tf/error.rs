//! Why a transform could not be stored or looked up, in tf2's words.

/// Which end of a link's data a requested time fell beyond.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtrapolationDirection {
    /// Before the earliest sample.
    Past,
    /// After the latest sample.
    Future,
}

impl ExtrapolationDirection {
    /// Which data bounds the request: `"earliest"` for the past, `"latest"` for the future.
    pub fn edge(self) -> &'static str {
        match self {
            Self::Past => "earliest",
            Self::Future => "latest",
        }
    }
}

impl std::fmt::Display for ExtrapolationDirection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Past => "past",
            Self::Future => "future",
        })
    }
}

/// Why a transform could not be stored or looked up. Messages follow tf2's.
///
/// The frame fields are `target_frame` / `source_frame` (a field called `source` would be taken by
/// `thiserror` for the error's cause).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TfError {
    /// A frame no transform has mentioned.
    #[error("\"{0}\" passed to lookupTransform does not exist")]
    UnknownFrame(String),
    /// Both frames exist but in different trees.
    #[error(
        "Could not find a connection between '{target_frame}' and '{source_frame}' because they are not part of the \
         same tree. Tf has two or more unconnected trees."
    )]
    NotConnected {
        /// The frame the transform is to.
        target_frame: String,
        /// The frame the transform is from.
        source_frame: String,
    },
    /// The requested time is outside a link's data.
    #[error(
        "Lookup would require extrapolation into the {direction}. Requested time {requested:.9} but the {} data is at \
         time {available:.9}, when looking up transform from frame [{source_frame}] to frame [{target_frame}]",
        .direction.edge()
    )]
    Extrapolation {
        /// Before the earliest or after the latest data.
        direction: ExtrapolationDirection,
        /// The requested time, seconds.
        requested: f64,
        /// The earliest (past) or latest (future) time the failing link has data for, seconds.
        available: f64,
        /// The frame the transform is to.
        target_frame: String,
        /// The frame the transform is from.
        source_frame: String,
    },
    /// A transform or an argument that cannot be used (the message says which and why).
    #[error("{0}")]
    Invalid(String),
}
