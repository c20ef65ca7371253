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

/// The fast physics profile against the reference, action by action: both start every action
/// of a seeded random stream (End excluded, MoveAhead twice as likely) from the same pose at
/// rest, the pose the reference reached, in two generated houses, and must end within the
/// tolerances `docs/decisions.md#physics-profiles` states. Measured when written: success
/// agreed on 299 of 300 actions and the collision flag on 286; free actions ended within 4.5 mm
/// and 0.35° of each other; blocked moves slid 0.09 m and turned 16.7° on average, against
/// 0.03 m and 7.8°; the fast profile took 2.2× fewer MuJoCo steps.
#[test]
fn fast_physics_ends_actions_where_the_reference_does() {
    use promptnav::house::{assets::AssetLibrary, generate::generate, HouseConfig};
    use promptnav::mjcf::Physics;
    use rand::{Rng, SeedableRng};
    let p = ActionParams::default();
    let (mut n, mut same_success, mut same_collided) = (0, 0, 0);
    let (mut steps_ref, mut steps_fast) = (0u64, 0u64);
    // free actions (both succeeded without contact): the largest position and heading gap
    let (mut gap_m, mut gap_deg) = (0.0f64, 0.0f64);
    // moves the reference found blocked: count, distance moved and heading change, per profile
    let (mut blocked, mut moved, mut turned) = (0.0, [0.0; 2], [0.0; 2]);
    let angle = |a: f64, b: f64| ((a - b + 180.0).rem_euclid(360.0) - 180.0).abs();
    for seed in [3u64, 11] {
        let house = generate(
            &format!("h{seed}"),
            seed,
            &HouseConfig::default(),
            AssetLibrary::builtin(),
        )
        .unwrap();
        let build = |physics| {
            let opts = EmitOptions {
                physics,
                ..EmitOptions::default()
            };
            World::build(house.clone(), &Robot::builtin(), &opts).unwrap()
        };
        let (wr, wf) = (build(Physics::Reference), build(Physics::Fast));
        let (mut dr, mut df) = (wr.make_data(), wf.make_data());
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let mut pose = house.start_pose;
        for _ in 0..150 {
            let a = [
                Action::MoveAhead,
                Action::MoveAhead,
                Action::RotateLeft,
                Action::RotateRight,
                Action::LookUp,
                Action::LookDown,
            ][rng.random_range(0..6)];
            wr.reset_data(&mut dr, pose);
            wf.reset_data(&mut df, pose);
            let or = execute(&wr, &mut dr, a, Mode::Dynamic, &p);
            let of = execute(&wf, &mut df, a, Mode::Dynamic, &p);
            assert!(!or.warning && !of.warning, "{a:?} {or:?} {of:?}");
            let (qr, qf) = (wr.pose(&dr), wf.pose(&df));
            n += 1;
            same_success += u32::from(or.success == of.success);
            same_collided += u32::from(or.collided == of.collided);
            steps_ref += u64::from(or.sim_steps);
            steps_fast += u64::from(of.sim_steps);
            if or.success && of.success && !or.collided && !of.collided {
                gap_m = gap_m.max((qr.x - qf.x).hypot(qr.y - qf.y));
                gap_deg = gap_deg.max(angle(qr.yaw_deg, qf.yaw_deg));
                assert!((qr.pitch_deg - qf.pitch_deg).abs() < 1.0, "{qr:?} {qf:?}");
            }
            if a == Action::MoveAhead && or.collided {
                blocked += 1.0;
                for (k, (o, q)) in [(or, qr), (of, qf)].into_iter().enumerate() {
                    moved[k] += o.moved_m;
                    turned[k] += angle(q.yaw_deg, pose.yaw_deg);
                }
            }
            pose = qr;
        }
    }
    let share = |k: u32| f64::from(k) / f64::from(n);
    assert!(
        share(same_success) >= 0.98,
        "success agreed on {same_success} of {n}"
    );
    assert!(
        share(same_collided) >= 0.9,
        "collided agreed on {same_collided} of {n}"
    );
    assert!(
        gap_m < 0.01 && gap_deg < 1.0,
        "free actions {gap_m} m, {gap_deg}°"
    );
    // a blocked move slides along what it met, further under the fast profile, but stays a
    // fraction of a step and of a turn
    assert!(blocked >= 20.0, "{blocked} blocked moves");
    let (moved_fast, turned_fast) = (moved[1] / blocked, turned[1] / blocked);
    assert!(
        moved[0] / blocked < 0.05 && turned[0] / blocked < 10.0,
        "{moved:?} {turned:?}"
    );
    assert!(
        moved_fast < 0.125 && turned_fast < 22.5,
        "{moved:?} {turned:?}"
    );
    let cut = steps_ref as f64 / steps_fast as f64;
    assert!(cut > 2.0, "{steps_ref} -> {steps_fast} MuJoCo steps");
}
