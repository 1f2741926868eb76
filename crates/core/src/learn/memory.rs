//! The memory guard: a table over a house's states (Q values and visited marks, solver
//! layers, exact evaluations) is checked against a limit before it is allocated, so
//! that a house too large for the machine gets a message, never an out-of-memory kill.

use crate::House;
use crate::{Error, Result};

/// The largest default memory limit, 2 GiB: a command that needs more is given it by
/// `--max-memory` (Python: `max_memory=`), never by default.
pub const DEFAULT_MAX_MEMORY_CAP: u64 = 2 << 30;

/// The default memory limit: half of this machine's memory (`MemTotal` in
/// `/proc/meminfo`; 8 GiB where that cannot be read), at most
/// [`DEFAULT_MAX_MEMORY_CAP`].
pub fn default_max_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib * 1024 / 2)
        })
        .unwrap_or(8 << 30)
        .min(DEFAULT_MAX_MEMORY_CAP)
}

/// The least of a process's memory set aside beside a slice cache: `plan` on a small
/// house of two obstacles (6 x 5, two threads writing the file) peaked 13 to 16 MiB
/// above its cache's bound, whatever the bound (`docs/benchmarks.md`).
pub const PROCESS_RESERVE: u64 = 20 << 20;

/// The bytes a slice cache may keep in a process held to `limit` bytes: what is left
/// once a reserve is set aside for the rest of the process (the program, the memory
/// its allocator keeps after freeing planners' buffers, SQLite's pages while a file is
/// written): a quarter of the limit, at least half of it up to 64 MiB, and at least
/// [`PROCESS_RESERVE`] (0 left for a limit below it, which no cache fits). Measured
/// with the 2 GiB default: processes peaked 0.22 GiB (the default house refined by 3)
/// and 0.36 GiB (two obstacles refined by 2) above their caches' bound
/// (`docs/benchmarks.md`).
pub fn cache_budget(limit: u64) -> u64 {
    let reserve = (limit / 4).max((limit / 2).min(64 << 20)).max(PROCESS_RESERVE);
    limit.saturating_sub(reserve)
}

/// The bytes [`cache_budget`] leaves a slice cache within `limit`, refused when that
/// is less than `slice`, one slice's bytes ([`crate::SlicePolicy::slice_bytes`]): the
/// error names the least limit that holds one.
pub fn check_cache_room(limit: u64, slice: u64) -> Result<u64> {
    let budget = cache_budget(limit);
    if budget >= slice {
        return Ok(budget);
    }
    // cache_budget never falls as the limit grows: the least limit by bisection.
    let (mut lo, mut hi) = (limit, slice.saturating_mul(4).saturating_add(PROCESS_RESERVE + (64 << 20)));
    while lo + 1 < hi {
        let mid = lo + (hi - lo) / 2;
        if cache_budget(mid) >= slice { hi = mid } else { lo = mid }
    }
    Err(Error::CacheRoom { limit, budget, slice, least: hi })
}

/// Seconds of one core a unit of planning takes ([`phase_units`]), as measured on the
/// reference machine of `docs/benchmarks.md` (the default house refined by 3: 20 to 23
/// ms a phase of 88,209 states): what the estimates printed before planning use.
pub const PLAN_SECONDS_PER_UNIT: f64 = 2.4e-7;

/// The units of planning one phase of `house` takes: its states times `3^(K - 1)` for
/// `K` obstacles, the growth of a state's cost with the obstacles measured on the
/// reference machine (a state of one, two and three obstacles: 3.4e-7, 7.8e-7 and
/// 2.6e-6 s of one core; `docs/benchmarks.md`, "Exact evaluation, kept and estimated").
pub fn phase_units(house: &House) -> f64 {
    units_of(house.states().slice_states(), house.obstacle_count())
}

/// The units of planning a phase of `states` states of `obstacles` obstacles
/// ([`phase_units`]; a policy's phase may hold other states than the house's slice).
pub fn units_of(states: usize, obstacles: u32) -> f64 {
    states as f64 * 3f64.powi(obstacles.max(1) as i32 - 1)
}

/// The planning an evaluation of a policy planned on demand may do by default, in
/// [`phase_units`] (about 0.24 µs of one core a unit on the reference machine of
/// `docs/benchmarks.md`: 1.2e9 units are about 2.5 minutes on 2 cores).
pub const EVAL_PLAN_UNITS: f64 = 1.2e9;

/// The most evaluation episodes by default ([`crate::TrainSpec::DEFAULT`]'s).
const EVAL_EPISODES_MOST: u64 = 100_000;

/// The fewest evaluation episodes by default.
const EVAL_EPISODES_FEWEST: u64 = 100;

/// The default number of evaluation episodes of a policy of `house`, planned on demand
/// when `on_demand`: 100,000 for a whole table; for a policy planned on demand, as many
/// as plan about [`EVAL_PLAN_UNITS`] (each episode meets a slice, planned the first time:
/// `E` episodes meet about `S (1 - e^(-E/S))` of the house's `S` slices), from 100 to
/// 100,000. A function of the house alone, so the same seed gives the same figure on
/// any machine.
pub fn default_eval_episodes(house: &House, on_demand: bool) -> u64 {
    if !on_demand {
        return EVAL_EPISODES_MOST;
    }
    let units = phase_units(house);
    let slices = house.states().slice_count().max(1) as f64;
    // The held phases come first: one a human.
    let phases = EVAL_PLAN_UNITS / units.max(1.0) - house.grid().free_cells().len() as f64;
    if phases >= slices {
        return EVAL_EPISODES_MOST;
    }
    let episodes = -slices * (1.0 - phases.max(0.0) / slices).ln();
    (episodes.round() as u64).clamp(EVAL_EPISODES_FEWEST, EVAL_EPISODES_MOST)
}

/// The phases the greedy evaluations of `runs` policies of `house` planned on demand
/// plan in `episodes` episodes each, about (each episode meets a slice, a new one with
/// the probability of the slices not yet met, and its human's held phase once), and the
/// seconds that takes on `threads` threads ([`phase_units`] at
/// [`PLAN_SECONDS_PER_UNIT`]), no more of them at once than planners fit in the
/// default cache (a phase of 16.6 M states plans on one).
pub fn eval_planning(house: &House, episodes: u64, runs: u32, threads: usize) -> (u64, f64) {
    let slices = house.states().slice_count().max(1) as f64;
    let met = slices * (1.0 - (-(episodes as f64) / slices).exp());
    let free = house.grid().free_cells().len().max(1) as f64;
    let held = free * (1.0 - (-(episodes as f64) / free).exp());
    let phases = (met + held) * f64::from(runs);
    let fit = cache_budget(default_max_memory()) / crate::SlicePolicy::slice_bytes(house).max(1);
    let at_once = (threads.max(1) as u64).min(fit.max(1)) as f64;
    let seconds = phases * phase_units(house) * PLAN_SECONDS_PER_UNIT / at_once;
    (phases.round() as u64, seconds)
}

/// The most seconds the default evaluation of a policy planned on demand may plan for
/// (`train` refuses a house whose fewest default episodes would plan longer, naming
/// the episodes that fit): 8 minutes on 2 cores.
pub const EVAL_SECONDS_MOST: f64 = 480.0;

/// The evaluation episodes whose planning takes at most [`EVAL_PLAN_UNITS`] (about 2.5
/// minutes on 2 cores), at least 1: what `train` names when the default would take
/// longer than [`EVAL_SECONDS_MOST`].
pub fn eval_episodes_that_fit(house: &House, runs: u32) -> u64 {
    let seconds = EVAL_PLAN_UNITS * PLAN_SECONDS_PER_UNIT / 2.0;
    let mut episodes = EVAL_EPISODES_FEWEST;
    while episodes > 1 && eval_planning(house, episodes, runs, 2).1 > seconds {
        episodes = episodes * 4 / 5;
    }
    episodes.max(1)
}

/// Refuses `bytes` of `what`, a whole table of `house`'s states, when they pass
/// `limit`, naming the bytes, the house's states and what would help; and refuses it
/// for a house the dense state index does not cover ([`StateIndex::check_dense`](crate::StateIndex::check_dense)).
pub fn check_memory(what: &str, bytes: u64, house: &House, limit: u64) -> Result<()> {
    house.states().check_dense(what)?;
    check_bytes(what, bytes, house, limit)
}

/// Refuses `bytes` of `what` for `house` (tables of some of its states, a slice's) when
/// they pass `limit`, naming the bytes, the house's states and what would help.
pub fn check_bytes(what: &str, bytes: u64, house: &House, limit: u64) -> Result<()> {
    if bytes > limit {
        return Err(Error::Memory { what: what.to_owned(), bytes, states: house.states().count() as u64, limit });
    }
    Ok(())
}

/// Bytes of one training run: its Q table (16 bytes a state of the index of the
/// house's policy, [`House::policy_house`]), its visited marks (1 byte a state) and one
/// batch of drawn starts (32 bytes an episode of [`crate::BATCH`]).
pub fn run_bytes(house: &House) -> u64 {
    policy_states(house) * 17 + crate::BATCH * 32
}

/// Bytes a model run needs while it plans (on the index of the house's policy),
/// beside its Q table and visited marks: the values (8 bytes a state), the new Q rows
/// (16 bytes a state) and each thread's two buffers of one human's part (counted as 8
/// bytes a state more).
pub fn plan_bytes(house: &House) -> u64 {
    policy_states(house) * 32
}

/// Bytes of the solver's layers: two of values (8 bytes a state) and one of actions;
/// with `keep_policy` also two of costs (4 bytes a state) and one byte a state for each
/// of the `max_steps` steps.
pub fn solver_bytes(house: &House, keep_policy: bool, max_steps: u32) -> u64 {
    let states = house.states().count() as u64;
    let kept = if keep_policy { states * (8 + u64::from(max_steps)) } else { 0 };
    states * 17 + kept
}

/// Bytes of a policy of `house` read into memory: a dense Q table over the index of
/// its policy, with its visited marks.
pub fn policy_bytes(house: &House) -> u64 {
    policy_states(house) * 17
}

/// The states of the index of `house`'s policy ([`House::policy_house`]): the house's,
/// but for the goal walk's, without destinations.
fn policy_states(house: &House) -> u64 {
    house.policy_view().state_count() as u64
}

/// `5000000` as `5,000,000`.
pub fn thousands(n: impl Into<u128>) -> String {
    let digits = n.into().to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// A byte count for people: `5.45 GiB (5,848,000,000 bytes)`.
pub fn bytes_text(bytes: u64) -> String {
    let units = [("GiB", 1u64 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)];
    let grouped = thousands(bytes);
    match units.iter().find(|&&(_, size)| bytes >= size) {
        Some(&(unit, size)) => format!("{:.2} {unit} ({grouped} bytes)", bytes as f64 / size as f64),
        None => format!("{grouped} bytes"),
    }
}

/// Parses a byte count as people write it: `12G`, `12GiB`, `512M`, `1.5e9`, `4096`
/// (K, M, G, T are powers of 1024, with or without `iB`).
pub fn parse_bytes(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E').unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let scale: u64 = match unit.trim().to_ascii_uppercase().trim_end_matches("IB").trim_end_matches('B') {
        "" => 1,
        "K" => 1 << 10,
        "M" => 1 << 20,
        "G" => 1 << 30,
        "T" => 1 << 40,
        _ => return Err(format!("`{text}` is not a size: write e.g. 12G, 512M or 4096 (bytes)")),
    };
    let x: f64 = number.trim().parse().map_err(|_| format!("`{text}` is not a size: write e.g. 12G, 512M or 4096"))?;
    let bytes = x * scale as f64;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("`{text}` must be at least 1 byte and under 16 EiB"));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_parsed_and_shown() {
        assert_eq!(parse_bytes("12G"), Ok(12 << 30));
        assert_eq!(parse_bytes("12GiB"), Ok(12 << 30));
        assert_eq!(parse_bytes("512m"), Ok(512 << 20));
        assert_eq!(parse_bytes("1.5e9"), Ok(1_500_000_000));
        assert_eq!(parse_bytes("4096"), Ok(4096));
        for bad in ["", "12X", "-1G", "0", "NaN", "1e30"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
        assert_eq!(bytes_text(5_848_000_000), "5.45 GiB (5,848,000,000 bytes)");
        assert_eq!(bytes_text(512), "512 bytes");
        assert!(default_max_memory() >= 1 << 20);
    }

    #[test]
    fn tables_past_the_limit_are_refused_naming_bytes_and_states() {
        let house = House::default();
        assert!(check_memory("a Q table", run_bytes(&house), &house, 1 << 30).is_ok());
        let err = check_memory("a Q table", run_bytes(&house), &house, 1 << 20).unwrap_err().to_string();
        assert!(
            err.contains("a Q table needs 40.89 MiB (42,880,876 bytes)") && err.contains("1581228 states"),
            "{err}"
        );
        assert!(err.contains("fewer obstacles or a coarser grid") && err.contains("1.00 MiB"), "{err}");
    }
}
