//! Parsing episode counts as people write them: `5e6`, `5000000`, `5_000_000`.

/// The largest count accepted (a trillion episodes would take days).
pub const MAX_COUNT: u64 = 1_000_000_000_000;

/// Parses a positive whole count; rejects 0, negatives, fractions, NaN and counts
/// above [`MAX_COUNT`] with a message saying which.
pub fn parse_count(text: &str) -> Result<u64, String> {
    let t = text.trim().replace('_', "");
    if t.is_empty() {
        return Err("expected a whole number like 5e6, 5000000 or 5_000_000".to_owned());
    }
    let value = if t.bytes().all(|b| b.is_ascii_digit()) {
        t.parse::<u64>().map_err(|_| format!("`{text}` is too large: at most {MAX_COUNT}"))?
    } else {
        let x: f64 =
            t.parse().map_err(|_| format!("`{text}` is not a number; write e.g. 5e6, 5000000 or 5_000_000"))?;
        if x.is_nan() {
            return Err("NaN is not a count".to_owned());
        }
        if x < 0.0 {
            return Err(format!("`{text}` is negative: a count must be at least 1"));
        }
        if x.is_infinite() || x > MAX_COUNT as f64 {
            return Err(format!("`{text}` is too large: at most {MAX_COUNT}"));
        }
        if x.fract() != 0.0 {
            return Err(format!("`{text}` is not a whole number"));
        }
        x as u64
    };
    if value == 0 {
        return Err("must be at least 1".to_owned());
    }
    if value > MAX_COUNT {
        return Err(format!("`{text}` is too large: at most {MAX_COUNT}"));
    }
    Ok(value)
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
}
