//! Scores of a hazard model: the area under the ROC curve of per-cell hazard probabilities, and the
//! intersection over union of predicted and true hazard cells.

/// AUROC of `scores` for the positives `labels` (the Mann–Whitney statistic, ties counted half);
/// `None` without both classes or with a non-finite score.
pub fn auroc(scores: &[f32], labels: &[bool]) -> Option<f64> {
    if scores.len() != labels.len() || scores.iter().any(|s| !s.is_finite()) {
        return None;
    }
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    let (mut rank_sum, mut pos) = (0f64, 0usize);
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && scores[idx[j + 1]] == scores[idx[i]] {
            j += 1;
        }
        // Ranks i+1 ..= j+1 share their mean.
        let mean_rank = (i + j + 2) as f64 / 2.0;
        for &k in &idx[i..=j] {
            if labels[k] {
                rank_sum += mean_rank;
                pos += 1;
            }
        }
        i = j + 1;
    }
    let neg = labels.len() - pos;
    if pos == 0 || neg == 0 {
        return None;
    }
    Some((rank_sum - (pos * (pos + 1)) as f64 / 2.0) / (pos as f64 * neg as f64))
}

/// IoU of two cell masks of the same length; `None` when both are empty.
pub fn iou(predicted: &[bool], truth: &[bool]) -> Option<f64> {
    let inter = predicted.iter().zip(truth).filter(|(a, b)| **a && **b).count();
    let union = predicted.iter().zip(truth).filter(|(a, b)| **a || **b).count();
    (union > 0).then(|| inter as f64 / union as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auroc_of_perfect_random_and_reversed_scores() {
        assert_eq!(auroc(&[0.1, 0.2, 0.8, 0.9], &[false, false, true, true]), Some(1.0));
        assert_eq!(auroc(&[0.9, 0.8, 0.2, 0.1], &[false, false, true, true]), Some(0.0));
        assert_eq!(auroc(&[0.5, 0.5, 0.5, 0.5], &[false, true, false, true]), Some(0.5));
        assert_eq!(auroc(&[0.1, 0.4, 0.35, 0.8], &[false, false, true, true]), Some(0.75));
        assert_eq!(auroc(&[0.1, 0.2], &[true, true]), None);
        assert_eq!(auroc(&[f32::NAN, 0.2], &[true, false]), None);
    }

    #[test]
    fn iou_counts_overlap_over_union() {
        assert_eq!(iou(&[true, true, false, false], &[true, false, true, false]), Some(1.0 / 3.0));
        assert_eq!(iou(&[false, false], &[false, false]), None);
    }
}
