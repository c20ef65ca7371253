//! The robot in MuJoCo: at rest it stays put; a wheel command drives it as far as expected.

use promptnav::house::fixture;
use promptnav::mjcf::{robot::Robot, EmitOptions};
use promptnav::sim::World;

fn world() -> World {
    World::build(
        fixture::single_room(),
        &Robot::builtin(),
        &EmitOptions::default(),
    )
    .unwrap()
}

#[test]
fn robot_stands_still_under_zero_command_for_ten_seconds() {
    let w = world();
    let mut d = w.make_data();
    let p0 = w.pose(&d);
    let steps = (10.0 / w.model.ffi().opt.timestep).round() as usize;
    for _ in 0..steps {
        d.step();
    }
    let p1 = w.pose(&d);
    assert!((p1.x - p0.x).hypot(p1.y - p0.y) < 0.005, "{p0:?} -> {p1:?}");
    assert!((p1.yaw_deg - p0.yaw_deg).abs() < 0.5);
    assert!(d.ffi().warning.iter().all(|w| w.number == 0));
}

#[test]
fn forward_wheel_command_moves_the_expected_distance() {
    let w = world();
    let mut d = w.make_data();
    let p0 = w.pose(&d);
    let v = 0.4; // m/s
    d.ctrl_mut()[w.ids.actuators[0]] = v / w.robot.wheel_radius_m;
    let dt = w.model.ffi().opt.timestep;
    for _ in 0..(2.0 / dt).round() as usize {
        d.step();
    }
    let p1 = w.pose(&d);
    // 2 s at 0.4 m/s = 0.8 m, less a short acceleration lag
    let dx = p1.x - p0.x;
    assert!((0.74..=0.81).contains(&dx), "moved {dx} m");
    assert!((p1.y - p0.y).abs() < 0.01, "drifted sideways {:?}", p1);
    assert!((p1.yaw_deg - p0.yaw_deg).abs() < 1.0);
}
