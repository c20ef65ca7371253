//! The navigation env on hand-made rooms: success only when the target is visible within 1 m,
//! collisions cost safety, the scalar reward is exactly w·terms + success, determinism and the
//! env-checker contract.

use promptnav::env::bank::HouseBank;
use promptnav::env::nav::{EnvConfig, NavEnv};
use promptnav::env::{Env, EnvError};
use promptnav::house::{fixture, Pose};
use promptnav::mjcf::robot::Robot;
use promptnav::task::episode::{Episode, EPISODE_SCHEMA_VERSION};
use promptnav::task::{Action, TaskKind, Weights};

/// Two rooms; a mug in room 1 at (3.2, 1.5) and a vase in room 2 right behind the wall x = 4.
fn bank() -> HouseBank {
    let mut h = fixture::two_rooms();
    fixture::with_box(
        &mut h,
        "Mug",
        1,
        3.2,
        1.5,
        0.0,
        [0.08, 0.08, 0.45],
        [0.9, 0.9, 0.2, 1.0],
    );
    fixture::with_box(
        &mut h,
        "Vase",
        2,
        4.3,
        0.5,
        0.0,
        [0.08, 0.08, 0.6],
        [0.9, 0.1, 0.1, 1.0],
    );
    HouseBank::from_specs(vec![h], Robot::builtin()).unwrap()
}

fn episode(target: &str, goal: &str, x: f64, y: f64, yaw: f64) -> Episode {
    Episode {
        schema_version: EPISODE_SCHEMA_VERSION,
        id: format!("ep-{target}"),
        task: TaskKind::ObjectNav,
        house: "fixture-two-rooms".into(),
        start: Pose {
            x,
            y,
            yaw_deg: yaw,
            pitch_deg: 30.0,
        },
        target: Some(target.into()),
        goal_ids: vec![goal.into()],
        shortest_path_l2: 0.0,
        shortest_path_geodesic: None,
    }
}

fn env() -> NavEnv {
    let cfg = EnvConfig {
        width: 96,
        height: 96,
        ..EnvConfig::default()
    };
    NavEnv::new(bank(), TaskKind::ObjectNav, cfg)
}

#[test]
fn end_facing_the_target_within_one_metre_succeeds() {
    let mut e = env();
    let (obs, _) = e
        .reset(&episode("Mug", "obj_0000", 2.5, 1.5, 0.0), 0)
        .unwrap();
    assert_eq!(obs.target, Some(10), "Mug is goal index 10");
    let s = e.step(Action::End).unwrap();
    assert!(s.terminated && s.info.success, "{:?}", s.info);
    assert_eq!(s.success_reward, 10.0);
    // facing away from it: not in frame, so not visible
    e.reset(&episode("Mug", "obj_0000", 2.5, 1.5, 180.0), 0)
        .unwrap();
    let s = e.step(Action::End).unwrap();
    assert!(s.terminated && !s.info.success);
    // too far (1.6 m to its AABB): in frame but beyond the visibility distance
    e.reset(&episode("Mug", "obj_0000", 1.5, 1.5, 0.0), 0)
        .unwrap();
    assert!(!e.step(Action::End).unwrap().info.success);
}

#[test]
fn the_goal_sight_and_failure_flags_follow_the_camera() {
    use promptnav::task::nav::FailureMode;
    let mut e = env();
    // 1.6 m from the mug, facing it: in view, but End would not succeed
    let (_, info) = e
        .reset(&episode("Mug", "obj_0000", 1.5, 1.5, 0.0), 0)
        .unwrap();
    let g = info.goal.expect("ObjectNav reports the goal's sight");
    assert!(g.in_view() && !g.end_succeeds(), "{g:?}");
    assert_eq!(g.end_distance_m, None, "{g:?}");
    // a full turn in place: the mug leaves the view and comes back
    let mut pixels = Vec::new();
    for _ in 0..12 {
        let s = e.step(Action::RotateLeft).unwrap();
        pixels.push(s.info.goal.unwrap().pixels);
    }
    assert!(pixels.contains(&0), "facing away hides the mug: {pixels:?}");
    assert!(pixels[11] > 0, "back where it started: {pixels:?}");
    let s = e.step(Action::End).unwrap();
    assert!(s.terminated && !s.info.success);
    let o = e.metrics().unwrap().outcome.unwrap();
    assert!(o.goal_seen && !o.goal_reached && o.stopped_wrong && !o.timed_out);
    assert_eq!(FailureMode::of(false, &o), FailureMode::StoppedWrong);
    // 0.7 m away, facing it: End would succeed from the first frame
    let (_, info) = e
        .reset(&episode("Mug", "obj_0000", 2.5, 1.5, 0.0), 0)
        .unwrap();
    let g = info.goal.unwrap();
    assert!(g.end_succeeds(), "{g:?}");
    // the x–y distance to the mug's box: its near face at x = 3.12, 0.62 m ahead
    let d = g.end_distance_m.expect("End would succeed, so a distance");
    assert!((d - 0.62).abs() < 0.02, "{g:?}");
    let s = e.step(Action::RotateLeft).unwrap();
    let g = s.info.goal.unwrap();
    assert!(!g.end_succeeds() || g.pixels > 0, "{g:?}");
    // facing away, then a timeout: reached (at the start), did not stop
    let cut = EnvConfig {
        width: 96,
        height: 96,
        task: promptnav::task::nav::TaskConfig {
            max_steps: 3,
            ..Default::default()
        },
        ..EnvConfig::default()
    };
    let mut short = NavEnv::new(bank(), TaskKind::ObjectNav, cut);
    short
        .reset(&episode("Mug", "obj_0000", 2.5, 1.5, 180.0), 0)
        .unwrap();
    let mut last = None;
    for _ in 0..3 {
        last = Some(short.step(Action::LookUp).unwrap());
    }
    assert!(last.unwrap().truncated);
    let o = short.metrics().unwrap().outcome.unwrap();
    assert_eq!(
        (o.goal_seen, o.goal_reached, o.timed_out),
        (false, false, true)
    );
    assert_eq!(FailureMode::of(false, &o), FailureMode::NeverSaw);
    // behind the wall, the vase has no pixel even within 1 m
    let (_, info) = e
        .reset(&episode("Vase", "obj_0001", 3.6, 0.5, 0.0), 0)
        .unwrap();
    assert_eq!(info.goal.unwrap().pixels, 0);
}

#[test]
fn end_with_the_target_behind_a_wall_fails() {
    let mut e = env();
    // 0.6 m from the vase's AABB, facing it, but the wall x = 4 is in between
    e.reset(&episode("Vase", "obj_0001", 3.6, 0.5, 0.0), 0)
        .unwrap();
    let s = e.step(Action::End).unwrap();
    assert!(s.terminated && !s.info.success, "{:?}", s.info);
}

#[test]
fn driving_into_a_wall_costs_the_collision_penalty() {
    let mut e = env();
    e.reset(&episode("Mug", "obj_0000", 1.0, 0.35, -90.0), 0)
        .unwrap();
    let s = e.step(Action::MoveAhead).unwrap();
    assert!(s.info.collided && !s.info.action_success, "{:?}", s.info);
    assert!((s.info.terms["safety_collision"] + 0.1).abs() < 1e-12);
    let p = e.pose().unwrap();
    assert!(p.y > 0.2, "the move stopped short at the wall: {p:?}");
    assert_eq!(e.collision_points().len(), 1);
    assert_eq!(e.metrics().unwrap().collisions, 1);
}

#[test]
fn scalar_reward_is_weights_dot_terms_plus_success_exactly() {
    let mut e = env();
    let w = Weights::new(TaskKind::ObjectNav, &[0.1, 0.3, 0.2, 0.25, 0.15]).unwrap();
    e.set_weights(w.clone()).unwrap();
    e.reset(&episode("Mug", "obj_0000", 1.0, 1.5, 0.0), 0)
        .unwrap();
    for a in [
        Action::MoveAhead,
        Action::MoveAhead,
        Action::RotateLeft,
        Action::RotateRight,
        Action::MoveAhead,
        Action::End,
    ] {
        let s = e.step(a).unwrap();
        let dot: f64 = w
            .as_slice()
            .iter()
            .zip(&s.sub_rewards.0)
            .map(|(a, b)| a * b)
            .sum();
        assert_eq!(s.reward, dot + s.success_reward);
        assert_eq!(s.info.terms["reward"], s.reward);
        assert_eq!(s.info.weights, w.as_slice());
    }
    assert!(matches!(e.step(Action::End), Err(EnvError::NeedsReset)));
    assert!(matches!(
        e.set_weights(Weights::uniform(TaskKind::FleeNav)),
        Err(EnvError::WrongTask { .. })
    ));
}

#[test]
fn env_checker_reset_and_step_are_deterministic_and_obs_in_bounds() {
    let actions = [
        Action::MoveAhead,
        Action::RotateLeft,
        Action::MoveAhead,
        Action::LookUp,
        Action::MoveAhead,
        Action::RotateRight,
        Action::MoveAhead,
    ];
    let run = || {
        let mut e = env();
        let (o0, _) = e
            .reset(&episode("Mug", "obj_0000", 1.0, 1.2, 30.0), 7)
            .unwrap();
        let mut obs = vec![o0.rgb];
        let mut rewards = Vec::new();
        for &a in &actions {
            let s = e.step(a).unwrap();
            assert_eq!(s.obs.rgb.len(), 96 * 96 * 3);
            assert_eq!((s.obs.width, s.obs.height), (96, 96));
            assert!(s.obs.target.is_some_and(|t| t < 16));
            assert!(s.sub_rewards.0.iter().all(|v| v.is_finite()));
            obs.push(s.obs.rgb);
            rewards.push(s.sub_rewards.0);
        }
        (obs, rewards, e.trajectory().to_vec())
    };
    let a = run();
    let b = run();
    assert_eq!(a.0, b.0, "same seed and actions → identical frames");
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    assert!(a.0.first() != a.0.last(), "the view changed");
}

#[test]
fn bad_episodes_are_clear_errors() {
    let mut e = env();
    let mut ep = episode("Mug", "obj_0000", 1.0, 1.5, 0.0);
    ep.house = "house-missing".into();
    let err = e.reset(&ep, 0).unwrap_err().to_string();
    assert!(err.contains("house-missing"), "{err}");
    let ep = episode("Unicorn", "obj_0000", 1.0, 1.5, 0.0);
    let err = e.reset(&ep, 0).unwrap_err().to_string();
    assert!(err.contains("Unicorn"), "{err}");
    let mut ep = episode("Mug", "obj_0000", 1.0, 1.5, 0.0);
    ep.start.x = 0.05;
    let err = e.reset(&ep, 0).unwrap_err().to_string();
    assert!(err.contains("not reachable"), "{err}");
}

#[test]
fn threaded_vector_env_matches_single_envs() {
    use promptnav::env::threaded::ThreadedVecEnv;
    use promptnav::env::VectorEnv;
    let cfg = EnvConfig {
        width: 64,
        height: 64,
        ..EnvConfig::default()
    };
    let eps = [
        episode("Mug", "obj_0000", 1.0, 1.5, 0.0),
        episode("Mug", "obj_0000", 1.0, 1.0, 60.0),
    ];
    let acts = [
        Action::MoveAhead,
        Action::RotateLeft,
        Action::MoveAhead,
        Action::End,
    ];
    let mut v = ThreadedVecEnv::new(2, bank(), TaskKind::ObjectNav, cfg);
    assert_eq!(v.num_envs(), 2);
    for (i, ep) in eps.iter().enumerate() {
        v.reset(i, ep, Weights::uniform(TaskKind::ObjectNav), 0)
            .unwrap();
    }
    let mut vec_rewards = Vec::new();
    for &a in &acts {
        let steps = v.step(&[a, a]).unwrap();
        vec_rewards.push(steps.iter().map(|s| s.reward).collect::<Vec<_>>());
    }
    for (i, ep) in eps.iter().enumerate() {
        let mut e = NavEnv::new(bank(), TaskKind::ObjectNav, cfg);
        e.reset(ep, 0).unwrap();
        for (k, &a) in acts.iter().enumerate() {
            assert_eq!(e.step(a).unwrap().reward, vec_rewards[k][i]);
        }
        let (m, traj, _) = v.episode_summary(i).unwrap();
        assert_eq!(m.unwrap(), e.metrics().unwrap());
        assert_eq!(traj, e.trajectory());
    }
}

#[test]
fn an_episode_does_not_depend_on_the_one_before_it() {
    let acts = [
        Action::MoveAhead,
        Action::RotateLeft,
        Action::MoveAhead,
        Action::MoveAhead,
    ];
    let play = |e: &mut NavEnv, ep: &Episode| {
        e.reset(ep, 0).unwrap();
        for &a in &acts {
            e.step(a).unwrap();
        }
        e.trajectory().to_vec()
    };
    let a = episode("Mug", "obj_0000", 1.0, 1.0, 0.0);
    let b = episode("Mug", "obj_0000", 2.0, 2.0, 90.0);
    let mut fresh = env();
    let expect = play(&mut fresh, &b);
    let mut used = env();
    play(&mut used, &a);
    assert_eq!(play(&mut used, &b), expect);
}

/// The step loop skips the segmentation render for near objects whose box lies outside the
/// view frustum; on random poses of generated houses (every pitch), no such box ever has a
/// pixel in the segmentation render, so the skip never changes what is visible.
#[test]
fn boxes_outside_the_view_frustum_never_have_a_pixel() {
    use promptnav::env::nav::aabb_may_be_in_view;
    use promptnav::house::assets::AssetLibrary;
    use promptnav::house::generate::generate;
    use promptnav::house::HouseConfig;
    use promptnav::render::camera::{Renderer, View};
    use promptnav::sim::GeomOwner;
    let cfg = HouseConfig {
        rooms_min: 1,
        rooms_max: 3,
        ..HouseConfig::default()
    };
    let houses: Vec<_> = (0..3)
        .map(|i| generate(&format!("h{i}"), 40 + i, &cfg, AssetLibrary::builtin()).unwrap())
        .collect();
    let bank = HouseBank::from_specs(houses.clone(), Robot::builtin()).unwrap();
    let mut rng = promptnav::seeding::rng(7, "frustum-test", 0);
    let (mut skipped, mut seen) = (0, 0);
    let mut seg = Vec::new();
    for h in &houses {
        let loaded = bank.get(&h.id).unwrap();
        let w = &loaded.world;
        let mut d = w.make_data();
        let mut r = Renderer::new(&w.model, 224, 224).unwrap();
        let lattice = loaded.ctx.nav.lattice();
        for _ in 0..60 {
            let pose = promptnav::dataset::poses::random_pose(lattice, &mut rng).unwrap();
            w.set_pose(&mut d, pose);
            r.segmentation(&mut d, View::Robot, &mut seg).unwrap();
            let mut pixels = vec![0usize; h.objects.len()];
            for &g in &seg {
                if let Some(GeomOwner::Object(i)) =
                    usize::try_from(g).ok().and_then(|g| w.geom_owner.get(g))
                {
                    pixels[*i] += 1;
                }
            }
            let cam = w.ids.camera;
            let (pos, mat) = (d.cam_xpos()[cam], d.cam_xmat()[cam]);
            for (i, o) in h.objects.iter().enumerate() {
                if aabb_may_be_in_view(pos, &mat, &o.aabb) {
                    seen += usize::from(pixels[i] > 0);
                } else {
                    assert_eq!(pixels[i], 0, "{} {} at {pose:?}", h.id, o.id);
                    skipped += 1;
                }
            }
        }
    }
    // the test means something: many boxes are judged outside, many inside are visible
    assert!(
        skipped > 1000 && seen > 300,
        "skipped {skipped}, seen {seen}"
    );
}

#[test]
fn a_bank_under_the_fast_physics_compiles_its_houses_with_it() {
    use promptnav::mjcf::Physics;
    let bank = bank();
    let dt = |b: &HouseBank| {
        b.get("fixture-two-rooms")
            .unwrap()
            .world
            .model
            .ffi()
            .opt
            .timestep
    };
    assert_eq!((bank.physics(), dt(&bank)), (Physics::Reference, 0.01));
    let fast = bank.clone().with_physics(Physics::Fast).unwrap();
    assert_eq!((fast.physics(), dt(&fast)), (Physics::Fast, 0.02));
    // the bank it came from keeps its houses as they were
    assert_eq!(dt(&bank), 0.01);
}
