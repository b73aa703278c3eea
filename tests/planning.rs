//! Global planners on hand-built maps and random maps: straight paths, a maze, goals in
//! obstacles, starts in the inscribed zone, unknown space, orientation modes, cancellation, and
//! paths that are collision-free, connected and within 1 % of the baseline optimum.

use ferrobase::clock::ManualClock;
use ferrobase::costmap::config::{CostmapConfig, FootprintSpec};
use ferrobase::costmap::cost::*;
use ferrobase::costmap::{Costmap, LayeredCostmap};
use ferrobase::geometry::Pose2;
use ferrobase::map::{MapInfo, OccupancyGrid};
use ferrobase::planning::*;
use rand::{Rng, SeedableRng};
use std::sync::Arc;

/// A costmap (static + inflation, robot_radius 0.1: one inscribed cell) from rows of text, top row first:
/// `#` wall, `?` unknown, anything else free. 0.1 m cells.
fn costmap_from(rows: &[&str]) -> LayeredCostmap {
    let h = rows.len() as u32;
    let w = rows[0].len() as u32;
    let mut data = vec![0i8; (w * h) as usize];
    for (j, r) in rows.iter().enumerate() {
        for (i, ch) in r.bytes().enumerate() {
            let y = h as usize - 1 - j;
            data[y * w as usize + i] = match ch {
                b'#' => 100,
                b'?' => -1,
                _ => 0,
            };
        }
    }
    let map = OccupancyGrid { info: MapInfo { width: w, height: h, resolution: 0.1, origin: Pose2::default() }, data };
    let cfg = CostmapConfig { footprint: FootprintSpec::Radius(0.1), ..Default::default() };
    let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
    lc.set_map(&map).unwrap();
    lc.update_map(Pose2::default(), 0.0).unwrap();
    lc
}

/// The first free cell (cost 0) on the diagonal from `(x, y)` up and to the right.
fn free_diagonally_from(c: &Costmap, x: u32, y: u32) -> (u32, u32) {
    let (mut x, mut y) = (x, y);
    while c.cost(x, y) != Some(0) {
        x += 1;
        y += 1;
    }
    (x, y)
}

fn plan(cfg: PlannerConfig, c: &Costmap, s: (f64, f64), g: (f64, f64), tol: Option<f64>) -> Result<Plan, PlanError> {
    PotentialPlanner::new(cfg).plan(c, Pose2::new(s.0, s.1, 0.0), Pose2::new(g.0, g.1, 0.0), tol, &CancelToken::new())
}

fn all_configs() -> Vec<PlannerConfig> {
    let mut v = vec![PlannerConfig::navfn(), PlannerConfig::global_planner(), PlannerConfig::astar()];
    v.push(PlannerConfig { use_grid_path: true, ..PlannerConfig::global_planner() });
    v.push(PlannerConfig { use_quadratic: false, ..PlannerConfig::global_planner() });
    v
}

/// Every pose on a passable cell (the first may be the inscribed start) and each pose's cell
/// next to the previous one.
fn check_path(c: &Costmap, cfg: &PlannerConfig, p: &Plan) {
    let model = CostModel::new(cfg);
    let cells: Vec<(u32, u32)> = p.poses.iter().map(|q| c.world_to_map(q.x, q.y).expect("pose off the map")).collect();
    for (k, &(x, y)) in cells.iter().enumerate() {
        let v = c.cost(x, y).unwrap();
        assert!(
            model.passable(v) || (k == 0 && p.start_in_inscribed) || (p.start_in_inscribed && v != LETHAL_OBSTACLE),
            "pose {k} in blocked cell ({x}, {y}) cost {v}"
        );
    }
    for w in cells.windows(2) {
        assert!(w[0].0.abs_diff(w[1].0) <= 1 && w[0].1.abs_diff(w[1].1) <= 1, "jump from {:?} to {:?}", w[0], w[1]);
    }
}

#[test]
fn open_room_gives_a_straight_path() {
    let rows: Vec<String> =
        (0..30).map(|j| if j == 0 || j == 29 { "#".repeat(60) } else { format!("#{}#", ".".repeat(58)) }).collect();
    let lc = costmap_from(&rows.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    for cfg in all_configs() {
        let p = plan(cfg.clone(), lc.master(), (1.0, 1.5), (5.0, 1.5), None).unwrap();
        check_path(lc.master(), &cfg, &p);
        let length: f64 = p.poses.windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y)).sum();
        assert!((length - 4.0).abs() < 0.15, "{:?}: length {length}", cfg.kind);
        assert!(p.poses.iter().all(|q| (q.y - 1.5).abs() <= 0.1), "{:?}: strays from the line", cfg.kind);
        assert_eq!(p.poses.first().map(|q| (q.x, q.y)), Some((1.0, 1.5)));
        assert_eq!(p.poses.last().map(|q| (q.x, q.y)), Some((5.0, 1.5)));
    }
}

const MAZE: &[&str] = &[
    "##############################",
    "#............................#",
    "#............................#",
    "#............................#",
    "#######################......#",
    "#######################......#",
    "#............................#",
    "#............................#",
    "#............................#",
    "#......#######################",
    "#......#######################",
    "#............................#",
    "#............................#",
    "#............................#",
    "##############################",
];

#[test]
fn maze_path_takes_the_only_corridor() {
    let lc = costmap_from(MAZE);
    let c = lc.master();
    for cfg in all_configs() {
        // from the bottom corridor to the top corridor, both at the left
        let p =
            plan(cfg.clone(), c, (0.5, 0.2 + 0.1), (0.5, 1.3), None).unwrap_or_else(|e| panic!("{:?}: {e}", cfg.kind));
        check_path(c, &cfg, &p);
        // it must pass the right-hand gap of the upper wall (x > 2.3) and the left-hand gap of the lower (x < 0.7)
        assert!(p.poses.iter().any(|q| q.x > 2.3 && (0.9..1.1).contains(&q.y)), "{:?}: missed the upper gap", cfg.kind);
        assert!(p.poses.iter().any(|q| q.x < 0.7 && (0.4..0.6).contains(&q.y)), "{:?}: missed the lower gap", cfg.kind);
    }
}

#[test]
fn goal_in_obstacle_with_and_without_tolerance() {
    let lc = costmap_from(MAZE);
    let c = lc.master();
    // (1.0, 0.95) is inside the lower wall block
    let e = plan(PlannerConfig::global_planner(), c, (0.5, 0.3), (1.0, 0.95), None).unwrap_err();
    match &e {
        PlanError::GoalInLethal { cell_x, cell_y, tolerance, .. } => {
            assert_eq!((*cell_x, *cell_y), (9, 9));
            assert_eq!(*tolerance, 0.0);
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("1.000") && e.to_string().contains("(9, 9)"), "{e}");
    let p = plan(PlannerConfig::global_planner(), c, (0.5, 0.3), (1.0, 0.95), Some(0.6)).unwrap();
    assert!((p.goal.x - 1.0).hypot(p.goal.y - 0.95) <= 0.6);
    check_path(c, &PlannerConfig::global_planner(), &p);
    // the default_tolerance parameter does the same
    let cfg = PlannerConfig { default_tolerance: 0.6, ..PlannerConfig::navfn() };
    assert!(plan(cfg, c, (0.5, 0.3), (1.0, 0.95), None).is_ok());
    // tolerance too small to reach free space
    assert!(matches!(
        plan(PlannerConfig::astar(), c, (0.5, 0.3), (1.0, 0.95), Some(0.05)),
        Err(PlanError::GoalInLethal { .. })
    ));
}

/// Regression (issue 27): `~make_plan` with tolerance 1e30 looped over (2·10^31)² cells while
/// holding the planner; the candidates now come from the window only.
#[test]
fn absurd_tolerances_are_clipped_to_the_window() {
    let lc = costmap_from(MAZE);
    let c = lc.master();
    for tol in [1e30, f64::MAX, f64::INFINITY] {
        let p = plan(PlannerConfig::global_planner(), c, (0.5, 0.3), (1.0, 0.95), Some(tol)).unwrap();
        check_path(c, &PlannerConfig::global_planner(), &p);
    }
    // A goal off the map stays an error whatever the tolerance.
    assert!(plan(PlannerConfig::navfn(), c, (0.5, 0.3), (1e6, 1e6), Some(1e30)).is_err());
}

#[test]
fn start_in_inscribed_zone_leaves_it_and_the_costmap_is_untouched() {
    let lc = costmap_from(MAZE);
    let c = lc.master();
    let before = c.data().to_vec();
    // cell (1, 1) touches the bottom-left walls: inscribed (253)
    let (sx, sy) = c.world_to_map(0.15, 0.15).unwrap();
    assert_eq!(c.cost(sx, sy), Some(INSCRIBED_INFLATED_OBSTACLE));
    for cfg in all_configs() {
        let p = plan(cfg.clone(), c, (0.15, 0.15), (2.5, 0.25), None).unwrap_or_else(|e| panic!("{:?}: {e}", cfg.kind));
        assert!(p.start_in_inscribed);
        check_path(c, &cfg, &p);
    }
    assert_eq!(c.data(), &before[..], "planners must not write into the costmap");
    // a start inside a wall is refused
    let e = plan(PlannerConfig::global_planner(), c, (0.05, 0.05), (2.5, 0.25), None).unwrap_err();
    assert!(matches!(e, PlanError::StartInLethal { cell_x: 0, cell_y: 0, cost: LETHAL_OBSTACLE, .. }), "{e:?}");
    assert!(matches!(
        plan(PlannerConfig::navfn(), c, (-1.0, 0.5), (2.5, 0.4), None),
        Err(PlanError::StartOffMap { .. })
    ));
    assert!(matches!(plan(PlannerConfig::navfn(), c, (0.5, 0.3), (9.0, 0.4), None), Err(PlanError::GoalOffMap { .. })));
    assert!(matches!(
        plan(PlannerConfig::navfn(), c, (f64::NAN, 0.3), (2.0, 0.4), None),
        Err(PlanError::NotFinite { .. })
    ));
}

#[test]
fn unknown_space_only_when_allowed() {
    // A wall with an unknown gap in the middle and a long detour at the right end.
    let rows = [
        "########################################",
        "#......................................#",
        "#......................................#",
        "#......................................#",
        "#......................................#",
        "##########??????####################...#",
        "##########??????####################...#",
        "#......................................#",
        "#......................................#",
        "#......................................#",
        "#......................................#",
        "########################################",
    ];
    let lc = costmap_from(&rows);
    let c = lc.master();
    let through_unknown = |p: &Plan| {
        p.poses.iter().any(|q| c.world_to_map(q.x, q.y).and_then(|(x, y)| c.cost(x, y)) == Some(NO_INFORMATION))
    };
    let yes =
        plan(PlannerConfig { allow_unknown: true, ..PlannerConfig::global_planner() }, c, (1.3, 0.3), (1.3, 1.0), None)
            .unwrap();
    assert!(through_unknown(&yes));
    for cfg in [PlannerConfig::navfn(), PlannerConfig::global_planner(), PlannerConfig::astar()] {
        let no = plan(PlannerConfig { allow_unknown: false, ..cfg }, c, (1.3, 0.3), (1.3, 1.0), None).unwrap();
        assert!(!through_unknown(&no), "crossed unknown space with allow_unknown false");
        assert!(no.poses.iter().any(|q| q.x > 3.6), "takes the detour");
    }
}

#[test]
fn lethal_cost_is_honoured_exactly() {
    let lc = costmap_from(MAZE);
    let c = lc.master();
    for lethal in [120u8, 200, 253] {
        let cfg = PlannerConfig { lethal_cost: lethal, ..PlannerConfig::global_planner() };
        let p = plan(cfg.clone(), c, (0.5, 0.3), (2.5, 1.3), None).unwrap();
        for q in &p.poses[1..] {
            let (x, y) = c.world_to_map(q.x, q.y).unwrap();
            assert!(c.cost(x, y).unwrap() < lethal, "lethal_cost {lethal}: entered cost {}", c.cost(x, y).unwrap());
        }
        // 252 is passable when lethal_cost is 253 (GlobalPlanner's Dijkstra would block it)
        if lethal == 253 {
            assert!(CostModel::new(&cfg).passable(252));
        }
    }
}

#[test]
fn orientation_modes_on_an_l() {
    let rows = [
        "####################",
        "#..............#...#",
        "#..............#...#",
        "#..............#...#",
        "#..............#...#",
        "#..............#...#",
        "#..................#",
        "#..................#",
        "#..................#",
        "####################",
    ];
    let lc = costmap_from(&rows);
    let c = lc.master();
    let goal = Pose2::new(1.75, 0.75, std::f64::consts::FRAC_PI_2);
    let run = |mode| {
        let cfg =
            PlannerConfig { orientation_mode: mode, orientation_window_size: 2, ..PlannerConfig::global_planner() };
        PotentialPlanner::new(cfg).plan(c, Pose2::new(0.5, 0.25, 1.0), goal, None, &CancelToken::new()).unwrap()
    };
    for mode in [
        OrientationMode::None,
        OrientationMode::Forward,
        OrientationMode::Interpolate,
        OrientationMode::ForwardThenInterpolate,
        OrientationMode::Backward,
        OrientationMode::Leftward,
        OrientationMode::Rightward,
    ] {
        let p = run(mode);
        let last = p.poses.last().unwrap();
        assert!((last.yaw - goal.yaw).abs() < 1e-9, "{mode:?}: the goal keeps its heading");
        let mid = p.poses[p.poses.len() / 4];
        let heading = |q: &Pose2| q.yaw;
        let along = {
            let i = p.poses.len() / 4;
            let (a, b) = (p.poses[i - 2], p.poses[i + 2]);
            (b.y - a.y).atan2(b.x - a.x)
        };
        let diff = |a: f64, b: f64| ferrobase::geometry::normalize_angle(a - b).abs();
        match mode {
            OrientationMode::None => assert_eq!(heading(&mid), 0.0),
            OrientationMode::Forward => {
                assert!(diff(mid.yaw, along) < 0.3, "{} vs {along}", mid.yaw)
            }
            OrientationMode::Backward => assert!(diff(mid.yaw, along + std::f64::consts::PI) < 0.3),
            OrientationMode::Leftward => {
                assert!(diff(mid.yaw, along - std::f64::consts::FRAC_PI_2) < 0.3)
            }
            OrientationMode::Rightward => {
                assert!(diff(mid.yaw, along + std::f64::consts::FRAC_PI_2) < 0.3)
            }
            OrientationMode::Interpolate | OrientationMode::ForwardThenInterpolate => {
                assert!(diff(p.poses[0].yaw, 1.0) < 1e-9)
            }
        }
    }
}

#[test]
fn cancellation_and_deadline_stop_the_search() {
    let lc = ferrobase::bench::bench_costmap_for_planning(300, 3).unwrap();
    let c = lc.master();
    let (s, g) = (Pose2::new(0.6, 0.6, 0.0), Pose2::new(14.2, 14.2, 0.0));
    let cancelled = CancelToken::new();
    cancelled.cancel();
    let mut p = PotentialPlanner::new(PlannerConfig::global_planner());
    assert_eq!(p.plan(c, s, g, Some(1.0), &cancelled).unwrap_err(), PlanError::Cancelled);
    let clock = Arc::new(ManualClock::new(10.0));
    let late = CancelToken::with_deadline(clock.clone(), 5.0);
    assert!(matches!(p.plan(c, s, g, Some(1.0), &late), Err(PlanError::Timeout { .. })));
    clock.set(1.0);
    // the same planner, buffers reused, plans normally afterwards
    assert!(p.plan(c, s, g, Some(1.0), &late).is_ok());
}

#[test]
fn random_maps_paths_are_valid_and_near_optimal() {
    for seed in 0..8u64 {
        let lc = ferrobase::bench::bench_costmap_for_planning(160, seed).unwrap();
        let c = lc.master();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for cfg in all_configs() {
            let model = CostModel::new(&cfg);
            let mut planned = 0;
            for _ in 0..4 {
                let pick = |rng: &mut rand_chacha::ChaCha8Rng| loop {
                    let (x, y) = (rng.gen_range(1..159), rng.gen_range(1..159));
                    if c.cost(x, y) == Some(0) {
                        return (x, y);
                    }
                };
                let (s, g) = (pick(&mut rng), pick(&mut rng));
                let (sw, gw) = (c.map_to_world(s.0, s.1), c.map_to_world(g.0, g.1));
                let base = baseline_dijkstra(c, &model, s, g);
                match plan(cfg.clone(), c, sw, gw, None) {
                    Ok(p) => {
                        check_path(c, &cfg, &p);
                        let poses = base.expect("the planner found a path the baseline did not").poses(c);
                        let (ours, theirs) = (path_cost(c, &model, &p.poses), path_cost(c, &model, &poses));
                        assert!(
                            ours <= 1.01 * theirs,
                            "seed {seed} {:?} grid {}: cost {ours} vs baseline {theirs}",
                            cfg.kind,
                            cfg.use_grid_path
                        );
                        planned += 1;
                    }
                    Err(PlanError::NoPath { .. }) => {
                        assert!(base.is_none(), "seed {seed}: no path but the baseline found one")
                    }
                    Err(e) => panic!("seed {seed}: {e}"),
                }
            }
            assert!(planned > 0);
        }
    }
}

#[test]
fn astar_matches_the_dijkstra_potential_cost() {
    for seed in 0..4u64 {
        let lc = ferrobase::bench::bench_costmap_for_planning(200, 20 + seed).unwrap();
        let c = lc.master();
        let model = CostModel::new(&PlannerConfig::global_planner());
        let free = |x: u32, y: u32| {
            let (x, y) = free_diagonally_from(c, x, y);
            c.map_to_world(x, y)
        };
        let (s, g) = (free(3, 3), free(150, 150));
        let d = plan(PlannerConfig::global_planner(), c, s, g, None).unwrap();
        let a = plan(PlannerConfig::astar(), c, s, g, None).unwrap();
        let (cd, ca) = (path_cost(c, &model, &d.poses), path_cost(c, &model, &a.poses));
        // A* leaves cells beside its corridor unexpanded, so the descent takes grid steps there
        // more often than on the full potential: its path is at most a few per cent costlier.
        assert!(ca <= 1.03 * cd && ca >= 0.99 * cd, "seed {seed}: A* {ca} vs Dijkstra {cd}");
        assert!(a.expanded < d.expanded, "A* expands fewer cells");
    }
}

/// Out of potential order A* closes cells before a lower neighbour is final; reopening the large
/// errors keeps its field nearer the Dijkstra potential: the goal's potential ran 6.4–8.3 % high
/// without it on the first three of these maps, 2.6–5.3 % with it on all four. (The error left
/// is what keeps A*'s band of expanded cells wider than its heuristic alone would.)
#[test]
fn astar_potential_stays_near_the_dijkstra_potential() {
    for seed in [0, 1, 2, 5u64] {
        let lc = ferrobase::bench::bench_costmap_for_planning(300, 40 + seed).unwrap();
        let c = lc.master();
        let free = |x: u32, y: u32| free_diagonally_from(c, x, y);
        let (s, g) = (free(3, 3), free(250, 260));
        let (sw, gw) = (c.map_to_world(s.0, s.1), c.map_to_world(g.0, g.1));
        let at_goal = |cfg: PlannerConfig| {
            let mut p = PotentialPlanner::new(PlannerConfig { bidirectional: false, ..cfg });
            let plan =
                p.plan(c, Pose2::new(sw.0, sw.1, 0.0), Pose2::new(gw.0, gw.1, 0.0), None, &CancelToken::new()).unwrap();
            (p.potential(g.0, g.1), plan.expanded)
        };
        let (d, _) = at_goal(PlannerConfig::global_planner());
        let (a, expanded) = at_goal(PlannerConfig::astar());
        eprintln!("seed {seed}: A* {a} vs Dijkstra {d} at the goal ({:.4}), {expanded} expansions", a / d);
        assert!(a >= 0.995 * d && a <= 1.06 * d, "seed {seed}: A* potential {a} at the goal vs Dijkstra {d}");
    }
}

/// `bench plan`'s expansion bounds against searches that are exact: a one-sided Dijkstra
/// search expands the cells below the optimum, its bound (give or take the optimum's bucket); a
/// bidirectional one cannot do with fewer than the bidirectional bound; A*'s heuristic only
/// lowers the bounds of the same cost model; the busier side's share lies between half the total
/// and the total, and on a room symmetric about the start-goal line the two sides share evenly.
#[test]
fn expansion_bounds_hold_for_the_exact_searches() {
    use ferrobase::bench::{expansion_bound, ExpansionBound};
    let bound = |c: &Costmap, cfg: &PlannerConfig, s: (f64, f64), g: (f64, f64)| {
        let two = cfg.bidirectional;
        expansion_bound(c, cfg, Pose2::new(s.0, s.1, 0.0), Pose2::new(g.0, g.1, 0.0), two).unwrap()
    };
    let one_sided = |cfg: PlannerConfig| PlannerConfig { bidirectional: false, ..cfg };
    for seed in [3, 7u64] {
        let lc = ferrobase::bench::bench_costmap_for_planning(300, seed).unwrap();
        let c = lc.master();
        let (s, g) = (free_diagonally_from(c, 3, 3), free_diagonally_from(c, 250, 260));
        let (s, g) = (c.map_to_world(s.0, s.1), c.map_to_world(g.0, g.1));
        for cfg in [PlannerConfig::navfn(), PlannerConfig::global_planner()] {
            let b1 = bound(c, &one_sided(cfg.clone()), s, g);
            let e1 = plan(one_sided(cfg.clone()), c, s, g, None).unwrap().expanded;
            assert_eq!(b1.per_side, b1.total);
            // (The optimum's bucket: its cells after the goal are not expanded.)
            assert!(e1.abs_diff(b1.total) <= b1.total / 200, "seed {seed}: one-sided {e1} vs {b1:?}");
            let b2 = bound(c, &cfg, s, g);
            let e2 = plan(cfg.clone(), c, s, g, None).unwrap().expanded;
            assert!(e2 >= b2.total, "seed {seed}: bidirectional {e2} below the bound {b2:?}");
            assert!(b2.total < b1.total, "seed {seed}: two sides need fewer cells: {b2:?} vs {b1:?}");
            assert!(b2.per_side <= b2.total && 2 * b2.per_side >= b2.total, "seed {seed}: {b2:?}");
        }
        let (d1, a1) = (
            bound(c, &one_sided(PlannerConfig::global_planner()), s, g),
            bound(c, &one_sided(PlannerConfig::astar()), s, g),
        );
        let (d2, a2) = (bound(c, &PlannerConfig::global_planner(), s, g), bound(c, &PlannerConfig::astar(), s, g));
        assert!(
            a1.total < d1.total / 2 && a2.total < d2.total && a2.per_side < d2.per_side,
            "seed {seed}: {a1:?} {d1:?} {a2:?} {d2:?}"
        );
        assert!(a2.total <= a1.total, "seed {seed}: {a2:?} vs {a1:?}");
    }
    // An empty room, start and goal on its diagonal: the two sides' halves are mirror images.
    let rows: Vec<String> = (0..61)
        .map(|j| (0..61).map(|i| if i == 0 || j == 0 || i == 60 || j == 60 { '#' } else { '.' }).collect())
        .collect();
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    let lc = costmap_from(&rows);
    let c = lc.master();
    let ExpansionBound { total, per_side } = bound(c, &PlannerConfig::navfn(), (0.55, 0.55), (5.55, 5.55));
    assert!(total.abs_diff(2 * per_side) <= total / 50, "symmetric room: {total} vs 2 x {per_side}");
}

#[test]
fn planner_window_and_parameters() {
    let lc = costmap_from(MAZE);
    let c = lc.master();
    let cfg = PlannerConfig { planner_window_x: 1.0, planner_window_y: 1.0, ..PlannerConfig::global_planner() };
    let e = plan(cfg, c, (0.5, 0.3), (2.8, 1.3), None).unwrap_err();
    assert!(matches!(&e, PlanError::GoalOffMap { detail, .. } if detail.contains("planner_window")), "{e}");

    let yaml = ferrobase::params::parse_ros_yaml(
        "GlobalPlanner:\n  use_dijkstra: false\n  neutral_cost: 66\n  cost_factor: 0.55\n  lethal_cost: 250\n  orientation_mode: 3\n  old_navfn_behavior: true\n  bogus: 1\n",
    )
    .unwrap()
    .value;
    let (cfg, warnings) = PlannerConfig::from_params(&yaml, PlannerKind::GlobalPlanner).unwrap();
    assert_eq!(cfg.kind, PlannerKind::AStar);
    assert_eq!((cfg.neutral_cost, cfg.cost_factor, cfg.lethal_cost), (66.0, 0.55, 250));
    assert_eq!(cfg.orientation_mode, OrientationMode::ForwardThenInterpolate);
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    let bad = ferrobase::params::parse_ros_yaml("NavfnROS:\n  allow_unknown: maybe\n").unwrap().value;
    assert_eq!(PlannerConfig::from_params(&bad, PlannerKind::Navfn).unwrap_err().key, "NavfnROS/allow_unknown");
    // navfn's defaults from its parameter names
    let (navfn, _) = PlannerConfig::from_params(&ferrobase::params::Value::Null, PlannerKind::Navfn).unwrap();
    assert_eq!((navfn.cost_factor, navfn.neutral_cost, navfn.orientation_mode), (0.8, 50.0, OrientationMode::None));
}

#[test]
fn smoother_never_leaves_the_cost_bound_and_shortens_the_path() {
    let roughness = |p: &[Pose2]| -> f64 {
        p.windows(3).map(|w| (w[0].x - 2.0 * w[1].x + w[2].x).powi(2) + (w[0].y - 2.0 * w[1].y + w[2].y).powi(2)).sum()
    };
    let length = |p: &[Pose2]| -> f64 { p.windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y)).sum() };
    for seed in 0..5u64 {
        let lc = ferrobase::bench::bench_costmap_for_planning(160, 40 + seed).unwrap();
        let c = lc.master();
        let free = |x: u32, y: u32| {
            let (x, y) = free_diagonally_from(c, x, y);
            c.map_to_world(x, y)
        };
        let (s, g) = (free(3, 3), free(120, 130));
        let raw_cfg = PlannerConfig { use_grid_path: true, ..PlannerConfig::global_planner() };
        let raw = plan(raw_cfg.clone(), c, s, g, None).unwrap();
        let bound = 100u8;
        let smooth_cfg = PlannerConfig {
            smoothing: SmoothingConfig { enabled: true, cost_bound: bound, ..Default::default() },
            ..raw_cfg.clone()
        };
        let smooth = plan(smooth_cfg, c, s, g, None).unwrap();
        assert_eq!(smooth.poses.len(), raw.poses.len());
        assert_eq!((smooth.poses[0].x, smooth.poses[0].y), (raw.poses[0].x, raw.poses[0].y));
        let (a, b) = (smooth.poses.last().unwrap(), raw.poses.last().unwrap());
        assert_eq!((a.x, a.y), (b.x, b.y));
        for (i, (q, r)) in smooth.poses.iter().zip(&raw.poses).enumerate() {
            let (x, y) = c.world_to_map(q.x, q.y).unwrap();
            let moved = (q.x - r.x).abs() > 1e-9 || (q.y - r.y).abs() > 1e-9;
            assert!(
                !moved || c.cost(x, y).unwrap() < bound,
                "seed {seed}: pose {i} moved into cost {}",
                c.cost(x, y).unwrap()
            );
            assert!((q.x - r.x).abs() <= 0.3 + 1e-9 && (q.y - r.y).abs() <= 0.3 + 1e-9, "left the corridor");
        }
        assert!(roughness(&smooth.poses) < 0.5 * roughness(&raw.poses), "seed {seed}: not smoother");
        assert!(length(&smooth.poses) < length(&raw.poses), "seed {seed}: not shorter");
    }
    // too short to smooth: returned as it is
    let lc = ferrobase::bench::bench_costmap_for_planning(60, 1).unwrap();
    let two = [Pose2::new(0.1, 0.1, 0.0), Pose2::new(0.2, 0.2, 0.0)];
    assert_eq!(smooth_path(lc.master(), &two, &SmoothingConfig::default()), two.to_vec());
}

/// A clock that moves one second forward each time it is read, from either thread.
struct TickingClock(std::sync::atomic::AtomicU64);

impl ferrobase::clock::Clock for TickingClock {
    fn now(&self) -> f64 {
        self.0.fetch_add(1, std::sync::atomic::Ordering::SeqCst) as f64
    }
}

#[test]
fn bidirectional_matches_unidirectional_on_random_maps() {
    for seed in 0..6u64 {
        let lc = ferrobase::bench::bench_costmap_for_planning(200, 100 + seed).unwrap();
        let c = lc.master();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for base_cfg in [PlannerConfig::navfn(), PlannerConfig::global_planner(), PlannerConfig::astar()] {
            let model = CostModel::new(&base_cfg);
            for _ in 0..4 {
                let pick = |rng: &mut rand_chacha::ChaCha8Rng| loop {
                    let (x, y) = (rng.gen_range(1..199), rng.gen_range(1..199));
                    if c.cost(x, y) == Some(0) {
                        return c.map_to_world(x, y);
                    }
                };
                let (s, g) = (pick(&mut rng), pick(&mut rng));
                let uni = plan(PlannerConfig { bidirectional: false, ..base_cfg.clone() }, c, s, g, None);
                let bi = plan(PlannerConfig { bidirectional: true, ..base_cfg.clone() }, c, s, g, None);
                let cell = |p: (f64, f64)| c.world_to_map(p.0, p.1).unwrap();
                let base = baseline_dijkstra(c, &model, cell(s), cell(g));
                match (uni, bi) {
                    (Ok(u), Ok(b)) => {
                        check_path(c, &base_cfg, &b);
                        let (cu, cb) = (path_cost(c, &model, &u.poses), path_cost(c, &model, &b.poses));
                        // No costlier than the single-sided search (it may be cheaper: a
                        // single-sided A* expands many cells before their diagonal neighbours
                        // are final, so its potential runs above the Dijkstra one and its descent
                        // can take a slightly longer way), and within 1 % of the optimum.
                        assert!(
                            cb <= 1.01 * cu,
                            "seed {seed} {:?}: bidirectional {cb} vs unidirectional {cu}",
                            base_cfg.kind
                        );
                        let poses = base.expect("the planners found a path the baseline did not").poses(c);
                        let optimum = path_cost(c, &model, &poses);
                        assert!(
                            cb <= 1.01 * optimum,
                            "seed {seed} {:?}: bidirectional {cb} vs baseline {optimum}",
                            base_cfg.kind
                        );
                        let (bf, uf) = (b.poses[0], u.poses[0]);
                        let (bl, ul) = (b.poses[b.poses.len() - 1], u.poses[u.poses.len() - 1]);
                        assert_eq!((bf.x, bf.y, bl.x, bl.y), (uf.x, uf.y, ul.x, ul.y));
                    }
                    (Err(PlanError::NoPath { .. }), Err(PlanError::NoPath { .. })) => {}
                    (u, b) => panic!("seed {seed}: unidirectional {u:?}, bidirectional {b:?}"),
                }
            }
        }
    }
}

#[test]
fn bidirectional_plans_are_deterministic_and_buffers_are_reused() {
    let lc = ferrobase::bench::bench_costmap_for_planning(300, 7).unwrap();
    let c = lc.master();
    let (s, g) = (Pose2::new(0.6, 0.6, 0.0), Pose2::new(14.2, 14.2, 0.0));
    for cfg in [PlannerConfig::navfn(), PlannerConfig::astar()] {
        let mut p = PotentialPlanner::new(cfg.clone());
        let first = p.plan(c, s, g, Some(1.0), &CancelToken::new()).unwrap();
        for _ in 0..5 {
            // the same planner (buffers reused) and a fresh one give the same plan, whatever the
            // threads' timing
            assert_eq!(p.plan(c, s, g, Some(1.0), &CancelToken::new()).unwrap(), first);
            assert_eq!(
                PotentialPlanner::new(cfg.clone()).plan(c, s, g, Some(1.0), &CancelToken::new()).unwrap(),
                first
            );
        }
    }
}

#[test]
fn bidirectional_no_path_from_either_enclosed_end() {
    // the start (left) and the goal (right) each in a closed box
    let rows = [
        "##########################",
        "#                        #",
        "#                        #",
        "#  #######      #######  #",
        "#  #     #      #     #  #",
        "#  #     #      #     #  #",
        "#  #     #      #     #  #",
        "#  #######      #######  #",
        "#                        #",
        "#                        #",
        "##########################",
    ];
    let lc = costmap_from(&rows);
    let c = lc.master();
    // cell (12, 2) is open floor; (6, 5) and (19, 5) the middles of the boxes
    let free = (1.25, 0.25);
    let (sbox, gbox) = ((0.65, 0.55), (1.95, 0.55));
    for cfg in [PlannerConfig::navfn(), PlannerConfig::astar()] {
        for (s, g) in [(sbox, free), (free, gbox), (sbox, gbox)] {
            let r = plan(cfg.clone(), c, s, g, None);
            assert!(matches!(r, Err(PlanError::NoPath { .. })), "{:?} {s:?} -> {g:?}: {r:?}", cfg.kind);
        }
        // and the same start and goal cell plans trivially
        let p = plan(cfg.clone(), c, free, free, None).unwrap();
        check_path(c, &cfg, &p);
    }
}

#[test]
fn bidirectional_cancellation_and_deadline_stop_both_threads() {
    let lc = ferrobase::bench::bench_costmap_for_planning(400, 5).unwrap();
    let c = lc.master();
    let (s, g) = (Pose2::new(0.6, 0.6, 0.0), Pose2::new(19.2, 19.2, 0.0));
    for cfg in [PlannerConfig::global_planner(), PlannerConfig::astar()] {
        let mut p = PotentialPlanner::new(cfg.clone());
        let cancelled = CancelToken::new();
        cancelled.cancel();
        assert_eq!(p.plan(c, s, g, None, &cancelled).unwrap_err(), PlanError::Cancelled);
        // the deadline passes on whichever thread checks it third: both stop, the call returns
        let clock = Arc::new(TickingClock(std::sync::atomic::AtomicU64::new(0)));
        let late = CancelToken::with_deadline(clock, 2.5);
        let r = p.plan(c, s, g, None, &late);
        assert!(matches!(r, Err(PlanError::Timeout { .. })), "{:?}", r.map(|p| p.expanded));
        // a cancel from another thread while searching: the call ends (cancelled or done)
        let token = CancelToken::new();
        let r = std::thread::scope(|sc| {
            sc.spawn(|| token.cancel());
            p.plan(c, s, g, None, &token)
        });
        assert!(matches!(r, Ok(_) | Err(PlanError::Cancelled)), "{r:?}");
        // and the planner works normally afterwards
        let ok = p.plan(c, s, g, None, &CancelToken::new()).unwrap();
        check_path(c, &cfg, &ok);
    }
}
