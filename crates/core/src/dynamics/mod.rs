//! How the world changes in one step (SPEC §3, §9): the robot's half of a step, the
//! obstacles' walk (sampled and exact, one implementation each), the sampled step,
//! the exact transitions, and how episodes are seeded.

pub(crate) mod robot;
pub(crate) mod seeding;
pub(crate) mod step;
pub(crate) mod transitions;
pub(crate) mod turns;
pub(crate) mod walk;
pub(crate) mod walks;
