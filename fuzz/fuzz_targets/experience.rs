//! Fuzzes the experience-log reader: any bytes give a log (its bad lines counted) or an
//! error naming the line, never a panic, on houses of every walk: the default house,
//! two walkers with headings, walkers to destinations, and bodies with a pace (SPEC
//! §9-§11). The first byte picks the house and whether the reading is strict.
#![no_main]

use std::sync::OnceLock;

use househelper_core::{House, read_experience};
use libfuzzer_sys::fuzz_target;

/// The houses a log is read against.
fn houses() -> &'static [House] {
    static HOUSES: OnceLock<Vec<House>> = OnceLock::new();
    HOUSES.get_or_init(|| {
        let texts = [
            include_str!("../../crates/core/layouts/default.toml"),
            include_str!("../../crates/core/layouts/two-heading.toml"),
            include_str!("../../crates/core/layouts/people-goal.toml"),
            include_str!("../../crates/core/layouts/body-studio.toml"),
        ];
        texts.iter().map(|t| House::from_toml(t).expect("a shipped house")).collect()
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, log)) = data.split_first() else { return };
    let houses = houses();
    let house = &houses[usize::from(pick & 0x7f) % houses.len()];
    let strict = pick & 0x80 != 0;
    if let Ok(read) = read_experience(house, log, strict) {
        assert!(!strict || read.bad.is_empty(), "a strict read keeps no bad line");
    }
});
