//! `ferrobase costmap`: a costmap from a map and costmap_2d parameters.

use super::{emit, parse_pose};
use anyhow::{Context, Result};
use clap::Args;
use ferrobase::costmap::config::CostmapConfig;
use ferrobase::costmap::params::costmap_config_from_yaml;
use ferrobase::costmap::{render_png, LayeredCostmap};
use ferrobase::geometry::Pose2;
use ferrobase::map::load_map;
use ferrobase::params::load_files as load_param_files;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub(crate) struct CostmapArgs {
    /// The map YAML.
    #[arg(long)]
    pub(crate) map: PathBuf,
    /// costmap_2d parameter files, loaded in order (repeatable).
    #[arg(long)]
    pub(crate) params: Vec<PathBuf>,
    /// The costmap namespace to read from the parameter files.
    #[arg(long, default_value = "global_costmap")]
    pub(crate) ns: String,
    /// Robot pose x,y[,yaw] (centre of a rolling window; footprint clearing).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) robot: Option<String>,
    /// Write a PNG in rviz's costmap colours.
    #[arg(long)]
    pub(crate) png: Option<PathBuf>,
    /// Write the master grid (u8, row-major from (0,0), no header).
    #[arg(long)]
    pub(crate) dump: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Builds the costmap the way `ferrobase costmap` does; returns it with the time it took (ms).
pub(crate) fn build_costmap(
    map: &Path,
    params: &[PathBuf],
    ns: &str,
    robot: Option<&str>,
) -> Result<(LayeredCostmap, Vec<String>, f64)> {
    let loaded = load_map(map)?;
    let cfg = if params.is_empty() {
        // No parameters: a static layer and costmap_2d's default inflation.
        CostmapConfig::default()
    } else {
        let files: Vec<&Path> = params.iter().map(|p| p.as_path()).collect();
        let (tree, duplicates) = load_param_files(&files, ns)?;
        let mut cfg = costmap_config_from_yaml(&tree, ns)?;
        cfg.warnings.splice(0..0, duplicates);
        cfg
    };
    for w in &cfg.warnings {
        eprintln!("warning: {w}");
    }
    let start = Instant::now();
    let mut lc = LayeredCostmap::from_config(&cfg)?;
    lc.set_map(&loaded.grid)?;
    let robot = match robot {
        Some(s) => parse_pose(s)?,
        None => {
            let i = loaded.grid.info;
            let r = i.resolution as f64;
            Pose2::new(i.origin.x + i.width as f64 * r / 2.0, i.origin.y + i.height as f64 * r / 2.0, 0.0)
        }
    };
    lc.update_map(robot, 0.0)?;
    Ok((lc, cfg.warnings, start.elapsed().as_secs_f64() * 1e3))
}

pub(crate) fn run(a: &CostmapArgs) -> Result<()> {
    let (lc, warnings, millis) = build_costmap(&a.map, &a.params, &a.ns, a.robot.as_deref())?;
    let m = lc.master();
    if let Some(p) = &a.png {
        render_png(m, p).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.dump {
        std::fs::write(p, m.data()).with_context(|| format!("writing {}", p.display()))?;
    }
    let (ox, oy) = m.origin();
    let fp = lc.footprint();
    let mut hist = [0usize; 4];
    for &v in m.data() {
        match v {
            0 => hist[0] += 1,
            253 => hist[1] += 1,
            254 => hist[2] += 1,
            255 => hist[3] += 1,
            _ => {}
        }
    }
    let value = json!({
        "size_x": m.size_x(), "size_y": m.size_y(), "resolution": m.resolution(), "origin": [ox, oy],
        "inscribed_radius": fp.inscribed_radius(), "circumscribed_radius": fp.circumscribed_radius(),
        "millis": millis, "layers": lc.layer_names(), "warnings": warnings,
        "free": hist[0], "inscribed": hist[1], "lethal": hist[2], "unknown": hist[3],
    });
    let human = format!(
        "costmap {}x{} at {} m/cell, origin ({ox}, {oy}); layers {:?}; inscribed {:.6} m, circumscribed {:.6} m; built in {millis:.1} ms",
        m.size_x(),
        m.size_y(),
        m.resolution(),
        lc.layer_names(),
        fp.inscribed_radius(),
        fp.circumscribed_radius()
    );
    emit(a.json, value, human);
    Ok(())
}
