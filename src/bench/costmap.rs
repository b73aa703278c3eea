//! `ferrobase bench costmap`: the full static + inflation update of ferrobase against the
//! costmap_2d-faithful wavefront, and map loading against a map_server-style per-pixel loader.

use super::{median_ms, median_ms_with_setup, random_rectangles_map};
use crate::costmap::config::{CostmapConfig, FootprintSpec, InflationLayerConfig, PluginConfig, StaticLayerConfig};
use crate::costmap::{Costmap, CostmapError, InflationLayer, LayeredCostmap, WavefrontInflation};
use crate::geometry::Pose2;
use crate::map::{decode_image, load_map, save_map, MapError, MapMetadata, SaveThresholds};

/// What `bench costmap` measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CostmapBenchReport {
    /// Map side, cells.
    pub size: u32,
    /// Repetitions per measurement.
    pub reps: usize,
    /// Median full update (static + inflation), ferrobase, ms.
    pub ferrobase_ms: f64,
    /// Median full update, costmap_2d-faithful wavefront baseline, ms.
    pub baseline_ms: f64,
    /// baseline_ms / ferrobase_ms.
    pub ratio: f64,
    /// Median full update with inflation on one thread, ms.
    pub ferrobase_single_thread_ms: f64,
    /// baseline_ms / ferrobase_single_thread_ms.
    pub single_thread_ratio: f64,
    /// Cells where the two master grids differ.
    pub differing_cells: usize,
    /// Of those, cells where ferrobase's cost is lower (must be 0: the exact transform is the more conservative).
    pub ferrobase_lower_cells: usize,
    /// Largest cost difference between the grids.
    pub max_cost_difference: u8,
    /// Median map load (YAML + PGM), ferrobase, ms.
    pub load_ms: f64,
    /// Median map load with map_server's per-pixel conversion, ms.
    pub load_baseline_ms: f64,
    /// load_baseline_ms / load_ms.
    pub load_ratio: f64,
}

impl CostmapBenchReport {
    /// The human-readable report.
    pub fn table(&self) -> String {
        let r = self;
        format!(
            "costmap {n}x{n}: full update ferrobase {:.2} ms, costmap_2d wavefront baseline {:.2} ms, ratio {:.1}x \
             (one thread: {:.2} ms, {:.1}x); \
             {} differing cells ({} lower in ferrobase, max difference {}); map load {:.2} ms vs map_server-style {:.2} ms, ratio {:.1}x",
            r.ferrobase_ms,
            r.baseline_ms,
            r.ratio,
            r.ferrobase_single_thread_ms,
            r.single_thread_ratio,
            r.differing_cells,
            r.ferrobase_lower_cells,
            r.max_cost_difference,
            r.load_ms,
            r.load_baseline_ms,
            r.load_ratio,
            n = r.size
        )
    }
}

/// Errors of the benchmark.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// Building the costmap failed.
    #[error(transparent)]
    Costmap(#[from] CostmapError),
    /// Writing or reading the generated map failed.
    #[error(transparent)]
    Map(#[from] MapError),
    /// No temporary folder.
    #[error("temporary folder: {0}")]
    Io(#[from] std::io::Error),
}

/// Runs the benchmark on an `n × n` generated map (0.05 m, ~10 % rectangles, inflation 0.55 m,
/// cost_scaling_factor 10, robot_radius 0.2).
pub fn bench_costmap(n: u32, reps: usize) -> Result<CostmapBenchReport, BenchError> {
    let map = random_rectangles_map(n, 0.05, 0.10, 7);
    let cfg = CostmapConfig {
        footprint: FootprintSpec::Radius(0.2),
        plugins: vec![
            PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()),
            PluginConfig::Inflation(
                "inflation_layer".into(),
                InflationLayerConfig { inflation_radius: 0.55, cost_scaling_factor: 10.0, ..Default::default() },
            ),
        ],
        ..Default::default()
    };
    let mut lc = LayeredCostmap::from_config(&cfg)?;
    lc.set_map(&map)?;
    let robot = Pose2::new(1.0, 1.0, 0.0);
    lc.update_map(robot, 0.0)?;

    // The baseline: the same static overwrite, then costmap_2d's wavefront over the whole map.
    let static_costs: Costmap = lc
        .layer_mut::<crate::costmap::StaticLayer>("static_layer")
        .and_then(|s| s.grid().cloned())
        .ok_or_else(|| CostmapError::BadMap("static layer has no map".into()))?;
    let mut wave =
        WavefrontInflation::new(static_costs.resolution(), 0.55, lc.footprint().inscribed_radius(), 10.0, false);
    let mut baseline = static_costs.clone();
    let full = baseline.full_window();
    let mut err = None;

    // Both time the same work: reset the window, static overwrite, inflate (costmap_2d's
    // updateMap for a full-map update); ferrobase's layers are told to redo everything first.
    let baseline_ms = median_ms(reps, || {
        baseline.reset_window(full);
        baseline.data_mut().copy_from_slice(static_costs.data());
        wave.inflate(&mut baseline, full);
    });
    let ferrobase_ms = median_ms_with_setup(
        reps,
        &mut lc,
        |lc| lc.reset_layers(),
        |lc| {
            if let Err(e) = lc.update_map(robot, 0.0) {
                err = Some(e);
            }
        },
    );
    // The same on one thread, to show what the algorithm alone buys.
    if let Some(l) = lc.layer_mut::<InflationLayer>("inflation_layer") {
        l.set_threads(1);
    }
    let single_thread_ms = median_ms_with_setup(
        reps,
        &mut lc,
        |lc| lc.reset_layers(),
        |lc| {
            if let Err(e) = lc.update_map(robot, 0.0) {
                err = Some(e);
            }
        },
    );
    if let Some(e) = err {
        return Err(e.into());
    }

    let (mut differing, mut lower, mut max_diff) = (0, 0, 0u8);
    for (&a, &b) in lc.master().data().iter().zip(baseline.data()) {
        if a != b {
            differing += 1;
            lower += (a < b) as usize;
            max_diff = max_diff.max(a.abs_diff(b));
        }
    }

    // Map loading: write the map as map_saver would, then load it back.
    let dir = tempfile::Builder::new().prefix("ferrobase-bench").tempdir()?;
    let (_, yaml) = save_map(&map, &dir.path().join("bench"), SaveThresholds::default())?;
    let mut load_err = None;
    let load_ms = median_ms(reps, || {
        if let Err(e) = load_map(&yaml) {
            load_err = Some(e);
        }
    });
    let load_baseline_ms = median_ms(reps, || {
        let r = MapMetadata::from_file(&yaml).and_then(|m| decode_image(&m.image).map(|px| (m, px)));
        match r {
            Ok((m, px)) => {
                std::hint::black_box(map_server_style_convert(&px, &m));
            }
            Err(e) => load_err = Some(e),
        }
    });
    if let Some(e) = load_err {
        return Err(e.into());
    }

    Ok(CostmapBenchReport {
        size: n,
        reps,
        ferrobase_ms,
        baseline_ms,
        ratio: baseline_ms / ferrobase_ms,
        ferrobase_single_thread_ms: single_thread_ms,
        single_thread_ratio: baseline_ms / single_thread_ms,
        differing_cells: differing,
        ferrobase_lower_cells: lower,
        max_cost_difference: max_diff,
        load_ms,
        load_baseline_ms,
        load_ratio: load_baseline_ms / load_ms,
    })
}

/// map_server's `loadMapFromFile` loop: per pixel, per channel, in doubles.
pub fn map_server_style_convert(px: &crate::map::Pixels, m: &MapMetadata) -> Vec<i8> {
    use crate::map::MapMode;
    let n = px.channels as usize;
    let (w, h) = (px.width as usize, px.height as usize);
    let avg_channels = if m.mode == MapMode::Trinary || !px.has_alpha { n } else { n - 1 };
    let mut out = vec![0i8; w * h];
    for j in 0..h {
        for i in 0..w {
            let p = &px.data[(j * w + i) * n..][..n];
            let mut sum = 0u32;
            for &c in &p[..avg_channels] {
                sum += c as u32;
            }
            let mut avg = sum as f64 / avg_channels as f64;
            let alpha = if n == 1 { 1 } else { p[n - 1] as i32 };
            if m.negate {
                avg = 255.0 - avg;
            }
            let value: i32 = if m.mode == MapMode::Raw {
                avg as i32
            } else {
                let occ = (255.0 - avg) / 255.0;
                if occ > m.occupied_thresh {
                    100
                } else if occ < m.free_thresh {
                    0
                } else if m.mode == MapMode::Trinary || alpha < 1 {
                    -1
                } else {
                    (1.0 + 98.0 * (occ - m.free_thresh) / (m.occupied_thresh - m.free_thresh)) as i32
                }
            };
            out[(h - j - 1) * w + i] = value as i8;
        }
    }
    out
}
