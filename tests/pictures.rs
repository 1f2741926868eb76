//! `househelper plot`, `render` and `replay` end to end: the pictures decode at the
//! expected size, the text forms are plain when piped, bad arguments are refused.

use std::path::Path;
use std::process::Output;

use househelper_core::{Cell, House, Situation};
use househelper_render::{ARROWS, PlanGeometry};

use crate::common::{assert_fails, househelper, in_new_folder};

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The size of a PNG file, decoded.
fn png_size(path: &Path) -> (u32, u32) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    (info.width, info.height)
}

/// The size and frame count of a GIF file, decoded.
fn gif_frames(path: &Path) -> ((u32, u32), usize) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let size = (u32::from(decoder.width()), u32::from(decoder.height()));
    let mut n = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    (size, n)
}

/// A small policy file: 2 runs, short episodes so that the solver is quick.
fn small_policy(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("p.sqlite");
    let path = out.to_str().unwrap();
    ok(&househelper(&[
        "train",
        "--episodes",
        "20000",
        "--seeds",
        "2",
        "--block",
        "2000",
        "--max-steps",
        "30",
        "--eval-episodes",
        "500",
        "--quiet",
        "--out",
        path,
    ]));
    out
}

#[test]
fn render_writes_the_plan_and_prints_it_plain() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("house.png");
    let out = ok(&househelper(&["render", "--out", png.to_str().unwrap(), "--cell-px", "40"]));
    assert!(out.contains("house.png"), "{out}");
    assert_eq!(png_size(&png), PlanGeometry::new(&House::default(), 40, false).size());
    let svg = dir.path().join("house.svg");
    ok(&househelper(&["render", "--out", svg.to_str().unwrap(), "--robot", "7,4", "--ball", "held"]));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let text = ok(&househelper(&["render", "--robot", "3,3", "--human", "6,0"]));
    assert!(!text.contains('\x1b'), "piped output is plain: {text:?}");
    assert_eq!(text.lines().nth(1), Some("0  . . . . . . H . T"), "{text}");
    assert_eq!(text.lines().nth(4), Some("3  B B S R . . . . A"), "{text}");
    let legend = "R robot  O obstacle  H human  b ball  B bed  S sofa  T stove  A table  C chair";
    assert_eq!(text.lines().nth(6), Some(legend), "one letter a piece, named: {text}");
}

#[test]
fn render_refuses_impossible_situations() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("bad.png");
    let p = png.to_str().unwrap();
    for (args, message) in [
        (vec!["--robot", "0,3"], "robot cell `(0,3)` is on furniture `bed`"),
        (vec!["--human", "9,0"], "human cell `(9,0)` is outside the 9x5 house"),
        (vec!["--obstacle", "-1,2"], "obstacle cell `(-1,2)` is outside the 9x5 house"),
        (vec!["--robot", "5,1"], "robot and obstacle are both at cell `(5,1)`"),
        (vec!["--ball", "0,4"], "has no free neighbour"),
    ] {
        let mut all = vec!["render", "--out", p];
        all.extend(args);
        assert_fails(&househelper(&all), message);
        assert!(!png.exists(), "nothing written for {message}");
    }
    let o = househelper(&["render", "--robot", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert_fails(&o, "write X,Y");
    assert_fails(&househelper(&["render", "--out", "house.jpg"]), "must end in `.png` or `.svg`");
    let missing = dir.path().join("no/such/dir/house.png");
    assert_fails(&househelper(&["render", "--out", missing.to_str().unwrap()]), "cannot write");
    let layout = dir.path().join("bare.toml");
    std::fs::write(&layout, "width = 4\nheight = 2\n").unwrap();
    assert_fails(
        &househelper(&["render", "--layout", layout.to_str().unwrap(), "--robot", "0,0"]),
        "give --obstacle, --human, --ball",
    );
}

#[test]
fn plot_and_replay_a_policy_file() {
    let (dir, policy) = in_new_folder(small_policy);

    let curves = dir.path().join("curves.png");
    let out = ok(&househelper(&["plot", &policy, "--out", curves.to_str().unwrap(), "--size", "900x600"]));
    assert!(out.contains("2 run(s) in 1 configuration(s), 10 blocks"), "{out}");
    assert_eq!(png_size(&curves), (900, 600));
    let svg = dir.path().join("curves.svg");
    ok(&househelper(&["plot", &policy, "--out", svg.to_str().unwrap()]));
    let svg = std::fs::read_to_string(svg).unwrap();
    assert!(svg.contains("optimum success") && svg.contains("paper: 80% success"), "legend");

    let gif = dir.path().join("replay.gif");
    let out = ok(&househelper(&["replay", &policy, "--seed", "5", "--out", gif.to_str().unwrap(), "--cell-px", "30"]));
    let frames: usize = out.split(" (").nth(1).and_then(|s| s.split(' ').next()).unwrap().parse().unwrap();
    let (size, n) = gif_frames(&gif);
    assert_eq!(n, frames, "{out}");
    assert_eq!(size, PlanGeometry::new(&House::default(), 30, true).size());
    assert!((2..=31).contains(&frames), "at most 30 steps: {out}");

    let text = ok(&househelper(&["replay", &policy, "--seed", "5"]));
    assert!(!text.contains('\x1b'), "piped output is plain");
    assert_eq!(text.matches("\n   0 1 2 3 4 5 6 7 8\n").count(), frames, "a grid per frame: {text}");
    assert_eq!(text, ok(&househelper(&["replay", &policy, "--seed", "5"])), "same seed, same episode");
    let last = text.lines().last().unwrap();
    assert!(out.ends_with(&format!("{last}\n")), "the picture and the text tell the same outcome: {out} / {last}");
    let other = ok(&househelper(&["replay", &policy, "--seed", "5", "--run", "1", "--start", "layout"]));
    assert!(other.starts_with("run 1, seed 5, layout start\nstart (at most 30 steps)\nrobot (0,0)  obstacle (5,1)"));
}

#[test]
fn replay_plays_the_first_episode_of_an_evaluation() {
    // `replay --seed S` plays the episode `eval --seed S --episodes 1` counts.
    for seed in ["1", "2", "3"] {
        let text = ok(&househelper(&["replay", "--policy", "astar-replan", "--seed", seed]));
        let eval = ok(&househelper(&[
            "eval",
            "--policy",
            "astar-replan",
            "--episodes",
            "1",
            "--seed",
            seed,
            "--no-exact",
            "--json",
        ]));
        let v: serde_json::Value = serde_json::from_str(&eval).unwrap();
        let success = text.lines().last().unwrap().starts_with("success");
        assert_eq!(v["success"].as_f64() == Some(1.0), success, "seed {seed}: {text}");
    }
}

#[test]
fn plot_and_replay_refuse_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.sqlite");
    let m = missing.to_str().unwrap();
    assert_fails(&househelper(&["plot", m]), "does not exist");
    assert_fails(&househelper(&["replay", m]), "does not exist");
    let not_policy = dir.path().join("x.sqlite");
    std::fs::write(&not_policy, "hello").unwrap();
    assert_fails(&househelper(&["plot", not_policy.to_str().unwrap()]), "is not a househelper policy file");
    assert_fails(&househelper(&["plot", m, "--out", "c.gif"]), "must end in `.png` or `.svg`");
    assert_fails(&househelper(&["replay", "--policy", "greedy"]), "unknown policy `greedy`: the baselines are");
    assert_fails(&househelper(&["replay", "--policy", "random", "--out", "r.bmp"]), "`.gif`, `.png` or `.svg`");
    let o = househelper(&["plot", m, "--size", "10x10"]);
    assert_eq!(o.status.code(), Some(2));
    assert_fails(&o, "200 to 8000");
    let o = househelper(&["replay"]);
    assert_eq!(o.status.code(), Some(2), "a file or --policy is required");
}

#[test]
fn the_policy_map_shows_the_runs_best_action_in_every_robot_cell() {
    let (dir, path) = in_new_folder(small_policy);
    let text = ok(&househelper(&["render", &path, "--policy-map", "--obstacle", "5,1", "--human", "4,4", "--held"]));
    let file = househelper_store::PolicyFile::open(Path::new(&path)).unwrap();
    let house = file.house().clone();
    let run = file.run(None).unwrap();
    let q = file.q_table(run.run_id).unwrap();
    let obstacles = househelper_core::Obstacles::one(Cell::new(5, 1));
    let letters = house.furniture_letters();
    let grid: Vec<Vec<char>> = text
        .lines()
        .skip(1)
        .take(5)
        .map(|l| l.split(' ').skip(2).map(|g| g.chars().next().unwrap()).collect())
        .collect();
    let mut arrows = 0;
    for y in 0..house.grid().height() {
        for x in 0..house.grid().width() {
            let robot = Cell::new(x, y);
            let shown = grid[y as usize][x as usize];
            let expect = if let Some(piece) = house.grid().furniture_at(robot) {
                let i = house.layout().furniture.iter().position(|p| p.name == piece).unwrap();
                letters[i]
            } else if robot == Cell::new(5, 1) {
                'O'
            } else if robot == Cell::new(4, 4) {
                'H'
            } else {
                let s = Situation { robot, obstacles, human: Cell::new(4, 4), ball: None };
                let state = house.situations().encode(&s).unwrap();
                if q.is_visited(state) {
                    arrows += 1;
                    ARROWS[q.best_action(state) as usize]
                } else {
                    '?'
                }
            };
            assert_eq!(shown, expect, "cell ({x},{y}) of\n{text}");
        }
    }
    assert!(arrows > 10, "a trained run has visited most of this slice:\n{text}");
    assert_eq!(text.lines().last(), Some("the robot holds the ball"), "{text}");
    // The picture and the text file.
    let png = dir.path().join("map.png");
    ok(&househelper(&["render", &path, "--policy-map", "--out", png.to_str().unwrap(), "--cell-px", "40"]));
    assert_eq!(png_size(&png), PlanGeometry::new(&house, 40, true).size());
    let txt = dir.path().join("map.txt");
    ok(&househelper(&[
        "render",
        &path,
        "--policy-map",
        "--obstacle",
        "5,1",
        "--human",
        "4,4",
        "--held",
        "--out",
        txt.to_str().unwrap(),
    ]));
    assert_eq!(std::fs::read_to_string(&txt).unwrap(), text);
}

#[test]
fn a_bad_policy_map_situation_is_refused_naming_it() {
    let (_dir, path) = in_new_folder(small_policy);
    let map = |extra: &[&str]| househelper(&[&["render", &path, "--policy-map"], extra].concat());
    assert_fails(&map(&["--human", "2,2"]), "human cell `(2,2)` is on furniture `sofa`");
    assert_fails(&map(&["--obstacle", "9,0"]), "obstacle cell `(9,0)` is outside the 9x5 house");
    assert_fails(&map(&["--obstacle", "1,1", "--obstacle", "2,1"]), "give --obstacle once for each of the house's 1");
    assert_fails(&map(&["--human", "3,3", "--ball", "3,3"]), "ball and human are both at cell `(3,3)`");
    assert_fails(&map(&["--obstacle", "4,4", "--human", "4,4"]), "obstacle and human are both at cell `(4,4)`");
    assert_fails(&map(&["--robot", "0,0"]), "'--policy-map' cannot be used with '--robot");
    assert_fails(&map(&["--ball", "held", "--held"]), "'--ball <X,Y|held>' cannot be used with '--held'");
    assert_fails(&map(&["--out", "map.gif"]), "must end in `.png`, `.svg` or `.txt`");
    assert_fails(&househelper(&["render", &path]), "--policy-map");
}
