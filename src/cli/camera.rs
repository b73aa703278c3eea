//! `ferrobase camera capture`: one RGB-D frame of a world from a pose, as PNGs.

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use ferrobase::geometry::Pose2;
use ferrobase::sim::{Simulator, World};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Subcommand)]
pub enum CameraCommand {
    /// Render the simulated RGB-D camera at a pose: colour PNG, optionally depth (16-bit mm PNG).
    Capture {
        /// The world file.
        #[arg(long)]
        world: PathBuf,
        /// Robot pose x,y,yaw (metres, radians, map frame).
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Simulated time (where the people are), seconds.
        #[arg(long, default_value_t = 0.0)]
        time: f64,
        /// Colour image out.
        #[arg(long)]
        out: PathBuf,
        /// Depth image out (16-bit grey PNG, millimetres, 0 = no reading).
        #[arg(long)]
        depth: Option<PathBuf>,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Capture this many times and report the mean time (the last frame is written).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

fn parse_pose(s: &str) -> Result<Pose2> {
    let v: Vec<f64> =
        s.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().context("--pose x,y,yaw")?;
    match v.as_slice() {
        [x, y, yaw] if v.iter().all(|a| a.is_finite()) => Ok(Pose2::new(*x, *y, *yaw)),
        _ => bail!("--pose needs three finite numbers x,y,yaw, got '{s}'"),
    }
}

pub fn run(cmd: CameraCommand) -> Result<()> {
    match cmd {
        CameraCommand::Capture { world, pose, time, out, depth, seed, repeat, json } => {
            let pose = parse_pose(&pose)?;
            let w = World::load(&world)?;
            let mut sim = Simulator::new(w, seed)?;
            sim.teleport(pose);
            while sim.time() + 1e-9 < time {
                sim.step(ferrobase::geometry::Twist2::ZERO, (time - sim.time()).min(0.05));
                sim.teleport(pose);
            }
            sim.scene()?; // load photos outside the timing
            let t = Instant::now();
            let mut f = sim.capture_rgbd()?;
            for _ in 1..repeat {
                f = sim.capture_rgbd()?;
            }
            let ms = t.elapsed().as_secs_f64() * 1e3 / repeat.max(1) as f64;
            f.color.save(&out).with_context(|| format!("writing {}", out.display()))?;
            if let Some(p) = &depth {
                let mm: Vec<u16> = f
                    .depth
                    .data
                    .iter()
                    .map(|&d| if d.is_finite() && d > 0.0 { (d * 1000.0).round().min(65535.0) as u16 } else { 0 })
                    .collect();
                let img = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(
                    f.depth.width as u32,
                    f.depth.height as u32,
                    mm,
                )
                .context("depth buffer")?;
                img.save(p).with_context(|| format!("writing {}", p.display()))?;
            }
            let valid = f.depth.data.iter().filter(|d| d.is_finite()).count();
            if json {
                println!(
                    "{}",
                    json!({"pose": [pose.x, pose.y, pose.yaw], "colour": [f.color.width(), f.color.height()],
                        "depth": [f.depth.width, f.depth.height], "valid_depth_fraction": valid as f64 / f.depth.data.len() as f64,
                        "millis": ms, "out": out, "depth_out": depth})
                );
            } else {
                println!(
                    "{}x{} colour + {}x{} depth ({:.0} % valid) at ({:.2}, {:.2}, {:.2}) in {:.1} ms → {}",
                    f.color.width(),
                    f.color.height(),
                    f.depth.width,
                    f.depth.height,
                    100.0 * valid as f64 / f.depth.data.len() as f64,
                    pose.x,
                    pose.y,
                    pose.yaw,
                    ms,
                    out.display()
                );
            }
            Ok(())
        }
    }
}

/// `ferrobase bench camera`: median render time per frame at eight poses along random reachable
/// goals' start points, full and reduced resolution, with and without the hazards.
pub(crate) fn bench_camera(world: &std::path::Path, reps: usize, json: bool) -> Result<()> {
    let full = World::load(world)?;
    let mut reduced = full.clone();
    (reduced.camera.colour_width, reduced.camera.colour_height) = (320, 240);
    (reduced.camera.depth_width, reduced.camera.depth_height) = (160, 120);
    let bare = |w: &World| {
        let mut b = w.clone();
        b.hazards.clear();
        b.floor_areas.clear();
        b.floor = Default::default();
        b
    };
    // Poses: the start, then free cells of the map picked by a seeded RNG (the same for all rows).
    let sim = Simulator::new(full.clone(), 1)?;
    let mut rng = ferrobase::sim::goal_rng(1);
    let mut poses = vec![sim.true_pose()];
    let fp = sim.footprint.points().to_vec();
    let info = sim.map.grid.info;
    while poses.len() < 8 {
        use rand::Rng;
        let x = info.origin.x + rng.gen_range(0.0..info.width as f64 * info.resolution as f64);
        let y = info.origin.y + rng.gen_range(0.0..info.height as f64 * info.resolution as f64);
        let p = Pose2::new(x, y, rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI));
        let free = sim.truth.hazard_class_at(x, y) == ferrobase::sim::HazardClass::Free;
        if free && !sim.truth.collides(&fp, p, &[]) {
            poses.push(p);
        }
    }
    let time = |w: World| -> Result<f64> {
        let mut s = Simulator::new(w, 1)?;
        s.scene()?;
        let mut ms = Vec::new();
        for p in &poses {
            s.teleport(*p);
            for _ in 0..reps.max(1) {
                let t = Instant::now();
                s.capture_rgbd()?;
                ms.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        ms.sort_by(f64::total_cmp);
        Ok(ms[ms.len() / 2])
    };
    let (hf, bf, hr, br) = (time(full.clone())?, time(bare(&full))?, time(reduced.clone())?, time(bare(&reduced))?);
    let c = &full.camera;
    let out = json!({
        "world": world,
        "poses": poses.len(),
        "reps": reps,
        "full": {"colour": [c.colour_width, c.colour_height], "depth": [c.depth_width, c.depth_height],
                 "hazards_ms": hf, "baseline_ms": bf, "ratio": hf / bf.max(1e-9)},
        "reduced": {"colour": [320, 240], "depth": [160, 120], "hazards_ms": hr, "baseline_ms": br, "ratio": hr / br.max(1e-9),
                    "speedup_over_full": hf / hr.max(1e-9)},
    });
    let human = format!(
        "camera render, median per frame: {}x{} + {}x{}: {hf:.1} ms with hazards, {bf:.1} ms without (x{:.2}); \
         320x240 + 160x120: {hr:.1} ms with hazards, {br:.1} ms without (x{:.2}); reduced is {:.1}x faster",
        c.colour_width,
        c.colour_height,
        c.depth_width,
        c.depth_height,
        hf / bf.max(1e-9),
        hr / br.max(1e-9),
        hf / hr.max(1e-9)
    );
    super::emit(json, out, human);
    Ok(())
}
