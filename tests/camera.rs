//! The simulator's RGB-D camera on the shipped office world: the depth image's range, noise and
//! holes, determinism, target projection end to end (a captured frame's true object box →
//! `project_target` → the object's map position, with camera tilt), and MACK finding the cup in a
//! captured frame with the fetch knowledge. Needs the vision cache (`scripts/setup.sh`) and, for
//! the MACK test, the fetch knowledge (`ferrobase mack build --set fetch`, run by scripts/test.sh).

use ferrobase::geometry::Pose2;
use ferrobase::mack::{iou, CnnEncoder, MatchConfig, Matcher, SlidingWindows};
use ferrobase::perception::projection::{project_target, ProjectionConfig};
use ferrobase::perception::segment::{segment_object, ObjectSegment, SegmentConfig, SegmentError};
use ferrobase::perception::RgbdCapture;
use ferrobase::sim::{object_box, Simulator, World, WorldError};
use std::path::{Path, PathBuf};

fn office() -> Simulator {
    Simulator::new(World::load(Path::new("maps/office.world.yaml")).unwrap(), 7).unwrap()
}

/// The office world with its text edited, in a temporary directory next to a copy of the map.
fn edited_office(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    for f in ["office.yaml", "office.pgm"] {
        std::fs::copy(Path::new("maps").join(f), dir.join(f)).unwrap();
    }
    let text = edit(std::fs::read_to_string("maps/office.world.yaml").unwrap());
    let p = dir.join("office.world.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

fn index_of(sim: &Simulator, label: &str, near: [f64; 2]) -> usize {
    sim.world
        .objects()
        .iter()
        .position(|o| o.label == label && (o.position[0] - near[0]).hypot(o.position[1] - near[1]) < 0.5)
        .unwrap_or_else(|| panic!("no {label} near {near:?}"))
}

/// Captures from `pose` and projects object `i`'s true box to the map.
fn locate(sim: &mut Simulator, i: usize, pose: Pose2) -> (RgbdCapture, [f64; 4], (f64, f64), f64) {
    sim.teleport(pose);
    let f = sim.capture_rgbd().unwrap();
    let scene = sim.scene().unwrap();
    let b = object_box(&sim.world, i, &scene.1[i], &f).unwrap();
    let est = project_target(
        b,
        &f.depth,
        &f.depth_intrinsics,
        &f.color_intrinsics,
        &f.depth_to_color,
        &f.depth_mount,
        (pose.x, pose.y, pose.yaw),
        &ProjectionConfig::default(),
    )
    .unwrap_or_else(|e| panic!("object {i} from {pose:?}: {e}"));
    let o = &sim.world.objects()[i];
    let err = (est.map_xy.0 - o.position[0]).hypot(est.map_xy.1 - o.position[1]);
    (f, b, est.map_xy, err)
}

fn facing(from: (f64, f64), to: [f64; 2]) -> Pose2 {
    Pose2::new(from.0, from.1, (to[1] - from.1).atan2(to[0] - from.0))
}

#[test]
fn a_captured_object_projects_to_its_map_position() {
    let mut sim = office();
    for (label, near, from) in [
        ("cup", [21.8, 17.0], (20.4, 16.6)),
        ("apple", [33.0, 16.85], (32.6, 15.3)),
        ("cup", [31.5, 22.05], (31.0, 20.6)),
    ] {
        let i = index_of(&sim, label, near);
        let target = sim.world.objects()[i].position;
        let (f, b, xy, err) = locate(&mut sim, i, facing(from, target));
        eprintln!("{label} at {target:?}: box {b:.1?}, projected to ({:.3}, {:.3}), error {err:.3} m", xy.0, xy.1);
        assert!(b[0] >= 0.0 && b[2] < f.color.width() as f64 && b[3] < f.color.height() as f64, "in view: {b:?}");
        assert!(err < 0.04, "{label}: error {err} m");
    }
}

fn segment(f: &RgbdCapture, b: [f64; 4], cfg: &SegmentConfig) -> Result<ObjectSegment, SegmentError> {
    let p = f.robot_pose;
    segment_object(
        b,
        &f.depth,
        &f.depth_intrinsics,
        &f.color_intrinsics,
        &f.depth_to_color,
        &f.depth_mount,
        (p.x, p.y, p.yaw),
        &ProjectionConfig::default(),
        cfg,
    )
}

/// A box like MACK's for a small object (e.g. [109, 240, 211, 291] for an apple at x 97–135):
/// twice the object's width with the object at one end, and twice its height, reaching down
/// onto the table.
fn loose_box(b: [f64; 4], side: f64) -> [f64; 4] {
    let (w, h) = (b[2] - b[0], b[3] - b[1]);
    if side < 0.0 {
        [b[0] - 0.9 * w, b[1], b[2] + 0.1 * w, b[3] + h]
    } else {
        [b[0] - 0.1 * w, b[1], b[2] + 0.9 * w, b[3] + h]
    }
}

#[test]
fn segmentation_finds_the_object_in_a_loose_box_closer_than_the_box_median() {
    let mut sim = office();
    // Object, where, seen from, the height of the table it stands on.
    for (label, near, from, table) in [
        ("apple", [33.0, 16.85], (33.3, 15.6), 0.75),
        ("cup", [31.5, 22.05], (31.0, 20.6), 0.9),
        ("orange", [33.6, 17.35], (33.2, 18.6), 0.75),
        ("bottle", [26.3, 17.5], (27.6, 17.4), 0.75),
    ] {
        let i = index_of(&sim, label, near);
        let target = sim.world.objects()[i].position;
        let (f, b, _, _) = locate(&mut sim, i, facing(from, target));
        for side in [-1.0, 1.0] {
            let lb = loose_box(b, side);
            let seg = segment(&f, lb, &SegmentConfig::default()).unwrap_or_else(|e| panic!("{label}: {e}"));
            let err = (seg.map_xy.0 - target[0]).hypot(seg.map_xy.1 - target[1]);
            let median = project_target(
                lb,
                &f.depth,
                &f.depth_intrinsics,
                &f.color_intrinsics,
                &f.depth_to_color,
                &f.depth_mount,
                (f.robot_pose.x, f.robot_pose.y, f.robot_pose.yaw),
                &ProjectionConfig::default(),
            )
            .map(|e| (e.map_xy.0 - target[0]).hypot(e.map_xy.1 - target[1]))
            .unwrap_or(f64::INFINITY);
            eprintln!(
                "{label} box {lb:.0?}: segmented {err:.3} m off (support z {:.2}, {} points, box {:.0?}), box median {median:.3} m off",
                seg.support_z, seg.points, seg.color_box
            );
            assert!(err < 0.03, "{label}: segmented {err} m off");
            assert!(err <= median, "{label}: segmented {err} m off, the box median {median} m");
            assert!((seg.support_z - table).abs() < 0.02, "{label}: the table top at {table}, not {}", seg.support_z);
            // The tight box overlaps the object's true box well.
            assert!(
                iou(seg.color_box.map(|v| v as f32), b.map(|v| v as f32)) > 0.4,
                "{label}: {:?} vs {b:?}",
                seg.color_box
            );
        }
    }
}

#[test]
fn segmentation_finds_nothing_on_a_bare_table_a_wall_or_a_table_side() {
    let mut sim = office();
    let cfg = SegmentConfig::default();
    // Looking north in the kitchen: the counter against the far wall, the kitchen table on the right.
    sim.teleport(Pose2::new(32.0, 15.4, std::f64::consts::FRAC_PI_2));
    let f = sim.capture_rgbd().unwrap();
    for (what, b) in [
        ("wall", [20.0, 60.0, 100.0, 140.0]),
        ("bare table top", [450.0, 210.0, 560.0, 250.0]),
        ("table side", [430.0, 300.0, 510.0, 380.0]),
        ("bare floor", [100.0, 380.0, 200.0, 460.0]),
    ] {
        let r = segment(&f, b, &cfg);
        eprintln!("{what}: {r:?}");
        assert!(matches!(r, Err(SegmentError::NoSupport { .. }) | Err(SegmentError::NoObject { .. })), "{what}: {r:?}");
    }
    let bad = SegmentConfig { search_scale: 0.5, ..cfg };
    assert!(matches!(segment(&f, [0.0, 0.0, 10.0, 10.0], &bad), Err(SegmentError::InvalidConfig(_))));
    assert!(matches!(segment(&f, [f64::NAN, 0.0, 10.0, 10.0], &cfg), Err(SegmentError::Projection(_))));
}

#[test]
fn projection_holds_with_a_steeper_tilt_and_a_rolled_camera() {
    let dir = tempfile::tempdir().unwrap();
    let p = edited_office(dir.path(), |t| {
        t.replace("pitch: 0.2618, roll: 0.0", "pitch: 0.45, roll: 0.03").replace("z: 1.1, yaw", "z: 1.3, yaw")
    });
    let mut sim = Simulator::new(World::load(&p).unwrap(), 3).unwrap();
    assert!((sim.world.camera.mount.pitch - 0.45).abs() < 1e-12);
    let i = index_of(&sim, "cup", [21.8, 17.0]);
    let target = sim.world.objects()[i].position;
    let (_, b, xy, err) = locate(&mut sim, i, facing((20.6, 16.5), target));
    eprintln!("tilted 0.45 rad: box {b:.1?}, projected to {xy:.3?}, error {err:.3} m");
    assert!(err < 0.04, "error {err} m");
}

#[test]
fn the_office_world_shows_only_world_split_photos() {
    use ferrobase::mack::{PhotoCatalogue, Split};
    let c = PhotoCatalogue::shipped().unwrap();
    let sim = office();
    for o in sim.world.objects() {
        let s = c.stamp(&o.photo).unwrap_or_else(|| panic!("{}: {} is not a stamp", o.label, o.photo));
        assert_eq!(s.split, Split::World, "{} shows a knowledge photo {}", o.label, o.photo);
    }
    for want in ["cup", "apple", "bottle"] {
        assert!(sim.world.objects().iter().any(|o| o.label == want), "{want}");
    }
    let rooms: Vec<_> = sim
        .world
        .objects()
        .iter()
        .filter(|o| o.label == "cup")
        .filter_map(|o| sim.world.room_at(ferrobase::geometry::Point2::new(o.position[0], o.position[1])))
        .collect();
    assert!(rooms.contains(&"kitchen") && rooms.contains(&"conference room"), "{rooms:?}");
}

#[test]
fn depth_is_in_range_noisy_and_the_same_for_the_same_seed() {
    let mut a = office();
    let mut b = office();
    let pose = Pose2::new(20.4, 16.6, 0.3);
    a.teleport(pose);
    b.teleport(pose);
    let (fa, fb) = (a.capture_rgbd().unwrap(), b.capture_rgbd().unwrap());
    assert_eq!(fa.color, fb.color);
    assert_eq!(
        fa.depth.data.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
        fb.depth.data.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
    );
    let valid: Vec<f32> = fa.depth.data.iter().copied().filter(|d| d.is_finite()).collect();
    assert!(valid.len() > fa.depth.data.len() / 3, "{} valid", valid.len());
    assert!(valid.iter().all(|&d| (0.5..=4.5).contains(&d)), "out of range");
    // Another frame has other noise: the differences look like σ(z) at those depths.
    let fa2 = a.capture_rgbd().unwrap();
    let diffs: Vec<f64> = fa
        .depth
        .data
        .iter()
        .zip(&fa2.depth.data)
        .filter(|(x, y)| x.is_finite() && y.is_finite() && (**x - 1.5).abs() < 0.2)
        .map(|(x, y)| (*x - *y) as f64)
        .collect();
    assert!(diffs.len() > 1000, "{} pixels near 1.5 m", diffs.len());
    let sd = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt() / 2f64.sqrt();
    let want = 0.0012 + 0.0019 * (1.5f64 - 0.4).powi(2);
    eprintln!("noise σ at 1.5 m: {sd:.4} m (model {want:.4})");
    assert!((sd - want).abs() < 0.4 * want, "σ {sd} vs {want}");
    // Colour and depth cameras are separate: a 5 cm baseline, the same orientation.
    assert!((fa.depth_to_color.translation.vector.norm() - 0.052).abs() < 1e-9);
}

#[test]
fn a_transparent_object_leaves_holes_in_depth() {
    let dir = tempfile::tempdir().unwrap();
    let p = edited_office(dir.path(), |t| {
        t.replace(
            "{label: cup, photo: household/dishes/mug.png, position: [21.8, 17.0], height: 0.11}",
            "{label: cup, photo: household/dishes/mug.png, position: [21.8, 17.0], height: 0.11, transparent: true}",
        )
    });
    let frame_box = |path: &Path| {
        let mut sim = Simulator::new(World::load(path).unwrap(), 3).unwrap();
        let i = index_of(&sim, "cup", [21.8, 17.0]);
        let pose = facing((20.4, 16.6), sim.world.objects()[i].position);
        sim.teleport(pose);
        let f = sim.capture_rgbd().unwrap();
        let scene = sim.scene().unwrap();
        let b = object_box(&sim.world, i, &scene.1[i], &f).unwrap();
        let r = project_target(
            b,
            &f.depth,
            &f.depth_intrinsics,
            &f.color_intrinsics,
            &f.depth_to_color,
            &f.depth_mount,
            (pose.x, pose.y, pose.yaw),
            &ProjectionConfig::default(),
        );
        (f, r, sim.world.objects()[i].position)
    };
    let (_, opaque, _) = frame_box(Path::new("maps/office.world.yaml"));
    let (_, glass, pos) = frame_box(&p);
    let opaque = opaque.unwrap();
    // Through the glass the sensor sees the wall behind (or nothing): the estimate is not the cup.
    match glass {
        Err(e) => eprintln!("transparent cup: {e}"),
        Ok(est) => {
            let err = (est.map_xy.0 - pos[0]).hypot(est.map_xy.1 - pos[1]);
            eprintln!("transparent cup: {} valid pixels, {err:.2} m off", est.valid_pixels);
            assert!(est.valid_pixels < opaque.valid_pixels / 2 || err > 0.3, "{est:?} vs {opaque:?}");
        }
    }
}

#[test]
fn bad_objects_and_cameras_are_typed_errors() {
    let dir = tempfile::tempdir().unwrap();
    type Case = (&'static str, &'static str, fn(&WorldError) -> bool);
    let cases: [Case; 4] = [
        ("photo: household/dishes/mug.png, position: [21.8", "photo: nothere.png, position: [21.8", |e| {
            matches!(e, WorldError::UnknownPhoto { .. })
        }),
        ("position: [21.8, 17.0]", "position: [21.8, 14.0]", |e| {
            matches!(e, WorldError::NotOnTable { below: None, .. })
        }),
        ("position: [21.8, 17.0], height: 0.11}", "position: [21.8, 17.0], height: 0.11, z: 0.2}", |e| {
            matches!(e, WorldError::NotOnTable { below: Some(_), .. })
        }),
        ("depth_offset: [0.0, -0.052, 0.0]", "depth_offset: [0.0, -0.052, 0.0]\n  max_depth: -1.0", |e| {
            matches!(e, WorldError::BadValue { .. })
        }),
    ];
    for (from, to, want) in cases {
        let p = edited_office(dir.path(), |t| t.replacen(from, to, 1));
        let e = World::load(&p).err().unwrap_or_else(|| panic!("{to}: loaded"));
        assert!(want(&e), "{to}: {e}");
    }
    let p = edited_office(dir.path(), |t| t.replace("height: 0.45", "height: .nan"));
    assert!(matches!(World::load(&p), Err(WorldError::BadValue { .. })));
    let p = edited_office(dir.path(), |t| t.replace("height: 0.45", "height: -0.45"));
    assert!(matches!(World::load(&p), Err(WorldError::BadValue { .. })));
}

#[test]
fn mack_finds_the_cup_in_a_captured_office_frame_and_scores_a_frame_without_it_lower() {
    let enc = CnnEncoder::load(&ferrobase::vision::default_weights(), CnnEncoder::DEFAULT_LONG_SIDE)
        .expect("run scripts/setup.sh");
    let kp = ferrobase::mack::default_fetch_knowledge_path();
    let k = ferrobase::mack::Knowledge::load(&kp)
        .unwrap_or_else(|e| panic!("{e}: build it with `ferrobase mack build --set fetch`"));
    let proposer = SlidingWindows::default();
    let m = Matcher::new(&enc, &proposer, &k, MatchConfig::default()).unwrap();
    let mut sim = office();
    let i = index_of(&sim, "cup", [21.8, 17.0]);
    let target = sim.world.objects()[i].position;
    let pose = facing((20.4, 16.6), target);
    sim.teleport(pose);
    let f = sim.capture_rgbd().unwrap();
    let scene = sim.scene().unwrap();
    let truth = object_box(&sim.world, i, &scene.1[i], &f).unwrap().map(|v| v as f32);
    let r = m.match_word("cup", &f.color).unwrap();
    let c = [(r.best[0] + r.best[2]) / 2.0, (r.best[1] + r.best[3]) / 2.0];
    let centre_inside = c[0] >= truth[0] && c[0] <= truth[2] && c[1] >= truth[1] && c[1] <= truth[3];
    eprintln!(
        "cup in view: S_max {:.3}, δ {:.3}, box {:?}, truth {truth:?}, IoU {:.2}",
        r.s_max,
        r.delta,
        r.best,
        iou(r.best, truth)
    );
    // δ is the cross-photo calibration's (the cup is in one knowledge photo only, so it gets the
    // pooled δ of the words calibrated across photos; see data/fetch/README.md).
    assert!(r.matched, "S_max {} < δ {}", r.s_max, r.delta);
    assert!(iou(r.best, truth) >= 0.3 || centre_inside, "box {:?} vs truth {truth:?}", r.best);
    // Turned away from the table (towards the room's west wall): no cup in view, a lower score.
    sim.teleport(Pose2::new(pose.x, pose.y, pose.yaw + std::f64::consts::PI));
    let away = m.match_word("cup", &sim.capture_rgbd().unwrap().color).unwrap();
    eprintln!("no cup in view: S_max {:.3}", away.s_max);
    assert!(away.s_max + 0.05 < r.s_max, "{} vs {}", away.s_max, r.s_max);
}
