//! `ferrobase map …`: maps in the map_server format.

use super::emit;
use anyhow::{Context, Result};
use clap::Subcommand;
use ferrobase::map::load_map;
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(Subcommand)]
pub(crate) enum MapCommand {
    /// Print a map's metadata and cell counts; optionally dump its OccupancyGrid data or a PNG.
    Show {
        /// The map YAML.
        #[arg(long)]
        map: PathBuf,
        /// Write the OccupancyGrid data as map_server publishes it (int8, row-major from (0,0)).
        #[arg(long)]
        dump_occupancy: Option<PathBuf>,
        /// Write a PNG of the map (as map_saver would draw it).
        #[arg(long)]
        png: Option<PathBuf>,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Save the map a ROS map topic serves, as map_saver does (`-f name`, `--occ`, `--free`, `map:=…`).
    #[cfg(feature = "ros1")]
    Save(super::ros::NodeArgs),
}

/// Runs a `map` subcommand.
pub(crate) fn run(command: MapCommand) -> Result<()> {
    match command {
        MapCommand::Show { map, dump_occupancy, png, json } => {
            map_show(&map, dump_occupancy.as_deref(), png.as_deref(), json)
        }
        #[cfg(feature = "ros1")]
        MapCommand::Save(a) => Ok(ferrobase::ros::map_server::save(&a.args)?),
    }
}

pub(crate) fn map_show(map: &Path, dump: Option<&Path>, png: Option<&Path>, json: bool) -> Result<()> {
    let loaded = load_map(map)?;
    let g = &loaded.grid;
    let c = g.counts();
    if let Some(p) = dump {
        let bytes: Vec<u8> = g.data.iter().map(|&v| v as u8).collect();
        std::fs::write(p, bytes).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = png {
        let (w, h) = (g.info.width as usize, g.info.height as usize);
        let mut px = Vec::with_capacity(w * h);
        for y in (0..h).rev() {
            px.extend(g.data[y * w..(y + 1) * w].iter().map(|&v| match v {
                0 => 254u8,
                100 => 0,
                -1 => 205,
                v => 255u8.saturating_sub((v.clamp(0, 100) as u32 * 255 / 100) as u8),
            }));
        }
        image::GrayImage::from_raw(w as u32, h as u32, px)
            .context("image size")?
            .save_with_format(p, image::ImageFormat::Png)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    let o = g.info.origin;
    let value = json!({
        "width": g.info.width, "height": g.info.height, "resolution": g.info.resolution as f64,
        "origin": [o.x, o.y, o.yaw], "free": c.free, "occupied": c.occupied, "unknown": c.unknown, "other": c.other,
        "mode": loaded.metadata.mode, "image": loaded.metadata.image,
    });
    let human = format!(
        "{}: {}x{} cells at {} m/cell, origin ({}, {}, {}); {} free, {} occupied, {} unknown, {} other",
        map.display(),
        g.info.width,
        g.info.height,
        g.info.resolution,
        o.x,
        o.y,
        o.yaw,
        c.free,
        c.occupied,
        c.unknown,
        c.other
    );
    emit(json, value, human);
    Ok(())
}
