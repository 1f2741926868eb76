//! A run cut in two for profilers: `WARM` episodes on the global pool, then `MORE`
//! measured ones inside `phase2` on a 1-thread pool, so that
//! `valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*phase2*'` counts
//! only those. `cargo build --profile profiling -p househelper-core --example profile_phase`,
//! then run it with `WARM MORE` (e.g. `4e6 5e5` for the late phase, `0 5e5` for the early one).
use std::sync::atomic::AtomicBool;

use househelper_core::{House, Run, TrainConfig};

#[inline(never)]
fn phase2(run: &mut Run, house: &House, config: &TrainConfig, episodes: u64) {
    run.train(house, config, episodes, &AtomicBool::new(false), &|_| {});
}

fn main() {
    let arg = |i: usize| -> u64 {
        let text = std::env::args().nth(i).expect("usage: profile_phase WARM MORE");
        text.parse::<f64>().expect("WARM and MORE are episode counts, e.g. 4e6") as u64
    };
    let (warm, more) = (arg(1), arg(2));
    let house = House::default();
    let config = TrainConfig::default();
    let mut run = Run::new(&house, config.learner, 7, 0);
    run.train(&house, &config, warm, &AtomicBool::new(false), &|_| {});
    let before = run.steps;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a 1-thread pool");
    let (clock, cpu) = (std::time::Instant::now(), cpu_seconds());
    pool.install(|| phase2(&mut run, &house, &config, more));
    let (steps, seconds) = (run.steps - before, clock.elapsed().as_secs_f64());
    let rate = |s: f64| steps as f64 / s / 1e6;
    print!("{more} episodes after {warm}: {steps} steps in {seconds:.3} s, {:.1} M steps/s", rate(seconds));
    match (cpu, cpu_seconds()) {
        // CPU time leaves out what the host's other guests took (steal time).
        (Some(a), Some(b)) => println!("; {:.2} CPU s, {:.1} M steps/CPU s", b - a, rate(b - a)),
        _ => println!(),
    }
}

/// This process's user and system time so far, from `/proc/self/stat` (Linux; in
/// clock ticks of 1/100 s).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name (in parentheses): utime and stime are the
    // 12th and 13th.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split(' ').collect();
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    Some((ticks(11)? + ticks(12)?) / 100.0)
}
