//! Kinematics: IK∘FK = identity for random twists (paper base and other layouts), saturation that
//! keeps direction and respects every wheel limit, odometry against the closed form.

use ferrobase::geometry::{integrate_twist, Pose2, Twist2};
use ferrobase::kinematics::*;
use rand::{Rng, SeedableRng};

fn close(a: Twist2, b: Twist2, tol: f64) -> bool {
    (a.vx - b.vx).abs() < tol && (a.vy - b.vy).abs() < tol && (a.wz - b.wz).abs() < tol
}

#[test]
fn forward_inverts_inverse_for_random_twists() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let bases: Vec<Box<dyn Kinematics>> = vec![
        Box::new(Omni::three_wheel(30f64.to_radians(), 0.2, 0.05).unwrap()),
        Box::new(Omni::three_wheel(20f64.to_radians(), 0.31, 0.07).unwrap()),
        Box::new(Omni::new(vec![0.0, 1.5, 3.0, 4.5], 0.25, 0.05).unwrap()),
    ];
    for k in &bases {
        for _ in 0..200 {
            let t = Twist2::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-3.0..3.0));
            let back = k.forward(&k.inverse(t)).unwrap();
            assert!(close(t, back, 1e-12), "{t:?} -> {back:?}");
        }
        // and the other way for three-wheel bases (square matrices)
        if k.wheel_count() == 3 {
            for _ in 0..200 {
                let w: Vec<f64> = (0..3).map(|_| rng.gen_range(-1.0..1.0)).collect();
                let again = k.inverse(k.forward(&w).unwrap());
                assert!(w.iter().zip(&again).all(|(a, b)| (a - b).abs() < 1e-12));
            }
        }
    }
    let d = DiffDrive::new(0.4, 0.05).unwrap();
    for _ in 0..100 {
        let t = Twist2::new(rng.gen_range(-1.0..1.0), 0.0, rng.gen_range(-3.0..3.0));
        assert!(close(d.forward(&d.inverse(t)).unwrap(), t, 1e-12));
    }
    assert!(!d.holonomic());
}

#[test]
fn saturation_keeps_direction_and_limits_every_wheel() {
    let k = Omni::three_wheel(30f64.to_radians(), 0.2, 0.05).unwrap();
    let limits = WheelLimits { max_speed: 0.5, max_accel: f64::INFINITY };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for _ in 0..500 {
        let t = Twist2::new(rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0), rng.gen_range(-6.0..6.0));
        let s = limits.apply(&k, t, Twist2::ZERO, 0.05);
        let wheels = k.inverse(s.twist);
        assert!(wheels.iter().all(|v| v.abs() <= 0.5 + 1e-9), "{wheels:?}");
        let needed = k.inverse(t).iter().any(|v| v.abs() > 0.5);
        assert_eq!(s.saturated, needed);
        // a pure scaling: same direction, same turn-to-drive ratio
        let f = s.twist.vx / t.vx;
        assert!(f > 0.0 && f <= 1.0 + 1e-12);
        assert!(close(s.twist, Twist2::new(t.vx * f, t.vy * f, t.wz * f), 1e-9));
        if needed {
            assert!(wheels.iter().any(|v| (v.abs() - 0.5).abs() < 1e-9), "scaled exactly to the limit");
        }
    }
    // acceleration limits: the change per cycle is scaled, the previous command kept as base
    let acc = WheelLimits { max_speed: 1.0, max_accel: 1.0 };
    let s = acc.apply(&k, Twist2::new(0.5, 0.0, 0.0), Twist2::ZERO, 0.1);
    assert!(s.saturated);
    let w = k.inverse(s.twist);
    assert!(w.iter().all(|v| v.abs() <= 0.1 + 1e-9) && w.iter().any(|v| (v.abs() - 0.1).abs() < 1e-9));
    assert!(s.twist.vy.abs() < 1e-12 && s.twist.wz.abs() < 1e-12);
    // NaN requests stop
    assert_eq!(acc.apply(&k, Twist2::new(f64::NAN, 0.0, 0.0), Twist2::ZERO, 0.1).twist, Twist2::ZERO);
}

#[test]
fn odometry_of_a_constant_twist_matches_the_closed_form() {
    let k = Omni::three_wheel(30f64.to_radians(), 0.2, 0.05).unwrap();
    let t = Twist2::new(0.4, 0.1, 0.5);
    let wheels = k.inverse(t);
    let mut p = Pose2::new(1.0, -1.0, 0.3);
    for _ in 0..1000 {
        p = integrate_wheels(&k, p, &wheels, 0.002).unwrap();
    }
    // closed form for 2 s: rotate the body-frame displacement of an arc
    let (w, dt) = (0.5f64, 2.0f64);
    let (dx, dy) = (
        (t.vx * (w * dt).sin() - t.vy * (1.0 - (w * dt).cos())) / w,
        (t.vx * (1.0 - (w * dt).cos()) + t.vy * (w * dt).sin()) / w,
    );
    let (s0, c0) = 0.3f64.sin_cos();
    let expect = Pose2::new(1.0 + c0 * dx - s0 * dy, -1.0 + s0 * dx + c0 * dy, 0.3 + w * dt);
    assert!(
        (p.x - expect.x).abs() < 1e-9 && (p.y - expect.y).abs() < 1e-9 && (p.yaw - expect.yaw).abs() < 1e-9,
        "{p:?} vs {expect:?}"
    );
    let one = integrate_twist(Pose2::new(1.0, -1.0, 0.3), t, 2.0);
    assert!((one.x - expect.x).abs() < 1e-9);
}
