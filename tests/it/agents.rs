//! Reference agents on hand-made rooms: the shortest-path oracle finds a target in the next
//! room through the doorway, with a high geodesic SPL; FleeNav's oracle ends far away.

use promptnav::agents::{Agent, OracleAgent, RandomAgent};
use promptnav::env::bank::HouseBank;
use promptnav::env::nav::{EnvConfig, NavEnv};
use promptnav::env::Env;
use promptnav::house::Pose;
use promptnav::mjcf::robot::Robot;
use promptnav::task::episode::{Episode, EPISODE_SCHEMA_VERSION};
use promptnav::task::TaskKind;

fn bank() -> HouseBank {
    let h = super::two_rooms_with_vase();
    HouseBank::from_specs(vec![h], Robot::builtin()).unwrap()
}

fn run(agent: &mut dyn Agent, task: TaskKind) -> promptnav::task::nav::EpisodeMetrics {
    let mut env = NavEnv::new(
        bank(),
        task,
        EnvConfig {
            width: 64,
            height: 64,
            ..EnvConfig::default()
        },
    );
    let ep = Episode {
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
    };
    let (mut obs, _) = env.reset(&ep, 3).unwrap();
    agent.reset(3);
    loop {
        let a = agent.act(&mut env, &obs).unwrap();
        let s = env.step(a).unwrap();
        obs = s.obs.clone();
        if s.terminated || s.truncated {
            return env.metrics().unwrap();
        }
    }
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
fn random_agent_rarely_succeeds_and_is_seeded() {
    let a = run(&mut RandomAgent::default(), TaskKind::ObjectNav);
    let b = run(&mut RandomAgent::default(), TaskKind::ObjectNav);
    assert_eq!(a, b);
    assert_eq!(a.success, 0.0, "{a:?}");
}
