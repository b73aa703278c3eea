//! MACK cross-modal retrieval after Yuan et al., "Multimodal Pretrained Knowledge for Real-world
//! Object Navigation": region features of a camera image (`encoder`: one CNN pass, RoI average
//! pooling; `crop`: each box cut out at the network's input size), region proposals (`proposals`;
//! `rgbd`: with the RGB-D object proposals of [`crate::perception`]), knowledge of word prototypes with their calibration
//! (`knowledge`, built from Open Images-format boxes by `build`), cosine matching with `S_max` and
//! δ and crop-then-match (`matcher`), the Table 3/4-style evaluation on the shipped photos
//! (`eval`), and the photo stamps the fetch knowledge and the simulator's worlds share (`stamps`).
//! Nothing here knows about robots: `fetch` uses it to find an object.

mod build;
mod crop;
mod encoder;
mod eval;
mod knowledge;
mod matcher;
mod openimages;
mod proposals;
mod rgbd;
mod stamps;

pub use build::{build, find_image, open_rgb, to_pixels, BuildConfig, BuildError, BuildStats};
pub use crop::CropEncoder;
pub use encoder::{
    bhattacharyya, cosine, normalise, region_matrix, similarity_matrix, softmax, BoxPx, CnnEncoder, EncoderInfo,
    ImageFeatures, MackError, RegionEncoder,
};
pub use eval::{
    build_default, default_knowledge_path, group_by_image, rows, sample, EvalError, EvalRow, Samples, ShippedSet,
};
pub(crate) use knowledge::edit_distance;
pub use knowledge::{
    calibrate, normalise_word, prototype, rank_words, Entry, Knowledge, Vocabulary, DEFAULT_DELTA, FORMAT,
};
pub use matcher::{MatchConfig, MatchResult, Matcher, Zoom};
pub use openimages::{read_boxes, read_class_descriptions, BoxReader, BoxRow, CsvError};
pub use proposals::{iou, RegionProposer, Scored, SlidingWindows};
pub use rgbd::RgbdMatcher;
pub use stamps::{
    build_fetch_knowledge, data_dir, default_fetch_knowledge_path, fetch_fingerprint, read_stamps, stamps_dir, HeldOut,
    PhotoCatalogue, Split, StampError, StampRow,
};
