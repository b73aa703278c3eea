//! The CNN operations EfficientNet-Lite needs, on channels-last (HWC) `f32` feature maps:
//! pointwise (1×1) convolutions as one GEMM, depthwise k×k convolutions, a dense k×k convolution
//! (im2col + GEMM) for the stem, TensorFlow "SAME" padding, folded batch norm and ReLU6.

/// A feature map, channels last: element `(y, x, c)` is `data[(y · w + x) · c_len + c]`.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureMap {
    /// Height.
    pub h: usize,
    /// Width.
    pub w: usize,
    /// Channels.
    pub c: usize,
    /// Elements.
    pub data: Vec<f32>,
}

impl FeatureMap {
    /// A zero map.
    pub fn zeros(h: usize, w: usize, c: usize) -> Self {
        Self { h, w, c, data: vec![0.0; h * w * c] }
    }

    /// The channel vector at `(y, x)`.
    pub fn at(&self, y: usize, x: usize) -> &[f32] {
        let i = (y * self.w + x) * self.c;
        &self.data[i..i + self.c]
    }
}

/// Activation after a convolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Act {
    /// None (linear).
    Linear,
    /// `min(max(x, 0), 6)`.
    Relu6,
}

#[inline]
fn activate(v: &mut [f32], bias: &[f32], act: Act) {
    match act {
        Act::Linear => v.iter_mut().zip(bias).for_each(|(x, b)| *x += b),
        Act::Relu6 => v.iter_mut().zip(bias).for_each(|(x, b)| *x = (*x + b).clamp(0.0, 6.0)),
    }
}

/// TensorFlow "SAME" padding for one axis: output size `ceil(i / s)` and the padding before.
pub fn same_padding(i: usize, k: usize, s: usize) -> (usize, usize) {
    let o = i.div_ceil(s);
    let total = ((o - 1) * s + k).saturating_sub(i);
    (o, total / 2)
}

/// `C (m×n) = A (m×k) · B (k×n)`, all row-major and dense.
pub fn gemm(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm operands too small");
    // SAFETY: the slices hold at least m·k, k·n and m·n elements with the row-major strides given.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            k as isize,
            1,
            b.as_ptr(),
            n as isize,
            1,
            0.0,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

/// `C (m×n) = A (m×k) · Bᵀ` with `B` stored row-major as `n × k` (rows of B are vectors).
pub fn gemm_abt(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm operands too small");
    // SAFETY: as in `gemm`; B is read through strides (1, k), which stay inside its n·k elements.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            k as isize,
            1,
            b.as_ptr(),
            1,
            k as isize,
            0.0,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

/// A 1×1 convolution with folded batch norm: weights `[cin][cout]`.
#[derive(Debug, Clone)]
pub struct Pointwise {
    /// Input channels.
    pub cin: usize,
    /// Output channels.
    pub cout: usize,
    /// `[cin][cout]`, row-major.
    pub w: Vec<f32>,
    /// Per output channel.
    pub b: Vec<f32>,
    /// Activation.
    pub act: Act,
}

impl Pointwise {
    /// Applies the convolution.
    pub fn forward(&self, x: &FeatureMap) -> FeatureMap {
        assert_eq!(x.c, self.cin, "pointwise input channels");
        let mut out = FeatureMap::zeros(x.h, x.w, self.cout);
        gemm(x.h * x.w, self.cin, self.cout, &x.data, &self.w, &mut out.data);
        for px in out.data.chunks_exact_mut(self.cout) {
            activate(px, &self.b, self.act);
        }
        out
    }
}

/// A depthwise k×k convolution with stride and "SAME" padding, folded batch norm: weights `[k·k][c]`.
#[derive(Debug, Clone)]
pub struct Depthwise {
    /// Channels.
    pub c: usize,
    /// Kernel size.
    pub k: usize,
    /// Stride.
    pub stride: usize,
    /// `[ky · k + kx][c]`.
    pub w: Vec<f32>,
    /// Per channel.
    pub b: Vec<f32>,
    /// Activation.
    pub act: Act,
}

impl Depthwise {
    /// Applies the convolution; rows are split over up to `threads` threads.
    pub fn forward(&self, x: &FeatureMap, threads: usize) -> FeatureMap {
        assert_eq!(x.c, self.c, "depthwise channels");
        let (oh, pt) = same_padding(x.h, self.k, self.stride);
        let (ow, pl) = same_padding(x.w, self.k, self.stride);
        let c = self.c;
        let mut out = FeatureMap::zeros(oh, ow, c);
        let row_len = ow * c;
        let rows_per = oh.div_ceil(threads.max(1)).max(1);
        let run = |y0: usize, chunk: &mut [f32]| {
            for (dy, orow) in chunk.chunks_exact_mut(row_len).enumerate() {
                let oy = y0 + dy;
                for ox in 0..ow {
                    let acc = &mut orow[ox * c..ox * c + c];
                    acc.fill(0.0);
                    for ky in 0..self.k {
                        let iy = (oy * self.stride + ky) as isize - pt as isize;
                        if iy < 0 || iy >= x.h as isize {
                            continue;
                        }
                        for kx in 0..self.k {
                            let ix = (ox * self.stride + kx) as isize - pl as isize;
                            if ix < 0 || ix >= x.w as isize {
                                continue;
                            }
                            let src = &x.data[(iy as usize * x.w + ix as usize) * c..][..c];
                            let w = &self.w[(ky * self.k + kx) * c..][..c];
                            for ((a, s), w) in acc.iter_mut().zip(src).zip(w) {
                                *a += s * w;
                            }
                        }
                    }
                    activate(acc, &self.b, self.act);
                }
            }
        };
        if threads <= 1 || oh < 8 {
            run(0, &mut out.data);
        } else {
            std::thread::scope(|s| {
                for (i, chunk) in out.data.chunks_mut(rows_per * row_len).enumerate() {
                    let run = &run;
                    s.spawn(move || run(i * rows_per, chunk));
                }
            });
        }
        out
    }
}

/// A dense k×k convolution with stride and "SAME" padding (im2col + GEMM), folded batch norm:
/// weights `[(ky · k + kx) · cin + ci][cout]`.
#[derive(Debug, Clone)]
pub struct Dense {
    /// Input channels.
    pub cin: usize,
    /// Output channels.
    pub cout: usize,
    /// Kernel size.
    pub k: usize,
    /// Stride.
    pub stride: usize,
    /// Weights, row-major `[k·k·cin][cout]`.
    pub w: Vec<f32>,
    /// Per output channel.
    pub b: Vec<f32>,
    /// Activation.
    pub act: Act,
}

impl Dense {
    /// Applies the convolution.
    pub fn forward(&self, x: &FeatureMap) -> FeatureMap {
        assert_eq!(x.c, self.cin, "dense input channels");
        let (oh, pt) = same_padding(x.h, self.k, self.stride);
        let (ow, pl) = same_padding(x.w, self.k, self.stride);
        let kk = self.k * self.k * self.cin;
        let mut cols = vec![0.0f32; oh * ow * kk];
        for oy in 0..oh {
            for ox in 0..ow {
                let dst = &mut cols[(oy * ow + ox) * kk..][..kk];
                for ky in 0..self.k {
                    let iy = (oy * self.stride + ky) as isize - pt as isize;
                    if iy < 0 || iy >= x.h as isize {
                        continue;
                    }
                    for kx in 0..self.k {
                        let ix = (ox * self.stride + kx) as isize - pl as isize;
                        if ix < 0 || ix >= x.w as isize {
                            continue;
                        }
                        let src = &x.data[(iy as usize * x.w + ix as usize) * self.cin..][..self.cin];
                        dst[(ky * self.k + kx) * self.cin..][..self.cin].copy_from_slice(src);
                    }
                }
            }
        }
        let mut out = FeatureMap::zeros(oh, ow, self.cout);
        gemm(oh * ow, kk, self.cout, &cols, &self.w, &mut out.data);
        for px in out.data.chunks_exact_mut(self.cout) {
            activate(px, &self.b, self.act);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_padding_matches_tensorflow() {
        // stride 2, k 3, even input: 1 pixel of padding, all after.
        assert_eq!(same_padding(224, 3, 2), (112, 0));
        // stride 2, k 5: 3 pixels, 1 before.
        assert_eq!(same_padding(28, 5, 2), (14, 1));
        // stride 1: k − 1, split evenly.
        assert_eq!(same_padding(14, 5, 1), (14, 2));
        assert_eq!(same_padding(7, 3, 2), (4, 1));
    }

    #[test]
    fn dense_equals_direct_convolution() {
        let x = FeatureMap { h: 5, w: 4, c: 2, data: (0..40).map(|i| ((i * 7) % 11) as f32 - 5.0).collect() };
        let (k, cout) = (3, 3);
        let w: Vec<f32> = (0..k * k * 2 * cout).map(|i| ((i * 5) % 7) as f32 * 0.1 - 0.3).collect();
        let conv = Dense { cin: 2, cout, k, stride: 2, w: w.clone(), b: vec![0.5, -0.5, 0.0], act: Act::Linear };
        let y = conv.forward(&x);
        let (oh, pt) = same_padding(5, 3, 2);
        let (ow, pl) = same_padding(4, 3, 2);
        assert_eq!((y.h, y.w, y.c), (oh, ow, cout));
        for oy in 0..oh {
            for ox in 0..ow {
                for co in 0..cout {
                    let mut s = conv.b[co];
                    for ky in 0..3 {
                        for kx in 0..3 {
                            let (iy, ix) = ((oy * 2 + ky) as isize - pt as isize, (ox * 2 + kx) as isize - pl as isize);
                            if iy < 0 || ix < 0 || iy >= 5 || ix >= 4 {
                                continue;
                            }
                            for ci in 0..2 {
                                s += x.at(iy as usize, ix as usize)[ci] * w[((ky * 3 + kx) * 2 + ci) * cout + co];
                            }
                        }
                    }
                    assert!((y.at(oy, ox)[co] - s).abs() < 1e-4);
                }
            }
        }
    }

    #[test]
    fn depthwise_threads_agree_and_relu6_clamps() {
        let x = FeatureMap { h: 17, w: 9, c: 3, data: (0..17 * 9 * 3).map(|i| (i % 13) as f32 - 4.0).collect() };
        let dw = Depthwise {
            c: 3,
            k: 5,
            stride: 2,
            w: (0..75).map(|i| (i % 5) as f32 * 0.2 - 0.3).collect(),
            b: vec![0.1, 0.2, 0.3],
            act: Act::Relu6,
        };
        let a = dw.forward(&x, 1);
        let b = dw.forward(&x, 2);
        assert_eq!(a, b);
        assert!(a.data.iter().all(|&v| (0.0..=6.0).contains(&v)));
        assert!(a.data.contains(&6.0) && a.data.contains(&0.0));
    }
}
