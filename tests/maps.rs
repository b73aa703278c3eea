//! Map loading and saving against hand-computed cells, every bad-input case, and every shipped map.

use ferrobase::map::{convert_pixels, decode_image, load_map, save_map, MapError, MapMetadata, SaveThresholds};
use std::path::{Path, PathBuf};

const YAML: &str = "resolution: 0.05\norigin: [-1.0, -2.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

fn write_yaml(dir: &Path, image: &str, negate: u8, mode: Option<&str>) -> PathBuf {
    let mut text = format!("image: {image}\n{YAML}negate: {negate}\n");
    if let Some(m) = mode {
        text.push_str(&format!("mode: {m}\n"));
    }
    let p = dir.join(format!("{image}.{negate}.{}.yaml", mode.unwrap_or("default")));
    std::fs::write(&p, text).unwrap();
    p
}

/// A P5 PGM of `w x h` whose rows are given top row first.
fn write_pgm(dir: &Path, name: &str, w: usize, rows: &[&[u8]]) {
    let mut bytes = format!("P5\n# test\n{w} {}\n255\n", rows.len()).into_bytes();
    for r in rows {
        assert_eq!(r.len(), w);
        bytes.extend_from_slice(r);
    }
    std::fs::write(dir.join(name), bytes).unwrap();
}

fn load(yaml: &Path) -> Vec<i8> {
    load_map(yaml).unwrap().grid.data
}

#[test]
fn trinary_negate_scale_raw_on_gray() {
    let d = tempfile::tempdir().unwrap();
    // Top row first; the map's row 0 is the image's bottom row.
    write_pgm(d.path(), "g.pgm", 4, &[&[0, 254, 205, 100], &[80, 150, 200, 255]]);
    // bottom row of the map = image row 1
    assert_eq!(load(&write_yaml(d.path(), "g.pgm", 0, None)), vec![100, -1, -1, 0, 100, 0, -1, -1]);
    assert_eq!(load(&write_yaml(d.path(), "g.pgm", 0, Some("trinary"))), vec![100, -1, -1, 0, 100, 0, -1, -1]);
    // negate: p = v / 255
    assert_eq!(load(&write_yaml(d.path(), "g.pgm", 1, None)), vec![-1, -1, 100, 100, 0, 100, 100, -1]);
    // scale: between the thresholds 1 + 98 (p - free) / (occ - free), truncated
    assert_eq!(load(&write_yaml(d.path(), "g.pgm", 0, Some("scale"))), vec![100, 47, 5, 0, 100, 0, 1, 89]);
    // raw: the value itself (int8 wrap-around), negated as 255 - v
    assert_eq!(load(&write_yaml(d.path(), "g.pgm", 0, Some("raw"))), vec![80, -106, -56, -1, 0, -2, -51, 100]);
    assert_eq!(load(&write_yaml(d.path(), "g.pgm", 1, Some("raw"))), vec![-81, 105, 55, 0, -1, 1, 50, -101]);
}

#[test]
fn ascii_pgm_and_maxval_scaling() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("a.pgm"), "P2\n# comment\n3 1\n15\n0 15 7\n").unwrap();
    let data = load(&write_yaml(d.path(), "a.pgm", 0, Some("raw")));
    assert_eq!(data, vec![0, -1, 119]); // 15 -> 255, 7 -> 119
}

#[test]
fn png_gray_alpha_rgb_rgba() {
    let d = tempfile::tempdir().unwrap();
    // gray+alpha, one row: (0,255) (100,255) (100,0) (254,255)
    let ga = image::GrayAlphaImage::from_raw(4, 1, vec![0, 255, 100, 255, 100, 0, 254, 255]).unwrap();
    ga.save(d.path().join("ga.png")).unwrap();
    // Trinary averages alpha in as a fourth channel: (0*3+255)/4 = 63.75 -> 100; (300+255)/4 -> -1; (300)/4 = 75 -> 100.
    assert_eq!(load(&write_yaml(d.path(), "ga.png", 0, None)), vec![100, -1, 100, 0]);
    // Scale averages the colour channels only; alpha 0 is unknown.
    assert_eq!(load(&write_yaml(d.path(), "ga.png", 0, Some("scale"))), vec![100, 89, -1, 0]);

    let rgba = image::RgbaImage::from_raw(2, 1, vec![100, 100, 100, 255, 100, 100, 100, 0]).unwrap();
    rgba.save(d.path().join("rgba.png")).unwrap();
    assert_eq!(load(&write_yaml(d.path(), "rgba.png", 0, Some("scale"))), vec![89, -1]);

    // RGB: map_server reads the last channel (blue) as "alpha" in scale mode.
    let rgb = image::RgbImage::from_raw(3, 1, vec![100, 100, 100, 100, 100, 0, 150, 150, 0]).unwrap();
    rgb.save(d.path().join("rgb.png")).unwrap();
    assert_eq!(load(&write_yaml(d.path(), "rgb.png", 0, Some("scale"))), vec![89, 100, -1]);
    assert_eq!(load(&write_yaml(d.path(), "rgb.png", 0, None)), vec![-1, 100, -1]);

    let gray = image::GrayImage::from_raw(2, 2, vec![0, 254, 205, 0]).unwrap();
    gray.save(d.path().join("g.png")).unwrap();
    assert_eq!(load(&write_yaml(d.path(), "g.png", 0, None)), vec![-1, 100, 100, 0]);
}

#[test]
fn conversion_equals_map_servers_per_pixel_loop_on_random_images() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for &(channels, alpha) in &[(1u8, false), (3, false), (4, true)] {
        for mode in ["trinary", "scale", "raw"] {
            for negate in [0, 1] {
                let (w, h) = (37u32, 23u32);
                let data: Vec<u8> = (0..w * h * channels as u32).map(|_| rng.gen()).collect();
                let px = ferrobase::map::Pixels { width: w, height: h, channels, has_alpha: alpha, data };
                let text = format!("image: x.pgm\n{YAML}negate: {negate}\nmode: {mode}\n");
                let meta = MapMetadata::from_str(Path::new("/t.yaml"), &text).unwrap();
                assert_eq!(
                    convert_pixels(&px, &meta),
                    ferrobase::bench::map_server_style_convert(&px, &meta),
                    "{channels} channels, {mode}, negate {negate}"
                );
            }
        }
    }
}

#[test]
fn bad_images_are_typed_errors_naming_the_file() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("corrupt.pgm", b"P5\n4 x\n255\n".to_vec()),
        ("truncated.pgm", b"P5\n10 10\n255\n0123456789".to_vec()),
        ("sixteen.pgm", b"P5\n2 1\n65535\n\0\0\0\0".to_vec()),
        ("huge.pgm", b"P5\n100000 100000\n255\n\0".to_vec()),
        ("empty.pgm", b"P5\n0 10\n255\n".to_vec()),
        ("notimage.pgm", b"hello world".to_vec()),
        ("badpng.png", b"\x89PNG\r\n\x1a\nnot really".to_vec()),
        ("ascii_short.pgm", b"P2\n3 1\n255\n1 2\n".to_vec()),
    ];
    for (name, bytes) in &cases {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let p16 = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(2, 1, vec![0, 65535]).unwrap();
    p16.save(dir.join("sixteen.png")).unwrap();

    let check = |name: &str, pred: fn(&MapError) -> bool| {
        let e = load_map(&write_yaml(dir, name, 0, None)).unwrap_err();
        assert!(pred(&e), "{name}: unexpected {e:?}");
        assert!(e.to_string().contains(name), "{name}: message does not name the file: {e}");
    };
    check("corrupt.pgm", |e| matches!(e, MapError::Image { .. }));
    check("truncated.pgm", |e| matches!(e, MapError::Truncated { expected: 100, found: 10, .. }));
    check("sixteen.pgm", |e| matches!(e, MapError::SixteenBit { .. }));
    check("sixteen.png", |e| matches!(e, MapError::SixteenBit { .. }));
    check("huge.pgm", |e| matches!(e, MapError::BadSize { width: 100000, height: 100000, .. }));
    check("empty.pgm", |e| matches!(e, MapError::BadSize { .. }));
    check("notimage.pgm", |e| matches!(e, MapError::Image { .. }));
    check("badpng.png", |e| matches!(e, MapError::Image { .. }));
    check("ascii_short.pgm", |e| matches!(e, MapError::Truncated { .. }));
    check("missing.pgm", |e| matches!(e, MapError::Io { .. }));

    // A missing YAML names the YAML.
    let e = load_map(&dir.join("nope.yaml")).unwrap_err();
    assert!(matches!(e, MapError::Io { .. }) && e.to_string().contains("nope.yaml"));
}

#[test]
fn save_writes_what_map_saver_writes_and_loads_back() {
    let d = tempfile::tempdir().unwrap();
    let loaded = load_map(Path::new("maps/lab.yaml")).unwrap();
    let (pgm, yaml) = save_map(&loaded.grid, &d.path().join("saved"), SaveThresholds::default()).unwrap();
    let text = std::fs::read_to_string(&yaml).unwrap();
    assert_eq!(
        text,
        "image: saved.pgm\nresolution: 0.050000\norigin: [-0.500000, -0.500000, 0.000000]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n"
    );
    let bytes = std::fs::read(&pgm).unwrap();
    let header = b"P5\n# CREATOR: map_saver.cpp 0.050 m/pix\n240 200\n255\n";
    assert_eq!(&bytes[..header.len()], header);
    assert!(bytes[header.len()..].iter().all(|&b| b == 254 || b == 0 || b == 205));
    let again = load_map(&yaml).unwrap();
    assert_eq!(again.grid, loaded.grid);
}

#[test]
fn save_applies_thresholds() {
    let d = tempfile::tempdir().unwrap();
    let grid = ferrobase::map::OccupancyGrid {
        info: ferrobase::map::MapInfo {
            width: 5,
            height: 1,
            resolution: 0.1,
            origin: ferrobase::geometry::Pose2::new(1.0, 2.0, 0.5),
        },
        data: vec![0, 25, 26, 65, -1],
    };
    let (pgm, yaml) = save_map(&grid, &d.path().join("t"), SaveThresholds::default()).unwrap();
    let bytes = std::fs::read(pgm).unwrap();
    assert_eq!(&bytes[bytes.len() - 5..], &[254, 254, 205, 0, 205]);
    assert!(std::fs::read_to_string(yaml).unwrap().contains("origin: [1.000000, 2.000000, 0.500000]"));
}

#[test]
fn every_shipped_map_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir("maps").unwrap() {
        let p = entry.unwrap().path();
        if p.extension().and_then(|e| e.to_str()) != Some("yaml") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        if text.lines().any(|l| l.starts_with("map:")) {
            continue; // a world file, not a map
        }
        let m = load_map(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let c = m.grid.counts();
        assert!(c.free > 0 && c.occupied > 0, "{}: {c:?}", p.display());
        assert_eq!(m.grid.data.len(), (m.grid.info.width * m.grid.info.height) as usize);
        n += 1;
    }
    assert!(n >= 2, "expected at least two maps in maps/, found {n}");
    // decode_image is the same reader the loader uses
    assert!(decode_image(Path::new("maps/office.pgm")).is_ok());
}
