//! The memory guard's formulas against what is allocated: the peak of the heap while
//! the optimum, an exact evaluation and a plan run (a counting allocator, this test
//! binary's own, `peakmem-alloc`): the optimum's and the exact evaluation's within a
//! tenth of their formulas, a plan's under its bound.

use std::alloc::System;

use househelper_core::{
    Baseline, Controller, Criterion, House, PlanQuery, Rewards, Solver, exact_bytes, exact_evaluate, plan_bytes,
    solver_bytes,
};
use peakmem_alloc::{INSTRUMENTED_SYSTEM, PeakMemAlloc, PeakMemAllocTrait};

#[global_allocator]
static GLOBAL: &PeakMemAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The peak of the heap above what was in use before, while `f` runs (its result
/// kept until the peak is read).
fn peak_of<T>(f: impl FnOnce() -> T) -> u64 {
    GLOBAL.reset_peak_memory();
    let kept = f();
    let peak = GLOBAL.get_peak_memory();
    drop(kept);
    peak as u64
}

fn assert_near(what: &str, measured: u64, formula: u64) {
    let ratio = measured as f64 / formula as f64;
    assert!((0.9..=1.1).contains(&ratio), "{what}: {measured} bytes allocated at the peak, the formula says {formula}");
}

// One test, so that no other test allocates while a peak is measured; one thread, so
// that the per-thread buffers are counted once.
#[test]
fn the_memory_formulas_are_what_is_allocated() {
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global().unwrap();
    let house =
        House::from_toml("width = 6\nheight = 4\n[[furniture]]\nname = 'table'\ncells = [[2, 1], [3, 1]]\n").unwrap();
    let solver = peak_of(|| Solver::new(&house).solve(20));
    assert_near("solve", solver, solver_bytes(&house, false, 20));
    let kept = peak_of(|| Solver::new(&house).solve_with_policy(20));
    assert_near("solve keeping the policy", kept, solver_bytes(&house, true, 20));
    let random = Controller::baseline(&house, Baseline::Random, 20).unwrap();
    let exact = peak_of(|| exact_evaluate(&house, &random, 20));
    assert_near("exact evaluation", exact, exact_bytes(&house, 20));
    let criterion = Criterion::discounted(&Rewards::SPEC, 0.95);
    let planned = peak_of(|| PlanQuery::new(criterion).run(&house, house.walk(), None));
    // A bound: its values and Q rows (24 bytes a state) are allocated, and its 8 bytes
    // a state more cover each thread's two buffers of one human's part for up to half
    // as many threads as humans (one here).
    let states = house.states().count() as u64;
    assert!(
        (states * 24..=plan_bytes(&house)).contains(&planned),
        "plan: {planned} bytes allocated at the peak for {states} states, the formula says {}",
        plan_bytes(&house)
    );
    a_slice_cache_holds_its_bound_at_the_peak();
}

/// The slice cache's bound holds at the heap's peak: an evaluation of a policy planned on
/// demand (which plans every slice its episodes meet, planning a slice costing more than
/// the cache keeps) never takes more than the budget it was given and the phase it reads.
fn a_slice_cache_holds_its_bound_at_the_peak() {
    let house = House::from_toml("width = 5\nheight = 3\n[obstacles]\ncount = 2\n").unwrap();
    let law = househelper_core::EstimatedLaw::of(house.walk().random().unwrap());
    let criterion = Criterion::discounted(&Rewards::SPEC, 0.95);
    let one = househelper_core::SlicePolicy::slice_bytes(&house);
    for slices in [1, 3] {
        let budget = slices * one;
        let policy =
            househelper_core::SlicePolicy::new(&house, law.clone(), criterion, househelper_core::Until::MODEL, budget)
                .unwrap();
        let query = househelper_core::EvalQuery { episodes: 2000, ..househelper_core::EvalQuery::default() };
        // On two threads: their planners are counted in the bound too.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let peak = peak_of(|| pool.install(|| query.run_on_demand(&house, &policy)));
        assert!(policy.planned() > 100, "{} phases planned", policy.planned());
        // The phase being read is kept beyond the bound: its rows, its human's held rows
        // and plan, all within one slice's bytes.
        assert!(peak <= budget + one, "a cache of {budget} bytes peaked at {peak} (one slice: {one})");
    }
}
