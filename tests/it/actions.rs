//! Physically simulated actions on hand-made rooms: moves and turns reach their targets, a move
//! into a wall collides and stops short, the tilt is clamped, and the kinematic mode leaves the
//! pose unchanged on contact.

use promptnav::house::{fixture, Pose};
use promptnav::mjcf::{robot::Robot, EmitOptions};
use promptnav::sim::{execute, Action, ActionParams, Mode, World};

fn world() -> World {
    World::build(
        fixture::single_room(),
        &Robot::builtin(),
        &EmitOptions::default(),
    )
    .unwrap()
}

fn at(
    w: &World,
    x: f64,
    y: f64,
    yaw: f64,
) -> mujoco_rs::prelude::MjData<std::sync::Arc<mujoco_rs::prelude::MjModel>> {
    let mut d = w.make_data();
    w.set_pose(
        &mut d,
        Pose {
            x,
            y,
            yaw_deg: yaw,
            pitch_deg: 30.0,
        },
    );
    d
}

#[test]
fn move_ahead_and_rotations_reach_their_targets() {
    let w = world();
    let p = ActionParams::default();
    let mut d = at(&w, 1.0, 1.5, 0.0);
    for k in 1..=4 {
        let o = execute(&w, &mut d, Action::MoveAhead, Mode::Dynamic, &p);
        assert!(o.success && !o.collided && !o.warning, "{o:?}");
        let q = w.pose(&d);
        assert!(
            (q.x - (1.0 + 0.25 * k as f64)).abs() < 0.01,
            "after {k} moves: {q:?}"
        );
        assert!((q.y - 1.5).abs() < 0.01 && q.yaw_deg.abs() < 1.0, "{q:?}");
    }
    let o = execute(&w, &mut d, Action::RotateLeft, Mode::Dynamic, &p);
    assert!(o.success && !o.collided);
    assert!((w.pose(&d).yaw_deg - 30.0).abs() < 1.0, "{:?}", w.pose(&d));
    for _ in 0..3 {
        execute(&w, &mut d, Action::RotateRight, Mode::Dynamic, &p);
    }
    assert!((w.pose(&d).yaw_deg + 60.0).abs() < 1.5, "{:?}", w.pose(&d));
    let q = w.pose(&d);
    assert!(
        (q.x - 2.0).abs() < 0.02 && (q.y - 1.5).abs() < 0.02,
        "turning moved the base: {q:?}"
    );
}

#[test]
fn driving_into_a_wall_collides_and_stops_short() {
    let w = world();
    let p = ActionParams::default();
    // the wall x = 4 has its face at 3.94; the base (radius 0.18) touches it at x = 3.76
    let mut d = at(&w, 3.6, 1.5, 0.0);
    let o = execute(&w, &mut d, Action::MoveAhead, Mode::Dynamic, &p);
    assert!(o.collided && !o.success, "{o:?}");
    let q = w.pose(&d);
    assert!(q.x < 3.8 && q.x > 3.65, "{q:?}");
    assert!(o.moved_m < 0.2, "{o:?}");
}

#[test]
fn a_move_pressed_against_a_wall_gives_up_within_half_a_second() {
    let w = world();
    let p = ActionParams::default();
    let dt = w.model.ffi().opt.timestep;
    // already touching the wall x = 4 (base face at 3.76), head-on and at 30° to it (the base
    // slides and the contact creeps, which must not count as progress)
    for yaw in [0.0, 30.0, -30.0] {
        let mut d = at(&w, 3.75, 1.5, yaw);
        let o = execute(&w, &mut d, Action::MoveAhead, Mode::Dynamic, &p);
        assert!(o.collided && !o.success, "yaw {yaw}: {o:?}");
        let sim_s = f64::from(o.sim_steps) * dt;
        assert!(sim_s <= 0.5, "yaw {yaw}: pushed for {sim_s:.2} s: {o:?}");
    }
}

#[test]
fn camera_tilt_is_clamped_to_minus_30_plus_60() {
    let w = world();
    let p = ActionParams::default();
    let mut d = at(&w, 2.0, 1.5, 0.0);
    let o = execute(&w, &mut d, Action::LookDown, Mode::Dynamic, &p);
    assert!(o.success);
    assert!((w.pose(&d).pitch_deg - 60.0).abs() < 1.0);
    let o = execute(&w, &mut d, Action::LookDown, Mode::Dynamic, &p);
    assert!((w.pose(&d).pitch_deg - 60.0).abs() < 1.0, "{o:?}");
    for _ in 0..4 {
        execute(&w, &mut d, Action::LookUp, Mode::Dynamic, &p);
    }
    assert!(
        (w.pose(&d).pitch_deg + 30.0).abs() < 1.0,
        "{:?}",
        w.pose(&d)
    );
}

#[test]
fn kinematic_mode_fails_on_contact_and_keeps_the_pose() {
    let w = world();
    let p = ActionParams::default();
    let mut d = at(&w, 3.6, 1.5, 0.0);
    let before = w.pose(&d);
    let o = execute(&w, &mut d, Action::MoveAhead, Mode::Kinematic, &p);
    assert!(o.collided && !o.success);
    assert_eq!(w.pose(&d).x, before.x);
    let mut d = at(&w, 1.0, 1.5, 0.0);
    let o = execute(&w, &mut d, Action::MoveAhead, Mode::Kinematic, &p);
    assert!(o.success && !o.collided);
    assert!((w.pose(&d).x - 1.25).abs() < 1e-9);
}

#[test]
fn same_actions_give_identical_trajectories() {
    let w = world();
    let p = ActionParams::default();
    let seq = [
        Action::MoveAhead,
        Action::RotateLeft,
        Action::MoveAhead,
        Action::LookUp,
        Action::RotateRight,
        Action::MoveAhead,
    ];
    let run = || {
        let mut d = at(&w, 1.0, 1.0, 0.0);
        seq.iter()
            .map(|&a| {
                execute(&w, &mut d, a, Mode::Dynamic, &p);
                let q = w.pose(&d);
                [q.x, q.y, q.yaw_deg, q.pitch_deg]
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn action_timing_in_simulated_steps_is_bounded() {
    let w = world();
    let p = ActionParams::default();
    let mut d = at(&w, 1.0, 1.5, 0.0);
    let max = (p.timeout_s / w.model.ffi().opt.timestep) as u32;
    for a in [Action::MoveAhead, Action::RotateLeft, Action::LookDown] {
        let o = execute(&w, &mut d, a, Mode::Dynamic, &p);
        assert!(o.success, "{a:?} {o:?}");
        assert!(o.sim_steps < max / 2, "{a:?} took {} steps", o.sim_steps);
    }
}

#[test]
fn a_mujoco_warning_is_reported_not_hidden() {
    let w = world();
    let p = ActionParams::default();
    let mut d = at(&w, 1.0, 1.5, 0.0);
    // a non-finite velocity makes MuJoCo warn (and reset its data)
    d.qvel_mut()[0] = f64::NAN;
    let o = execute(&w, &mut d, Action::MoveAhead, Mode::Dynamic, &p);
    assert!(o.warning, "{o:?}");
    assert!(!o.success);
}
