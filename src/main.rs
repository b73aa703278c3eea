//! The `ferrobase` command line.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use ferrobase::costmap::config::CostmapConfig;
use ferrobase::costmap::params::{costmap_config_from_yaml, load_param_files};
use ferrobase::costmap::{render_png, LayeredCostmap};
use ferrobase::geometry::Pose2;
use ferrobase::map::load_map;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "ferrobase",
    version,
    about = "A Rust drop-in for the ROS 1 navigation stack"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect maps in the map_server format.
    Map {
        #[command(subcommand)]
        command: MapCommand,
    },
    /// Build a costmap from a map and costmap_2d parameters.
    Costmap(CostmapArgs),
    /// Benchmarks against in-repo baselines, measured in the same run.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
}

#[derive(Subcommand)]
enum MapCommand {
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
}

#[derive(Args)]
struct CostmapArgs {
    /// The map YAML.
    #[arg(long)]
    map: PathBuf,
    /// costmap_2d parameter files, loaded in order (repeatable).
    #[arg(long)]
    params: Vec<PathBuf>,
    /// The costmap namespace to read from the parameter files.
    #[arg(long, default_value = "global_costmap")]
    ns: String,
    /// Robot pose x,y[,yaw] (centre of a rolling window; footprint clearing).
    #[arg(long)]
    robot: Option<String>,
    /// Write a PNG in rviz's costmap colours.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Write the master grid (u8, row-major from (0,0), no header).
    #[arg(long)]
    dump: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Full static + inflation update against costmap_2d's wavefront; map loading against map_server's loop.
    Costmap {
        /// Map side in cells.
        #[arg(long, default_value_t = 2000)]
        size: u32,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 15)]
        reps: usize,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

fn parse_pose(s: &str) -> Result<Pose2> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .with_context(|| format!("{t:?} in pose {s:?} is not a number"))
        })
        .collect::<Result<_>>()?;
    match v.as_slice() {
        [x, y] => Ok(Pose2::new(*x, *y, 0.0)),
        [x, y, yaw] => Ok(Pose2::new(*x, *y, *yaw)),
        _ => bail!("pose {s:?} must be x,y or x,y,yaw"),
    }
}

fn emit(json: bool, value: serde_json::Value, human: String) {
    if json {
        eprintln!("{human}");
        println!("{value}");
    } else {
        println!("{human}");
    }
}

fn map_show(map: &Path, dump: Option<&Path>, png: Option<&Path>, json: bool) -> Result<()> {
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

fn costmap(a: &CostmapArgs) -> Result<()> {
    let loaded = load_map(&a.map)?;
    let cfg = if a.params.is_empty() {
        // No parameters: a static layer and costmap_2d's default inflation.
        CostmapConfig::default()
    } else {
        let files: Vec<&Path> = a.params.iter().map(|p| p.as_path()).collect();
        let (tree, duplicates) = load_param_files(&files, &a.ns)?;
        let mut cfg = costmap_config_from_yaml(&tree, &a.ns)?;
        cfg.warnings.splice(0..0, duplicates);
        cfg
    };
    for w in &cfg.warnings {
        eprintln!("warning: {w}");
    }
    let start = Instant::now();
    let mut lc = LayeredCostmap::from_config(&cfg)?;
    lc.set_map(&loaded.grid)?;
    let robot = match &a.robot {
        Some(s) => parse_pose(s)?,
        None => {
            let i = loaded.grid.info;
            let r = i.resolution as f64;
            Pose2::new(
                i.origin.x + i.width as f64 * r / 2.0,
                i.origin.y + i.height as f64 * r / 2.0,
                0.0,
            )
        }
    };
    lc.update_map(robot, 0.0)?;
    let millis = start.elapsed().as_secs_f64() * 1e3;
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
        "millis": millis, "layers": lc.layer_names(), "warnings": cfg.warnings,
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

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Map {
            command:
                MapCommand::Show {
                    map,
                    dump_occupancy,
                    png,
                    json,
                },
        } => map_show(&map, dump_occupancy.as_deref(), png.as_deref(), json),
        Command::Costmap(a) => costmap(&a),
        Command::Bench {
            command: BenchCommand::Costmap { size, reps, json },
        } => {
            if size < 50 {
                bail!("--size must be at least 50");
            }
            let r = ferrobase::bench::bench_costmap(size, reps)?;
            let human = format!(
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
            );
            emit(json, serde_json::to_value(&r)?, human);
            Ok(())
        }
    }
}
