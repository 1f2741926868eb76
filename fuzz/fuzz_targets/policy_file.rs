//! Fuzzes the policy-file reader: any file contents give a clean error or a file
//! whose runs, Q tables and (planned on demand) phases and law read back, never a panic.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use househelper_store::PolicyFile;
use libfuzzer_sys::fuzz_target;

/// One scratch file per process, rewritten for each input (in memory when /dev/shm exists).
fn scratch() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = if std::path::Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
        dir.join(format!("househelper-fuzz-{}.sqlite", std::process::id()))
    })
}

fuzz_target!(|data: &[u8]| {
    let path = scratch();
    std::fs::write(path, data).expect("the scratch file is writable");
    let Ok(file) = PolicyFile::open(path) else { return };
    for run in file.runs().to_vec() {
        let _ = file.q_table(run.run_id);
        let _ = file.blocks(run.run_id);
        let _ = file.load_run(run.run_id);
        // A policy planned on demand: its listing, every phase it holds (checked state
        // by state) and its law, nothing planned.
        if file.on_demand().is_some() {
            let Ok(listed) = file.slices(run.run_id) else { continue };
            let mut humans: Vec<u32> = listed.iter().map(|p| p.0).collect();
            humans.dedup();
            for human in humans {
                let _ = file.human_phases(run.run_id, human, &listed);
            }
            let _ = file.slice_planner(run.run_id, 64 << 20);
        }
    }
});
