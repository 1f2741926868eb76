//! What Q-learning can reach at best: value iteration of the discounted task (SPEC §4
//! rewards, discount `gamma`) on the exact model ([`PlanQuery`] with the house's own walk),
//! and the exact rates of the greedy policy of its Q values.
//! `[LAYOUT=FILE] [TOLERANCE=1e-7] cargo run --release -p househelper-core --example ceiling -- GAMMA [GAMMA ...]`
//! (the default house without `LAYOUT`).
use househelper_core::{Controller, Criterion, House, PlanQuery, Rewards, Until, exact_evaluate};

fn main() {
    let house = match std::env::var("LAYOUT") {
        Ok(path) => {
            House::from_toml(&std::fs::read_to_string(path).expect("a readable LAYOUT")).expect("a valid LAYOUT")
        }
        Err(_) => House::default(),
    };
    let tolerance = std::env::var("TOLERANCE").map_or(Until::MODEL.tolerance, |t| t.parse().expect("a number"));
    for gamma in std::env::args().skip(1).map(|g| g.parse::<f32>().unwrap()) {
        let until = Until { tolerance, ..Until::MODEL };
        let planned = PlanQuery { until, ..PlanQuery::new(Criterion::discounted(&Rewards::SPEC, gamma)) }.run(
            &house,
            house.walk(),
            None,
        );
        let e = exact_evaluate(&house, &Controller::Greedy(&planned.q), 100);
        let u = e.uniform;
        println!(
            "gamma {gamma}: {} sweeps {:.2}s | exact success {:.6} collision {:.6} empty {:.6} timeout {:.6}",
            planned.sweeps, planned.seconds, u.success, u.collision, u.empty_handed, u.timeout
        );
    }
}
