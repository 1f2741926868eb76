//! The one error type of the store: what can go wrong reading or writing a policy file
//! or an experience log.

use std::path::PathBuf;

/// What went wrong with a policy file or an experience log.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read, written or renamed.
    #[error("{what} `{path}`: {source}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file does not exist.
    #[error("policy file `{0}` does not exist")]
    Missing(PathBuf),
    /// The file is not a househelper policy file.
    #[error("`{path}` is not a househelper policy file: {reason}")]
    NotAPolicy {
        /// The file.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// A policy file of a schema version this build cannot read.
    #[error("policy file `{path}` has schema version {found}; this househelper reads versions 5 to {supported}{hint}")]
    SchemaVersion {
        /// The file.
        path: PathBuf,
        /// Its version.
        found: String,
        /// The newest version this build reads (from 5 on).
        supported: u32,
        /// Advice.
        hint: &'static str,
    },
    /// A part of a training (`train --humans`) where a whole policy file is needed.
    #[error(
        "`{path}` is a part of a training (humans {humans}), not a whole policy file: merge it with the other parts first (`househelper merge PART... --out FILE`)"
    )]
    Part {
        /// The file.
        path: PathBuf,
        /// Its humans.
        humans: String,
    },
    /// Parts that do not make one training, or one whole.
    #[error("cannot merge: {0}")]
    Merge(String),
    /// A policy file could not be written at this path (checked before training).
    #[error("{0}")]
    Output(String),
    /// The output exists and replacing it was not allowed.
    #[error("`{0}` already exists; pass --force to replace it")]
    Exists(PathBuf),
    /// A run id the file does not have.
    #[error("policy file has no run {id}; its runs are {known}")]
    UnknownRun {
        /// The id asked for.
        id: i64,
        /// The ids it has.
        known: String,
    },
    /// The file's content breaks the schema's rules.
    #[error("policy file `{path}` is damaged: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The layout stored in the file is not a valid house.
    #[error("policy file `{path}` holds an invalid layout: {source}")]
    Layout {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: househelper_core::Error,
    },
    /// A whole Q table asked of a policy planned on demand, which holds slices.
    #[error(
        "`{path}` is a policy planned on demand (its law and the (human, ball) slices planned so far): it has no \
         whole table, so {what} cannot be read; its slices are planned when needed (`househelper plan` adds them \
         to the file)"
    )]
    OnDemand {
        /// The file.
        path: PathBuf,
        /// What was asked for.
        what: String,
    },
    /// Slices asked of a whole-table policy.
    #[error("`{0}` is a whole-table policy, not one planned on demand: it has no slices to plan")]
    NotOnDemand(PathBuf),
    /// A slice cache that cannot hold one slice.
    #[error("cannot plan the slices of `{path}`: {cause}")]
    Cache {
        /// The file.
        path: PathBuf,
        /// The cause (in the message, not a source of its own: said once).
        cause: househelper_core::Error,
    },
    /// SQLite failed.
    #[error("sqlite error on `{path}`: {source}")]
    Sqlite {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: rusqlite::Error,
    },
}
