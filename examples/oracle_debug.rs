//! Replays the oracle on one episode of a built-in split, printing each step:
//! `cargo run --release --example oracle_debug SPLIT_DIR EPISODE_ID`.

use promptnav::agents::{Agent, OracleAgent};
use promptnav::env::bank::HouseBank;
use promptnav::env::nav::{EnvConfig, NavEnv};
use promptnav::env::Env;
use promptnav::mjcf::robot::Robot;
use promptnav::task::episode::read_episodes;
use promptnav::task::TaskKind;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let eps = read_episodes(&dir.join("episodes-objectnav.jsonl")).expect("episodes");
    let bank = HouseBank::from_dir(&dir.join("houses"), Robot::builtin());
    let mut env = NavEnv::new(
        bank,
        TaskKind::ObjectNav,
        EnvConfig {
            width: 64,
            height: 64,
            ..EnvConfig::default()
        },
    );
    // warm-up episodes (ids after the second argument) played first in the same env
    for id in &args[3..] {
        let w = eps.iter().find(|e| &e.id == id).expect("episode");
        env.reset(w, 0).expect("reset");
        for _ in 0..5 {
            env.step(promptnav::task::Action::MoveAhead).expect("step");
        }
    }
    let ep = eps.iter().find(|e| e.id == args[2]).expect("episode");
    let (mut obs, _) = env.reset(ep, 0).expect("reset");
    let mut agent = OracleAgent::default();
    println!("{ep:?}");
    for t in 0..120 {
        let a = agent.act(&mut env, &obs).expect("act");
        let s = env.step(a).expect("step");
        obs = s.obs.clone();
        let p = env.pose().expect("pose");
        let st = env.task_state().expect("state");
        println!(
            "{t}: {a:?} -> ({:.2},{:.2},{:.0},{:.0}) geo {:?} coll {} vis {}",
            p.x,
            p.y,
            p.yaw_deg,
            p.pitch_deg,
            st.geodesic_to_goal(p.x, p.y)
                .map(|d| (d * 100.0).round() / 100.0),
            s.info.collided,
            s.info.terms["visible_objects"]
        );
        if s.terminated || s.truncated {
            println!("done success {}", s.info.success);
            break;
        }
    }
}
