//! The command line's value parsers (choices from the core's tables, episode counts,
//! floors, sizes, cells) and the values they make.

use clap::builder::{PossibleValue, TypedValueParser};
use househelper_core::{Count, Named};

/// A choice of the core's table of `T` ([`Named`]: the learners, the ways of exploring,
/// the decays, the start distributions): its names are the possible values, each with
/// its line of help; a name not in the table gets the core's message
/// ([`Named::parse`]).
pub(crate) fn choice<T: Named + Send + Sync>() -> Choice<T> {
    Choice(std::marker::PhantomData)
}

/// The parser [`choice`] makes.
#[derive(Debug)]
pub(crate) struct Choice<T>(std::marker::PhantomData<T>);

impl<T> Clone for Choice<T> {
    fn clone(&self) -> Self {
        Choice(std::marker::PhantomData)
    }
}

impl<T: Named + Send + Sync> TypedValueParser for Choice<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        // Through clap's own wrapping of a parser's message (`invalid value 'x' for
        // '--flag'`).
        let named = |text: &str| T::parse(text).map_err(|e| rule_message(&e));
        named.parse_ref(cmd, arg, value)
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(T::ALL.iter().map(|&c| PossibleValue::new(c.name()).help(c.about()))))
    }
}

/// The core's message of a setting's rule, without the error kind's prefix (clap names
/// the flag before it).
fn rule_message(e: &househelper_core::Error) -> String {
    match e {
        househelper_core::Error::Config(m) => m.clone(),
        e => e.to_string(),
    }
}

/// A count of the rule `rule` (episodes, seeds, threads, steps, a block's episodes,
/// slices), written as [`parse_count`] reads it; out of range or not whole, the core's
/// message of the rule, as Python and the training's own check give it.
pub(crate) fn count(rule: Count) -> impl Fn(&str) -> Result<u64, String> + Clone + Send + Sync + 'static {
    move |text| {
        match parse_count(text)? {
            Number::Int(v) => rule.check_int(v),
            Number::Float(x) => rule.check_float(x, text.trim()),
        }
        .map_err(|e| rule_message(&e))
    }
}

/// [`count`] for a setting held in a `u32` (its rule's greatest value fits one).
pub(crate) fn count_u32(rule: Count) -> impl Fn(&str) -> Result<u32, String> + Clone + Send + Sync + 'static {
    assert!(u32::try_from(rule.max).is_ok(), "{} fits a u32", rule.name);
    let count = count(rule);
    move |text| count(text).map(|v| v as u32)
}

/// Pixels per cell of a picture: 16 to 400.
pub(crate) fn cell_px_parser() -> clap::builder::RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(16..=400)
}

/// A number as a count is written: digits (`5_000_000`, `-5`), or any other number
/// (`5e6`, `2.5`, `NaN`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Number {
    /// Digits, with a sign.
    Int(i128),
    /// Any other number.
    Float(f64),
}

/// Reads a count as written: digits with `_` between them (`5_000_000`), or a number
/// such as `5e6`; what is not a number is refused here, a number out of range or not
/// whole by the count's rule ([`count`]).
pub(crate) fn parse_count(text: &str) -> Result<Number, String> {
    let t = text.trim().replace('_', "");
    if t.is_empty() {
        return Err("expected a whole number like 5e6, 5000000 or 5_000_000".to_owned());
    }
    let digits = t.strip_prefix('-').unwrap_or(&t);
    if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
        // Too many digits for an i128 are far out of any range: read as a float.
        return Ok(t.parse::<i128>().map_or_else(|_| Number::Float(f64::INFINITY), Number::Int));
    }
    let x: f64 = t.parse().map_err(|_| format!("`{text}` is not a number; write e.g. 5e6, 5000000 or 5_000_000"))?;
    Ok(Number::Float(x))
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
    // A number out of range (`NaN`, `inf`, `1e9`) is the training's check to refuse, in
    // the core's words.
    match text.parse::<f32>() {
        Ok(v) => Ok(Floor(Some(v))),
        Err(_) => Err(format!("`{text}` is not a number or `none`")),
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
        let episodes = count(househelper_core::limits::EPISODES);
        for ok in ["5e6", "5000000", "5_000_000", "5E6", "5.0e6", " 5e6 ", "1"] {
            assert_eq!(episodes(ok).map(|v| v.min(5_000_000)), Ok(if ok == "1" { 1 } else { 5_000_000 }), "{ok}");
        }
        let range = "must be between 1 and 1000000000000";
        let whole = "must be a whole number between 1 and 1000000000000";
        for (bad, why) in [
            ("0", format!("episodes `0` {range}")),
            ("0e3", format!("episodes `0e3` {range}")),
            ("-5", format!("episodes `-5` {range}")),
            ("-5e6", format!("episodes `-5e6` {range}")),
            ("2.5", format!("episodes `2.5` {whole}")),
            ("1e-3", format!("episodes `1e-3` {whole}")),
            ("NaN", format!("episodes `NaN` {whole}")),
            ("inf", format!("episodes `inf` {range}")),
            ("1e30", format!("episodes `1e30` {range}")),
            ("99999999999999999999999", format!("episodes `99999999999999999999999` {range}")),
            ("9".repeat(50).as_str(), format!("episodes `{}` {range}", "9".repeat(50))),
            ("five", "not a number".to_owned()),
            ("", "whole number".to_owned()),
        ] {
            let err = episodes(bad).unwrap_err();
            assert!(err.contains(&why), "{bad}: {err}");
        }
        let seeds = count_u32(househelper_core::limits::SEEDS);
        assert_eq!(seeds("4"), Ok(4));
        assert_eq!(seeds("0").unwrap_err(), "seeds `0` must be between 1 and 1024");
    }

    #[test]
    fn floors() {
        assert_eq!(parse_floor("none"), Ok(Floor(None)));
        assert_eq!(parse_floor("-0.25"), Ok(Floor(Some(-0.25))));
        assert!(matches!(parse_floor("NaN"), Ok(Floor(Some(v))) if v.is_nan()));
        assert!(parse_floor("low").unwrap_err().contains("not a number"));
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
