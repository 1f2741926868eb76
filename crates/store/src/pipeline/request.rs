//! A training as a front-end asks for it ([`TrainRequest`]): what the person gave, as
//! the command line's flags or Python's keywords, with nothing filled in.
//! [`TrainRequest::check`] is the one place that knows which arguments go together (a
//! fresh training, a part of one, a resumed one, one from an experience log), fills in
//! the defaults and makes the [`Pipeline`]; the command line and Python only translate
//! their arguments into a request.

use std::path::PathBuf;

use househelper_core::{House, Humans, Settings, TrainSpec};

use crate::{Pipeline, TrainError};

/// A training as asked for: each field is `None` (or `false`) when it was not given.
#[derive(Debug, Clone, Default)]
pub struct TrainRequest {
    /// Episodes per run (with `resume`: more episodes for every run of the file);
    /// default [`TrainSpec::DEFAULT`]'s.
    pub episodes: Option<u64>,
    /// Independent runs; default 1.
    pub seeds: Option<u32>,
    /// The master seed; default 1.
    pub seed: Option<u64>,
    /// The house; default the default house.
    pub house: Option<House>,
    /// The learning settings; default [`Settings::DEFAULT`].
    pub settings: Option<Settings>,
    /// Worker threads; default one per core. Results do not depend on it.
    pub threads: Option<u32>,
    /// Greedy evaluation episodes per run; default 100,000, and for a policy planned on
    /// demand as many as plan a bounded amount ([`househelper_core::default_eval_episodes`]).
    pub eval_episodes: Option<u64>,
    /// The memory the runs' tables may take, in bytes; default half of this machine's.
    pub max_memory: Option<u64>,
    /// Learn only the parts of these humans (the whole table when all of them): the
    /// policy file is then a part of the training, which [`crate::merge`] makes whole.
    pub humans: Option<Humans>,
    /// Continue every run of this policy file, with its own settings, house and seeds.
    pub resume: Option<PathBuf>,
    /// Learn from this experience log (one model run) instead of playing episodes.
    pub experience: Option<PathBuf>,
    /// With `experience`: refuse a log with any bad line.
    pub strict: bool,
    /// The policy file to write (with `resume`: default the resumed file; otherwise no
    /// file by default).
    pub out: Option<PathBuf>,
    /// Replace an existing `out` (only a policy file).
    pub force: bool,
}

impl TrainRequest {
    /// A new training of `spec` on `house`, every field given.
    pub fn of_spec(house: House, spec: &TrainSpec) -> TrainRequest {
        TrainRequest {
            episodes: Some(spec.episodes),
            seeds: Some(spec.seeds),
            seed: Some(spec.seed),
            house: Some(house),
            settings: Some(spec.settings),
            threads: spec.threads,
            eval_episodes: Some(spec.eval_episodes),
            max_memory: spec.max_memory,
            ..TrainRequest::default()
        }
    }

    /// Checks the request (which arguments go together, then every value, the memory
    /// and the output path, or the file to resume and the log to learn from) and makes
    /// its pipeline, before anything is learned.
    pub fn check(self) -> Result<Pipeline, TrainError> {
        self.check_combination()?;
        let d = TrainSpec::DEFAULT;
        let eval_episodes = self.eval_episodes.unwrap_or(d.eval_episodes);
        let episodes = self.episodes.unwrap_or(d.episodes);
        if let Some(file) = &self.resume {
            let (threads, max_memory) = (self.threads, self.max_memory);
            return Pipeline::resume(
                file,
                episodes,
                threads,
                eval_episodes,
                max_memory,
                self.out.as_deref(),
                self.force,
            );
        }
        let mut spec = TrainSpec {
            settings: self.settings.unwrap_or(d.settings),
            episodes,
            seeds: self.seeds.unwrap_or(d.seeds),
            seed: self.seed.unwrap_or(d.seed),
            threads: self.threads,
            eval_episodes,
            max_memory: self.max_memory,
        };
        let house = self.house.unwrap_or_default();
        // Unless asked, a policy planned on demand is evaluated on as many episodes as
        // plan a bounded amount (`default_eval_episodes`, a function of the house).
        if self.eval_episodes.is_none()
            && let Ok(config) = spec.check(&house, self.humans.as_ref())
        {
            spec.eval_episodes = househelper_core::default_eval_episodes(&house, config.on_demand);
            // Even the fewest default episodes may plan for too long (phases of tens of
            // millions of states): refused at once, naming a number that fits.
            let (phases, seconds) = househelper_core::eval_planning(&house, spec.eval_episodes, spec.seeds, 2);
            if config.on_demand && seconds > househelper_core::EVAL_SECONDS_MOST {
                let fit = househelper_core::eval_episodes_that_fit(&house, spec.seeds);
                let (fit_phases, fit_seconds) = househelper_core::eval_planning(&house, fit, spec.seeds, 2);
                return Err(TrainError::Refused(format!(
                    "the default greedy evaluation ({} episodes a run) would plan about {} phase(s) of {} states \
                     (about {:.0} minutes on 2 cores, {} in the policy file): give --eval-episodes {fit} (about {} \
                     phases, {:.0} s), or more if you will wait",
                    spec.eval_episodes,
                    househelper_core::thousands(phases),
                    househelper_core::thousands(house.states().slice_states() as u64),
                    seconds / 60.0,
                    househelper_core::bytes_text(
                        phases * househelper_core::PhaseRows::bytes(house.states().slice_states())
                    ),
                    househelper_core::thousands(fit_phases),
                    fit_seconds,
                )));
            }
        }
        match &self.experience {
            Some(log) => Pipeline::from_experience(house, &spec, log, self.strict, self.out, self.force),
            None => Pipeline::fresh(house, &spec, self.humans, self.out, self.force),
        }
    }

    /// Refuses arguments that do not go with the kind of training asked for, naming the
    /// first.
    fn check_combination(&self) -> Result<(), TrainError> {
        let refuse = |why: &str, name: &str| Err(TrainError::Refused(format!("{why}: do not give {name}")));
        if self.resume.is_some() {
            let given = [
                ("seeds", self.seeds.is_some()),
                ("seed", self.seed.is_some()),
                ("house", self.house.is_some()),
                ("experience", self.experience.is_some()),
                ("humans", self.humans.is_some()),
                ("settings", self.settings.is_some()),
            ];
            if let Some((name, _)) = given.into_iter().find(|(_, g)| *g) {
                return refuse(&format!("a resumed training continues the file's runs with their own {name}"), name);
            }
        }
        if self.experience.is_some() {
            if self.seeds.is_some() {
                return refuse("a training from an experience log learns one run", "seeds");
            }
            if self.episodes.is_some() {
                return refuse("a training from an experience log learns from the log's episodes", "episodes");
            }
            if self.humans.is_some() {
                return refuse("a training from an experience log learns from it in one piece", "humans");
            }
        } else if self.strict {
            return Err(TrainError::Refused(
                "strict refuses an experience log with a bad line: give it with experience only".to_owned(),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(request: TrainRequest) -> String {
        match request.check() {
            Err(TrainError::Refused(why)) => why,
            Err(e) => panic!("refused for another reason: {e}"),
            Ok(_) => panic!("not refused"),
        }
    }

    #[test]
    fn each_kind_of_training_refuses_what_does_not_go_with_it() {
        let resume = TrainRequest { resume: Some("p.sqlite".into()), ..TrainRequest::default() };
        let why = refused(TrainRequest { seed: Some(2), ..resume.clone() });
        assert_eq!(why, "a resumed training continues the file's runs with their own seed: do not give seed");
        let why = refused(TrainRequest { settings: Some(Settings::DEFAULT), ..resume.clone() });
        assert!(why.ends_with("their own settings: do not give settings"), "{why}");
        let log = TrainRequest { experience: Some("log.jsonl".into()), ..TrainRequest::default() };
        assert!(refused(TrainRequest { episodes: Some(5), ..log.clone() }).ends_with("do not give episodes"));
        assert!(refused(TrainRequest { seeds: Some(2), ..log.clone() }).ends_with("do not give seeds"));
        let humans = Humans::parse(&House::default(), "0-3").unwrap();
        assert!(refused(TrainRequest { humans: Some(humans), ..log }).ends_with("do not give humans"));
        assert!(refused(TrainRequest { strict: true, ..TrainRequest::default() }).contains("experience only"));
    }
}
