//! What the laser misses, in the simulator: hazard parsing, the laser ignoring what lies below
//! its plane and mostly passing glass, the camera seeing low obstacles, drops and slow zones
//! (colour, depth, per-pixel truth), the bumper and cliff sensors, and the shipped hazard worlds
//! (every room reachable; the counts the issue asks for).

use ferrobase::geometry::{Point2, Pose2, Twist2};
use ferrobase::sim::*;
use rand::SeedableRng;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

/// A lab world (no people, the shipped lab map) starting at (1, 6.2) facing east, with `extra`
/// YAML appended (hazards, floors) and a small camera.
fn lab_world(dir: &Path, extra: &str) -> Result<World, WorldError> {
    let map = std::fs::canonicalize("maps/lab.yaml").expect("lab map");
    let text = format!(
        "map: {}\nrooms:\n  - {{name: lab, polygon: [[0.1, 0.1], [7.4, 0.1], [7.4, 9], [0.1, 9]]}}\n\
         robot: {{radius: 0.2, base: {{type: omni3, wheel_distance: 0.2, wheel_radius: 0.05}}, max_wheel_speed: 0.8, max_wheel_accel: 2.0}}\n\
         laser: {{angle_min: -2.356, angle_max: 2.356, beams: 181, range_min: 0.05, range_max: 8.0, rate_hz: 10, height: 0.3}}\n\
         start: [1.0, 6.2, 0.0]\n\
         camera: {{colour_width: 160, colour_height: 120, depth_width: 128, depth_height: 106}}\n{extra}",
        map.display()
    );
    let p: PathBuf = dir.join("w.world.yaml");
    std::fs::write(&p, text).expect("write");
    World::load(&p)
}

const BOX: &str = "  - {kind: low_obstacle, polygon: [[3.0, 5.8], [3.3, 5.8], [3.3, 6.6], [3.0, 6.6]], height: 0.1}\n";

#[test]
fn bad_hazards_are_refused_naming_the_key() {
    let d = tempfile::tempdir().expect("tempdir");
    let e =
        lab_world(d.path(), "hazards:\n  - {kind: pothole, polygon: [[0, 0], [1, 0], [1, 1]]}\n").expect_err("kind");
    assert!(
        matches!(&e, WorldError::UnknownName { key, name, .. } if key == "hazards[0].kind" && name == "pothole"),
        "{e}"
    );
    let e = lab_world(d.path(), "hazards:\n  - {kind: low_obstacle, polygon: [[0, 0], [1, 0]], height: 0.1}\n")
        .expect_err("polygon");
    assert!(matches!(&e, WorldError::BadValue { key, .. } if key == "hazards[0].polygon"), "{e}");
    let e = lab_world(
        d.path(),
        &format!("hazards:\n{BOX}  - {{kind: low_obstacle, polygon: [[0, 0], [1, 0], [1, 1]], height: 0.5}}\n"),
    )
    .expect_err("height");
    assert!(matches!(&e, WorldError::BadValue { key, .. } if key == "hazards[1].height"), "{e}");
    let e = lab_world(d.path(), "floor: {material: marble}\n").expect_err("floor");
    assert!(matches!(&e, WorldError::UnknownName { key, .. } if key == "floor.material"), "{e}");
    let e = lab_world(d.path(), "hazards:\n  - {kind: slow_zone, polygon: [[0, 0], [1, 0], [1, 1]], material: wet}\n")
        .expect_err("safe_speed");
    assert!(matches!(&e, WorldError::BadValue { key, .. } if key == "hazards[0].safe_speed"), "{e}");
}

#[test]
fn the_laser_ignores_low_obstacles_and_drops_and_mostly_passes_glass() {
    let d = tempfile::tempdir().expect("tempdir");
    let plain = Simulator::new(lab_world(d.path(), "").expect("world"), 1).expect("sim");
    let hazards = format!(
        "hazards:\n{BOX}  - {{kind: drop, polygon: [[4.0, 5.8], [4.5, 5.8], [4.5, 6.6], [4.0, 6.6]], depth: 0.5}}\n\
         \x20 - {{kind: glass, from: [2.0, 7.0], to: [2.0, 8.0]}}\n"
    );
    let s = Simulator::new(lab_world(d.path(), &hazards).expect("world"), 1).expect("sim");
    let o = Point2::new(1.0, 6.2);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let east = s.truth.cast_laser(o, 0.0, 8.0, &[], &mut rng);
    assert_eq!(east, plain.truth.cast(o, 0.0, 8.0, &[]), "the box and the drop are below the laser plane");
    assert!(east > 4.0, "the ray goes past the box at 2 m: {east}");
    // Toward the pane (1 m east, 1.3 m north): it returns at the pane about 15 % of the time.
    let a = (7.5f64 - 6.2).atan2(1.0);
    let at_pane = (1.0f64).hypot(1.3);
    let n = 4000;
    let stopped = (0..n).filter(|_| (s.truth.cast_laser(o, a, 8.0, &[], &mut rng) - at_pane).abs() < 0.02).count();
    let frac = stopped as f64 / n as f64;
    assert!((frac - 0.15).abs() < 0.03, "returns at the pane: {frac}");
    assert!(s.truth.cast(o, a, 8.0, &[]) > at_pane + 0.1, "cast (no laser) sees through glass");
    // Ground truth
    assert_eq!(s.truth.material_at(3.1, 6.2), Material::LowObstacle);
    assert_eq!(s.truth.height_at(3.1, 6.2), 0.1);
    assert_eq!(s.truth.height_at(4.2, 6.2), -0.5);
    assert_eq!(s.truth.hazard_class_at(4.2, 6.2), HazardClass::Lethal(LethalKind::Drop));
    assert_eq!(s.truth.hazard_class_at(2.0, 6.2), HazardClass::Free);
    let r = s.truth.hazard_raster([0.0, 5.0], 0.1, 50, 40);
    assert_eq!(r.at(31, 12), Some(HazardClass::Lethal(LethalKind::LowObstacle)));
    assert_eq!(r.at(20, 25), Some(HazardClass::Lethal(LethalKind::Glass)), "a 1.5 cm pane marks the cells it crosses");
    assert_eq!(r.at(10, 12), Some(HazardClass::Free));
}

/// Colour, depth and labels at the start pose (facing east) of a world.
fn frame(world: World) -> (ferrobase::perception::RgbdCapture, LabelImage) {
    let mut s = Simulator::new(world, 1).expect("sim");
    s.capture_labelled().expect("capture")
}

#[test]
fn the_camera_sees_low_obstacles_drops_and_slow_zones() {
    let d = tempfile::tempdir().expect("tempdir");
    let (plain, plain_labels) = frame(lab_world(d.path(), "").expect("world"));
    assert_eq!(plain_labels.count(PixelClass::LowObstacle), 0);
    // A box 2 m ahead: depth shorter than the floor it hides; labelled.
    let (b, bl) = frame(lab_world(d.path(), &format!("hazards:\n{BOX}")).expect("world"));
    assert!(bl.count(PixelClass::LowObstacle) > 50, "{}", bl.count(PixelClass::LowObstacle));
    let closer = b
        .depth
        .data
        .iter()
        .zip(&plain.depth.data)
        .filter(|(a, p)| a.is_finite() && p.is_finite() && **a < **p - 0.1)
        .count();
    assert!(closer > 50, "depth pixels on the box: {closer}");
    // A drop 2 m ahead: depth sees the lower floor, farther than the floor was.
    let drop = "hazards:\n  - {kind: drop, polygon: [[3.0, 5.6], [4.0, 5.6], [4.0, 6.8], [3.0, 6.8]], depth: 0.5}\n";
    let (dr, dl) = frame(lab_world(d.path(), drop).expect("world"));
    assert!(dl.count(PixelClass::Drop) > 50);
    let farther = dr
        .depth
        .data
        .iter()
        .zip(&plain.depth.data)
        .filter(|(a, p)| a.is_finite() && p.is_finite() && **a > **p + 0.1)
        .count();
    assert!(farther > 50, "depth pixels on the lower floor: {farther}");
    // A rug: labelled, and drawn unlike the floor under it.
    let rug = "hazards:\n  - {kind: slow_zone, polygon: [[2.0, 5.5], [3.5, 5.5], [3.5, 6.9], [2.0, 6.9]], material: rug, safe_speed: 0.2}\n";
    let (r, rl) = frame(lab_world(d.path(), rug).expect("world"));
    let mut diff = (0.0, 0usize);
    for (i, &c) in rl.data.iter().enumerate() {
        if c == PixelClass::Rug as u8 {
            let (u, v) = ((i % rl.width) as u32, (i / rl.width) as u32);
            let (a, p) = (r.color.get_pixel(u, v).0, plain.color.get_pixel(u, v).0);
            diff.0 += a.iter().zip(p).map(|(x, y)| (*x as f64 - y as f64).abs()).sum::<f64>() / 3.0;
            diff.1 += 1;
        }
    }
    assert!(diff.1 > 100, "rug pixels: {}", diff.1);
    assert!(diff.0 / diff.1 as f64 > 20.0, "mean colour difference on the rug: {}", diff.0 / diff.1 as f64);
    assert_eq!(plain_labels.count(PixelClass::Rug), 0);
    // The depth of a rug is the floor's: slow zones are flat.
    let same = r
        .depth
        .data
        .iter()
        .zip(&plain.depth.data)
        .filter(|(a, p)| a.is_finite() && p.is_finite() && (**a - **p).abs() > 0.1)
        .count();
    assert!(same < 20, "{same}");
}

#[test]
fn glass_gives_depth_holes_and_is_labelled() {
    let d = tempfile::tempdir().expect("tempdir");
    let pane = "hazards:\n  - {kind: glass, from: [2.5, 5.0], to: [2.5, 7.5], height: 2.0, depth_hole: 1.0}\n";
    let (g, gl) = frame(lab_world(d.path(), pane).expect("world"));
    let (plain, _) = frame(lab_world(d.path(), "").expect("world"));
    assert!(gl.count(PixelClass::Glass) > 1000, "{}", gl.count(PixelClass::Glass));
    let valid = |f: &ferrobase::perception::RgbdCapture| f.depth.data.iter().filter(|v| v.is_finite()).count();
    assert!(valid(&g) + 1000 < valid(&plain), "holes through the pane: {} vs {}", valid(&g), valid(&plain));
}

#[test]
fn laser_only_stack_bumps_a_low_obstacle_and_a_cliff_sensor_stops_it_before_a_drop() {
    let d = tempfile::tempdir().expect("tempdir");
    let params = ferrobase::params::Value::Null;
    let goal = Pose2::new(5.5, 6.2, 0.0);
    let mut ns =
        NavSim::new(lab_world(d.path(), &format!("hazards:\n{BOX}")).expect("world"), 2, &params).expect("navsim");
    let r = ns.run_goal(goal, None, 30.0);
    let bump = r.events.iter().find_map(|e| match e.kind {
        HazardEventKind::Bump { point, what } => Some((point, what)),
        _ => None,
    });
    let (point, what) = bump.expect("a bumper contact");
    assert_eq!(what, ContactWith::LowObstacle);
    assert!((point[0] - 3.0).abs() < 0.05 && (point[1] - 6.2).abs() < 0.4, "contact at {point:?}");
    assert_eq!(HazardCounts::of(&r.events).hazard_contacts, r.collisions);

    let drop = "hazards:\n  - {kind: drop, polygon: [[3.0, 4.8], [4.0, 4.8], [4.0, 7.6], [3.0, 7.6]], depth: 0.5}\n";
    let mut ns = NavSim::new(lab_world(d.path(), drop).expect("world"), 2, &params).expect("navsim");
    let r = ns.run_goal(goal, None, 30.0);
    assert!(r.events.iter().any(|e| matches!(e.kind, HazardEventKind::Cliff { .. })), "{:?}", r.events);
    assert!(!r.events.iter().any(|e| matches!(e.kind, HazardEventKind::Fall)));
    assert!(!ns.sim.fallen());
    let p = ns.sim.true_pose();
    assert!(p.x + 0.2 < 3.0 && p.x > 2.0, "stopped before the edge at x = 3: {p:?}");
}

#[test]
fn backing_into_a_drop_is_a_fall_and_a_fast_cable_crossing_is_an_incident() {
    let d = tempfile::tempdir().expect("tempdir");
    let extra = "hazards:\n  - {kind: drop, polygon: [[3.0, 4.8], [4.0, 4.8], [4.0, 7.6], [3.0, 7.6]], depth: 0.5}\n\
                 \x20 - {kind: slow_zone, polygon: [[1.98, 7.0], [2.02, 7.0], [2.02, 8.0], [1.98, 8.0]], material: cable, safe_speed: 0.1}\n";
    let over = "hazards:\n  - {kind: drop, polygon: [[0.5, 5.8], [1.5, 5.8], [1.5, 6.6], [0.5, 6.6]], depth: 0.5}\n";
    let refused = Simulator::new(lab_world(d.path(), over).expect("world"), 1);
    assert!(matches!(refused, Err(SimError::StartInCollision { .. })), "a start over a drop is refused");
    let mut s = Simulator::new(lab_world(d.path(), extra).expect("world"), 1).expect("sim");
    // Facing west, the cliff sensors look away from the drop: backing east falls in.
    s.teleport(Pose2::new(2.5, 6.2, std::f64::consts::PI));
    for _ in 0..100 {
        s.step(Twist2::new(-0.3, 0.0, 0.0), 0.05);
    }
    assert!(s.fallen());
    assert_eq!(HazardCounts::of(s.events()).falls, 1);
    let x = s.true_pose().x;
    for _ in 0..20 {
        s.step(Twist2::new(0.3, 0.0, 0.0), 0.05);
    }
    assert_eq!(s.true_pose().x, x, "a fallen robot does not move");
    // Across the cable at 0.4 m/s: one incident; at 0.05 m/s: none.
    for (speed, incidents) in [(0.4, 1), (0.05, 0)] {
        s.teleport(Pose2::new(1.4, 7.5, 0.0));
        let before = HazardCounts::of(s.events()).slow_incidents;
        for _ in 0..(1.2 / speed / 0.05) as usize {
            s.step(Twist2::new(speed, 0.0, 0.0), 0.05);
        }
        assert!(s.true_pose().x > 2.2, "crossed: {:?}", s.true_pose());
        assert_eq!(HazardCounts::of(s.events()).slow_incidents - before, incidents, "at {speed} m/s");
    }
}

#[test]
fn the_bumper_feels_glass_and_the_camera_hook_gets_frames() {
    let d = tempfile::tempdir().expect("tempdir");
    let pane = "hazards:\n  - {kind: glass, from: [2.0, 5.0], to: [2.0, 7.5]}\n";
    let mut s = Simulator::new(lab_world(d.path(), pane).expect("world"), 1).expect("sim");
    let mut contact = None;
    for _ in 0..100 {
        let f = s.step(Twist2::new(0.3, 0.0, 0.0), 0.05);
        contact = contact.or(f.base.bumper);
    }
    let c = contact.expect("the bumper touched the pane");
    assert_eq!(c.what, ContactWith::Glass);
    assert!((c.point[0] - 2.0).abs() < 0.03, "{c:?}");
    assert!(s.true_pose().x < 1.8);

    let mut ns =
        NavSim::new(lab_world(d.path(), "").expect("world"), 2, &ferrobase::params::Value::Null).expect("navsim");
    let frames = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counter = frames.clone();
    ns.set_camera(
        2.0,
        Some(Box::new(move |t: CameraTick<'_>| {
            assert_eq!(t.frame.color.width(), 160);
            counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })),
    )
    .expect("camera");
    assert!(ns.set_camera(0.0, None).is_err());
    let r = ns.run_goal(Pose2::new(3.0, 6.2, 0.0), None, 30.0);
    assert!(r.success, "{}", r.reason);
    let n = frames.load(std::sync::atomic::Ordering::Relaxed);
    let expected = r.time_s * 2.0;
    assert!((n as f64 - expected).abs() <= 2.0, "{n} frames in {} s", r.time_s);
    assert!(ns.last_capture().is_some());
}

/// Whether every room of a world has a cell a robot of its radius reaches from the start,
/// avoiding everything lethal (walls, tables, obstacles, low obstacles, glass, drops).
fn unreachable_rooms(path: &str) -> Vec<String> {
    let w = World::load(Path::new(path)).expect("world");
    let s = Simulator::new(w, 0).expect("sim");
    let info = &s.map.grid.info;
    let res = 0.05;
    let (ox, oy) = (info.origin.x, info.origin.y);
    let (nx, ny) = (info.width as usize, info.height as usize);
    let r = s.truth.hazard_raster([ox, oy], res, nx, ny);
    let radius = s.footprint.circumscribed_radius();
    let k = (radius / res).ceil() as i64;
    let mut blocked = vec![false; nx * ny];
    for j in 0..ny as i64 {
        for i in 0..nx as i64 {
            if r.cells[j as usize * nx + i as usize].is_lethal() {
                for dj in -k..=k {
                    for di in -k..=k {
                        let (a, b) = (i + di, j + dj);
                        if (di * di + dj * dj) as f64 * res * res <= radius * radius
                            && a >= 0
                            && b >= 0
                            && (a as usize) < nx
                            && (b as usize) < ny
                        {
                            blocked[b as usize * nx + a as usize] = true;
                        }
                    }
                }
            }
        }
    }
    let cell = |x: f64, y: f64| (((x - ox) / res) as usize, ((y - oy) / res) as usize);
    let start = cell(s.world.start[0], s.world.start[1]);
    let mut seen = vec![false; nx * ny];
    let mut q = VecDeque::from([start]);
    seen[start.1 * nx + start.0] = true;
    while let Some((i, j)) = q.pop_front() {
        for (a, b) in [(i + 1, j), (i.wrapping_sub(1), j), (i, j + 1), (i, j.wrapping_sub(1))] {
            if a < nx && b < ny && !seen[b * nx + a] && !blocked[b * nx + a] {
                seen[b * nx + a] = true;
                q.push_back((a, b));
            }
        }
    }
    s.world
        .rooms
        .iter()
        .filter(|room| {
            !(0..nx * ny).any(|c| {
                let (x, y) = (ox + ((c % nx) as f64 + 0.5) * res, oy + ((c / nx) as f64 + 0.5) * res);
                seen[c] && ferrobase::geometry::point_in_polygon(&room.polygon, x, y)
            })
        })
        .map(|room| room.name.clone())
        .collect()
}

#[test]
fn shipped_hazard_worlds_have_the_hazards_and_every_room_stays_reachable() {
    for path in
        ["maps/office_hazards.world.yaml", "maps/lab_hazards.world.yaml", "maps/heldout_office_hazards.world.yaml"]
    {
        let w = World::load(Path::new(path)).expect("world");
        let count = |f: fn(&HazardSpec) -> bool| w.hazards.iter().filter(|h| f(h)).count();
        assert!(count(|h| matches!(h, HazardSpec::LowObstacle { .. })) >= 6, "{path}");
        assert!(count(|h| matches!(h, HazardSpec::Glass { .. })) >= 2, "{path}");
        assert!(count(|h| matches!(h, HazardSpec::SlowZone { .. })) >= 3, "{path}");
        assert!(count(|h| matches!(h, HazardSpec::Drop { .. })) >= 1, "{path}");
        assert_eq!(unreachable_rooms(path), Vec::<String>::new(), "{path}");
    }
    // The held-out world's looks are not the training worlds'.
    let looks = |path: &str| {
        let w = World::load(Path::new(path)).expect("world");
        let mut v: Vec<String> = w
            .hazards
            .iter()
            .filter_map(|h| match h {
                HazardSpec::LowObstacle { look, .. } => Some(format!("low {:?} {:?}", look.texture, look.colour)),
                HazardSpec::SlowZone { material: SlowMaterial::Cable, look, .. } => {
                    Some(format!("cable {:?}", look.colour))
                }
                _ => None,
            })
            .collect();
        v.extend(
            w.floor_areas.iter().chain([&w.floor]).map(|f| format!("floor {:?} {:?}", f.material, f.look.texture)),
        );
        v
    };
    let training: Vec<String> =
        [looks("maps/office_hazards.world.yaml"), looks("maps/lab_hazards.world.yaml")].concat();
    let new = looks("maps/heldout_office_hazards.world.yaml").into_iter().filter(|l| !training.contains(l)).count();
    assert!(new >= 3, "held-out looks not seen in training: {new}");
}
