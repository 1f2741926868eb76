//! Times writing a policy file: reads every run of FILE, then saves them to a new
//! file three times, printing each time:
//! `cargo run --release -p househelper-store --example write_time -- policy.sqlite`.
use househelper_store::{PolicyFile, RunRecord, save};

fn main() {
    let path = std::env::args().nth(1).expect("a policy file");
    let file = PolicyFile::open(std::path::Path::new(&path)).expect("a policy file");
    let runs: Vec<_> = file.runs().iter().map(|r| (file.load_run(r.run_id).expect("a run"), r.clone())).collect();
    let records: Vec<RunRecord<'_>> = runs
        .iter()
        .map(|(run, info)| RunRecord {
            run,
            config: &info.config,
            master_seed: info.master_seed,
            evaluation: info.evaluation,
            eval_episodes: info.eval_episodes,
            eval_seed: info.eval_seed,
            is_default: info.is_default,
        })
        .collect();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let rows: usize = runs.iter().map(|(run, _)| run.q.visited()).sum();
    for i in 0..3 {
        let out = dir.path().join(format!("w{i}.sqlite"));
        let t = std::time::Instant::now();
        save(&out, file.house(), &records, false).expect("saved");
        println!("wrote {rows} Q rows in {:.3} s", t.elapsed().as_secs_f64());
    }
}
