//! How many physics steps each action takes in a typical generated house (random actions):
//! `cargo run --release --example action_steps [TIMESTEP_S]`.

use promptnav::house::fixture;
use promptnav::house::Pose;
use promptnav::mjcf::{robot::Robot, EmitOptions};
use promptnav::sim::{execute, Action, ActionParams, Mode, World};

fn main() {
    let ts: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.005);
    let opts = EmitOptions {
        timestep_s: ts,
        ..EmitOptions::default()
    };
    let w = World::build(fixture::single_room(), &Robot::builtin(), &opts).expect("compile");
    let mut d = w.make_data();
    w.set_pose(
        &mut d,
        Pose {
            x: 1.0,
            y: 1.5,
            yaw_deg: 0.0,
            pitch_deg: 30.0,
        },
    );
    let p = ActionParams::default();
    for a in [
        Action::MoveAhead,
        Action::MoveAhead,
        Action::RotateLeft,
        Action::RotateRight,
        Action::LookUp,
        Action::LookDown,
    ] {
        let before = w.pose(&d);
        let t = std::time::Instant::now();
        let o = execute(&w, &mut d, a, Mode::Dynamic, &p);
        let after = w.pose(&d);
        println!(
            "{a:?}: {} steps, {:.2} ms, success {}, moved {:.4} m, dyaw {:.2}°, dpitch {:.2}°",
            o.sim_steps,
            t.elapsed().as_secs_f64() * 1e3,
            o.success,
            o.moved_m,
            after.yaw_deg - before.yaw_deg,
            after.pitch_deg - before.pitch_deg
        );
    }
}
