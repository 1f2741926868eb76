//! Times the solver on the default house: `cargo run --release -p househelper-core --example solve_time`.
fn main() {
    let house = househelper_core::House::default();
    let t = std::time::Instant::now();
    let s = househelper_core::Solver::new(&house).solve(100);
    println!("{:.6} {:?} {:?}", s.success_uniform(), s.success_start(), t.elapsed());
}
