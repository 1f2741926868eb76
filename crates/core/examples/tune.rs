//! Trains one configuration and evaluates it greedily: the experiments behind the
//! default settings. `[FLOOR=F] cargo run --release -p househelper-core --example tune -- EPISODES ALPHA GAMMA [EPS_START EPS_END DECAY_EPISODES [exp]]`
use std::sync::atomic::AtomicBool;

use househelper_core::{Decay, EvalQuery, Exploration, House, StartDistribution, TrainConfig, train};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let episodes: f64 = a[0].parse().unwrap();
    let alpha: f32 = a[1].parse().unwrap();
    let gamma: f32 = a[2].parse().unwrap();
    let exploration = if a.len() > 3 {
        Exploration::Epsilon {
            start: a[3].parse().unwrap(),
            end: a[4].parse().unwrap(),
            decay: if a.get(6).map(String::as_str) == Some("exp") { Decay::Exponential } else { Decay::Linear },
            episodes: a[5].parse::<f64>().unwrap() as u64,
            floor: std::env::var("FLOOR").ok().map(|f| f.parse().unwrap()),
        }
    } else {
        Exploration::Paper
    };
    let house = match std::env::var("LAYOUT") {
        Ok(p) => House::from_toml(&std::fs::read_to_string(p).unwrap()).unwrap(),
        Err(_) => House::default(),
    };
    let block = std::env::var("BLOCK").map_or(10_000, |b| b.parse().unwrap());
    let config = TrainConfig { alpha, gamma, exploration, block, ..TrainConfig::default() };
    let t = std::time::Instant::now();
    let mut runs = vec![househelper_core::Run::new(&house, config.learner, 1, 0)];
    let stop = AtomicBool::new(false);
    // PHASES="0.5:3e6,0.1:2e6" trains in phases of (alpha, episodes).
    match std::env::var("PHASES") {
        Ok(phases) => {
            for ph in phases.split(',') {
                let (a, n) = ph.split_once(':').unwrap();
                let c = TrainConfig { alpha: a.parse().unwrap(), ..config };
                runs[0].train(&house, &c, n.parse::<f64>().unwrap() as u64, &stop, &|_| {});
            }
        }
        Err(_) => runs = train(&house, &config, 1, 1, episodes as u64, &stop, &|_| {}).unwrap(),
    }
    let secs = t.elapsed().as_secs_f64();
    let run = &runs[0];
    let eval_n = std::env::var("EVAL").map_or(200_000, |v| v.parse().unwrap());
    let query =
        EvalQuery { episodes: eval_n, start: StartDistribution::Uniform, max_steps: 100, ..EvalQuery::default() };
    let e = query.run_policy(&house, |s, _| run.q.best_action(s));
    let last = run.blocks.last().unwrap();
    println!(
        "{config:?}\n  train {secs:.2}s {} steps {:.1} Msteps/s | last block success {:.4} collision {:.4} | eval success {:.4} collision {:.4} empty {:.4} timeout {:.4} | visited {}",
        run.steps,
        run.steps as f64 / secs / 1e6,
        last.success_rate(),
        last.collision_rate(),
        e.success_rate(),
        e.collision_rate(),
        e.empty_handed_rate(),
        e.timeout_rate(),
        run.q.visited()
    );
}
