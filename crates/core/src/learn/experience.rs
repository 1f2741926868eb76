//! The experience log (what a ceiling camera sees, one JSON line a frame): its lines
//! ([`frame_line`]), the episodes that fill one ([`simulate`]), and its reading, which
//! checks every line against the rules ([`read_experience`]).
//!
//! A line is `{"episode": N, "step": T, "robot": [x, y], "obstacles": [[x, y], ...],
//! "human": [x, y], "ball": [x, y] | null}` (`null`: the robot holds the ball), cells as
//! SPEC §1. Frame `t` of an episode is the situation its step `t` ended in, the terminal
//! one included; frame 0 is the start.
//!
//! What [`read_experience`] refuses, each on its own line (a *bad line*):
//! - a line that is not a frame: not UTF-8, not JSON, not an object with exactly those
//!   six keys and types, or longer than [`MAX_LINE`] bytes;
//! - a frame the house cannot hold: a cell outside the grid or on furniture (a ball on
//!   furniture that no free cell touches), another number of obstacles than the house
//!   has, two obstacles on one cell;
//! - a frame no episode shows: a step 0 that is not a valid start (SPEC §2, §9); later,
//!   an obstacle or the ball on the human's cell, or an unheld ball on the robot's cell
//!   when the robot is not on an obstacle's (it grasps a ball within one cell, unless it
//!   walked into an obstacle first);
//! - a frame out of order. Episode numbers never go back (they may skip). An episode's
//!   first frame is its step 0, and each later frame's step is the previous one's plus
//!   one; a step at or below the previous frame's of its episode is bad, as is any
//!   frame after a terminal one (the robot on the human's cell or an obstacle's);
//! - a frame that no step explains from the one before: [`crate::explain_step`]'s
//!   reasons (the human moved, the robot or an obstacle jumped, ...), and the robot
//!   standing still where no move bumps, or holding the ball after a step when SPEC §3
//!   says it does not grasp it, or not holding it when it does. The reason is given on
//!   the later line.
//!
//! A file whose first line that is not empty is not text (it holds a NUL byte, or is
//! not UTF-8: a binary file such as a SQLite policy file) is not an experience log at
//! all: [`Error::NotExperienceLog`], strict or not, rather than one bad line a line.
//!
//! A frame holds cells only. On a house whose obstacles walk as SPEC §10 lets them, a
//! frame's [`Parts`] hold every heading none (and with the goal walk every destination
//! 0): the model learner reads the headings from consecutive frames
//! ([`crate::seen_headings`]), never from one.
//!
//! A bad line breaks its episode: the next good frame starts a new segment and is not
//! checked against the frames before the bad line, except that its episode must not go
//! back, its step must be above the last good step of its episode, and no frame may
//! follow a terminal one. Empty lines are ignored, and do not break anything.

use std::fmt::{self, Write as _};
use std::io::BufRead;
use std::ops::Range;

use serde::{Deserialize, Deserializer};

use crate::Cell;
use crate::StartDistribution;
use crate::explain_step;
use crate::{Controller, Player};
use crate::{Error, Result};
use crate::{House, Obstacles, Parts, Situation};
use crate::{episode_rng, start_with};

/// The longest line read, in bytes (a frame of four obstacles takes about 150); a
/// longer one is a bad line, skipped without being held in memory.
pub const MAX_LINE: usize = 1 << 16;

/// One good frame of an experience log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// Its line number, from 1 (0 when it did not come from a file).
    pub line: usize,
    /// The episode's number.
    pub episode: u64,
    /// The step it ended (0: the start).
    pub step: u32,
    /// The situation.
    pub parts: Parts,
}

/// A line of an experience log that breaks its rules, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadLine {
    /// Its number, from 1.
    pub line: usize,
    /// What is wrong with it.
    pub reason: String,
}

impl fmt::Display for BadLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.reason)
    }
}

/// An experience log as read: its good frames in segments, and its bad lines.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ExperienceLog {
    /// Runs of consecutive good frames of one episode, steps `t, t + 1, ...`, in the
    /// order of the log: each pair of neighbours in a segment is a step observed.
    pub segments: Vec<Vec<Frame>>,
    /// The bad lines, in order.
    pub bad: Vec<BadLine>,
    /// Lines read, empty ones included.
    pub lines: usize,
}

impl ExperienceLog {
    /// The good frames, in all segments.
    pub fn frame_count(&self) -> usize {
        self.segments.iter().map(Vec::len).sum()
    }
}

/// The line of one frame (without its newline): keys in the order of the format,
/// obstacles in reading order (by `y`, then `x`).
pub fn frame_line(house: &House, episode: u64, step: u32, p: Parts) -> String {
    let s = house.situations().situation(p);
    let mut out = String::with_capacity(96);
    // Writing to a String cannot fail.
    let _ = write!(
        out,
        "{{\"episode\": {episode}, \"step\": {step}, \"robot\": [{}, {}], \"obstacles\": [",
        s.robot.x, s.robot.y
    );
    for (i, c) in s.obstacles.cells().iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        let _ = write!(out, "{sep}[{}, {}]", c.x, c.y);
    }
    let _ = write!(out, "], \"human\": [{}, {}], \"ball\": ", s.human.x, s.human.y);
    match s.ball {
        Some(b) => {
            let _ = write!(out, "[{}, {}]}}", b.x, b.y);
        }
        None => out.push_str("null}"),
    }
    out
}

/// Plays the episodes numbered `episodes`, one after another, and shows each of their
/// frames: `frame(e, t, p)` for step `t` of episode `e` (step 0 its start). Episode `e`
/// starts where the trainer's episode `e` of a run seeded `seed` starts
/// ([`crate::start_with`]) and draws from the trainer's generator
/// ([`crate::episode_rng`]`(seed, e)`), played by `controller` for at most `max_steps`
/// steps ([`House::play_frames`]): an episode is the same whatever is played around it.
pub fn simulate(
    house: &House,
    controller: &Controller<'_>,
    start: StartDistribution,
    max_steps: u32,
    seed: u64,
    episodes: Range<u64>,
    frame: &mut dyn FnMut(u64, u32, Parts),
) {
    for e in episodes {
        simulate_episode(house, controller, start, max_steps, seed, e, &mut |t, p| frame(e, t, p));
    }
}

/// Episode `e` of [`simulate`]: shows its frames as `frame(t, p)` and returns how it
/// ended (the model learner's experience is played by this too).
pub fn simulate_episode(
    house: &House,
    controller: &Controller<'_>,
    start: StartDistribution,
    max_steps: u32,
    seed: u64,
    e: u64,
    frame: &mut dyn FnMut(u32, Parts),
) -> crate::Episode {
    let first = start_with(house, start, seed, e);
    let mut rng = episode_rng(seed, e);
    let mut player = Player::new(house, controller, first, max_steps);
    house.play_frames(first, max_steps, &mut rng, &mut player, frame)
}

/// Reads an experience log of `house` line by line and checks it (the rules are in
/// this module's documentation). Without `strict`, bad lines are collected in
/// [`ExperienceLog::bad`] and skipped; with it, the first one is an
/// [`Error::Experience`] naming its line and what is wrong. A failing reader is an
/// [`Error::ExperienceRead`].
pub fn read_experience(house: &House, mut reader: impl BufRead, strict: bool) -> Result<ExperienceLog> {
    let mut log = ExperienceLog::default();
    let mut checker = Checker { house, last: None, broken: false };
    let mut buf = Vec::new();
    // Whether a line that is not empty has been read (and was text).
    let mut seen_text = false;
    loop {
        buf.clear();
        let failed =
            |lines: usize| move |e: std::io::Error| Error::ExperienceRead { line: lines, reason: e.to_string() };
        let read = std::io::Read::take(&mut reader, MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut buf)
            .map_err(failed(log.lines))?;
        if read == 0 {
            break;
        }
        log.lines += 1;
        let line = log.lines;
        if !seen_text && !buf.iter().all(u8::is_ascii_whitespace) {
            if let Some(reason) = not_text(&buf) {
                return Err(Error::NotExperienceLog { reason });
            }
            seen_text = true;
        }
        let checked = if buf.len() > MAX_LINE && buf.last() != Some(&b'\n') {
            skip_line(&mut reader).map_err(failed(line))?;
            checker.broken = true;
            Err(format!("the line is longer than {MAX_LINE} bytes: not a frame"))
        } else {
            checker.check(&buf)
        };
        match checked {
            Ok(None) => {}
            Ok(Some(Checked { episode, step, parts, continues })) => {
                let frame = Frame { line, episode, step, parts };
                match log.segments.last_mut() {
                    Some(segment) if continues => segment.push(frame),
                    _ => log.segments.push(vec![frame]),
                }
            }
            Err(reason) if strict => return Err(Error::Experience { line, reason }),
            Err(reason) => log.bad.push(BadLine { line, reason }),
        }
    }
    Ok(log)
}

/// The SQLite file header: the first 16 bytes of every SQLite database (a policy file).
const SQLITE_HEADER: &[u8] = b"SQLite format 3\0";

/// Why `bytes`, a file's first line that is not empty (at most [`MAX_LINE`] + 1 bytes
/// of it), is not text: `None` when it is (UTF-8 without a NUL byte; a character cut
/// at the end of a longer line's first bytes counts as text).
fn not_text(bytes: &[u8]) -> Option<String> {
    let cut = bytes.len() > MAX_LINE;
    if bytes.starts_with(SQLITE_HEADER) {
        return Some("it is a SQLite database (a policy file?), not JSON lines".to_owned());
    }
    if bytes.contains(&0) {
        return Some("its first line holds a NUL byte: a binary file, not JSON lines".to_owned());
    }
    match std::str::from_utf8(bytes) {
        Err(e) if e.error_len().is_some() || !cut => Some(format!(
            "its first line is not UTF-8 text (byte {}): a binary file, not JSON lines",
            e.valid_up_to() + 1
        )),
        _ => None,
    }
}

/// Consumes the rest of a line, up to and with its newline, a buffer at a time.
fn skip_line(reader: &mut impl BufRead) -> std::io::Result<()> {
    loop {
        let buf = reader.fill_buf()?;
        if buf.is_empty() {
            return Ok(());
        }
        if let Some(i) = buf.iter().position(|&b| b == b'\n') {
            reader.consume(i + 1);
            return Ok(());
        }
        let n = buf.len();
        reader.consume(n);
    }
}

/// A line as JSON gives it: exactly these keys, `ball` required (`null` when held).
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a frame: an object with the keys episode, step, robot, obstacles, human and ball"
)]
struct RawFrame {
    episode: u64,
    step: u32,
    robot: Vec<i64>,
    obstacles: Vec<Vec<i64>>,
    human: Vec<i64>,
    #[serde(deserialize_with = "required")]
    ball: Option<Vec<i64>>,
}

/// An `Option` that must be given (as `null` or a value): serde's derive would take a
/// missing key for `None`.
fn required<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<Vec<i64>>, D::Error> {
    Option::deserialize(d)
}

/// The last good frame.
struct Last {
    episode: u64,
    step: u32,
    parts: Parts,
    /// How it ended its episode, if it did.
    end: Option<&'static str>,
}

/// A good frame, and whether it continues the segment of the frame before.
struct Checked {
    episode: u64,
    step: u32,
    parts: Parts,
    continues: bool,
}

/// The reading's state: the last good frame, and whether a bad line came after it.
struct Checker<'h> {
    house: &'h House,
    last: Option<Last>,
    broken: bool,
}

impl Checker<'_> {
    /// One line: `None` when it is empty, else the good frame or what is wrong.
    fn check(&mut self, bytes: &[u8]) -> std::result::Result<Option<Checked>, String> {
        let checked = match std::str::from_utf8(bytes) {
            Ok(text) if text.trim().is_empty() => return Ok(None),
            Ok(text) => self.frame(text.trim()),
            Err(_) => Err("the line is not UTF-8 text: not a frame".to_owned()),
        };
        match &checked {
            Ok(c) => {
                let end = end_of(self.house, c.parts);
                self.last = Some(Last { episode: c.episode, step: c.step, parts: c.parts, end });
                self.broken = false;
            }
            Err(_) => self.broken = true,
        }
        checked.map(Some)
    }

    fn frame(&self, text: &str) -> std::result::Result<Checked, String> {
        // serde would also read a struct from an array of its fields.
        if !text.starts_with('{') {
            return Err("not a frame: a frame is a JSON object, `{\"episode\": ...}`".to_owned());
        }
        let raw: RawFrame = serde_json::from_str(text).map_err(|e| json_reason(&e))?;
        let (episode, step) = (raw.episode, raw.step);
        let parts = self.parts_of(&raw)?;
        let continues = self.order(episode, step)?;
        let s = self.house.situations().situation(parts);
        if step == 0 {
            check_start(self.house, &s, parts).map_err(|e| format!("step 0 is not a valid start: {e}"))?;
        } else {
            check_seen(&s)?;
        }
        if continues {
            let last = self.last.as_ref().expect("a frame to continue");
            check_step(self.house, last.parts, parts).map_err(|reason| {
                format!("no step leads from step {} to step {step} of episode {episode}: {reason}", last.step)
            })?;
        }
        Ok(Checked { episode, step, parts, continues })
    }

    /// The frame's cells as the house's indices, each checked.
    fn parts_of(&self, raw: &RawFrame) -> std::result::Result<Parts, String> {
        let house = self.house;
        let cell = |what: &str, xy: &[i64]| match *xy {
            [x, y] => house.grid().cell_at(what, x, y).map_err(|e| e.to_string()),
            _ => Err(format!("not a frame: {what}: a cell is two integers `[x, y]`, not {} numbers", xy.len())),
        };
        let k = house.obstacle_count();
        if raw.obstacles.len() != k as usize {
            return Err(Error::ObstacleNumber { given: raw.obstacles.len(), house: k }.to_string());
        }
        let robot = cell("robot", &raw.robot)?;
        let cells = raw.obstacles.iter().map(|xy| cell("obstacle", xy)).collect::<std::result::Result<Vec<_>, _>>()?;
        let s = Situation {
            robot,
            obstacles: Obstacles::new(&cells).expect("one to four obstacles, as the house"),
            human: cell("human", &raw.human)?,
            ball: raw.ball.as_deref().map(|xy| cell("ball", xy)).transpose()?,
        };
        // A log's frames hold cells only: every heading none (the model learner reads
        // them from consecutive frames: `observe_segments`), and with the goal walk every
        // destination 0 (no camera sees one).
        house.situations().parts_with(&s, None).map_err(|e| e.to_string())
    }

    /// Whether a frame of `episode` at `step` may come now, and whether it continues
    /// the last good frame's segment.
    fn order(&self, episode: u64, step: u32) -> std::result::Result<bool, String> {
        let first = || {
            if self.broken || step == 0 {
                Ok(false)
            } else {
                Err(format!("episode {episode} starts at step {step}: the first frame of an episode is its step 0"))
            }
        };
        let Some(last) = &self.last else { return first() };
        if episode < last.episode {
            return Err(format!(
                "episode {episode} comes after episode {}: episode numbers must not go back",
                last.episode
            ));
        }
        if episode > last.episode {
            return first();
        }
        if let Some(end) = last.end {
            return Err(format!("a frame after the end of episode {episode}: at its step {} {end}", last.step));
        }
        if step <= last.step {
            return Err(format!(
                "step {step} of episode {episode} comes after its step {}: steps go up by one",
                last.step
            ));
        }
        if !self.broken && step != last.step + 1 {
            return Err(format!(
                "step {step} of episode {episode} comes right after its step {}: step {} is missing",
                last.step,
                last.step + 1
            ));
        }
        Ok(!self.broken)
    }
}

/// A JSON error without serde_json's position, which counts lines of the one line.
fn json_reason(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let message = match text.rsplit_once(" at line ") {
        Some((message, _)) if e.line() > 0 => message,
        _ => &text,
    };
    format!("not a frame: {message} (column {})", e.column())
}

/// How a frame ends its episode, if it does: the robot on the human's cell or on an
/// obstacle's.
fn end_of(house: &House, p: Parts) -> Option<&'static str> {
    if p.robot == p.human {
        Some("the robot reached the human")
    } else if house.bodies().set_has(p.obstacle, p.robot) {
        Some("the robot and an obstacle collided")
    } else {
        None
    }
}

/// A valid start (SPEC §2, §9): robot, human and obstacles apart, the ball not held
/// and on none of their cells.
fn check_start(house: &House, s: &Situation, p: Parts) -> Result<()> {
    house.situations().check_live(s)?;
    let Some(ball) = s.ball else { return Err(Error::StartHeld) };
    if s.obstacles.contains(ball) {
        return Err(Error::Overlap { first: "ball", second: "obstacle", cell: ball });
    }
    debug_assert!(house.starts().is_valid_start(p));
    Ok(())
}

/// What no frame after a start shows: an obstacle or the ball on the human's cell, or
/// an unheld ball on the robot's cell unless the robot walked into an obstacle there.
fn check_seen(s: &Situation) -> std::result::Result<(), String> {
    let overlap = |first, second, cell: Cell, why: &str| {
        let e = Error::Overlap { first, second, cell };
        Err(format!("{e}, which no episode shows: {why}"))
    };
    if s.obstacles.contains(s.human) {
        return overlap("obstacle", "human", s.human, "an obstacle never enters the human's cell");
    }
    match s.ball {
        Some(ball) if ball == s.human => {
            overlap("ball", "human", ball, "no start puts the ball there and the ball only moves once held")
        }
        Some(ball) if ball == s.robot && !s.obstacles.contains(ball) => overlap(
            "ball",
            "robot",
            ball,
            "the robot grasps a ball within one cell of it, unless it walked into an obstacle",
        ),
        _ => Ok(()),
    }
}

/// Whether one step leads from `before` to `after`: [`explain_step`], then what it
/// leaves to the robot's phase (SPEC §3 steps 1 and 3): the robot stays put only by
/// bumping, and holds the ball afterwards exactly when it held it or now grasps it.
fn check_step(house: &House, before: Parts, after: Parts) -> std::result::Result<(), String> {
    explain_step(house, before, after).map_err(|e| e.0)?;
    let cells = house.grid().free_cells();
    let to = cells[after.robot as usize];
    if !house.grid.robot_moves(before.robot).contains(&(after.robot as u16)) {
        return Err(format!(
            "the robot stayed at {to}, where every move leads to another free cell (nothing to bump into)"
        ));
    }
    if before.ball == house.grid().held() {
        return Ok(());
    }
    let ball = house.grid().ball_cells()[before.ball as usize];
    // A robot that walks into an obstacle (step 2) stops before it could grasp (step 3).
    let walked_in = house.bodies().set_has(before.obstacle, after.robot);
    let grasps = !walked_in && to.manhattan(ball) <= 1;
    let holds = after.ball == house.grid().held();
    match (grasps, holds) {
        (true, false) => {
            Err(format!("the robot at {to} is within one cell of the ball at {ball} and did not grasp it"))
        }
        (false, true) if walked_in => Err(format!(
            "the robot walked into an obstacle at {to} and holds the ball: a collision ends the step before a grasp"
        )),
        (false, true) => Err(format!("the robot at {to} holds the ball at {ball}, more than one cell away")),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Baseline, TrainConfig, start_of};

    fn houses() -> Vec<House> {
        vec![
            House::default(),
            House::from_toml(include_str!("../../layouts/two-obstacles.toml")).unwrap(),
            House::from_toml(include_str!("../../layouts/lazy-obstacle.toml")).unwrap(),
        ]
    }

    /// The frames `simulate` shows, and the log of them.
    fn simulated(house: &House, controller: &Controller<'_>, episodes: Range<u64>) -> (Vec<Frame>, String) {
        let (mut frames, mut text) = (Vec::new(), String::new());
        simulate(house, controller, StartDistribution::Uniform, 100, 5, episodes, &mut |episode, step, parts| {
            text.push_str(&frame_line(house, episode, step, parts));
            text.push('\n');
            frames.push(Frame { line: frames.len() + 1, episode, step, parts });
        });
        (frames, text)
    }

    fn read(house: &House, text: &str) -> ExperienceLog {
        read_experience(house, text.as_bytes(), false).unwrap()
    }

    #[test]
    fn a_simulated_log_reads_back_to_its_frames_one_segment_an_episode() {
        for house in houses() {
            for controller in [Controller::Baseline(Baseline::Random), Controller::Baseline(Baseline::AstarReplan)] {
                let (frames, text) = simulated(&house, &controller, 10..70);
                let log = read(&house, &text);
                assert!(log.bad.is_empty(), "{:?}", log.bad.first());
                assert_eq!(log.lines, frames.len());
                assert_eq!(log.segments.len(), 60, "one segment an episode");
                assert_eq!(log.segments.concat(), frames);
                for segment in &log.segments {
                    assert_eq!(segment[0].step, 0);
                    assert!(segment.windows(2).all(|w| w[1].step == w[0].step + 1 && w[1].episode == w[0].episode));
                }
                assert_eq!(read_experience(&house, text.as_bytes(), true).unwrap(), log);
            }
        }
    }

    #[test]
    fn simulated_episodes_start_as_the_trainers_and_do_not_depend_on_the_others() {
        let house = House::default();
        let random = Controller::Baseline(Baseline::Random);
        let (all, _) = simulated(&house, &random, 0..8);
        let (some, _) = simulated(&house, &random, 5..8);
        let tail: Vec<_> = all.iter().filter(|f| f.episode >= 5).map(|f| (f.episode, f.step, f.parts)).collect();
        assert_eq!(tail, some.iter().map(|f| (f.episode, f.step, f.parts)).collect::<Vec<_>>());
        let config = TrainConfig::default();
        assert_eq!(config.start, StartDistribution::Uniform);
        for f in all.iter().filter(|f| f.step == 0) {
            assert_eq!(f.parts, start_of(&house, &config, 5, f.episode));
        }
    }

    #[test]
    fn a_frame_line_has_the_keys_in_order_and_the_obstacles_in_reading_order() {
        let house = House::from_toml(include_str!("../../layouts/two-obstacles.toml")).unwrap();
        let s = Situation {
            robot: Cell::new(0, 0),
            obstacles: Obstacles::new(&[Cell::new(1, 2), Cell::new(3, 1)]).unwrap(),
            human: Cell::new(3, 2),
            ball: None,
        };
        let line = frame_line(&house, 7, 3, house.situations().parts(&s).unwrap());
        assert_eq!(
            line,
            r#"{"episode": 7, "step": 3, "robot": [0, 0], "obstacles": [[3, 1], [1, 2]], "human": [3, 2], "ball": null}"#
        );
    }

    /// A line of the default house (human at (4,4)); `ball` is JSON.
    fn line(episode: u64, step: u32, robot: (i64, i64), obstacle: (i64, i64), ball: &str) -> String {
        format!(
            r#"{{"episode": {episode}, "step": {step}, "robot": [{}, {}], "obstacles": [[{}, {}]], "human": [4, 4], "ball": {ball}}}"#,
            robot.0, robot.1, obstacle.0, obstacle.1
        )
    }

    /// The start of SPEC's Table 1, and two steps of it.
    fn s0() -> String {
        line(0, 0, (0, 0), (5, 1), "[8, 4]")
    }
    fn s1() -> String {
        line(0, 1, (1, 0), (5, 0), "[8, 4]")
    }
    fn s2() -> String {
        line(0, 2, (2, 0), (6, 0), "[8, 4]")
    }

    #[test]
    fn the_steps_of_the_hand_made_log_are_good() {
        let log = read(&House::default(), &[s0(), s1(), s2()].join("\n"));
        assert!(log.bad.is_empty(), "{:?}", log.bad);
        assert_eq!(log.segments.len(), 1);
    }

    #[test]
    fn each_kind_of_bad_line_is_reported_with_its_line_and_reason() {
        let house = House::default();
        let cases: Vec<(Vec<String>, usize, &str)> = vec![
            (vec![s0(), r#"{"episode": 0, "step": 1,"#.into()], 2, "not a frame: EOF while parsing"),
            (vec![s0(), "[1, 2]".into()], 2, "not a frame: a frame is a JSON object"),
            (
                vec![s0(), s1().replace("[1, 0]", "[1, 0, 2]")],
                2,
                "not a frame: robot: a cell is two integers `[x, y]`, not 3 numbers",
            ),
            (
                vec![s0(), s1().replace("[[5, 0]]", "[[5]]")],
                2,
                "not a frame: obstacle: a cell is two integers `[x, y]`, not 1 numbers",
            ),
            (vec![s0(), "{}".into()], 2, "not a frame: missing field `episode`"),
            (vec![s0(), s1().replace(r#", "ball": [8, 4]"#, "")], 2, "not a frame: missing field `ball`"),
            (
                vec![s0(), s1().replace("[1, 0]", r#""1,0""#)],
                2,
                "not a frame: invalid type: string \"1,0\", expected a sequence",
            ),
            (vec![s0(), s1().replace("\"step\": 1", "\"step\": 1.5")], 2, "invalid type: floating point `1.5`"),
            (vec![s0(), s1().replace('{', r#"{"time": 3, "#)], 2, "not a frame: unknown field `time`"),
            (vec![s0(), s1().replace("\"human\"", "\"robot\"")], 2, "duplicate field `robot`"),
            (vec![s0(), line(0, 1, (9, 0), (5, 0), "[8, 4]")], 2, "robot cell `(9,0)` is outside the 9x5 house"),
            (vec![s0(), s1().replace("[4, 4]", "[-1, 2]")], 2, "human cell `(-1,2)` is outside the 9x5 house"),
            (vec![s0(), line(0, 1, (1, 0), (2, 2), "[8, 4]")], 2, "obstacle cell `(2,2)` is on furniture `sofa`"),
            (vec![s0(), line(0, 1, (1, 0), (5, 0), "[0, 4]")], 2, "ball cell `(0,4)` on furniture `bed` has no free"),
            (vec![s0(), s1().replace("[[5, 0]]", "[[5, 0], [6, 0]]")], 2, "has 2 obstacle(s) and the house 1"),
            (vec![s0(), s1().replace("[[5, 0]]", "[]")], 2, "has 0 obstacle(s) and the house 1"),
            (vec![s0(), line(0, 1, (1, 0), (4, 4), "[8, 4]")], 2, "obstacle and human are both at cell `(4,4)`"),
            (vec![line(0, 0, (0, 0), (5, 1), "null")], 1, "step 0 is not a valid start: a start situation must not"),
            (vec![line(0, 0, (5, 1), (5, 1), "[8, 4]")], 1, "not a valid start: robot and obstacle are both at"),
            (vec![line(0, 0, (0, 0), (5, 1), "[5, 1]")], 1, "not a valid start: ball and obstacle are both at"),
            (vec![line(0, 0, (0, 0), (5, 1), "[4, 4]")], 1, "not a valid start: ball and human are both at"),
            (vec![s0(), line(0, 1, (1, 0), (5, 0), "[1, 0]")], 2, "ball and robot are both at cell `(1,0)`"),
            (vec![s1()], 1, "episode 0 starts at step 1: the first frame of an episode is its step 0"),
            (vec![s0(), s1(), line(1, 2, (2, 0), (6, 0), "[8, 4]")], 3, "episode 1 starts at step 2"),
            (vec![s0(), s2()], 2, "step 2 of episode 0 comes right after its step 0: step 1 is missing"),
            (vec![s0(), s1(), s1()], 3, "step 1 of episode 0 comes after its step 1: steps go up by one"),
            (vec![s0().replace("\"episode\": 0", "\"episode\": 4"), s0()], 2, "episode 0 comes after episode 4"),
            // Walking into the obstacle ends the episode.
            (
                vec![line(0, 0, (4, 1), (5, 1), "[8, 4]"), line(0, 1, (5, 1), (5, 1), "[8, 4]"), s2()],
                3,
                "a frame after the end of episode 0: at its step 1 the robot and an obstacle collided",
            ),
            (
                vec![line(0, 0, (4, 3), (5, 1), "[8, 4]"), line(0, 1, (4, 4), (5, 1), "[8, 4]"), s2()],
                3,
                "at its step 1 the robot reached the human",
            ),
            (
                vec![s0(), s1(), line(0, 2, (2, 0), (5, 2), "[8, 4]")],
                3,
                "no step leads from step 1 to step 2 of episode 0: no move of the obstacles leads from `(5,0)` to `(5,2)`",
            ),
            (vec![s0(), line(0, 1, (2, 0), (5, 0), "[8, 4]")], 2, "the robot jumped from `(0,0)` to `(2,0)`"),
            (vec![s0(), s1().replace("[4, 4]", "[4, 3]")], 2, "the human moved"),
            (
                vec![line(0, 0, (4, 2), (7, 1), "[8, 4]"), line(0, 1, (4, 2), (7, 0), "[8, 4]")],
                2,
                "the robot stayed at `(4,2)`, where every move leads to another free cell",
            ),
            (
                vec![line(0, 0, (7, 2), (5, 1), "[8, 3]"), line(0, 1, (7, 3), (5, 0), "[8, 3]")],
                2,
                "the robot at `(7,3)` is within one cell of the ball at `(8,3)` and did not grasp it",
            ),
            (vec![s0(), line(0, 1, (1, 0), (5, 0), "null")], 2, "holds the ball at `(8,4)`, more than one cell away"),
            (
                vec![line(0, 0, (4, 1), (5, 1), "[5, 2]"), line(0, 1, (5, 1), (5, 1), "null")],
                2,
                "walked into an obstacle at `(5,1)` and holds the ball",
            ),
        ];
        for (lines, at, reason) in cases {
            let text = lines.join("\n");
            let log = read(&house, &text);
            assert_eq!(log.bad.len(), 1, "{lines:?}: {:?}", log.bad);
            let bad = &log.bad[0];
            assert_eq!(bad.line, at, "{lines:?}: {bad}");
            assert!(bad.reason.contains(reason), "{lines:?}:\n{}\nlacks {reason:?}", bad.reason);
            assert_eq!(bad.to_string(), format!("line {at}: {}", bad.reason));
            let strict = read_experience(&house, text.as_bytes(), true).unwrap_err();
            assert_eq!(strict, Error::Experience { line: at, reason: bad.reason.clone() });
        }
    }

    #[test]
    fn a_bad_line_breaks_its_episode_into_segments_and_strict_refuses_the_first() {
        let house = House::default();
        let jump = line(0, 2, (2, 0), (5, 2), "[8, 4]");
        let s3 = line(0, 3, (3, 0), (5, 3), "[8, 4]");
        let next = line(1, 0, (0, 0), (5, 1), "[8, 4]");
        // Line 3 is empty; line 4 jumps; line 5 starts a segment (not checked against
        // line 2's frame); line 6 is not JSON; episode 1 starts on line 7.
        let text = [s0(), s1(), String::new(), jump, s3, "oops".into(), next, "  ".into()].join("\n");
        let log = read(&house, &text);
        assert_eq!(log.lines, 8);
        let lines: Vec<Vec<usize>> = log.segments.iter().map(|s| s.iter().map(|f| f.line).collect()).collect();
        assert_eq!(lines, [vec![1, 2], vec![5], vec![7]]);
        assert_eq!(log.bad.iter().map(|b| b.line).collect::<Vec<_>>(), [4, 6]);
        assert!(log.bad[0].reason.contains("no move of the obstacles"), "{}", log.bad[0]);
        assert_eq!(log.frame_count(), 4);
        let err = read_experience(&house, text.as_bytes(), true).unwrap_err();
        assert!(matches!(err, Error::Experience { line: 4, .. }), "{err}");
        assert!(err.to_string().starts_with("experience log line 4: no step leads from step 1 to step 2"), "{err}");
        // After a bad line a frame must still come later in its episode.
        let back = [s0(), s1(), "oops".into(), s1()].join("\n");
        let log = read(&house, &back);
        assert_eq!(log.bad.iter().map(|b| b.line).collect::<Vec<_>>(), [3, 4]);
        assert!(log.bad[1].reason.contains("comes after its step 1"), "{}", log.bad[1]);
    }

    #[test]
    fn an_obstacle_jumping_two_cells_is_reported() {
        let house = House::default();
        let random = Controller::Baseline(Baseline::Random);
        // The first episode of at least three frames: its step 1 is not terminal.
        let text =
            (0..100).map(|e| simulated(&house, &random, e..e + 1).1).find(|text| text.lines().count() >= 3).unwrap();
        let mut lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        let at = |v: &serde_json::Value| (v[0].as_i64().unwrap(), v[1].as_i64().unwrap());
        let (x0, y0) = at(&lines[0]["obstacles"][0]);
        let (robot, human) = (at(&lines[1]["robot"]), at(&lines[1]["human"]));
        // Frame 1's obstacle two cells from frame 0's, on a cell it could be on.
        let far = [(2, 0), (-2, 0), (0, 2), (0, -2), (1, 1), (1, -1), (-1, 1), (-1, -1)]
            .into_iter()
            .map(|(dx, dy)| (x0 + dx, y0 + dy))
            .find(|&(x, y)| {
                x >= 0
                    && y >= 0
                    && house.grid().is_free(Cell::new(x as u32, y as u32))
                    && (x, y) != robot
                    && (x, y) != human
            })
            .unwrap();
        lines[1]["obstacles"] = serde_json::json!([[far.0, far.1]]);
        let text: Vec<String> = lines.iter().map(ToString::to_string).collect();
        let log = read(&house, &text.join("\n"));
        assert_eq!(log.bad.len(), 1, "{:?}", log.bad);
        let bad = &log.bad[0];
        assert_eq!(bad.line, 2);
        let cell = |(x, y): (i64, i64)| format!("`({x},{y})`");
        let expect = format!("no move of the obstacles leads from {} to {}", cell((x0, y0)), cell(far));
        assert!(bad.reason.contains(&expect), "{bad}");
        // The frames after it start a new segment of the same episode.
        assert_eq!(log.segments.len(), 2);
        assert_eq!(log.segments[1][0].line, 3);
    }

    #[test]
    fn overlong_lines_and_failing_readers() {
        let house = House::default();
        let long = format!("{}\n{}\n{}\n", s0(), " ".repeat(MAX_LINE + 10) + "x", s1());
        let log = read(&house, &long);
        assert_eq!(log.bad.len(), 1);
        assert_eq!(log.bad[0].line, 2);
        assert!(log.bad[0].reason.contains("longer than 65536 bytes"), "{}", log.bad[0]);
        assert_eq!(log.lines, 3);
        assert_eq!(log.segments.len(), 2);
        let mut bytes = format!("{}\n", s0()).into_bytes();
        bytes.extend_from_slice(b"{\"episode\": \xff}\n");
        let log = read_experience(&house, bytes.as_slice(), false).unwrap();
        assert_eq!(log.bad, [BadLine { line: 2, reason: "the line is not UTF-8 text: not a frame".into() }]);
        struct Failing;
        impl std::io::Read for Failing {
            fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
                Err(std::io::Error::other("disk on fire"))
            }
        }
        let err = read_experience(&house, std::io::BufReader::new(Failing), false).unwrap_err();
        assert_eq!(err.to_string(), "cannot read the experience log after line 0: disk on fire");
    }

    #[test]
    fn a_binary_file_is_no_log_rather_than_a_bad_line_a_line() {
        let house = House::default();
        let no_log = |bytes: &[u8]| match read_experience(&house, bytes, false) {
            Err(Error::NotExperienceLog { reason }) => reason,
            other => panic!("read as a log: {other:?}"),
        };
        // A policy file's first bytes, then pages of anything, newlines among them.
        let mut sqlite = b"SQLite format 3\0".to_vec();
        sqlite.extend((0..100_000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8));
        assert_eq!(no_log(&sqlite), "it is a SQLite database (a policy file?), not JSON lines");
        assert_eq!(
            read_experience(&house, sqlite.as_slice(), true).unwrap_err().to_string(),
            "not an experience log: it is a SQLite database (a policy file?), not JSON lines",
            "strict or not"
        );
        assert!(no_log(b"\n  \nab\0cd\n").contains("its first line holds a NUL byte"), "empty lines first");
        assert!(no_log(b"\x89PNG\r\n\x1a\n").contains("not UTF-8 text (byte 1)"));
        // Text first: later binary lines are bad lines, as any damage.
        let mut later = format!("{}\n", s0()).into_bytes();
        later.extend_from_slice(b"\0\0\0\n");
        let log = read_experience(&house, later.as_slice(), false).unwrap();
        assert_eq!(log.bad.len(), 1);
        assert_eq!(log.bad[0].line, 2);
        // A long first line cut in a character is text (its first bytes); a short one
        // ending in half a character is not.
        let mut long = vec![b'x'; MAX_LINE];
        long.extend_from_slice(&"é".as_bytes()[..1]);
        assert_eq!(not_text(&long), None);
        assert!(not_text(&long[MAX_LINE - 3..]).is_some());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

        /// Damage anywhere (bytes changed, lines dropped or repeated) gives bad lines,
        /// never a panic, and what is kept is still a log of steps; damage that makes
        /// the first line binary (a NUL byte, not UTF-8) makes it no log at all.
        #[test]
        fn damage_gives_bad_lines_and_never_a_panic(
            flips in proptest::collection::vec((0usize..1 << 20, proptest::num::u8::ANY), 0..6),
            drop in proptest::option::of(0usize..1 << 20),
            repeat in proptest::option::of(0usize..1 << 20),
        ) {
            let house = House::from_toml(include_str!("../../layouts/two-obstacles.toml")).unwrap();
            let (_, text) = simulated(&house, &Controller::Baseline(Baseline::Random), 0..3);
            let mut lines: Vec<Vec<u8>> = text.lines().map(|l| l.as_bytes().to_vec()).collect();
            if let Some(i) = drop {
                lines.remove(i % lines.len());
            }
            if let Some(i) = repeat {
                let i = i % lines.len();
                lines.insert(i, lines[i].clone());
            }
            let mut bytes = lines.join(&b'\n');
            for (at, byte) in flips {
                let n = bytes.len();
                bytes[at % n] = byte;
            }
            let first_line = bytes.split(|&b| b == b'\n').find(|l| !l.iter().all(u8::is_ascii_whitespace));
            let binary = first_line.and_then(not_text);
            let log = match read_experience(&house, bytes.as_slice(), false) {
                Err(Error::NotExperienceLog { reason }) => {
                    proptest::prop_assert_eq!(Some(reason), binary);
                    return Ok(());
                }
                read => read.unwrap(),
            };
            proptest::prop_assert!(binary.is_none());
            proptest::prop_assert!(log.frame_count() + log.bad.len() <= log.lines);
            for segment in &log.segments {
                for w in segment.windows(2) {
                    proptest::prop_assert_eq!((w[1].episode, w[1].step), (w[0].episode, w[0].step + 1));
                    proptest::prop_assert!(check_step(&house, w[0].parts, w[1].parts).is_ok());
                }
            }
            if let Some(first) = log.bad.first() {
                let strict = read_experience(&house, bytes.as_slice(), true).unwrap_err();
                proptest::prop_assert_eq!(strict, Error::Experience { line: first.line, reason: first.reason.clone() });
            }
        }
    }
}
