//! How a run's episodes are seeded: the run's seed from the master seed, and each
//! episode's start and generator from the run's seed and the episode's number alone,
//! so that an episode plays the same whatever is played around it.

use rand_pcg::Pcg64Mcg;

use crate::StartDistribution;
use crate::TrainConfig;
use crate::{House, Parts};

/// The generator every episode owns (see [`episode_rng`]).
pub type RunRng = Pcg64Mcg;

/// The seed of run `index` under master seed `master` (SplitMix64 of both, so that
/// nearby master seeds and indices give unrelated generators).
pub fn run_seed(master: u64, index: u32) -> u64 {
    derived_seed(master, u64::from(index))
}

/// [`run_seed`] of any 64-bit index (the same for an index below 2^32).
pub(crate) fn derived_seed(master: u64, index: u64) -> u64 {
    splitmix64(splitmix64(master) ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

/// The generator of episode `episode` of the run seeded `seed`: it draws the episode's
/// exploration and the obstacle's moves, and nothing else, so an episode plays the
/// same whatever is played around it.
pub fn episode_rng(seed: u64, episode: u64) -> RunRng {
    // The 128-bit state is two SplitMix64 outputs: as well mixed as `seed_from_u64`
    // and a fifth of its cost, which counts once an episode.
    let a = splitmix64(seed ^ splitmix64(episode));
    RunRng::new(u128::from(a) << 64 | u128::from(splitmix64(a)))
}

/// The start of episode `episode` of the run seeded `seed`: drawn from one SplitMix64
/// word of its own ([`StartDistribution::from_word`]), unrelated to [`episode_rng`].
pub fn start_of(house: &House, config: &TrainConfig, seed: u64, episode: u64) -> Parts {
    start_with(house, config.start, seed, episode)
}

/// The start of episode `episode` under seed `seed` from `start`: the draw of
/// [`start_of`] for a configuration starting from `start` (the trainer's starts, for
/// any player of episodes such as [`crate::simulate`]).
pub fn start_with(house: &House, start: StartDistribution, seed: u64, episode: u64) -> Parts {
    start.from_word(house, splitmix64(seed.rotate_left(32) ^ splitmix64(episode)))
}

fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}
