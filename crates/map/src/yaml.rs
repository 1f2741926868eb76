//! A `map_server` YAML file: its image, resolution, origin, thresholds and mode,
//! each checked and named when wrong.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::MapError;

/// How pixels become occupancy (`map_server`'s `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Free below `free_thresh`, occupied above `occupied_thresh`, unknown between.
    Trinary,
    /// As trinary, but between the thresholds a pixel is partly occupied (a cost), and
    /// a pixel that is not opaque is unknown.
    Scale,
    /// The pixel's value is the occupancy in percent (0 free, 1-100 occupied), any other
    /// value unknown.
    Raw,
}

/// A map's YAML, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct MapFile {
    /// The YAML file.
    pub path: PathBuf,
    /// The image it names, resolved against the YAML's folder.
    pub image: PathBuf,
    /// Metres a pixel.
    pub resolution: f64,
    /// The lower-left pixel's corner in the map frame: `[x, y]` metres, and `yaw`.
    pub origin: [f64; 2],
    /// The image's rotation in the map frame, radians counter-clockwise.
    pub yaw: f64,
    /// Whether dark pixels are free and light ones occupied.
    pub negate: bool,
    /// Above this occupancy a pixel is occupied.
    pub occupied_thresh: f64,
    /// Below this occupancy a pixel is free.
    pub free_thresh: f64,
    /// How pixels are read.
    pub mode: Mode,
}

/// The YAML as written: every key `map_server` reads, none required by serde so that
/// a missing one is named by [`MapFile::read`].
#[derive(Deserialize)]
struct Raw {
    image: Option<String>,
    resolution: Option<f64>,
    origin: Option<Vec<f64>>,
    negate: Option<Flag>,
    occupied_thresh: Option<f64>,
    free_thresh: Option<f64>,
    mode: Option<String>,
}

/// `negate` is written `0`/`1` by `map_saver`, `true`/`false` by hand.
#[derive(Deserialize)]
#[serde(untagged)]
enum Flag {
    Bool(bool),
    Int(i64),
}

impl MapFile {
    /// Reads and checks the YAML at `path`; the image is not opened here.
    pub fn read(path: &Path) -> Result<MapFile, MapError> {
        let text = std::fs::read_to_string(path).map_err(|e| MapError::Read { path: path.to_owned(), source: e })?;
        MapFile::parse(path, &text)
    }

    /// Checks `text`, the YAML of the file at `path`.
    pub fn parse(path: &Path, text: &str) -> Result<MapFile, MapError> {
        let raw: Raw = serde_saphyr::from_str(text)
            .map_err(|e| MapError::Yaml { path: path.to_owned(), reason: first_line(&e.to_string()) })?;
        let key = |key: &'static str, reason: String| MapError::Key { path: path.to_owned(), key, reason };
        let missing = |name: &'static str, example: &str| key(name, format!("is missing (e.g. `{name}: {example}`)"));
        let image = raw.image.ok_or_else(|| missing("image", "map.pgm"))?;
        if image.trim().is_empty() {
            return Err(key("image", "is empty: name the map's PGM or PNG file".to_owned()));
        }
        let resolution = raw.resolution.ok_or_else(|| missing("resolution", "0.05"))?;
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(key("resolution", format!("= {resolution}: must be a number of metres a pixel above 0")));
        }
        let origin = raw.origin.ok_or_else(|| missing("origin", "[0.0, 0.0, 0.0]"))?;
        let (origin, yaw) = match origin[..] {
            [x, y] => ([x, y], 0.0),
            [x, y, yaw] => ([x, y], yaw),
            _ => return Err(key("origin", format!("has {} numbers: it is `[x, y, yaw]`", origin.len()))),
        };
        if !(origin.iter().all(|v| v.is_finite()) && yaw.is_finite()) {
            return Err(key("origin", "must hold finite numbers".to_owned()));
        }
        let negate = match raw.negate.ok_or_else(|| missing("negate", "0"))? {
            Flag::Bool(b) => b,
            Flag::Int(0) => false,
            Flag::Int(1) => true,
            Flag::Int(n) => return Err(key("negate", format!("= {n}: must be 0 or 1"))),
        };
        let thresh = |name: &'static str, value: Option<f64>, example: &str| {
            let v = value.ok_or_else(|| missing(name, example))?;
            if (0.0..=1.0).contains(&v) { Ok(v) } else { Err(key(name, format!("= {v}: must be in [0, 1]"))) }
        };
        let occupied_thresh = thresh("occupied_thresh", raw.occupied_thresh, "0.65")?;
        let free_thresh = thresh("free_thresh", raw.free_thresh, "0.196")?;
        if free_thresh > occupied_thresh {
            return Err(key(
                "free_thresh",
                format!(
                    "= {free_thresh} is above occupied_thresh = {occupied_thresh}: the thresholds are out of order \
                     (free_thresh <= occupied_thresh)"
                ),
            ));
        }
        let mode = match raw.mode.as_deref().map(str::trim) {
            None | Some("trinary") => Mode::Trinary,
            Some("scale") => Mode::Scale,
            Some("raw") => Mode::Raw,
            Some(other) => return Err(key("mode", format!("= `{other}`: must be `trinary`, `scale` or `raw`"))),
        };
        let image = path.parent().map_or_else(|| PathBuf::from(&image), |dir| dir.join(&image));
        Ok(MapFile {
            path: path.to_owned(),
            image,
            resolution,
            origin,
            yaw,
            negate,
            occupied_thresh,
            free_thresh,
            mode,
        })
    }
}

fn first_line(text: &str) -> String {
    text.lines().next().unwrap_or(text).trim().to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "image: flat.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.5, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    fn parse(text: &str) -> Result<MapFile, MapError> {
        MapFile::parse(Path::new("maps/flat.yaml"), text)
    }

    #[test]
    fn a_map_saver_file_reads() {
        let m = parse(GOOD).unwrap();
        assert_eq!(m.image, Path::new("maps/flat.pgm"));
        assert_eq!((m.resolution, m.origin, m.yaw, m.negate, m.mode), (0.05, [-1.5, 2.0], 0.0, false, Mode::Trinary));
        assert_eq!((m.occupied_thresh, m.free_thresh), (0.65, 0.196));
        let m = parse(&GOOD.replace("negate: 0", "negate: true").replace("trinary", "raw")).unwrap();
        assert_eq!((m.negate, m.mode), (true, Mode::Raw));
        let m = parse(&GOOD.replace("image: flat.pgm", "image: /abs/flat.png")).unwrap();
        assert_eq!(m.image, Path::new("/abs/flat.png"));
    }

    #[test]
    fn bad_files_are_refused_by_key() {
        let cases = [
            (GOOD.replace("resolution: 0.05\n", ""), "`resolution` is missing"),
            (GOOD.replace("0.05", "-0.05"), "`resolution` = -0.05: must be a number of metres a pixel above 0"),
            (GOOD.replace("0.196", "0.7"), "the thresholds are out of order"),
            (GOOD.replace("0.65", "1.5"), "`occupied_thresh` = 1.5: must be in [0, 1]"),
            (GOOD.replace("image: flat.pgm\n", ""), "`image` is missing"),
            (GOOD.replace("[-1.5, 2.0, 0.0]", "[1]"), "`origin` has 1 numbers"),
            (GOOD.replace("negate: 0", "negate: 2"), "`negate` = 2: must be 0 or 1"),
            (GOOD.replace("trinary", "fancy"), "`mode` = `fancy`"),
            ("image: [1, 2\n".to_owned(), "is not map_server YAML"),
        ];
        for (text, said) in cases {
            let err = parse(&text).unwrap_err().to_string();
            assert!(err.contains(said), "{said:?} not in {err:?}");
            assert!(err.contains("maps/flat.yaml"), "{err}");
        }
    }
}
