//! `househelper layout`: check a layout and print it as TOML or as a plan.

use househelper_core::DEFAULT_LAYOUT_TOML;

use crate::args::LayoutArgs;

pub(crate) fn run(args: &LayoutArgs) -> anyhow::Result<()> {
    let house = crate::load_house(args.file.as_deref())?;
    if args.plan {
        print!("{}", house.plan(house.start().as_ref()));
        println!(
            "{}x{} house: {} free cells, {} ball cells, {} states, {} valid starts",
            house.width(),
            house.height(),
            house.free_cells().len(),
            house.ball_cells().len(),
            house.state_count(),
            house.valid_start_count()
        );
        if house.start().is_none() {
            println!("no start situation (episodes start uniformly)");
        }
    } else if args.default {
        print!("{DEFAULT_LAYOUT_TOML}");
    } else {
        print!("{}", house.to_toml());
    }
    Ok(())
}
