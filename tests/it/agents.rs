//! Reference agents on hand-made rooms: the shortest-path oracle finds a target in the next
//! room through the doorway, with a high geodesic SPL; FleeNav's oracle ends far away; the
//! explorer finds it too without using where it is, and gives up (with a reason) on a goal it
//! can never see.

use promptnav::agents::{Agent, ExplorerAgent, OracleAgent, RandomAgent};
use promptnav::env::bank::HouseBank;
use promptnav::env::nav::{EnvConfig, NavEnv};
use promptnav::env::Env;
use promptnav::house::Pose;
use promptnav::mjcf::robot::Robot;
use promptnav::task::episode::{Episode, EPISODE_SCHEMA_VERSION};
use promptnav::task::{Action, TaskKind};

fn bank() -> HouseBank {
    let h = super::two_rooms_with_vase();
    HouseBank::from_specs(vec![h], Robot::builtin()).unwrap()
}

/// The two rooms with only a vase at (x, y).
fn bank_with_vase_at(x: f64, y: f64) -> HouseBank {
    let mut h = promptnav::house::fixture::two_rooms();
    promptnav::house::fixture::with_box(
        &mut h,
        "Vase",
        2,
        x,
        y,
        0.0,
        [0.1, 0.1, 0.5],
        [0.9, 0.1, 0.1, 1.0],
    );
    HouseBank::from_specs(vec![h], Robot::builtin()).unwrap()
}

/// The episode every test plays: from (1.0, 0.6) in room 1, looking along +y; ObjectNav's
/// target is the vase.
fn episode(task: TaskKind) -> Episode {
    Episode {
        schema_version: EPISODE_SCHEMA_VERSION,
        id: "ep".into(),
        task,
        house: "fixture-two-rooms".into(),
        start: Pose {
            x: 1.0,
            y: 0.6,
            yaw_deg: 90.0,
            pitch_deg: 30.0,
        },
        target: (task == TaskKind::ObjectNav).then(|| "Vase".into()),
        goal_ids: if task == TaskKind::ObjectNav {
            vec!["obj_0000".into()]
        } else {
            vec![]
        },
        shortest_path_l2: 0.0,
        shortest_path_geodesic: None,
    }
}

/// Plays `agent` in `bank`'s house from the usual start; returns the metrics and, per step,
/// the action taken and the goal pixels of the state it was taken in. Checks that the last
/// step's `success` term is the episode's success (FleeNav: normalised).
fn play(
    bank: HouseBank,
    agent: &mut dyn Agent,
    task: TaskKind,
) -> (promptnav::task::nav::EpisodeMetrics, Vec<(Action, u32)>) {
    let mut env = NavEnv::new(
        bank,
        task,
        EnvConfig {
            width: 64,
            height: 64,
            ..EnvConfig::default()
        },
    );
    let (mut obs, first) = env.reset(&episode(task), 3).unwrap();
    // FleeNav's info says what End would score (its stop head's target); ObjectNav's never
    assert_eq!(first.flee_fraction.is_some(), task == TaskKind::FleeNav);
    agent.reset(3);
    let mut steps = Vec::new();
    loop {
        let pixels = env.goal_sight().map_or(0, |g| g.pixels);
        let a = agent.act(&mut env, &obs).unwrap();
        steps.push((a, pixels));
        let s = env.step(a).unwrap();
        obs = s.obs.clone();
        if s.terminated || s.truncated {
            // the last step reports the episode's success metric, which training logs
            let m = env.metrics().unwrap();
            assert_eq!(s.info.terms.get("success"), Some(&m.success), "{m:?}");
            // and on FleeNav, where End was called, what End would score is what it scored
            let scored = (task == TaskKind::FleeNav && s.terminated).then_some(m.success);
            if task == TaskKind::ObjectNav || s.terminated {
                assert_eq!(s.info.flee_fraction, scored, "{m:?}");
            }
            return (m, steps);
        }
    }
}

fn run(agent: &mut dyn Agent, task: TaskKind) -> promptnav::task::nav::EpisodeMetrics {
    play(bank(), agent, task).0
}

#[test]
fn explorer_finds_the_target_without_using_where_it_is() {
    let mut explorer = ExplorerAgent::default();
    let (a, steps_a) = play(
        bank_with_vase_at(6.8, 2.4),
        &mut explorer,
        TaskKind::ObjectNav,
    );
    let (b, steps_b) = play(
        bank_with_vase_at(7.4, 0.6),
        &mut explorer,
        TaskKind::ObjectNav,
    );
    for m in [&a, &b] {
        assert_eq!(m.success, 1.0, "{m:?}");
        assert!(m.episode_length < 150, "{m:?}");
    }
    // until the vase first shows in either house, the explorer does the same thing in both
    let first_seen = |s: &[(Action, u32)]| s.iter().position(|&(_, p)| p > 0).unwrap();
    let common = first_seen(&steps_a).min(first_seen(&steps_b));
    assert!(common >= 4, "the vase showed after {common} steps");
    let acts = |s: &[(Action, u32)]| s[..common].iter().map(|x| x.0).collect::<Vec<_>>();
    assert_eq!(acts(&steps_a), acts(&steps_b));
    // it looks around: the first actions level the camera and turn
    assert!(
        acts(&steps_a).contains(&Action::LookUp),
        "{:?}",
        acts(&steps_a)
    );
    // and it wanders more than the oracle, which heads straight for the goal
    let oracle = run(&mut OracleAgent::default(), TaskKind::ObjectNav);
    assert!(
        a.path_length >= oracle.path_length - 0.5,
        "{a:?} vs {oracle:?}"
    );
}

#[test]
fn explorer_gives_up_with_a_reason_on_a_goal_it_can_never_see() {
    // the vase stands outside the house: no view point, no pixel from anywhere reachable
    let mut explorer = ExplorerAgent::default();
    let (m, steps) = play(
        bank_with_vase_at(9.5, 1.5),
        &mut explorer,
        TaskKind::ObjectNav,
    );
    assert_eq!(steps.last().map(|s| s.0), Some(Action::End), "{m:?}");
    assert!(m.episode_length < 500, "it ended by itself: {m:?}");
    let why = explorer.gave_up().expect("a recorded reason");
    assert!(why.contains("without seeing a goal"), "{why}");
    assert_eq!(m.success, 0.0);
    // an evaluation record keeps the reason; an episode it did not give up on has none
    let record = |x: f64, y: f64| {
        let mut env = NavEnv::new(
            bank_with_vase_at(x, y),
            TaskKind::ObjectNav,
            EnvConfig {
                width: 64,
                height: 64,
                ..EnvConfig::default()
            },
        );
        let config = promptnav::eval::configs::WeightConfig::new(
            "uniform",
            promptnav::task::Weights::uniform(TaskKind::ObjectNav),
        );
        promptnav::eval::run::rollout(
            &mut env,
            &mut ExplorerAgent::default(),
            "explorer",
            &config,
            "custom:test",
            &episode(TaskKind::ObjectNav),
            3,
        )
        .unwrap()
    };
    let lost = record(9.5, 1.5);
    assert!(lost
        .gave_up
        .as_deref()
        .is_some_and(|w| w.contains("without seeing a goal")));
    assert_eq!(lost.stopped_wrong, Some(true));
    let found = record(6.8, 2.4);
    assert_eq!((found.gave_up, found.success), (None, 1.0));
}

#[test]
fn oracle_finds_the_target_in_the_next_room_efficiently() {
    let m = run(&mut OracleAgent::default(), TaskKind::ObjectNav);
    assert_eq!(m.success, 1.0, "{m:?}");
    assert!(m.spl_geodesic > 0.8, "{m:?}");
    assert!(m.episode_length < 80, "{m:?}");
}

#[test]
fn fleenav_oracle_ends_near_the_furthest_point() {
    let m = run(&mut OracleAgent::default(), TaskKind::FleeNav);
    assert!(m.success > 0.9, "{m:?}");
    assert!(m.distance_to_goal < 0.3, "{m:?}");
}

#[test]
fn fleenav_expert_looks_around_first_when_asked_then_flees_as_the_oracle() {
    use promptnav::task::expert::ExplorerConfig;
    let (oracle, oracle_steps) = play(bank(), &mut OracleAgent::default(), TaskKind::FleeNav);
    // without a look-around the expert is the oracle, step for step
    let (plain, plain_steps) = play(bank(), &mut ExplorerAgent::default(), TaskKind::FleeNav);
    assert_eq!(plain_steps, oracle_steps);
    assert_eq!(plain, oracle);
    let mut scanning = ExplorerAgent::new(ExplorerConfig {
        flee_scan_turns: 12,
        ..ExplorerConfig::default()
    });
    let (m, steps) = play(bank(), &mut scanning, TaskKind::FleeNav);
    let actions: Vec<Action> = steps.iter().map(|s| s.0).collect();
    // the camera starts 30° down: level it, then a full turn to the left
    assert_eq!(actions[0], Action::LookUp, "{actions:?}");
    assert!(
        actions[1..13].iter().all(|&a| a == Action::RotateLeft),
        "{actions:?}"
    );
    assert_ne!(actions[13], Action::RotateLeft, "{actions:?}");
    // and then it flees as well as the oracle
    assert!(m.success > 0.9, "{m:?}");
    assert_eq!(*actions.last().unwrap(), Action::End);
}

#[test]
fn random_agent_rarely_succeeds_and_is_seeded() {
    let a = run(&mut RandomAgent::default(), TaskKind::ObjectNav);
    let b = run(&mut RandomAgent::default(), TaskKind::ObjectNav);
    assert_eq!(a, b);
    assert_eq!(a.success, 0.0, "{a:?}");
}
