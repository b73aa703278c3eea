//! Inflation against hand-computed values, a brute-force exact distance oracle, and the
//! costmap_2d-faithful wavefront baseline.

use ferrobase::costmap::config::*;
use ferrobase::costmap::cost::*;
use ferrobase::costmap::{compute_cost, Costmap, InflationLayer, Layer, LayeredCostmap, WavefrontInflation, Window};
use ferrobase::geometry::Pose2;
use ferrobase::map::{MapInfo, OccupancyGrid};
use rand::{Rng, SeedableRng};

fn grid(w: u32, h: u32, data: Vec<i8>) -> OccupancyGrid {
    OccupancyGrid { info: MapInfo { width: w, height: h, resolution: 0.05, origin: Pose2::new(0.0, 0.0, 0.0) }, data }
}

fn config(radius: f64, inflation: InflationLayerConfig, static_cfg: StaticLayerConfig) -> CostmapConfig {
    CostmapConfig {
        footprint: FootprintSpec::Radius(radius),
        plugins: vec![
            PluginConfig::Static("static_layer".into(), static_cfg),
            PluginConfig::Inflation("inflation_layer".into(), inflation),
        ],
        ..Default::default()
    }
}

fn build(map: &OccupancyGrid, cfg: &CostmapConfig) -> LayeredCostmap {
    let mut lc = LayeredCostmap::from_config(cfg).unwrap();
    lc.set_map(map).unwrap();
    lc.update_map(Pose2::new(0.0, 0.0, 0.0), 0.0).unwrap();
    lc
}

fn random_map(w: u32, h: u32, seed: u64, unknown: bool) -> OccupancyGrid {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut data = vec![0i8; (w * h) as usize];
    for _ in 0..(w * h / 400) {
        let (x0, y0) = (rng.gen_range(0..w), rng.gen_range(0..h));
        let (rw, rh) = (rng.gen_range(1..12), rng.gen_range(1..12));
        let v = if unknown && rng.gen_bool(0.3) { -1 } else { 100 };
        for y in y0..(y0 + rh).min(h) {
            for x in x0..(x0 + rw).min(w) {
                data[(y * w + x) as usize] = v;
            }
        }
    }
    for _ in 0..(w * h / 200) {
        let i = rng.gen_range(0..w * h) as usize;
        data[i] = if rng.gen_bool(0.5) {
            100
        } else if unknown {
            -1
        } else {
            0
        };
    }
    grid(w, h, data)
}

/// The exact answer: every cell gets the cost of its nearest lethal cell within the cell radius.
fn brute_force(static_costs: &Costmap, radius_cells: u32, inscribed: f64, csf: f64, inflate_unknown: bool) -> Vec<u8> {
    let (w, h) = (static_costs.size_x() as i64, static_costs.size_y() as i64);
    let r = radius_cells as i64;
    let res = static_costs.resolution();
    let src = static_costs.data();
    let mut out = src.to_vec();
    for y in 0..h {
        for x in 0..w {
            let mut best = i64::MAX;
            for dy in -r..=r {
                for dx in -r..=r {
                    let (xx, yy) = (x + dx, y + dy);
                    if xx >= 0 && yy >= 0 && xx < w && yy < h && src[(yy * w + xx) as usize] == LETHAL_OBSTACLE {
                        best = best.min(dx * dx + dy * dy);
                    }
                }
            }
            if best <= r * r {
                let c = compute_cost((best as f64).sqrt(), res, inscribed, csf);
                let old = out[(y * w + x) as usize];
                let cond = if inflate_unknown { c > FREE_SPACE } else { c >= INSCRIBED_INFLATED_OBSTACLE };
                out[(y * w + x) as usize] = if old == NO_INFORMATION && cond { c } else { old.max(c) };
            }
        }
    }
    out
}

fn static_costs(lc: &mut LayeredCostmap) -> Costmap {
    lc.layer_mut::<ferrobase::costmap::StaticLayer>("static_layer").unwrap().grid().unwrap().clone()
}

#[test]
fn single_obstacle_hand_computed() {
    let mut data = vec![0i8; 31 * 31];
    data[15 * 31 + 15] = 100;
    let lc = build(&grid(31, 31, data), &config(0.2, InflationLayerConfig::default(), StaticLayerConfig::default()));
    let m = lc.master();
    assert!((lc.footprint().inscribed_radius() - 0.205879).abs() < 1e-6);
    let at = |dx: i32, dy: i32| m.cost((15 + dx) as u32, (15 + dy) as u32).unwrap();
    assert_eq!(at(0, 0), LETHAL_OBSTACLE);
    assert_eq!(at(1, 0), INSCRIBED_INFLATED_OBSTACLE);
    assert_eq!(at(0, -4), INSCRIBED_INFLATED_OBSTACLE);
    // 252 * exp(-10 (d * 0.05 - 0.205879)), truncated
    assert_eq!(at(5, 0), 162);
    assert_eq!(at(3, 4), 162);
    assert_eq!(at(-6, 0), 98);
    assert_eq!(at(0, 8), 36);
    assert_eq!(at(10, 0), 13);
    assert_eq!(at(11, 0), 8);
    // beyond ceil(0.55 / 0.05) = 11 cells nothing is inflated, even where the cost would be > 0
    assert_eq!(at(5, 10), 0);
    assert_eq!(at(12, 0), 0);
    assert_eq!(at(-15, -15), 0);
}

#[test]
fn equals_exact_distance_oracle_and_is_never_below_costmap_2d() {
    for seed in 0..6 {
        let map = random_map(160, 120, seed, seed % 2 == 1);
        for inflate_unknown in [false, true] {
            let infl = InflationLayerConfig { inflate_unknown, ..Default::default() };
            let mut lc = build(&map, &config(0.2, infl, StaticLayerConfig::default()));
            let st = static_costs(&mut lc);
            let inscribed = lc.footprint().inscribed_radius();
            let oracle = brute_force(&st, 11, inscribed, 10.0, inflate_unknown);
            assert_eq!(lc.master().data(), &oracle[..], "seed {seed}, inflate_unknown {inflate_unknown}");

            let mut wave = st.clone();
            WavefrontInflation::new(st.resolution(), 0.55, inscribed, 10.0, inflate_unknown)
                .inflate(&mut wave, st.full_window());
            let mut differing = 0;
            for (i, (&a, &b)) in lc.master().data().iter().zip(wave.data()).enumerate() {
                assert!(a >= b, "seed {seed}: cell {i} ferrobase {a} < costmap_2d {b}");
                differing += (a != b) as usize;
            }
            assert!(differing * 1000 <= oracle.len(), "seed {seed}: {differing} cells differ from the wavefront");
        }
    }
}

#[test]
fn large_radius_uses_the_envelope_and_stays_exact() {
    let map = random_map(120, 90, 42, true);
    let infl =
        InflationLayerConfig { inflation_radius: 2.0, cost_scaling_factor: 3.0, inflate_unknown: false, enabled: true };
    let mut lc = build(&map, &config(0.3, infl, StaticLayerConfig::default()));
    let st = static_costs(&mut lc);
    let r = (2.0 / st.resolution()).ceil() as u32;
    assert!(r > ferrobase::costmap::WINDOW_PASS_MAX_CELLS);
    let oracle = brute_force(&st, r, lc.footprint().inscribed_radius(), 3.0, false);
    assert_eq!(lc.master().data(), &oracle[..]);
}

#[test]
fn unknown_space_rules() {
    // lethal at (10, 10); unknown at distance 2 (cost 253) and at distance 6 (cost 98)
    let mut data = vec![0i8; 21 * 21];
    data[10 * 21 + 10] = 100;
    data[10 * 21 + 12] = -1;
    data[10 * 21 + 16] = -1;
    let map = grid(21, 21, data);
    let at = |lc: &LayeredCostmap, x: u32| lc.master().cost(x, 10).unwrap();

    let lc = build(&map, &config(0.2, InflationLayerConfig::default(), StaticLayerConfig::default()));
    assert_eq!(at(&lc, 12), INSCRIBED_INFLATED_OBSTACLE, "unknown overwritten where the cost is inscribed");
    assert_eq!(at(&lc, 16), NO_INFORMATION, "unknown kept below inscribed with inflate_unknown false");

    let infl = InflationLayerConfig { inflate_unknown: true, ..Default::default() };
    let lc = build(&map, &config(0.2, infl, StaticLayerConfig::default()));
    assert_eq!(at(&lc, 16), 98);

    let untracked = StaticLayerConfig { track_unknown_space: false, ..Default::default() };
    let lc = build(&map, &config(0.2, InflationLayerConfig::default(), untracked));
    assert_eq!(at(&lc, 16), 98, "unknown became free and was inflated normally");

    // unknown cells never seed inflation
    let mut only_unknown = vec![0i8; 21 * 21];
    only_unknown[10 * 21 + 10] = -1;
    let lc =
        build(&grid(21, 21, only_unknown), &config(0.2, InflationLayerConfig::default(), StaticLayerConfig::default()));
    assert_eq!(lc.master().data().iter().filter(|&&c| c != FREE_SPACE).count(), 1);
}

#[test]
fn window_update_matches_full_reinflation() {
    let map = random_map(150, 150, 9, false);
    let cfg = config(0.2, InflationLayerConfig::default(), StaticLayerConfig::default());
    let mut lc = build(&map, &cfg);
    let st = static_costs(&mut lc);
    let geo = st.geometry();
    let mut layer = InflationLayer::new("inflation_layer", InflationLayerConfig::default());
    layer.match_size(&geo);
    layer.on_footprint_changed(lc.footprint());

    // Change obstacles inside a window, rebuild the window only: it must equal a full rebuild there.
    let mut changed = st.clone();
    for x in 60..70 {
        changed.set_cost(x, 75, LETHAL_OBSTACLE);
        changed.set_cost(x, 40, FREE_SPACE);
    }
    let mut full = changed.clone();
    let fw = full.full_window();
    layer.inflate(&mut full, fw);
    let window = Window { x0: 50, y0: 30, xn: 85, yn: 90 };
    let mut partial = changed.clone();
    layer.inflate(&mut partial, window);
    for y in window.y0..window.yn {
        for x in window.x0..window.xn {
            assert_eq!(partial.cost(x, y), full.cost(x, y), "cell ({x}, {y})");
        }
    }
    // outside the window nothing was touched
    assert_eq!(partial.cost(10, 10), changed.cost(10, 10));
    assert_eq!(partial.cost(140, 140), changed.cost(140, 140));
}

#[test]
fn zero_radius_and_disabled_layer_inflate_nothing() {
    let map = random_map(60, 60, 1, false);
    let st = StaticLayerConfig::default();
    let zero = InflationLayerConfig { inflation_radius: 0.0, ..Default::default() };
    let lc = build(&map, &config(0.2, zero, st.clone()));
    assert!(lc.master().data().iter().all(|&c| c == 0 || c == LETHAL_OBSTACLE));
    let off = InflationLayerConfig { enabled: false, ..Default::default() };
    let lc = build(&map, &config(0.2, off, st));
    assert!(lc.master().data().iter().all(|&c| c == 0 || c == LETHAL_OBSTACLE));
}

#[test]
fn single_and_two_threads_agree() {
    let map = random_map(700, 500, 5, true);
    let mut lc = build(&map, &config(0.2, InflationLayerConfig::default(), StaticLayerConfig::default()));
    let st = static_costs(&mut lc);
    let mut out = Vec::new();
    for threads in [1, 2] {
        let mut layer = InflationLayer::new("i", InflationLayerConfig::default());
        layer.set_threads(threads);
        layer.match_size(&st.geometry());
        layer.on_footprint_changed(lc.footprint());
        let mut m = st.clone();
        let fw = m.full_window();
        layer.inflate(&mut m, fw);
        out.push(m);
    }
    assert_eq!(out[0], out[1]);
    assert_eq!(out[0].data(), lc.master().data());
}

#[test]
fn wavefront_differences_are_the_documented_ones() {
    // Scattered point obstacles: where two sources compete, costmap_2d's wavefront sometimes hands a
    // cell the farther source. The exact transform gives the nearer one, so a higher cost, there only.
    let mut total = 0;
    for seed in 0..12u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut data = vec![0i8; 200 * 200];
        for _ in 0..140 {
            data[rng.gen_range(0..200 * 200)] = 100;
        }
        let map = grid(200, 200, data);
        let mut lc = build(&map, &config(0.2, InflationLayerConfig::default(), StaticLayerConfig::default()));
        let st = static_costs(&mut lc);
        let inscribed = lc.footprint().inscribed_radius();
        assert_eq!(lc.master().data(), &brute_force(&st, 11, inscribed, 10.0, false)[..], "seed {seed}");
        let mut wave = st.clone();
        WavefrontInflation::new(st.resolution(), 0.55, inscribed, 10.0, false).inflate(&mut wave, st.full_window());
        let diffs: Vec<(u8, u8)> =
            lc.master().data().iter().zip(wave.data()).filter(|(a, b)| a != b).map(|(&a, &b)| (a, b)).collect();
        assert!(diffs.len() <= 10, "seed {seed}: {} cells differ", diffs.len());
        for (a, b) in &diffs {
            assert!(a > b && a - b <= 12, "seed {seed}: ferrobase {a}, costmap_2d {b}");
        }
        total += diffs.len();
    }
    assert!(total > 0, "the wavefront is expected to be inexact somewhere on these maps");
}
