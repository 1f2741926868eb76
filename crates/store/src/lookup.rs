//! The plain-SQL lookup of a decision in a policy planned on demand: one query, written
//! for the file's house into `meta.action_sql`, that computes a situation's place in its
//! phase from tables `cells` and `binomials` and reads its letter from `phases`.

use std::fmt::Write as _;

use househelper_core::House;

/// The parameters of [`action_sql`]'s query for a house of `k` obstacles, each with its
/// heading when `headings`: `:robot_x, :robot_y`, each obstacle's `x, y` (and heading:
/// `-1` none, else the action id of its last move) named as `q_values`' columns, then
/// `:human_x, :human_y, :ball_x, :ball_y` (the ball's NULL when it is held).
pub fn action_sql_parameters(k: u32, headings: bool) -> Vec<String> {
    let mut out = vec!["robot_x".to_owned(), "robot_y".to_owned()];
    out.extend(crate::schema::obstacle_key_columns(k, headings));
    out.extend(["human_x", "human_y", "ball_x", "ball_y"].map(str::to_owned));
    out
}

/// The query giving the default run's decision in one situation of the policy planned
/// on demand of `house` (the file's index house): one row, `action` (0 up, 1 down, 2
/// left, 3 right; NULL where no step starts) and `action_name`, or no row when the
/// situation's slice is not in the file or a cell is not a free cell. Its parameters
/// are [`action_sql_parameters`]'. The obstacles may be given in any order: the index
/// of their set is the sum of `C(free_index, place)` over them, each at its place among
/// them by free index (SPEC's combinatorial order), and each heading a digit in base 5
/// at that place.
pub fn action_sql(house: &House) -> String {
    let k = house.obstacle_count() as usize;
    let headings = house.walk().has_headings();
    let free = house.grid().free_cells().len();
    let names: Vec<String> =
        (1..=k).map(|i| if i == 1 { "obstacle".to_owned() } else { format!("obstacle{i}") }).collect();
    let alias = |i: usize| format!("o{}", i + 1);
    // Obstacle i's place among them, from 1, by free index.
    let place = |i: usize| -> String {
        let smaller: Vec<String> = (0..k)
            .filter(|&j| j != i)
            .map(|j| format!("({}.free_index < {}.free_index)", alias(j), alias(i)))
            .collect();
        if smaller.is_empty() { "1".to_owned() } else { format!("1 + {}", smaller.join(" + ")) }
    };
    let rank: Vec<String> = (0..k)
        .map(|i| {
            if k == 1 {
                format!("{}.free_index", alias(i))
            } else {
                format!("(SELECT value FROM binomials WHERE n = {}.free_index AND k = {})", alias(i), place(i))
            }
        })
        .collect();
    let set = if rank.is_empty() { "0".to_owned() } else { rank.join(" + ") };
    let config = if headings {
        let digits: Vec<String> = (0..k)
            .map(|i| {
                let scale = format!("(CASE {} WHEN 1 THEN 1 WHEN 2 THEN 5 WHEN 3 THEN 25 ELSE 125 END)", place(i));
                format!("(:{}_heading + 1) * {scale}", names[i])
            })
            .collect();
        format!("({set}) * {} + {}", 5u32.pow(k as u32), digits.join(" + "))
    } else {
        set
    };
    let mut joins = String::new();
    for (i, name) in names.iter().enumerate() {
        let o = alias(i);
        let _ = write!(joins, "\n  JOIN cells AS {o} ON {o}.x = :{name}_x AND {o}.y = :{name}_y");
    }
    let width = house.grid().width();
    format!(
        "SELECT CASE letter WHEN 'u' THEN 0 WHEN 'd' THEN 1 WHEN 'l' THEN 2 WHEN 'r' THEN 3 END AS action,\n       \
         CASE letter WHEN 'u' THEN 'up' WHEN 'd' THEN 'down' WHEN 'l' THEN 'left' WHEN 'r' THEN 'right' END AS \
         action_name\nFROM (SELECT substr(p.actions, 1 + r.free_index + {free} * ({config}), 1) AS letter\n  \
         FROM phases AS p\n  JOIN cells AS r ON r.x = :robot_x AND r.y = :robot_y{joins}\n  \
         WHERE p.run_id = (SELECT run_id FROM runs WHERE is_default = 1)\n    \
         AND p.human_x = :human_x AND p.human_y = :human_y\n    \
         AND p.holding = (:ball_x IS NULL) AND p.ball_key = coalesce(:ball_y * {width} + :ball_x, -1))"
    )
}

/// The action [`action_sql`]'s query `sql` answers on `conn` for the situation `p` of
/// `house` (the file's index house): its `action` (`None` where no step starts), or
/// `Err(())` when it gives no row.
#[cfg(test)]
pub(crate) fn sql_action(
    conn: &rusqlite::Connection,
    sql: &str,
    house: &House,
    p: househelper_core::Parts,
) -> Result<Option<i64>, ()> {
    let s = house.situations().situation(p);
    let xy = |c: househelper_core::Cell| [i64::from(c.x), i64::from(c.y)];
    let mut values: Vec<Option<i64>> = xy(s.robot).map(Some).to_vec();
    let headings = house.walk().has_headings();
    for (&c, h) in s.obstacles.cells().iter().zip(s.obstacles.headings()) {
        values.extend(xy(c).map(Some));
        if headings {
            values.push(Some(h.map_or(-1, |a| i64::from(a.id()))));
        }
    }
    values.extend(xy(s.human).map(Some));
    values.extend(match s.ball {
        Some(b) => xy(b).map(Some),
        None => [None, None],
    });
    let names = action_sql_parameters(house.obstacle_count(), headings);
    let mut st = conn.prepare_cached(sql).unwrap();
    for (name, v) in names.iter().zip(&values) {
        let i = st.parameter_index(&format!(":{name}")).unwrap().unwrap_or_else(|| panic!("no :{name}"));
        st.raw_bind_parameter(i, v).unwrap();
    }
    let mut rows = st.raw_query();
    match rows.next().unwrap() {
        Some(r) => Ok(r.get(0).unwrap()),
        None => Err(()),
    }
}
