//! A set of human cells (indices of the free cells in reading order): the parts of
//! the Q table a training learns, a file holds or a lookup loads.

use std::fmt;

use crate::House;
use crate::Result;
use crate::error::Error;

/// Some of a house's human cells, by index of [`crate::Grid::free_cells`] (reading order).
/// The human never moves, so each human's part of the Q table is learned, stored and
/// looked up on its own.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Humans {
    /// One mark per free cell of the house.
    marks: Vec<bool>,
}

impl Humans {
    /// Every human cell of a house of `free` free cells.
    pub fn all(free: usize) -> Humans {
        Humans { marks: vec![true; free] }
    }

    /// The cells `indices` of a house of `free` free cells; an index out of range or
    /// given twice, or none at all, is refused by name.
    pub fn from_indices(free: usize, indices: impl IntoIterator<Item = u64>) -> Result<Humans> {
        let mut marks = vec![false; free];
        for i in indices {
            let at = usize::try_from(i).ok().filter(|&i| i < free).ok_or_else(|| {
                Error::Humans(format!("human `{i}` is out of range: the house has {free} free cells (0-{})", free - 1))
            })?;
            if marks[at] {
                return Err(Error::Humans(format!("human `{i}` is listed twice")));
            }
            marks[at] = true;
        }
        if !marks.contains(&true) {
            return Err(Error::Humans("no human is listed".to_owned()));
        }
        Ok(Humans { marks })
    }

    /// Parses ranges and commas, `0-15,20,30-32`, for `house`.
    pub fn parse(house: &House, text: &str) -> Result<Humans> {
        let free = house.grid().free_cells().len();
        let mut indices = Vec::new();
        for item in text.split(',').map(str::trim) {
            let number = |s: &str| {
                s.trim().parse::<u64>().map_err(|_| {
                    Error::Humans(format!("humans `{text}`: `{item}` is not an index or a range like `0-15`"))
                })
            };
            match item.split_once('-') {
                Some((a, b)) => {
                    let (a, b) = (number(a)?, number(b)?);
                    if a > b {
                        return Err(Error::Humans(format!("humans `{text}`: the range `{item}` runs backwards")));
                    }
                    // The range's end is checked first, so that a huge range is not listed.
                    indices.push(b);
                    indices.extend(a..b.min(free as u64));
                }
                None => indices.push(number(item)?),
            }
        }
        Humans::from_indices(free, indices)
    }

    /// How many free cells the house has.
    pub fn free(&self) -> usize {
        self.marks.len()
    }

    /// How many humans are in the set.
    pub fn count(&self) -> usize {
        self.marks.iter().filter(|&&m| m).count()
    }

    /// Whether every human of the house is in the set.
    pub fn is_all(&self) -> bool {
        self.marks.iter().all(|&m| m)
    }

    /// Whether human `human` is in the set.
    #[inline]
    pub fn contains(&self, human: u32) -> bool {
        self.marks.get(human as usize).copied().unwrap_or(false)
    }

    /// The share of `bytes` (a table of the whole house) that the parts of the set take.
    pub fn share_of(&self, bytes: u64) -> u64 {
        if self.is_all() { bytes } else { bytes.div_ceil(self.free() as u64) * self.count() as u64 }
    }

    /// Refuses a situation of `house` whose human is not in the set, naming it.
    pub fn check(&self, house: &House, human: u32) -> Result<()> {
        if self.contains(human) {
            return Ok(());
        }
        let cell = house.grid().free_cells()[human as usize];
        Err(Error::HumanNotLoaded { cell, human, loaded: self.to_string() })
    }

    /// The indices in the set, in increasing order.
    pub fn indices(&self) -> impl Iterator<Item = u32> + '_ {
        (0u32..).zip(&self.marks).filter(|(_, m)| **m).map(|(i, _)| i)
    }

    /// Whether the two sets share a human.
    pub fn overlaps(&self, other: &Humans) -> bool {
        self.marks.iter().zip(&other.marks).any(|(a, b)| *a && *b)
    }

    /// Both sets' humans.
    #[must_use]
    pub fn union(&self, other: &Humans) -> Humans {
        Humans { marks: self.marks.iter().zip(&other.marks).map(|(a, b)| *a || *b).collect() }
    }

    /// The humans of the house not in the set.
    #[must_use]
    pub fn complement(&self) -> Humans {
        Humans { marks: self.marks.iter().map(|m| !m).collect() }
    }
}

/// Ranges and commas, as [`Humans::parse`] reads them (`0-15,20`); empty for no human.
impl fmt::Display for Humans {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        let mut i = 0;
        while i < self.marks.len() {
            if !self.marks[i] {
                i += 1;
                continue;
            }
            let start = i;
            while i + 1 < self.marks.len() && self.marks[i + 1] {
                i += 1;
            }
            if !first {
                f.write_str(",")?;
            }
            first = false;
            if start == i {
                write!(f, "{start}")?;
            } else {
                write!(f, "{start}-{i}")?;
            }
            i += 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_commas_read_and_print_back() {
        let house = House::default();
        let h = Humans::parse(&house, "0-3, 7,9-10").unwrap();
        assert_eq!(h.indices().collect::<Vec<_>>(), vec![0, 1, 2, 3, 7, 9, 10]);
        assert_eq!(h.to_string(), "0-3,7,9-10");
        assert_eq!(Humans::parse(&house, &h.to_string()).unwrap(), h);
        assert!(Humans::parse(&house, "0-32").unwrap().is_all());
        assert_eq!(h.union(&h.complement()), Humans::all(33));
        assert!(!h.overlaps(&h.complement()));
    }

    #[test]
    fn bad_lists_are_named() {
        let house = House::default();
        let err = |t: &str| Humans::parse(&house, t).unwrap_err().to_string();
        assert!(err("33").contains("human `33` is out of range: the house has 33 free cells (0-32)"), "{}", err("33"));
        assert!(err("30-40").contains("human `40` is out of range"), "{}", err("30-40"));
        assert!(err("1,0-2").contains("human `1` is listed twice"));
        assert!(err("5-2").contains("runs backwards"));
        assert!(err("a").contains("`a` is not an index"));
        assert!(err("").contains("`` is not an index"));
    }
}
