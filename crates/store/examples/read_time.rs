//! Times opening a policy file and reading its default run into a dense Q table:
//! `cargo run --release -p househelper-store --example read_time -- policy.sqlite`.
fn main() {
    let path = std::env::args().nth(1).expect("a policy file");
    let t = std::time::Instant::now();
    let file = househelper_store::PolicyFile::open(std::path::Path::new(&path)).expect("a policy file");
    let id = file.default_run().run_id;
    let q = file.q_table(id).expect("a Q table");
    println!("read {} visited states of run {id} in {:.3} s", q.visited(), t.elapsed().as_secs_f64());
}
