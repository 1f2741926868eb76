//! The model learner on a house of SPEC §10's walks, measured exactly: `cargo run --release
//! --example model_on_walks -- LAYOUT EPISODES [STEPS]` trains one model run (seed 1) on
//! `EPISODES` episodes, prints its heading and cell tests, and evaluates exactly within `STEPS` steps
//! (100 by default) its policy, the policy planned on the same counts by picture alone
//! (SPEC §9's state), the policy planned alike on the house's own law (not on a goal
//! house), and the optimum (the full-information bound with the goal walk).
//! Each policy's table is over the index of the house's policy (`House::policy_house`),
//! evaluated on the house's own chain through its view.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use househelper_core::{
    Controller, Criterion, House, LearnerKind, PlanQuery, Sees, Settings, Solver, exact_evaluate_elsewhere, train,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, layout, episodes, rest @ ..] = args.as_slice() else {
        return Err("usage: model_on_walks LAYOUT EPISODES [STEPS]".into());
    };
    let house = House::from_toml(&std::fs::read_to_string(layout)?)?;
    let episodes: u64 = episodes.parse()?;
    let steps: u32 = rest.first().map_or(Ok(100), |s| s.parse())?;
    println!("{} states, walk {}", house.states().count(), house.walk());
    let config = Settings { learner: LearnerKind::Model, ..Settings::DEFAULT }.config(episodes);
    let clock = Instant::now();
    let runs = train(&house, &config, 1, 1, episodes, &AtomicBool::new(false), &|_| {})?;
    println!("trained {episodes} episodes in {:.1} s", clock.elapsed().as_secs_f64());
    let estimate = runs[0].state.estimate().ok_or("a model run has an estimate")?;
    if let Some(test) = estimate.heading_test() {
        println!("heading test: {test}");
    }
    if let Some(test) = estimate.cell_test() {
        println!("cell test: {}", test.cells_text());
    }
    let index = house.policy_house();
    let exact = |q| {
        exact_evaluate_elsewhere(&index, &Controller::Greedy(q), Sees::of(&house), &house, steps)
            .expect("a table of the house's policy")
            .uniform
    };
    let learned = exact(&runs[0].q);
    println!(
        "learned, exact within {steps} steps from uniform starts: success {:.6}, collision {:.6}",
        learned.success, learned.collision
    );
    let criterion = Criterion::discounted(&config.rewards, config.gamma);
    let plain = PlanQuery::new(criterion).run(&index, &estimate.law(), None).q;
    let plain = exact(&plain);
    println!("the same counts by picture alone: success {:.6}, collision {:.6}", plain.success, plain.collision);
    if index.states().count() == house.states().count() {
        // The house's own law planned the same way: what a discounted plan of a
        // stationary policy reaches with the law known (not on a goal house, whose law
        // reads destinations its policy's index does not hold).
        let known = PlanQuery::new(criterion).run(&index, house.walk(), None).q;
        let known = exact(&known);
        println!("the house's own law planned alike: success {:.6}, collision {:.6}", known.success, known.collision);
    }
    let optimum = Solver::new(&house).solve(steps).success_uniform();
    println!("optimum (the full-information bound of a goal walk): {optimum:.6}");
    Ok(())
}
