//! The exact model reproduces every line of the independent test vectors
//! (`tests/vectors/transitions.jsonl`, computed by an implementation of docs/SPEC.md
//! written independently of this project).

use househelper_core::{Action, Cell, House, Obstacles, Situation};
use serde_json::Value;

fn cell(v: &Value) -> Option<Cell> {
    let a = v.as_array()?;
    Some(Cell::new(a[0].as_u64()? as u32, a[1].as_u64()? as u32))
}

/// The obstacles of a situation or outcome: `"obstacle": [x, y]`, or
/// `"obstacles": [[x, y], ...]` in the files of SPEC §9, with `"headings"` beside them
/// in those of SPEC §10.
fn obstacles(v: &Value) -> Obstacles {
    let cells: Vec<Cell> = match cell(&v["obstacle"]) {
        Some(c) => vec![c],
        None => v["obstacles"].as_array().expect("obstacles").iter().map(|c| cell(c).expect("a cell")).collect(),
    };
    let headings: Vec<Option<Action>> = match v["headings"].as_array() {
        Some(list) => list.iter().map(|h| h.as_str().map(|name| Action::from_name(name).expect("a heading"))).collect(),
        None => vec![None; cells.len()],
    };
    Obstacles::with_headings(&cells, &headings).expect("one to four obstacles")
}

/// The goal walk's `"destinations"` of a situation or outcome (none without).
fn destinations(v: &Value) -> Vec<u32> {
    v["destinations"].as_array().map_or_else(Vec::new, |list| list.iter().map(|d| d.as_u64().unwrap() as u32).collect())
}

/// Checks every line of a vector file against the house's exact model: the same
/// outcomes with the same probabilities (the files round them to 12 decimals, so to
/// within 1e-12). Every line must agree.
fn check_vectors(house: &House, text: &str) -> usize {
    let (lines, failed) = vector_lines(house, text);
    assert!(failed.is_empty(), "lines {failed:?} differ");
    lines
}

/// The lines of a vector file, and the numbers of those the exact model does not
/// reproduce (each printed with both sides).
fn vector_lines(house: &House, text: &str) -> (usize, Vec<usize>) {
    let mut lines = 0;
    let mut failed = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let v: Value = serde_json::from_str(line).unwrap();
        let situation = Situation {
            robot: cell(&v["robot"]).unwrap(),
            obstacles: obstacles(&v),
            human: cell(&v["human"]).unwrap(),
            ball: cell(&v["ball"]),
        };
        let action = Action::from_name(v["action"].as_str().unwrap()).unwrap();
        let start = house.situations().chain_parts(&situation, &destinations(&v)).unwrap();
        let (ends, next) = house.next_parts_of(start, action);
        // The model's outcomes as (name, next situation and destinations, p).
        type Next = Option<(Situation, Vec<u32>)>;
        let mut got: Vec<(String, Next, f64)> = Vec::new();
        for (name, p) in ["success", "collision", "empty_handed"].into_iter().zip(ends) {
            if p > 0.0 {
                got.push((name.to_owned(), None, p));
            }
        }
        for (next, p) in next {
            got.push((
                "continue".to_owned(),
                Some((house.situations().situation(next), house.situations().destinations(next))),
                p,
            ));
        }
        let want: Vec<(String, Next, f64)> = v["outcomes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                let name = o["outcome"].as_str().unwrap().to_owned();
                let next = (name == "continue").then(|| {
                    let s = Situation {
                        robot: cell(&o["robot"]).unwrap(),
                        obstacles: obstacles(o),
                        human: situation.human,
                        ball: cell(&o["ball"]),
                    };
                    (s, destinations(o))
                });
                (name, next, o["p"].as_f64().unwrap())
            })
            .collect();
        let same = got.len() == want.len()
            && want.iter().all(|w| got.iter().any(|g| g.0 == w.0 && g.1 == w.1 && (g.2 - w.2).abs() < 1e-12));
        if !same {
            eprintln!("line {}: {want:?}\nvs {got:?}", n + 1);
            failed.push(n + 1);
        }
        lines += 1;
    }
    (lines, failed)
}

#[test]
fn exact_model_reproduces_every_vector() {
    assert_eq!(check_vectors(&House::default(), include_str!("vectors/transitions.jsonl")), 400);
}

#[test]
fn a_lazy_obstacle_reproduces_every_vector() {
    let house = House::from_toml(include_str!("../crates/core/layouts/lazy-obstacle.toml")).unwrap();
    assert_eq!(house.stay(), 0.25);
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-lazy.jsonl")), 200);
}

#[test]
fn the_refined_house_reproduces_every_vector() {
    let house = House::default().refine(2).unwrap();
    assert_eq!(
        (house.grid().width(), house.grid().height(), house.grid().free_cells().len(), house.grid().ball_cells().len()),
        (18, 10, 132, 158)
    );
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-refined-2.jsonl")), 150);
}

/// The two-obstacle house of SPEC §9, with `extra` added under its `[obstacles]`.
fn two_obstacles(extra: &str) -> House {
    let text = include_str!("../crates/core/layouts/two-obstacles.toml");
    House::from_toml(&text.replace("[obstacles]\n", &format!("[obstacles]\n{extra}"))).unwrap()
}

#[test]
fn two_obstacles_reproduce_every_vector() {
    let house = two_obstacles("");
    assert_eq!(house.obstacle_count(), 2);
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-2-obstacles.jsonl")), 300);
}

#[test]
fn two_lazy_obstacles_reproduce_every_vector() {
    let house = two_obstacles("stay = 0.25\n");
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-2-lazy.jsonl")), 150);
}

#[test]
fn three_obstacles_reproduce_every_vector() {
    let text = include_str!("../crates/core/layouts/default.toml").split("[start]").next().unwrap().to_owned();
    let house = House::from_toml(&format!("{text}[obstacles]\ncount = 3\n")).unwrap();
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-3-obstacles.jsonl")), 150);
}

#[test]
fn obstacles_that_keep_their_heading_reproduce_every_vector() {
    let house = House::from_toml(include_str!("vectors/heading-2.toml")).unwrap();
    assert_eq!((house.obstacle_count(), house.walk().name()), (2, "heading"));
    // Lines 2, 4 and 5 list their obstacles out of reading order; their outcomes are
    // those of SPEC §9 and §10, the obstacles moving in the reading order of their cells.
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-heading.jsonl")), 400);
}

#[test]
fn obstacles_walking_to_places_reproduce_every_vector() {
    let house = House::from_toml(include_str!("vectors/goal-2.toml")).unwrap();
    assert_eq!((house.obstacle_count(), house.walk().destination_count()), (2, 4));
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-goal.jsonl")), 400);
}

#[test]
fn people_with_a_body_and_a_pace_reproduce_every_vector() {
    // SPEC §11: one obstacle of the heading walk, a 3 x 3 body that makes two moves a
    // step; 56 of its lines have a body pass over the robot and move on.
    let house = House::from_toml(include_str!("../crates/core/layouts/body-studio.toml")).unwrap();
    assert_eq!((house.body().size(), house.body().pace(), house.walk().name()), (3, 2, "heading"));
    assert_eq!(check_vectors(&house, include_str!("vectors/transitions-body.jsonl")), 300);
}
