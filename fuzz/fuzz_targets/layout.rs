//! Fuzzes the layout parser and checker: any bytes give a house or an error, never a
//! panic, and a house that builds survives its own TOML round trip.
#![no_main]

use househelper_core::House;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(house) = House::from_toml(text) {
        let again = House::from_toml(&house.to_toml()).expect("a house's own TOML reads back");
        assert_eq!(again.layout(), house.layout());
        assert_eq!(again.state_count(), house.state_count());
    }
});
