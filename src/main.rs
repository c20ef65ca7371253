use promptnav::house::fixture;
use promptnav::mjcf::{robot::Robot, EmitOptions};
use promptnav::sim::World;
fn main() {
    let h = fixture::single_room();
    let robot = Robot::builtin();
    let w = World::build(h, &robot, &EmitOptions::default()).unwrap();
    let mut d = w.make_data();
    let p0 = w.pose(&d);
    for _ in 0..2000 {
        d.step();
    }
    let p1 = w.pose(&d);
    println!("still: {:?} -> {:?} z={}", p0, p1, d.qpos()[2]);
    let v = 0.5;
    let r = w.robot.wheel_radius_m;
    d.ctrl_mut()[w.ids.actuators[0]] = v / r;
    let t = std::time::Instant::now();
    for _ in 0..200 {
        d.step();
    }
    println!("{:?}", t.elapsed());
    let p2 = w.pose(&d);
    println!("fwd 1s: {:?}  dist {}", p2, p2.x - p1.x);
    d.ctrl_mut()[w.ids.actuators[0]] = 0.0;
    d.ctrl_mut()[w.ids.actuators[1]] = 1.0 / (2.0 * r / w.robot.wheel_track_m);
    for _ in 0..200 {
        d.step();
    }
    let p3 = w.pose(&d);
    println!(
        "turn 1s at 1 rad/s: {:?} dyaw {}",
        p3,
        p3.yaw_deg - p2.yaw_deg
    );
    d.ctrl_mut()[w.ids.actuators[2]] = 0.5;
    d.ctrl_mut()[w.ids.actuators[1]] = 0.0;
    for _ in 0..100 {
        d.step();
    }
    println!("tilt {:?}", w.pose(&d));
    println!(
        "warnings {:?}",
        d.ffi().warning.iter().map(|w| w.number).collect::<Vec<_>>()
    );
}
