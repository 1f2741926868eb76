//! The rules the rows of a policy file must follow, checked in one place as they are
//! read: a file from a crash, a disk fault or another program gets an error naming
//! the table, the run and the row, never a wrong policy or a panic.

use househelper_core::{Cell, Error as CoreError, House, Obstacles, Parts, PhaseRows, Situation, State};

/// One `q_values` row as stored, before it is checked.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QRow {
    pub(crate) robot: [i64; 2],
    /// Each obstacle's `x, y`, in the columns' order: the first `obstacle_count`.
    pub(crate) obstacles: [[i64; 2]; 4],
    /// On a house with headings, each obstacle's heading code (`-1` none, else an action
    /// id), in the same order.
    pub(crate) headings: Option<[i64; 4]>,
    pub(crate) obstacle_count: usize,
    pub(crate) human: [i64; 2],
    pub(crate) holding: i64,
    pub(crate) ball_key: i64,
    pub(crate) ball: [Option<i64>; 2],
    pub(crate) state: i64,
    pub(crate) q: [f64; 4],
}

/// The column names of [`QRow::q`], for messages.
const Q_NAMES: [&str; 4] = ["q_up", "q_down", "q_left", "q_right"];

impl QRow {
    /// Where the row says everything is, for messages: raw values, checked or not.
    pub(crate) fn describe(&self) -> String {
        let [bx, by] = self.ball.map(|v| v.map_or_else(|| "NULL".to_owned(), |v| v.to_string()));
        let obstacles: Vec<String> = self.obstacles[..self.obstacle_count]
            .iter()
            .enumerate()
            .map(|(i, [x, y])| match self.headings {
                Some(h) => format!("({x},{y}) heading {}", h[i]),
                None => format!("({x},{y})"),
            })
            .collect();
        let obstacle = if self.obstacle_count == 1 { "obstacle" } else { "obstacles" };
        format!(
            "robot ({},{}) {obstacle} {} human ({},{}) holding {} ball ({bx},{by})",
            self.robot[0],
            self.robot[1],
            obstacles.join(" "),
            self.human[0],
            self.human[1],
            self.holding
        )
    }
}

/// Checks the columns of one row of table `phases` (the phase of `human` and `ball`):
/// a letter (`actions`) and a 4-byte value (`q_best`) for each state of the phase, `.`
/// exactly where no step starts, each value finite and at most `bound` in size (0
/// where no step starts); returns the phase's rows.
pub(crate) fn check_phase(
    house: &House,
    human: u32,
    ball: u32,
    actions: &[u8],
    values: &[u8],
    bound: f64,
) -> Result<PhaseRows, String> {
    let states = house.states().slice_states();
    if actions.len() != states || values.len() != 4 * states {
        return Err(format!(
            "it has {} letters and {} bytes of values for its {states} states (one letter and 4 bytes a state)",
            actions.len(),
            values.len()
        ));
    }
    let free = house.grid().free_cells().len();
    let mut codes = Vec::with_capacity(states);
    let mut out = Vec::with_capacity(states);
    for (i, (&letter, bytes)) in actions.iter().zip(values.chunks_exact(4)).enumerate() {
        let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human, ball };
        let value = f32::from_le_bytes(bytes.try_into().expect("4 bytes"));
        let code = match letter {
            b'.' => PhaseRows::NO_STEP,
            _ => match crate::write::ACTION_LETTERS.iter().position(|&l| l == letter) {
                Some(a) => a as u8,
                None => return Err(format!("state {i} has the letter `{}`, not one of `udlr.`", char::from(letter))),
            },
        };
        let live = house.situations().is_live(p);
        if live != (code != PhaseRows::NO_STEP) {
            let what = if live { "a step starts from it" } else { "no step starts from it" };
            return Err(format!(
                "state {i} ({}) has the letter `{}` but {what}",
                describe(house, p),
                char::from(letter)
            ));
        }
        if !value.is_finite() || f64::from(value).abs() > bound || (!live && value != 0.0) {
            return Err(format!(
                "state {i} ({}) has the value `{value}`: no value of this policy is beyond {bound:.6} in size, and                  one where no step starts is 0",
                describe(house, p)
            ));
        }
        codes.push(code);
        out.push(value);
    }
    Ok(PhaseRows::from_parts(codes, out).expect("as many values as actions"))
}

/// Where everything is in `p`, for messages.
fn describe(house: &House, p: Parts) -> String {
    let s = house.situations().situation(p);
    let obstacles: Vec<String> = s.obstacles.cells().iter().map(ToString::to_string).collect();
    let ball = s.ball.map_or_else(|| "held".to_owned(), |b| b.to_string());
    format!("robot {} obstacles {} ball {ball}", s.robot, obstacles.join(" "))
}

/// The four values of a row as `f32`, or why one is not a finite `f32`.
fn finite_values(row: &QRow, bound: f64) -> Result<[f32; 4], String> {
    let mut values = [0.0f32; 4];
    for ((slot, v), name) in values.iter_mut().zip(row.q).zip(Q_NAMES) {
        if !v.is_finite() {
            return Err(format!("`{name}` is `{v}`: a Q value must be finite, not NaN or infinite"));
        }
        *slot = v as f32;
        if !slot.is_finite() {
            return Err(format!("`{name}` `{v:e}` is too large for a 32-bit Q value"));
        }
        if v.abs() > bound {
            return Err(format!("`{name}` is `{v}`: no Q value of this run is beyond {bound:.6} in size"));
        }
    }
    Ok(values)
}

/// Checks the `q_values` rows of one run: each must be a situation that can occur
/// before a step (robot, obstacle and human on distinct free cells of the house, an
/// unheld ball on a ball cell apart from the robot and the human), its `state` the
/// dense index of those coordinates, its `ball_key` and `holding` consistent, its four
/// values finite `f32` numbers, and no state twice.
pub(crate) struct QRowCheck<'a> {
    house: &'a House,
    seen: Vec<u64>,
    /// The largest size a Q value of the run can have ([`househelper_core::TrainConfig::value_bound`]).
    bound: f64,
}

impl<'a> QRowCheck<'a> {
    pub(crate) fn new(house: &'a House, bound: f64) -> Self {
        QRowCheck { house, seen: vec![0; house.states().count().div_ceil(64)], bound }
    }

    /// The state and the values of a row, or why the row is wrong.
    ///
    /// The fast path decodes `state` and compares the coordinates with it (two table
    /// lookups a row, so a full default-house read stays fast); only a row that fails
    /// is examined further, to say exactly what is wrong with it.
    pub(crate) fn check(&mut self, row: &QRow) -> Result<(State, [f32; 4]), String> {
        let states = self.house.states().count();
        let state = match u32::try_from(row.state) {
            Ok(s) if (s as usize) < states && self.matches(row, s) => s,
            _ => return Err(self.explain(row)),
        };
        let parts = self.house.states().parts_of(state);
        if !self.house.situations().is_live(parts) {
            return Err(self.explain(row));
        }
        let (word, bit) = (state as usize / 64, state % 64);
        if self.seen[word] >> bit & 1 == 1 {
            return Err(format!("state `{state}` has a second row"));
        }
        self.seen[word] |= 1 << bit;
        Ok((state, finite_values(row, self.bound)?))
    }

    /// Whether the row's coordinates, `holding` and `ball_key` are those of `state`.
    fn matches(&self, row: &QRow, state: State) -> bool {
        let s = self.house.situations().situation(self.house.states().parts_of(state));
        let xy = |c: Cell| [i64::from(c.x), i64::from(c.y)];
        let ball = match s.ball {
            None => row.holding == 1 && row.ball == [None, None] && row.ball_key == -1,
            Some(b) => {
                let [x, y] = xy(b);
                row.holding == 0
                    && row.ball == [Some(x), Some(y)]
                    && row.ball_key == y * i64::from(self.house.grid().width()) + x
            }
        };
        let headings_match = row.headings.is_none_or(|codes| {
            s.obstacles
                .headings()
                .iter()
                .map(|h| h.map_or(-1, |a| i64::from(a.id())))
                .eq(codes[..row.obstacle_count].iter().copied())
        });
        ball && row.robot == xy(s.robot)
            && s.obstacles.cells().iter().map(|&c| xy(c)).eq(row.obstacles[..row.obstacle_count].iter().copied())
            && headings_match
            && row.human == xy(s.human)
    }

    /// What is wrong with a row that failed the fast path.
    fn explain(&self, row: &QRow) -> String {
        let situation = match self.situation(row) {
            Ok(s) => s,
            Err(reason) => return reason,
        };
        if let Err(e) = self.house.situations().check_live(&situation) {
            return format!("{e}: no step starts from this situation");
        }
        let states = self.house.states().count();
        if !(0..states as i64).contains(&row.state) {
            return format!("`state` `{}` is outside the house (its states are 0..{states})", row.state);
        }
        match self.house.situations().encode(&situation) {
            Ok(state) => format!("`state` is `{}` but its coordinates are state `{state}`", row.state),
            Err(e) => e.to_string(),
        }
    }

    fn situation(&self, row: &QRow) -> Result<Situation, String> {
        let width = i64::from(self.house.grid().width());
        let ball = match (row.holding, row.ball) {
            (1, [None, None]) if row.ball_key == -1 => None,
            (1, [None, None]) => return Err(format!("`ball_key` is `{}` for a held ball, not `-1`", row.ball_key)),
            (1, _) => return Err("`holding` is 1 but `ball_x`/`ball_y` are not NULL".to_owned()),
            (0, [Some(x), Some(y)]) => {
                let cell = self.cell("ball", [x, y])?;
                let key = y * width + x;
                if row.ball_key != key {
                    return Err(format!("`ball_key` is `{}`, not `ball_y * {width} + ball_x` = `{key}`", row.ball_key));
                }
                Some(cell)
            }
            (0, _) => return Err("`holding` is 0 but `ball_x`/`ball_y` are NULL".to_owned()),
            (h, _) => return Err(format!("`holding` is `{h}`, not 0 or 1")),
        };
        Ok(Situation {
            robot: self.cell("robot", row.robot)?,
            obstacles: self.obstacles(row)?,
            human: self.cell("human", row.human)?,
            ball,
        })
    }

    /// The row's obstacles: as many as the house has, on distinct cells, in reading
    /// order.
    fn obstacles(&self, row: &QRow) -> Result<Obstacles, String> {
        let cells = row.obstacles[..row.obstacle_count]
            .iter()
            .map(|&xy| self.cell("obstacle", xy))
            .collect::<Result<Vec<Cell>, String>>()?;
        let mut headings = Vec::with_capacity(cells.len());
        for &code in row.headings.iter().flat_map(|h| &h[..row.obstacle_count]) {
            let heading = match code {
                -1 => None,
                0..=3 => househelper_core::Action::from_id(code as u8),
                _ => {
                    return Err(format!(
                        "an obstacle's heading is `{code}`, not -1 (none) or an action id (0 up, 1 down, 2 left, 3 right)"
                    ));
                }
            };
            headings.push(heading);
        }
        if headings.is_empty() {
            headings = vec![None; cells.len()];
        }
        let sorted = Obstacles::with_headings(&cells, &headings).ok_or("a row needs one to four obstacles")?;
        if sorted.cells() != cells.as_slice() {
            return Err("the obstacles' columns are not in reading order (by y, then x)".to_owned());
        }
        Ok(sorted)
    }

    fn cell(&self, what: &str, [x, y]: [i64; 2]) -> Result<Cell, String> {
        let (width, height) = (self.house.grid().width(), self.house.grid().height());
        match (u32::try_from(x), u32::try_from(y)) {
            (Ok(cx), Ok(cy)) if cx < width && cy < height => Ok(Cell::new(cx, cy)),
            _ => Err(CoreError::CellOutside { what: what.to_owned(), x, y, width, height }.to_string()),
        }
    }
}

/// The numbers of one `runs` row that must be counts, rates or durations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunNumbers {
    pub(crate) episodes: i64,
    pub(crate) steps: i64,
    pub(crate) wall_seconds: f64,
    pub(crate) visited_states: i64,
    pub(crate) eval_episodes: i64,
    /// `eval_success`, `eval_collision`, `eval_empty_handed`, `eval_timeout`.
    pub(crate) eval_rates: [f64; 4],
    pub(crate) eval_mean_steps: f64,
}

/// Checks a `runs` row's numbers: counts at least 0 (visited states at most the
/// house's states), rates in [0, 1] adding up to 1 (or all 0 in a part of a training
/// that played no evaluation episode), durations finite and at least 0.
pub(crate) fn check_run_numbers(n: &RunNumbers, states: usize, part: bool) -> Result<(), String> {
    for (name, v) in [
        ("episodes", n.episodes),
        ("steps", n.steps),
        ("visited_states", n.visited_states),
        ("eval_episodes", n.eval_episodes),
    ] {
        if v < 0 {
            return Err(format!("`{name}` is `{v}`, below 0"));
        }
    }
    if n.visited_states as u64 > states as u64 {
        return Err(format!("`visited_states` is `{}`, more than the house's {states} states", n.visited_states));
    }
    for (name, v) in [("wall_seconds", n.wall_seconds), ("eval_mean_steps", n.eval_mean_steps)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("`{name}` is `{v}`, not a finite number of at least 0"));
        }
    }
    let names = ["eval_success", "eval_collision", "eval_empty_handed", "eval_timeout"];
    for (name, v) in names.into_iter().zip(n.eval_rates) {
        if !(0.0..=1.0).contains(&v) {
            return Err(format!("`{name}` is `{v}`, not a rate in [0, 1]"));
        }
    }
    // A part of a training may have drawn evaluation episodes and played none (none
    // had its humans): its rates are then all 0.
    let sum: f64 = n.eval_rates.iter().sum();
    if n.eval_episodes > 0 && (sum - 1.0).abs() > 1e-6 && !(part && sum == 0.0) {
        return Err(format!("the evaluation rates add up to `{sum}`, not 1"));
    }
    Ok(())
}

/// One `blocks` row as stored.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockRow {
    pub(crate) block: i64,
    /// `episodes, success, collision, empty_handed, timeout`.
    pub(crate) counts: [i64; 5],
    pub(crate) steps: i64,
}

/// Checks a `blocks` row, the `index`-th of its run: numbered from 0 without gaps,
/// counts that fit a `u32` and add up (`success + collision + empty_handed + timeout
/// = episodes`), steps at least 0.
pub(crate) fn check_block(row: &BlockRow, index: usize) -> Result<househelper_core::Block, String> {
    if row.block != index as i64 {
        return Err(format!("block number `{}` where `{index}` was expected", row.block));
    }
    let names = ["episodes", "success", "collision", "empty_handed", "timeout"];
    let mut counts = [0u32; 5];
    for ((slot, v), name) in counts.iter_mut().zip(row.counts).zip(names) {
        *slot = u32::try_from(v).map_err(|_| format!("`{name}` is `{v}`, not a count"))?;
    }
    let [episodes, success, collision, empty_handed, timeout] = counts;
    let ends = u64::from(success) + u64::from(collision) + u64::from(empty_handed) + u64::from(timeout);
    if ends != u64::from(episodes) {
        return Err(format!("success + collision + empty_handed + timeout = {ends}, not `episodes` = {episodes}"));
    }
    let steps = u64::try_from(row.steps).map_err(|_| format!("`steps` is `{}`, below 0", row.steps))?;
    Ok(househelper_core::Block {
        episodes,
        ends: househelper_core::Ends { success, collision, empty_handed, timeout },
        steps,
    })
}

/// Checks which runs are marked default: exactly one, and the one `meta.default_run`
/// names when it is there.
pub(crate) fn check_default(marked: &[u32], meta_default: Option<&str>) -> Result<(), String> {
    match marked {
        [] => return Err("no run is marked `is_default`: the file has no default policy".to_owned()),
        [_] => {}
        many => {
            let ids: Vec<String> = many.iter().map(u32::to_string).collect();
            return Err(format!("runs {} are all marked `is_default`; exactly one must be", ids.join(", ")));
        }
    }
    if let Some(text) = meta_default
        && text != marked[0].to_string()
    {
        return Err(format!("`meta.default_run` is `{text}` but run {} is marked `is_default`", marked[0]));
    }
    Ok(())
}
