//! One table of bad training settings (`tests/bad-settings.toml`, which Python's and
//! Ray's test reads too): the core's resolution of each refuses it with the row's
//! message, and `househelper train` prints that message, once.

use househelper_core::{
    Count, Decay, ExplorationKind, House, LearnerKind, Named, StartDistribution, TrainSpec, limits,
};
use serde::Deserialize;

use crate::common::househelper;

/// The table.
#[derive(Deserialize)]
struct Table {
    bad: Vec<Row>,
}

/// A bad setting: as flags, as Python's keywords, and the core's message of it.
#[derive(Deserialize)]
struct Row {
    cli: Vec<String>,
    python: toml::Table,
    message: String,
}

fn table() -> Vec<Row> {
    toml::from_str::<Table>(include_str!("bad-settings.toml")).expect("the table parses").bad
}

/// A whole number as Python's bindings take one (an int, or a float such as `5e6`),
/// by the core's rule.
fn whole(value: &toml::Value, rule: Count) -> househelper_core::Result<u64> {
    match value {
        toml::Value::Integer(i) => rule.check_int(i128::from(*i)),
        toml::Value::Float(x) => rule.check_float(*x, x),
        v => panic!("{v} is not a number"),
    }
}

fn number(value: &toml::Value) -> f64 {
    value.as_float().or_else(|| value.as_integer().map(|i| i as f64)).expect("a number")
}

fn name<T: Named>(value: &toml::Value) -> househelper_core::Result<T> {
    T::parse(value.as_str().expect("a name"))
}

/// The training of Python's keywords, resolved and checked by the core as the
/// bindings resolve them (the defaults, then each keyword).
fn resolve(keywords: &toml::Table) -> househelper_core::Result<()> {
    let mut spec = TrainSpec { episodes: 100, eval_episodes: 5, ..TrainSpec::DEFAULT };
    let s = &mut spec.settings;
    for (key, v) in keywords {
        match key.as_str() {
            "episodes" => spec.episodes = whole(v, limits::EPISODES)?,
            "eval_episodes" => spec.eval_episodes = whole(v, limits::EVAL_EPISODES)?,
            "seeds" => spec.seeds = whole(v, limits::SEEDS)? as u32,
            "seed" => spec.seed = whole(v, limits::SEED)?,
            "threads" => spec.threads = Some(whole(v, limits::THREADS)? as u32),
            "max_steps" => s.max_steps = whole(v, limits::STEPS)? as u32,
            "block" => s.block = whole(v, limits::BLOCK)? as u32,
            "epsilon_episodes" => s.epsilon_episodes = Some(whole(v, limits::EPSILON_EPISODES)?),
            "alpha" => s.alpha = number(v) as f32,
            "gamma" => s.gamma = number(v) as f32,
            "epsilon_start" => s.epsilon_start = number(v),
            "explore_floor" => s.explore_floor = Some(number(v) as f32),
            "reward_step" => s.rewards.step = number(v) as f32,
            "reward_success" => s.rewards.success = number(v) as f32,
            "learner" => s.learner = name::<LearnerKind>(v)?,
            "exploration" => s.exploration = name::<ExplorationKind>(v)?,
            "epsilon_decay" => s.epsilon_decay = name::<Decay>(v)?,
            "start" => s.start = name::<StartDistribution>(v)?,
            other => panic!("the test does not know the keyword `{other}`"),
        }
    }
    spec.check(&House::default(), None).map(drop)
}

#[test]
fn every_front_end_refuses_a_bad_setting_with_the_cores_one_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let rows = table();
    assert!(rows.len() >= 20, "the table has its rows");
    for row in rows {
        let core = resolve(&row.python).expect_err(&row.message).to_string();
        assert!(core.contains(&row.message), "the core says {core:?}, the table {:?}", row.message);

        let mut args = vec!["train".to_owned(), "--quiet".to_owned(), format!("--out={}", out.display())];
        for (flag, value) in [("--episodes", "100"), ("--eval-episodes", "5")] {
            if row.cli[0] != flag {
                args.push(format!("{flag}={value}"));
            }
        }
        // `--flag=value`, so that a negative value is not read as a flag.
        args.push(format!("{}={}", row.cli[0], row.cli[1]));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = househelper(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{:?} was accepted", row.cli);
        assert_eq!(err.matches(&row.message).count(), 1, "{:?}: stderr lacks the message once: {err}", row.cli);
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{:?} wrote a file", row.cli);
    }
}
