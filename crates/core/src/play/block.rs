//! The statistics of one block of episodes (SPEC §6): how each ended, and their steps.

use serde::{Deserialize, Serialize};

use crate::End;
use crate::Outcome;

/// The statistics of one block of episodes (SPEC §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Block {
    /// Episodes in the block (the configured block size, or fewer for the last one).
    pub episodes: u32,
    /// Episodes ended in success.
    pub success: u32,
    /// Episodes ended in a collision.
    pub collision: u32,
    /// Episodes ended empty-handed.
    pub empty_handed: u32,
    /// Episodes truncated at `max_steps`.
    pub timeout: u32,
    /// Steps of all its episodes.
    pub steps: u64,
}

impl Block {
    /// Counts one episode.
    #[inline]
    pub fn record(&mut self, end: End, steps: u32) {
        self.episodes += 1;
        self.steps += u64::from(steps);
        match end {
            End::Outcome(Outcome::Success) => self.success += 1,
            End::Outcome(Outcome::Collision) => self.collision += 1,
            End::Outcome(Outcome::EmptyHanded) => self.empty_handed += 1,
            End::Timeout => self.timeout += 1,
        }
    }

    /// Adds the counts of `other` (the same block, counted elsewhere).
    pub fn add(&mut self, other: &Block) {
        self.episodes += other.episodes;
        self.success += other.success;
        self.collision += other.collision;
        self.empty_handed += other.empty_handed;
        self.timeout += other.timeout;
        self.steps += other.steps;
    }

    /// Mean episode length.
    pub fn mean_length(&self) -> f64 {
        if self.episodes == 0 { 0.0 } else { self.steps as f64 / f64::from(self.episodes) }
    }

    /// Fraction of episodes that succeeded.
    pub fn success_rate(&self) -> f64 {
        rate(self.success, self.episodes)
    }

    /// Fraction of episodes that collided.
    pub fn collision_rate(&self) -> f64 {
        rate(self.collision, self.episodes)
    }
}

fn rate(n: u32, of: u32) -> f64 {
    if of == 0 { 0.0 } else { f64::from(n) / f64::from(of) }
}
