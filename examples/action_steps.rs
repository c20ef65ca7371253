//! How many physics steps each action takes in a generated house under uniformly random
//! actions from its start pose (blocked moves and timeouts included), and how many of them are
//! spent settling (target within tolerance, robot not yet at rest):
//! `cargo run --release --example action_steps [HOUSE_JSON] [ACTIONS] [reference|fast]`
//! (default: the single-room fixture, 600 actions, the reference physics).

use promptnav::house::{fixture, io::load_spec};
use promptnav::mjcf::{robot::Robot, EmitOptions, Physics};
use promptnav::sim::{execute, Action, ActionParams, Mode, World};
use rand::{Rng, SeedableRng};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let house = match args.get(1) {
        Some(p) => load_spec(std::path::Path::new(p)).expect("house spec"),
        None => fixture::single_room(),
    };
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(600);
    let mut opts = EmitOptions::default();
    if let Some(p) = args.get(3) {
        opts.physics = Physics::parse(p).expect("physics: reference or fast");
    }
    let start = house.start_pose;
    let w = World::build(house, &Robot::builtin(), &opts).expect("compile");
    let mut d = w.make_data();
    w.reset_data(&mut d, start);
    let p = ActionParams::default();
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    // per action index: count, sim steps, seconds, failures, collisions, settle steps
    let mut stats = [(0u32, 0u64, 0f64, 0u32, 0u32, 0u64); 6];
    for _ in 0..n {
        let a = Action::ALL[rng.random_range(0..6)];
        let t = std::time::Instant::now();
        let o = execute(&w, &mut d, a, Mode::Dynamic, &p);
        let s = &mut stats[a.index()];
        s.0 += 1;
        s.1 += u64::from(o.sim_steps);
        s.2 += t.elapsed().as_secs_f64();
        s.3 += u32::from(!o.success);
        s.4 += u32::from(o.collided);
        s.5 += u64::from(o.settle_steps);
    }
    println!("action        n  steps/action  settling  ms/action  failed  collided");
    let (mut steps, mut secs) = (0u64, 0f64);
    for (a, s) in Action::ALL.iter().zip(stats) {
        steps += s.1;
        secs += s.2;
        let k = f64::from(s.0.max(1));
        println!(
            "{:<12} {:>3}  {:>12.1}  {:>8.1}  {:>9.3}  {:>6}  {:>8}",
            format!("{a:?}"),
            s.0,
            s.1 as f64 / k,
            s.5 as f64 / k,
            s.2 * 1e3 / k,
            s.3,
            s.4
        );
    }
    println!(
        "all          {n:>3}  {:>12.1}  {:>8.1}  {:>9.3}   ({:.1} µs per physics step)",
        steps as f64 / n as f64,
        stats.iter().map(|s| s.5).sum::<u64>() as f64 / n as f64,
        secs * 1e3 / n as f64,
        secs * 1e6 / steps.max(1) as f64
    );
}
