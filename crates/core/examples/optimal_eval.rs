//! Evaluates the solver's time-dependent optimal policy by sampling:
//! `cargo run --release -p househelper-core --example optimal_eval`.
use househelper_core::{EVAL_SEED, House, Policy, RunRng, Solver, StartDistribution};
use rand::SeedableRng;
fn main() {
    let house = House::default();
    let s = Solver::new(&house).solve_with_policy(100);
    let mut rng = RunRng::seed_from_u64(EVAL_SEED);
    let mut ends = std::collections::BTreeMap::new();
    let n = 1_000_000;
    for _ in 0..n {
        let start = StartDistribution::Uniform.sample(&house, &mut rng);
        let mut t = 0u32;
        let mut agent = Policy(|_: &mut RunRng, st, _| {
            t += 1;
            s.action_with(st, 101 - t).unwrap()
        });
        let e = house.play(start, 100, &mut rng, &mut agent);
        *ends.entry(format!("{:?}", e.end)).or_insert(0u64) += 1;
    }
    for (k, v) in ends {
        println!("{k}: {:.5}", v as f64 / f64::from(n));
    }
}
