//! `househelper render`: the house as a plan with a situation, or a policy file's
//! greedy policy as a map (`--policy-map`), as a picture or text.

use std::io::IsTerminal as _;

use anyhow::{Context as _, bail};
use househelper_core::{Cell, House, Obstacles, Situation, check_memory, policy_bytes};
use househelper_render::{
    Format, Paths, PolicyMap, Scene, Underlay, situation_text, write_policy_map, write_scene_over,
};
use househelper_store::PolicyFile;

use crate::args::RenderArgs;
use crate::parse::BallAt;

pub(crate) fn run(args: &RenderArgs) -> anyhow::Result<()> {
    if args.policy_map {
        return policy_map(args);
    }
    if let Some(out) = &args.out {
        Format::of_path(out, &[Format::Png, Format::Svg])?;
    }
    let house = crate::load_house(args.layout.as_deref())?;
    let underlay = if args.underlay { Some(underlay_of(&house, args.layout.as_deref())?) } else { None };
    let situation = situation_of(&house, args)?;
    match &args.out {
        Some(out) => {
            let scene = Scene { situation, paths: Paths::default(), caption: None };
            write_scene_over(out, &house, &scene, args.cell_px, underlay.as_ref())?;
            println!("wrote {}", out.display());
        }
        None => print!("{}", situation_text(&house, &situation, std::io::stdout().is_terminal())),
    }
    Ok(())
}

/// The occupancy map a house was imported from, placed by its `[map]` table.
fn underlay_of(house: &House, layout: Option<&std::path::Path>) -> anyhow::Result<Underlay> {
    let name = layout.map_or_else(String::new, |p| p.display().to_string());
    let Some(spec) = &house.layout().map else {
        bail!(
            "layout `{name}` has no [map] table: --underlay draws the map a house was imported from (`househelper layout --from-map MAP.yaml`)"
        )
    };
    let Some(source) = &spec.source else {
        bail!(
            "layout `{name}`'s [map] table has no `source`: add `source = \"MAP.yaml\"`, the map_server YAML it came from"
        )
    };
    let yaml = househelper_map::source_path(layout, source);
    let file = househelper_map::MapFile::read(&yaml).context("cannot draw the map under the house (--underlay)")?;
    let occupancy =
        househelper_map::Occupancy::read(&file).context("cannot draw the map under the house (--underlay)")?;
    Ok(Underlay::new(occupancy, spec))
}

/// `render POLICY --policy-map`: the greedy action of a run in every robot cell.
fn policy_map(args: &RenderArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.out {
        Format::of_path(out, &[Format::Png, Format::Svg, Format::Txt])?;
    }
    let path = args.policy.as_deref().expect("clap requires a policy file with --policy-map");
    let file = PolicyFile::open(path).with_context(|| format!("cannot draw the policy map of `{}`", path.display()))?;
    let house = file.house().clone();
    let run = file.run(args.run)?;
    check_memory("the policy's Q table", policy_bytes(&house), &house, crate::memory_limit(args.max_memory))?;
    let q = file.q_table(run.run_id)?;
    let (obstacles, human, ball) = others_of(&house, args)?;
    // The table is over the index of the house's policy (a goal house's: headings, no
    // destination, SPEC §10); the house itself is drawn.
    let map = PolicyMap::new(file.index_house(), &q, obstacles, human, ball).with_context(|| {
        format!("cannot draw the policy map of `{}` with these --obstacle, --human and --ball", path.display())
    })?;
    let name = format!("run {}", run.run_id);
    match &args.out {
        Some(out) => {
            write_policy_map(out, &house, &map, &name, args.cell_px)?;
            println!("wrote {}", out.display());
        }
        None => print!("{}", map.text(&house)),
    }
    Ok(())
}

/// The others of a policy map (obstacles, human, ball) from the flags; each one
/// missing is taken from the layout's start, if it has one.
fn others_of(house: &House, args: &RenderArgs) -> anyhow::Result<(Obstacles, Cell, Option<Cell>)> {
    let flags = Flags::new(
        house,
        args,
        [
            ("--obstacle", args.obstacle.is_empty()),
            ("--human", args.human.is_none()),
            ("--ball or --held", args.ball.is_none() && !args.held),
        ],
    )?;
    Ok((flags.obstacles()?, flags.cell("human", args.human, flags.start.human)?, flags.ball()?))
}

/// The situation of the flags, each object defaulting to the layout's start, checked
/// by the core: on the grid, off furniture, apart.
fn situation_of(house: &House, args: &RenderArgs) -> anyhow::Result<Situation> {
    let flags = Flags::new(
        house,
        args,
        [
            ("--robot", args.robot.is_none()),
            ("--obstacle", args.obstacle.is_empty()),
            ("--human", args.human.is_none()),
            ("--ball", args.ball.is_none() && !args.held),
        ],
    )?;
    let obstacles = flags.obstacles()?;
    let situation = Situation {
        robot: flags.cell("robot", args.robot, flags.start.robot)?,
        obstacles,
        human: flags.cell("human", args.human, flags.start.human)?,
        ball: flags.ball()?,
    };
    house.situations().check_live(&situation).context("cannot draw this situation")?;
    Ok(situation)
}

/// The objects of `render`'s flags, each one the flags leave out taken from the
/// layout's start.
struct Flags<'a> {
    house: &'a House,
    args: &'a RenderArgs,
    /// The layout's start; with no start and no flag missing, a placeholder whose every
    /// object the flags replace.
    start: Situation,
}

impl<'a> Flags<'a> {
    /// The flags of `args` in `house`; refused, naming the `missing` flags (each with
    /// whether it is absent), when some are absent and the layout has no start.
    fn new<const N: usize>(house: &'a House, args: &'a RenderArgs, missing: [(&str, bool); N]) -> anyhow::Result<Self> {
        let missing: Vec<&str> = missing.into_iter().filter_map(|(flag, absent)| absent.then_some(flag)).collect();
        let Some(start) = house.start().or_else(|| {
            missing.is_empty().then_some(Situation {
                robot: Cell::new(0, 0),
                obstacles: Obstacles::one(Cell::new(0, 0)),
                human: Cell::new(0, 0),
                ball: None,
            })
        }) else {
            bail!("the layout has no [start] table to take positions from: give {}", missing.join(", "));
        };
        Ok(Flags { house, args, start })
    }

    /// The cell `xy` of object `what`, `default` when it is not given.
    fn cell(&self, what: &str, xy: Option<(i64, i64)>, default: Cell) -> anyhow::Result<Cell> {
        xy.map_or(Ok(default), |xy| cell_of(self.house, what, xy))
    }

    /// The obstacles of `--obstacle`, else the start's.
    fn obstacles(&self) -> anyhow::Result<Obstacles> {
        if self.args.obstacle.is_empty() {
            Ok(self.start.obstacles)
        } else {
            obstacles_of(self.house, &self.args.obstacle)
        }
    }

    /// The ball of `--ball` or `--held`, else the start's.
    fn ball(&self) -> anyhow::Result<Option<Cell>> {
        Ok(match self.args.ball {
            None if self.args.held => None,
            None => self.start.ball,
            Some(BallAt::Held) => None,
            Some(BallAt::Cell(x, y)) => Some(cell_of(self.house, "ball", (x, y))?),
        })
    }
}

/// The obstacles of `--obstacle`, once for each of the house's obstacles.
fn obstacles_of(house: &House, given: &[(i64, i64)]) -> anyhow::Result<Obstacles> {
    let cells = given.iter().map(|&xy| cell_of(house, "obstacle", xy)).collect::<anyhow::Result<Vec<_>>>()?;
    if cells.len() != house.obstacle_count() as usize {
        bail!(
            "give --obstacle once for each of the house's {} obstacle(s), not {} time(s)",
            house.obstacle_count(),
            cells.len()
        );
    }
    Obstacles::new(&cells).context("at most 4 obstacles")
}

/// A cell of the house from coordinates as typed; outside the grid is an error.
pub(crate) fn cell_of(house: &House, what: &str, (x, y): (i64, i64)) -> anyhow::Result<Cell> {
    let inside = |v: i64, side: u32| (0..i64::from(side)).contains(&v);
    if inside(x, house.grid().width()) && inside(y, house.grid().height()) {
        return Ok(Cell::new(x as u32, y as u32));
    }
    Err(househelper_core::Error::CellOutside {
        what: what.to_owned(),
        x,
        y,
        width: house.grid().width(),
        height: house.grid().height(),
    })
    .context("cannot draw this situation")
}
