//! The command line's value parsers (choices from the core's tables, episode counts,
//! floors, sizes, cells) and the values they make.

use clap::builder::{PossibleValue, PossibleValuesParser, RangedI64ValueParser, TypedValueParser};
use househelper_core::Named;
use househelper_core::limits::{MAX_EPISODES, MAX_STEPS};

/// A choice of the core's table of `T` ([`Named`]: the learners, the ways of exploring,
/// the decays, the start distributions): its names are the possible values, each with
/// its line of help.
pub(crate) fn choice<T: Named + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::ALL.iter().map(|&c| PossibleValue::new(c.name()).help(c.about())))
        .map(|name| T::from_name(&name).expect("clap accepts only the table's names"))
}

/// A count of 1 to `max` (seeds, threads, a block's episodes).
pub(crate) fn up_to(max: u32) -> RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(1..=i64::from(max))
}

/// An episode's step limit: 1 to [`MAX_STEPS`], the training pipeline's own limit.
pub(crate) fn steps_parser() -> RangedI64ValueParser<u32> {
    up_to(MAX_STEPS)
}

/// Pixels per cell of a picture: 16 to 400.
pub(crate) fn cell_px_parser() -> RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(16..=400)
}

/// Parses a positive whole count; rejects 0, negatives, fractions, NaN and counts
/// above [`MAX_EPISODES`] with a message saying which.
pub fn parse_count(text: &str) -> Result<u64, String> {
    let t = text.trim().replace('_', "");
    if t.is_empty() {
        return Err("expected a whole number like 5e6, 5000000 or 5_000_000".to_owned());
    }
    let value = if t.bytes().all(|b| b.is_ascii_digit()) {
        t.parse::<u64>().map_err(|_| format!("`{text}` is too large: at most {MAX_EPISODES}"))?
    } else {
        let x: f64 =
            t.parse().map_err(|_| format!("`{text}` is not a number; write e.g. 5e6, 5000000 or 5_000_000"))?;
        if x.is_nan() {
            return Err("NaN is not a count".to_owned());
        }
        if x < 0.0 {
            return Err(format!("`{text}` is negative: a count must be at least 1"));
        }
        if x.is_infinite() || x > MAX_EPISODES as f64 {
            return Err(format!("`{text}` is too large: at most {MAX_EPISODES}"));
        }
        if x.fract() != 0.0 {
            return Err(format!("`{text}` is not a whole number"));
        }
        x as u64
    };
    if value == 0 {
        return Err("must be at least 1".to_owned());
    }
    if value > MAX_EPISODES {
        return Err(format!("`{text}` is too large: at most {MAX_EPISODES}"));
    }
    Ok(value)
}

/// `--explore-floor`: a value, or none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor(pub Option<f32>);

impl std::fmt::Display for Floor {
    /// As typed: the value, or `none` (clap shows the default this way).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(v) => write!(f, "{v}"),
            None => f.write_str("none"),
        }
    }
}

pub(crate) fn parse_floor(text: &str) -> Result<Floor, String> {
    if text == "none" {
        return Ok(Floor(None));
    }
    match text.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(Floor(Some(v))),
        _ => Err(format!("`{text}` is not a finite number or `none`")),
    }
}

/// Parses a picture size `WIDTHxHEIGHT` (200 to 8000 pixels a side).
pub(crate) fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("`{text}` is not a size: write WIDTHxHEIGHT such as 1200x800");
    let (w, h) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if !(200..=8000).contains(&w) || !(200..=8000).contains(&h) {
        return Err(format!("`{text}`: each side must be 200 to 8000 pixels"));
    }
    Ok((w, h))
}

/// Where the ball is, as typed: a cell or `held`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BallAt {
    /// The robot holds it.
    Held,
    /// On the cell `(x, y)` as typed.
    Cell(i64, i64),
}

/// Parses `X,Y` (spaces allowed) into two integers.
pub(crate) fn parse_xy(text: &str) -> Result<(i64, i64), String> {
    let mut parts = text.split(',').map(str::trim);
    let (Some(x), Some(y), None) = (parts.next(), parts.next(), parts.next()) else {
        return Err(format!("`{text}` is not a cell: write X,Y such as 3,4"));
    };
    let number = |s: &str| s.parse::<i64>().map_err(|_| format!("`{text}` is not a cell: `{s}` is not an integer"));
    Ok((number(x)?, number(y)?))
}

/// Parses `X,Y`, or `held` for a ball the robot holds.
pub(crate) fn parse_ball(text: &str) -> Result<BallAt, String> {
    if text.trim().eq_ignore_ascii_case("held") {
        return Ok(BallAt::Held);
    }
    parse_xy(text).map(|(x, y)| BallAt::Cell(x, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts() {
        for ok in ["5e6", "5000000", "5_000_000", "5E6", "5.0e6", " 5e6 ", "1"] {
            assert_eq!(parse_count(ok).map(|v| v.min(5_000_000)), Ok(if ok == "1" { 1 } else { 5_000_000 }), "{ok}");
        }
        for (bad, why) in [
            ("0", "at least 1"),
            ("0e3", "at least 1"),
            ("-5", "negative"),
            ("-5e6", "negative"),
            ("2.5", "whole"),
            ("1e-3", "whole"),
            ("NaN", "NaN"),
            ("inf", "too large"),
            ("1e30", "too large"),
            ("99999999999999999999999", "too large"),
            ("five", "not a number"),
            ("", "whole number"),
        ] {
            let err = parse_count(bad).unwrap_err();
            assert!(err.contains(why), "{bad}: {err}");
        }
    }

    #[test]
    fn floors() {
        assert_eq!(parse_floor("none"), Ok(Floor(None)));
        assert_eq!(parse_floor("-0.25"), Ok(Floor(Some(-0.25))));
        assert!(parse_floor("NaN").unwrap_err().contains("finite"));
        assert_eq!(Floor(Some(-0.25)).to_string(), "-0.25");
        assert_eq!(Floor(None).to_string(), "none");
    }

    #[test]
    fn sizes() {
        assert_eq!(parse_size("1200x800"), Ok((1200, 800)));
        assert!(parse_size("12x8").unwrap_err().contains("200 to 8000"));
        assert!(parse_size("big").unwrap_err().contains("WIDTHxHEIGHT"));
    }

    #[test]
    fn cells_are_parsed() {
        assert_eq!(parse_xy("3,4"), Ok((3, 4)));
        assert_eq!(parse_xy(" -1 , 2 "), Ok((-1, 2)));
        assert!(parse_xy("3").unwrap_err().contains("X,Y"));
        assert!(parse_xy("3,4,5").is_err());
        assert!(parse_xy("a,4").unwrap_err().contains("`a` is not an integer"));
        assert_eq!(parse_ball("held"), Ok(BallAt::Held));
        assert_eq!(parse_ball("8,4"), Ok(BallAt::Cell(8, 4)));
    }
}
