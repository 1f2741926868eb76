//! `cargo bench -p househelper-bench --bench planner [-- HOUSE.toml ...]`: the online
//! planner's decision times (median, p99, max) and success over uniform-start episodes.
//!
//! Each house is a layout file (relative to the workspace root; the default house by
//! default, `default` names it). Episodes are those of `eval --policy planner` (the same
//! seed, starts and draws); they play one after another on one thread, so that every
//! decision is timed alone. Environment: `EPISODES` (default 200), `MAX_STEPS` (100),
//! `BUDGET` (the planner's default).

use std::time::Instant;

use househelper_core::{
    Agent, Controller, EVAL_SEED, End, House, Outcome, Planner, PlannerSettings, Player, StartDistribution, eval_rng,
};

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// A timing agent: the planner's move, each decision's time kept.
struct Timed<'a, 'q> {
    player: Player<'a, 'q>,
    times: &'a mut Vec<f64>,
}

impl<R: rand::Rng + ?Sized> Agent<R> for Timed<'_, '_> {
    fn choose(
        &mut self,
        rng: &mut R,
        state: househelper_core::State,
        parts: househelper_core::Parts,
    ) -> househelper_core::Action {
        let clock = Instant::now();
        let a = self.player.choose(rng, state, parts);
        self.times.push(clock.elapsed().as_secs_f64() * 1e3);
        a
    }
}

fn main() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let mut files: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    if files.is_empty() {
        files.push("default".into());
    }
    let episodes = env_u64("EPISODES", 200);
    let max_steps = env_u64("MAX_STEPS", 100) as u32;
    let settings =
        PlannerSettings { budget: env_u64("BUDGET", PlannerSettings::DEFAULT.budget), ..PlannerSettings::DEFAULT };
    println!("house | episodes | success | collision | decisions | median ms | p99 ms | max ms | outcomes");
    for file in files {
        let house = if file == "default" {
            House::default()
        } else {
            let path = std::path::Path::new(root).join(&file);
            House::from_toml(&std::fs::read_to_string(&path).expect("a layout file")).expect("a valid layout")
        };
        let planner = Planner::new(&house, settings).expect("a house the planner plans");
        let outcomes = planner.outcomes();
        let controller = Controller::Planner(planner);
        let mut times = Vec::new();
        let (mut success, mut collision) = (0u64, 0u64);
        for e in 0..episodes {
            let mut rng = eval_rng(EVAL_SEED, e);
            let p = StartDistribution::Uniform.sample(&house, &mut rng);
            let mut agent = Timed { player: Player::new(&house, &controller, p, max_steps), times: &mut times };
            let episode = house.play(p, max_steps, &mut rng, &mut agent);
            success += u64::from(episode.end == End::Outcome(Outcome::Success));
            collision += u64::from(episode.end == End::Outcome(Outcome::Collision));
        }
        times.sort_by(f64::total_cmp);
        let at = |q: f64| times[((times.len() as f64 - 1.0) * q).round() as usize];
        println!(
            "{file} | {episodes} | {:.4} | {:.4} | {} | {:.3} | {:.3} | {:.3} | {outcomes:?}",
            success as f64 / episodes as f64,
            collision as f64 / episodes as f64,
            times.len(),
            at(0.5),
            at(0.99),
            at(1.0)
        );
    }
}
