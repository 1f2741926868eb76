//! The statistics of one block of episodes (SPEC §6): how each ended, and their steps.

use serde::{Deserialize, Serialize};

use crate::{End, Ends};

/// The statistics of one block of episodes (SPEC §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Block {
    /// Episodes in the block (the configured block size, or fewer for the last one).
    pub episodes: u32,
    /// How many ended each way.
    #[serde(flatten)]
    pub ends: Ends<u32>,
    /// Steps of all its episodes.
    pub steps: u64,
}

impl Block {
    /// Counts one episode.
    #[inline]
    pub fn record(&mut self, end: End, steps: u32) {
        self.episodes += 1;
        self.steps += u64::from(steps);
        self.ends.count(end);
    }

    /// Adds the counts of `other` (the same block, counted elsewhere).
    pub fn add(&mut self, other: &Block) {
        self.episodes += other.episodes;
        self.ends = self.ends.plus(&other.ends);
        self.steps += other.steps;
    }

    /// Mean episode length.
    pub fn mean_length(&self) -> f64 {
        if self.episodes == 0 { 0.0 } else { self.steps as f64 / f64::from(self.episodes) }
    }

    /// Fraction of episodes that succeeded.
    pub fn success_rate(&self) -> f64 {
        rate(self.ends.success, self.episodes)
    }

    /// Fraction of episodes that collided.
    pub fn collision_rate(&self) -> f64 {
        rate(self.ends.collision, self.episodes)
    }
}

fn rate(n: u32, of: u32) -> f64 {
    if of == 0 { 0.0 } else { f64::from(n) / f64::from(of) }
}
