use super::*;
use crate::geometry::{LaserScan, Pose2};
use crate::perception::people::DetectionKind;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn det(x: f64, y: f64) -> Detection {
    Detection { position: Point2::new(x, y), sigma_m: 0.05, kind: DetectionKind::Torso }
}

fn noisy(p: Point2, rng: &mut ChaCha8Rng) -> Detection {
    det(p.x + 0.03 * crate::sampling::gaussian(rng), p.y + 0.03 * crate::sampling::gaussian(rng))
}

fn nearest_id(people: &[PersonEstimate], p: Point2) -> (u64, f64) {
    people
        .iter()
        .map(|q| (q.id, (q.position.x - p.x).hypot(q.position.y - p.y)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

#[test]
fn reports_after_min_hits_and_estimates_the_velocity() {
    let mut t = PeopleTracker::new(PeopleTrackerConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let at = |k: usize| Point2::new(1.0 + 0.1 * k as f64, 2.0 - 0.05 * k as f64); // (1.0, -0.5) m/s
    for k in 0..2 {
        t.update(0.1 * k as f64, &[noisy(at(k), &mut rng)], None).unwrap();
        assert!(t.people().is_empty(), "reported after {} hits", k + 1);
    }
    for k in 2..40 {
        t.update(0.1 * k as f64, &[noisy(at(k), &mut rng)], None).unwrap();
    }
    let p = t.people();
    assert_eq!(p.len(), 1);
    assert!((p[0].velocity.x - 1.0).abs() < 0.1 && (p[0].velocity.y + 0.5).abs() < 0.1, "{:?}", p[0]);
    // Prediction one second ahead lands near where the person will be.
    let ahead = p[0].predict(1.0);
    let truth = at(49);
    assert!((ahead.x - truth.x).hypot(ahead.y - truth.y) < 0.15, "{ahead:?} vs {truth:?}");
    assert!(p[0].covariance[0] > 0.0 && p[0].covariance[0] < 0.01, "{:?}", p[0].covariance);
}

#[test]
fn people_passing_each_other_keep_their_ids() {
    // Head-on in a corridor, 0.5 m apart sideways, 1.2 m/s closing speed.
    let mut t = PeopleTracker::new(PeopleTrackerConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let a = |s: f64| Point2::new(0.6 * s, 0.0);
    let b = |s: f64| Point2::new(6.0 - 0.6 * s, 0.5);
    let mut ids = None;
    for k in 0..100 {
        let s = 0.1 * k as f64;
        t.update(s, &[noisy(a(s), &mut rng), noisy(b(s), &mut rng)], None).unwrap();
        let p = t.people();
        if k == 10 {
            ids = Some((nearest_id(&p, a(s)).0, nearest_id(&p, b(s)).0));
        }
        if k > 10 {
            assert_eq!(p.len(), 2, "at {s}");
            assert_eq!(Some((nearest_id(&p, a(s)).0, nearest_id(&p, b(s)).0)), ids, "at {s}");
        }
    }
}

#[test]
fn crossing_people_who_merge_for_a_moment_keep_their_ids() {
    // Crossing at right angles; near the crossing one detection only (the two merge) for 0.4 s.
    let mut t = PeopleTracker::new(PeopleTrackerConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let a = |s: f64| Point2::new(-3.0 + s, 0.0);
    let b = |s: f64| Point2::new(0.0, -3.0 + s);
    let (mut ida, mut idb) = (0, 0);
    for k in 0..60 {
        let s = 0.1 * k as f64;
        let merged = (a(s).x).abs() < 0.2;
        let dets = if merged {
            let m = Point2::new((a(s).x + b(s).x) / 2.0, (a(s).y + b(s).y) / 2.0);
            vec![noisy(m, &mut rng)]
        } else {
            vec![noisy(a(s), &mut rng), noisy(b(s), &mut rng)]
        };
        t.update(s, &dets, None).unwrap();
        let p = t.people();
        if k == 20 {
            (ida, idb) = (nearest_id(&p, a(s)).0, nearest_id(&p, b(s)).0);
            assert_ne!(ida, idb);
        }
        if k == 59 {
            assert_eq!(nearest_id(&p, a(s)), (ida, nearest_id(&p, a(s)).1));
            assert_eq!(nearest_id(&p, b(s)).0, idb);
            assert!(nearest_id(&p, a(s)).1 < 0.15 && nearest_id(&p, b(s)).1 < 0.15);
        }
    }
}

fn blocked_scan() -> LaserScan {
    // Everything in front of the sensor hidden by a return 0.5 m away.
    LaserScan { angle_min: -1.5, angle_increment: 0.01, range_min: 0.05, range_max: 8.0, ranges: vec![0.5; 301] }
}

#[test]
fn an_occluded_person_is_kept_and_a_visible_lost_one_dies() {
    let cfg = PeopleTrackerConfig::default();
    let mut t = PeopleTracker::new(cfg.clone()).unwrap();
    let at = |s: f64| Point2::new(3.0, -1.0 + 0.5 * s);
    for k in 0..20 {
        t.update(0.1 * k as f64, &[det(at(0.1 * k as f64).x, at(0.1 * k as f64).y)], None).unwrap();
    }
    let id = t.people()[0].id;
    let mut hidden = t.clone();
    let scan = blocked_scan();
    let view = ScanView { scan: &scan, sensor: Pose2::default(), max_range_m: 8.0 };
    // Half a second behind something: still reported, predicted on, less sure.
    for k in 20..25 {
        hidden.update(0.1 * k as f64, &[], Some(&view)).unwrap();
    }
    let p = hidden.people();
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].id, id);
    assert!((p[0].position.y - at(2.4).y).abs() < 0.1, "{:?}", p[0]);
    assert!(p[0].covariance[2] > 0.01, "the covariance grows while hidden: {:?}", p[0].covariance);
    // 2 s behind it: kept (occluded_keep_time_s = 2.5) though no longer reported.
    for k in 25..40 {
        hidden.update(0.1 * k as f64, &[], Some(&view)).unwrap();
    }
    assert!(hidden.people().is_empty());
    assert_eq!(hidden.track_count(), 1);
    // Reappearing where predicted: the same track.
    hidden.update(4.0, &[det(at(4.0).x, at(4.0).y)], Some(&view)).unwrap();
    assert_eq!(hidden.people()[0].id, id);
    // In plain view but unseen for 1 s (keep_time_s = 0.8): gone.
    for k in 20..30 {
        t.update(0.1 * k as f64, &[], None).unwrap();
    }
    assert!(t.people().is_empty());
    assert_eq!(t.track_count(), 0);
}

#[test]
fn tracks_are_capped_and_bad_input_is_refused() {
    let cfg = PeopleTrackerConfig { max_tracks: 5, ..Default::default() };
    let mut t = PeopleTracker::new(cfg).unwrap();
    let dets: Vec<Detection> = (0..50).map(|i| det(i as f64, 0.0)).chain([det(f64::NAN, 0.0)]).collect();
    t.update(0.0, &dets, None).unwrap();
    assert_eq!(t.track_count(), 5);
    assert_eq!(t.update(-1.0, &[], None), Err(PeopleError::OutOfOrder { stamp: -1.0, last: 0.0 }));
    assert!(t.update(f64::NAN, &[], None).is_err());
    assert!(PeopleTracker::new(PeopleTrackerConfig { max_tracks: 0, ..Default::default() }).is_err());
}

#[test]
fn external_people_fuse_into_the_laser_track() {
    let mut t = PeopleTracker::new(PeopleTrackerConfig::default()).unwrap();
    for k in 0..10 {
        let s = 0.1 * k as f64;
        let camera = Detection { position: Point2::new(2.0 + 0.02, 1.0), sigma_m: 0.15, kind: DetectionKind::External };
        t.update(s, &[det(2.0, 1.0)], None).unwrap();
        t.update(s + 0.05, &[camera], None).unwrap();
    }
    assert_eq!(t.people().len(), 1, "{:?}", t.people());
}
