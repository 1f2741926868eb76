//! The house's walks (SPEC §9, §10) and their one registry, [`HouseWalk`]: each walk is
//! a [`WalkKind`] in its own file; `walks!` below lists them, and every question the
//! rest of the code asks of a house's walk goes through [`HouseWalk`]'s methods.
//!
//! Adding a walk: write its file here (a type with [`WalkKind`]: its name and keys,
//! how it reads them, its exact turn and its sampled turn), then add one line to
//! `walks!`.

mod goal;
mod heading;
mod random;

use rand::Rng;

pub use goal::GoalWalk;
pub use heading::HeadingWalk;
pub use random::RandomWalk;

use crate::dynamics::walk::{Follow, ObstacleLaw, Pass, TurnAt};
use crate::{Cell, Error, House, ObstaclesSpec, Result};

/// One walk of the house: what the layout, the step, the exact law and the policy
/// file need of it. [`HouseWalk`] dispatches to it without a virtual call.
pub(crate) trait WalkKind: Sized {
    /// Its name in a layout: `walk = "NAME"`.
    const NAME: &'static str;
    /// Its own keys of `[obstacles]` (beside `count`, `stay`, `size` and `pace`).
    const KEYS: &'static [&'static str];
    /// What the obstacles carry beside their cells under it, as `layout` says it after
    /// "obstacles".
    const CARRIES: &'static str;
    /// Whether the obstacles have headings (SPEC §10).
    const HEADINGS: bool;

    /// The walk of `spec`'s keys (none but its own are given: checked before), with
    /// stay probability `stay` (checked); each key out of range is refused by name.
    fn from_keys(spec: &ObstaclesSpec, stay: f64) -> Result<Self>;

    /// `p`, the probability that an obstacle stays put in its turn.
    fn stay(&self) -> f64;

    /// The number of destinations an obstacle may be bound for (1 without them).
    fn destination_count(&self) -> u32 {
        1
    }

    /// The exact outcomes of the turn `at`, `mass` split among them.
    fn follow_exact(&self, at: TurnAt<'_>, mass: f64) -> Follow<f64>;

    /// The turn `at` drawn from `rng` (see [`WalkKind::follow_exact`]).
    fn follow_sampled<R: Rng + ?Sized>(&self, at: TurnAt<'_>, rng: &mut R) -> Follow<()>;

    /// Its numbers in words, after its name: `keep 0.7, stay 0`.
    fn numbers(&self) -> String;

    /// The keys and values a policy file records of it beside `walk` (the free cells
    /// `free` name its cells).
    fn file_keys(&self, _free: &[Cell]) -> Vec<(&'static str, String)> {
        Vec::new()
    }
}

/// Declares [`HouseWalk`], one variant a walk, and the dispatch of [`WalkKind`].
macro_rules! walks {
    ($($(#[$doc:meta])* $variant:ident($kind:ty),)+) => {
        /// The house's walk (SPEC §9, §10): one of the walks of this module.
        #[derive(Debug, Clone, PartialEq)]
        pub enum HouseWalk {
            $($(#[$doc])* $variant($kind),)+
        }

        impl HouseWalk {
            /// Every walk's name, in the registry's order.
            const NAMES: &'static [&'static str] = &[$(<$kind as WalkKind>::NAME),+];

            /// The keys of the walk called `name`, if there is one.
            fn keys_of(name: &str) -> Option<&'static [&'static str]> {
                match name {
                    $(<$kind as WalkKind>::NAME => Some(<$kind as WalkKind>::KEYS),)+
                    _ => None,
                }
            }

            /// The walk called `name` (one of [`HouseWalk::NAMES`]) read from `spec`.
            fn read(name: &str, spec: &ObstaclesSpec, stay: f64) -> Result<HouseWalk> {
                match name {
                    $(<$kind as WalkKind>::NAME => <$kind as WalkKind>::from_keys(spec, stay).map(HouseWalk::$variant),)+
                    _ => unreachable!("a walk's name is checked before it is read"),
                }
            }

            /// Its name in a layout file: `random`, `heading` or `goal`.
            pub fn name(&self) -> &'static str {
                match self {
                    $(HouseWalk::$variant(_) => <$kind as WalkKind>::NAME,)+
                }
            }

            /// `p`, the probability that an obstacle stays put in its turn.
            pub fn stay(&self) -> f64 {
                match self {
                    $(HouseWalk::$variant(w) => w.stay(),)+
                }
            }

            /// Whether the obstacles have headings (the heading and goal walks).
            pub fn has_headings(&self) -> bool {
                match self {
                    $(HouseWalk::$variant(_) => <$kind as WalkKind>::HEADINGS,)+
                }
            }

            /// The number of destinations (the goal walk's), 1 for a walk without them.
            pub fn destination_count(&self) -> u32 {
                match self {
                    $(HouseWalk::$variant(w) => w.destination_count(),)+
                }
            }

            /// What the obstacles carry beside their cells, as words after "obstacles":
            /// `""`, `" with their headings"`, ...
            pub fn carries(&self) -> &'static str {
                match self {
                    $(HouseWalk::$variant(_) => <$kind as WalkKind>::CARRIES,)+
                }
            }

            /// The keys and values a policy file records of the walk beside its name,
            /// the house's free cells `free` naming its cells.
            pub fn file_keys(&self, free: &[Cell]) -> Vec<(&'static str, String)> {
                match self {
                    $(HouseWalk::$variant(w) => w.file_keys(free),)+
                }
            }

            /// See [`WalkKind::follow_exact`].
            #[inline]
            pub(crate) fn follow_exact(&self, at: TurnAt<'_>, mass: f64) -> Follow<f64> {
                match self {
                    $(HouseWalk::$variant(w) => w.follow_exact(at, mass),)+
                }
            }

            /// See [`WalkKind::follow_sampled`].
            #[inline]
            pub(crate) fn follow_sampled<R: Rng + ?Sized>(&self, at: TurnAt<'_>, rng: &mut R) -> Follow<()> {
                match self {
                    $(HouseWalk::$variant(w) => w.follow_sampled(at, rng),)+
                }
            }
        }

        impl std::fmt::Display for HouseWalk {
            /// The walk and its numbers: `heading (keep 0.7, stay 0)`.
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                match self {
                    $(HouseWalk::$variant(w) => write!(f, "{} ({})", <$kind as WalkKind>::NAME, w.numbers()),)+
                }
            }
        }
    };
}

walks! {
    /// §9's random walk, the default.
    Random(RandomWalk),
    /// §10's heading walk.
    Heading(HeadingWalk),
    /// §10's goal walk.
    Goal(GoalWalk),
}

impl HouseWalk {
    /// The walk of `[obstacles]` (SPEC §9, §10): its name, its own keys and none of
    /// another's, each in range. The goal walk's destinations are placed once the
    /// cells are indexed ([`HouseWalk::with_destinations`]); here they hold none.
    pub(crate) fn from_spec(spec: &ObstaclesSpec) -> Result<HouseWalk> {
        let stay = spec.stay.unwrap_or(0.0);
        if !(0.0..1.0).contains(&stay) {
            return Err(Error::Stay { stay: stay.to_string() });
        }
        let walk = spec.walk.as_deref().unwrap_or(RandomWalk::NAME);
        let given = [
            ("keep", spec.keep.is_some()),
            ("destinations", spec.destinations.is_some()),
            ("rationality", spec.rationality.is_some()),
        ];
        let Some(own) = HouseWalk::keys_of(walk) else {
            return Err(Error::WalkKey {
                key: format!("[obstacles] walk = `{walk}`"),
                reason: format!("the walk is one of `{}`", HouseWalk::NAMES.join("`, `")),
            });
        };
        for (key, is_given) in given {
            if is_given && !own.contains(&key) {
                return Err(Error::WalkKey {
                    key: format!("[obstacles] {key}"),
                    reason: format!(
                        "is not a key of the `{walk}` walk{}",
                        match own {
                            [] => String::new(),
                            own => format!(" (its keys: `{}`)", own.join("`, `")),
                        }
                    ),
                });
            }
        }
        HouseWalk::read(walk, spec, stay)
    }

    /// The random walk, if this is it.
    pub fn random(&self) -> Option<&RandomWalk> {
        match self {
            HouseWalk::Random(w) => Some(w),
            _ => None,
        }
    }

    /// The random walk, or [`crate::Error::WalkNotSupported`] naming `what` refuses the
    /// others.
    pub fn random_for(&self, what: &str) -> Result<&RandomWalk> {
        self.random().ok_or_else(|| Error::WalkNotSupported { walk: self.name(), what: what.to_owned() })
    }

    /// Whether the obstacles are bound for destinations (the goal walk): the chain then
    /// holds what no policy sees (SPEC §10), so a policy plays it through a view and
    /// the optimum of the chain is an upper bound.
    pub fn has_destinations(&self) -> bool {
        matches!(self, HouseWalk::Goal(_))
    }

    /// The destinations' free cells, in the layout's order (none without them).
    pub fn destinations(&self) -> &[u32] {
        match self {
            HouseWalk::Goal(w) => w.destinations(),
            _ => &[],
        }
    }

    /// Whether destination `j` is "on the human's cell" (SPEC §10, §11), the human at
    /// free cell `human`; never without destinations.
    #[inline]
    pub(crate) fn destination_on_human(&self, j: usize, human: u32) -> bool {
        match self {
            HouseWalk::Goal(w) => w.on_human(j, human),
            _ => false,
        }
    }

    /// The destinations an obstacle may start bound for with the human at free cell
    /// `human`: those not on the human's cell, in the layout's order; `[0]` without
    /// destinations.
    pub(crate) fn open_destinations(&self, human: u32) -> Vec<u32> {
        (0..self.destination_count()).filter(|&j| !self.destination_on_human(j as usize, human)).collect()
    }

    /// This walk with its destinations placed at the free cells `destinations` of
    /// `house` (the goal walk; any other walk is returned as it is).
    pub(crate) fn with_destinations(&self, house: &House, destinations: Vec<u32>) -> HouseWalk {
        match self {
            HouseWalk::Goal(w) => HouseWalk::Goal(GoalWalk::new(house, w.stay, w.rationality, destinations)),
            other => other.clone(),
        }
    }
}

impl Default for HouseWalk {
    /// The random walk that never stays.
    fn default() -> HouseWalk {
        HouseWalk::Random(RandomWalk::new(0.0))
    }
}

impl ObstacleLaw for HouseWalk {
    fn law(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        match self {
            HouseWalk::Random(w) => house.turns().obstacles_law(w, human, set, out),
            _ => house.turns().course_law(self, human, set, out),
        }
    }

    fn law_passing(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>, passes: &mut Vec<Pass>) {
        if house.body().pace() == 1 {
            self.law(house, human, set, out);
            passes.clear();
        } else {
            house.turns().passing_law(self, human, set, out, passes);
        }
    }
}
