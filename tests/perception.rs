//! RGB-D object proposals on frames the simulator renders of the shipped office world: the table
//! top is found as a support, the object on it as a cluster whose box is its true box, an empty
//! table gives no proposal, no box ever leaves the image, and a malformed frame is refused.

use ferrobase::geometry::Pose2;
use ferrobase::mack::iou;
use ferrobase::perception::{propose_objects, ProposalConfig, ProposalError, RgbdCapture, RgbdProposals};
use ferrobase::sim::{object_box, Simulator, World};
use std::path::{Path, PathBuf};

fn sim_of(path: &Path) -> Simulator {
    Simulator::new(World::load(path).unwrap(), 7).unwrap()
}

/// The office world without any object, in a temporary directory next to a copy of the map.
fn empty_office(dir: &Path) -> PathBuf {
    for f in ["office.yaml", "office.pgm"] {
        std::fs::copy(Path::new("maps").join(f), dir.join(f)).unwrap();
    }
    let text = std::fs::read_to_string("maps/office.world.yaml").unwrap();
    let (head, rest) = text.split_once("\nobjects:\n").unwrap();
    let tail = &rest[rest.find("\ncamera:").unwrap()..];
    let p = dir.join("office.world.yaml");
    std::fs::write(&p, format!("{head}\nobjects: []{tail}")).unwrap();
    p
}

fn facing(from: (f64, f64), to: [f64; 2]) -> Pose2 {
    Pose2::new(from.0, from.1, (to[1] - from.1).atan2(to[0] - from.0))
}

fn capture(sim: &mut Simulator, pose: Pose2) -> (RgbdCapture, RgbdProposals) {
    sim.teleport(pose);
    let f = sim.capture_rgbd().unwrap();
    let p = propose_objects(&f, &ProposalConfig::default()).unwrap();
    (f, p)
}

/// Views of objects on the conference table, the kitchen counter and the kitchen table.
const VIEWS: [(&str, [f64; 2], (f64, f64)); 3] =
    [("cup", [21.8, 17.0], (20.4, 16.6)), ("apple", [33.0, 16.85], (32.6, 15.3)), ("cup", [31.5, 22.05], (31.0, 20.6))];

#[test]
fn the_table_top_and_the_object_on_it_are_found() {
    let mut sim = sim_of(Path::new("maps/office.world.yaml"));
    for (label, near, from) in VIEWS {
        let i = sim
            .world
            .objects()
            .iter()
            .position(|o| o.label == label && (o.position[0] - near[0]).hypot(o.position[1] - near[1]) < 0.5)
            .unwrap();
        let o = sim.world.objects()[i].clone();
        let (f, p) = capture(&mut sim, facing(from, o.position));
        let table_z = o.z;
        eprintln!("{label}: supports {:?}", p.supports);
        assert!(
            p.supports.iter().any(|s| (s.z_m - table_z).abs() < 0.03),
            "{label}: no support at the table's {table_z} m among {:?}",
            p.supports
        );
        let scene = sim.scene().unwrap();
        let truth = object_box(&sim.world, i, &scene.1[i], &f).unwrap().map(|v| v as f32);
        let best = p.objects.iter().max_by(|a, b| iou(a.bbox, truth).total_cmp(&iou(b.bbox, truth))).unwrap();
        eprintln!("{label}: true box {truth:?}, best proposal {best:?} of {}", p.objects.len());
        assert!(iou(best.bbox, truth) >= 0.5, "{label}: IoU {}", iou(best.bbox, truth));
        let d = (best.centroid[0] - o.position[0]).hypot(best.centroid[1] - o.position[1]);
        assert!(d < 0.1, "{label}: centroid {:?} is {d} m from {:?}", best.centroid, o.position);
        assert!(best.extent_m[2] > 0.5 * o.height && best.extent_m[2] < 1.5 * o.height, "{label}: {:?}", best.extent_m);
    }
}

#[test]
fn an_empty_table_gives_no_proposal() {
    let dir = std::env::temp_dir().join(format!("ferrobase-perception-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sim = sim_of(&empty_office(&dir));
    for (_, near, from) in VIEWS {
        let (_, p) = capture(&mut sim, facing(from, near));
        let on_tables: Vec<_> = p
            .objects
            .iter()
            .filter(|o| {
                sim.world.tables.iter().filter(|t| t.height > 0.6).any(|t| {
                    let poly: Vec<(f64, f64)> = t.polygon.iter().map(|q| (q[0], q[1])).collect();
                    ferrobase::geometry::point_in_polygon(&poly, o.centroid[0], o.centroid[1])
                })
            })
            .collect();
        eprintln!("supports {:?}, objects {:?}", p.supports, p.objects);
        assert!(p.supports.iter().any(|s| s.z_m > 0.6), "the table top is still a support: {:?}", p.supports);
        assert!(on_tables.is_empty(), "proposals on an empty table: {on_tables:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn proposals_never_leave_the_image() {
    let mut sim = sim_of(Path::new("maps/office.world.yaml"));
    let mut n = 0;
    for (i, &(x, y)) in
        [(20.4, 16.6), (31.0, 20.6), (32.6, 15.3), (24.0, 15.0), (5.5, 5.5), (3.0, 16.0)].iter().enumerate()
    {
        for k in 0..4 {
            let (f, p) = capture(&mut sim, Pose2::new(x, y, i as f64 * 0.7 + k as f64 * 1.57));
            let (w, h) = (f.color.width() as f32, f.color.height() as f32);
            for o in &p.objects {
                let b = o.bbox;
                assert!(b[0] >= 0.0 && b[1] >= 0.0 && b[2] <= w && b[3] <= h && b[0] < b[2] && b[1] < b[3], "{b:?}");
                n += 1;
            }
        }
    }
    assert!(n > 0, "no proposal in 24 frames");
}

#[test]
fn a_malformed_frame_is_refused() {
    let mut sim = sim_of(Path::new("maps/office.world.yaml"));
    sim.teleport(Pose2::new(20.4, 16.6, 0.28));
    let mut f = sim.capture_rgbd().unwrap();
    f.depth.data.truncate(10);
    assert!(matches!(propose_objects(&f, &ProposalConfig::default()), Err(ProposalError::DepthSize { .. })));
    let f = sim.capture_rgbd().unwrap();
    let bad = ProposalConfig { stride: 0, ..Default::default() };
    assert!(matches!(propose_objects(&f, &bad), Err(ProposalError::BadConfig(_))));
}
