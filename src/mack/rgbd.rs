//! Matching on an RGB-D frame: the RGB-D proposer's object boxes ([`propose_objects`]) scored
//! beside the image-only proposer's, non-maximum suppression over both, the rest as
//! [`Matcher::match_word`] (eq. 2–4).

use super::encoder::{MackError, RegionEncoder};
use super::matcher::{MatchResult, Matcher};
use super::proposals::RegionProposer;
use crate::perception::{propose_objects, ProposalConfig, RgbdCapture, RgbdProposals};

/// A [`Matcher`] with RGB-D object proposals.
pub struct RgbdMatcher<'a, E: RegionEncoder, P: RegionProposer> {
    /// The matcher (encoder, image-only proposer, knowledge).
    pub matcher: Matcher<'a, E, P>,
    /// The RGB-D proposer's settings.
    pub proposals: ProposalConfig,
}

impl<E: RegionEncoder, P: RegionProposer> RgbdMatcher<'_, E, P> {
    /// The RGB-D proposals of a frame.
    pub fn propose(&self, cap: &RgbdCapture) -> Result<RgbdProposals, MackError> {
        Ok(propose_objects(cap, &self.proposals)?)
    }

    /// Matches `word` on a frame: RGB-D and image-only proposals together.
    pub fn match_capture(&self, word: &str, cap: &RgbdCapture) -> Result<MatchResult, MackError> {
        let boxes: Vec<_> = self.propose(cap)?.objects.iter().map(|o| o.bbox).collect();
        self.matcher.match_word_with(word, &cap.color, &boxes)
    }

    /// Several words on a frame, each view's proposals embedded once.
    pub fn match_words_capture(&self, words: &[&str], cap: &RgbdCapture) -> Result<Vec<MatchResult>, MackError> {
        let boxes: Vec<_> = self.propose(cap)?.objects.iter().map(|o| o.bbox).collect();
        self.matcher.match_words_with(words, &cap.color, &boxes)
    }
}
