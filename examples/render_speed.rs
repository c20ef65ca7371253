//! Quick render-speed probe on a hand-made scene with many objects:
//! `cargo run --release --example render_speed [N_OBJECTS]`. Writes `/tmp/render_speed.xml`
//! so the Python peer can render the same file.

use promptnav::house::fixture;
use promptnav::mjcf::{emit, robot::Robot, EmitOptions};
use promptnav::render::camera::{Renderer, View};
use promptnav::sim::World;
use std::time::Instant;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(120);
    let mut h = fixture::two_rooms();
    for i in 0..n {
        let x = 0.4 + (i % 15) as f64 * 0.5;
        let y = 0.3 + (i / 15 % 5) as f64 * 0.5;
        let c = [(i % 7) as f32 / 7.0, 0.5, 0.3, 1.0];
        fixture::with_box(
            &mut h,
            "Vase",
            1,
            x,
            y,
            0.0,
            [0.05, 0.05, 0.1 + 0.02 * (i % 5) as f64],
            c,
        );
    }
    let robot = Robot::builtin();
    let xml = emit(&h, &robot, &EmitOptions::default());
    std::fs::write("/tmp/render_speed.xml", &xml).expect("write xml");
    let w = World::build(h, &robot, &EmitOptions::default()).expect("compile");
    let mut d = mujoco_rs::prelude::MjData::new(w.model.clone());
    d.forward();
    let mut r = Renderer::new(&w.model, 224, 224).expect("renderer");
    for _ in 0..10 {
        r.rgb(&mut d, View::Robot).expect("render");
    }
    let frames = 400;
    let t = Instant::now();
    for _ in 0..frames {
        r.rgb(&mut d, View::Robot).expect("render");
    }
    println!(
        "{} geoms: {:.1} RGB frames/s at 224x224",
        w.model.ffi().ngeom,
        frames as f64 / t.elapsed().as_secs_f64()
    );
}
