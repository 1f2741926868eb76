//! A map's image read as `map_server` reads it: each pixel free, occupied or unknown.

use image::{DynamicImage, ImageFormat, ImageReader, Limits};

use crate::{MapError, MapFile, Mode};

/// What a pixel of the map holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pixel {
    /// Free space (occupancy 0).
    Free,
    /// Occupied, wholly or in part (occupancy 1 to 100).
    Occupied,
    /// Not seen (occupancy -1).
    Unknown,
}

/// The largest image read, in pixels a side: a 32,768-pixel side at 1 cm is 327 m.
pub const MAX_IMAGE_SIDE: u32 = 32_768;

/// The map's pixels and where they lie.
#[derive(Debug, Clone, PartialEq)]
pub struct Occupancy {
    /// Columns of the image.
    pub width: u32,
    /// Rows of the image.
    pub height: u32,
    /// Row by row from the image's top row, as the image stores them.
    pub pixels: Vec<Pixel>,
    /// Metres a pixel.
    pub resolution: f64,
    /// The image's lower-left corner in the map frame, metres.
    pub origin: [f64; 2],
    /// The image's rotation in the map frame, radians.
    pub yaw: f64,
}

impl Occupancy {
    /// Reads the image `file` names and classifies its pixels. The image must be PGM
    /// or PNG (by its content, whatever its name).
    pub fn read(file: &MapFile) -> Result<Occupancy, MapError> {
        let bytes = std::fs::read(&file.image).map_err(|e| MapError::Image {
            path: file.path.clone(),
            image: file.image.clone(),
            reason: e.to_string(),
        })?;
        Occupancy::decode(&bytes, file)
    }

    /// The image `file` names, given as its bytes: PGM or PNG by its content, at most
    /// [`MAX_IMAGE_SIDE`] pixels a side.
    pub fn decode(bytes: &[u8], file: &MapFile) -> Result<Occupancy, MapError> {
        let bad = |reason: String| MapError::Image { path: file.path.clone(), image: file.image.clone(), reason };
        let mut reader =
            ImageReader::new(std::io::Cursor::new(bytes)).with_guessed_format().map_err(|e| bad(e.to_string()))?;
        match reader.format() {
            Some(ImageFormat::Png | ImageFormat::Pnm) => {}
            Some(other) => return Err(bad(format!("it is {other:?}, not PGM or PNG: save the map as PGM or PNG"))),
            None => return Err(bad("it is not a PGM or PNG image".to_owned())),
        }
        let mut limits = Limits::default();
        limits.max_image_width = Some(MAX_IMAGE_SIDE);
        limits.max_image_height = Some(MAX_IMAGE_SIDE);
        reader.limits(limits);
        let image = reader.decode().map_err(|e| bad(e.to_string()))?;
        Ok(Occupancy::classify(&image, file))
    }

    /// The pixels of `image` read with `file`'s mode, negate and thresholds, as
    /// `map_server` does: a pixel's shade is the mean of its colour channels (and of
    /// its opacity in trinary mode, when it has one) in [0, 1]; its occupancy is
    /// `1 - shade`, or `shade` with `negate`.
    pub fn classify(image: &DynamicImage, file: &MapFile) -> Occupancy {
        let alpha = image.color().has_alpha();
        let colour = image.color().has_color();
        let rgba = image.to_rgba16();
        let pixels = rgba
            .pixels()
            .map(|p| {
                let [r, g, b, a] = p.0.map(u32::from);
                let (sum, n) = match (colour, alpha && file.mode == Mode::Trinary) {
                    (true, true) => (r + g + b + a, 4),
                    (true, false) => (r + g + b, 3),
                    (false, true) => (r + a, 2),
                    (false, false) => (r, 1),
                };
                let shade = f64::from(sum) / f64::from(n * 65_535);
                let occ = if file.negate { shade } else { 1.0 - shade };
                if file.mode == Mode::Scale && a != 65_535 {
                    return Pixel::Unknown;
                }
                match file.mode {
                    Mode::Raw => match (shade * 255.0).round() {
                        0.0 => Pixel::Free,
                        v if (1.0..=100.0).contains(&v) => Pixel::Occupied,
                        _ => Pixel::Unknown,
                    },
                    _ if file.occupied_thresh < occ => Pixel::Occupied,
                    _ if occ < file.free_thresh => Pixel::Free,
                    Mode::Trinary => Pixel::Unknown,
                    Mode::Scale => {
                        // Between the thresholds: a cost of 0 to 100, occupied unless
                        // it rounds to 0.
                        let span = file.occupied_thresh - file.free_thresh;
                        if span <= 0.0 {
                            return Pixel::Unknown;
                        }
                        let cost = ((occ - file.free_thresh) / span * 100.0).round_ties_even();
                        if cost >= 1.0 { Pixel::Occupied } else { Pixel::Free }
                    }
                }
            })
            .collect();
        Occupancy {
            width: image.width(),
            height: image.height(),
            pixels,
            resolution: file.resolution,
            origin: file.origin,
            yaw: file.yaw,
        }
    }

    /// The pixel in column `i`, row `j` counted from the image's bottom row (the map
    /// frame's `y` runs up).
    pub fn at(&self, i: u32, j: u32) -> Pixel {
        self.pixels[((self.height - 1 - j) * self.width + i) as usize]
    }

    /// A point of the image frame (metres from its lower-left corner, `x` right, `y`
    /// up) in the map frame.
    pub fn to_map(&self, [x, y]: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        [self.origin[0] + c * x - s * y, self.origin[1] + s * x + c * y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{GrayImage, Luma, Rgba, RgbaImage};
    use std::path::Path;

    fn file(mode: &str, negate: u8) -> MapFile {
        let text = format!(
            "image: m.pgm\nmode: {mode}\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: {negate}\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
        );
        MapFile::parse(Path::new("m.yaml"), &text).unwrap()
    }

    #[test]
    fn pixels_are_read_as_map_server_reads_them() {
        // map_saver's values: 254 free, 0 occupied, 205 unknown; 100 is 0.61 occupied.
        let grey = GrayImage::from_fn(4, 1, |x, _| Luma([[254, 0, 205, 100][x as usize]]));
        let image = DynamicImage::ImageLuma8(grey);
        let trinary = Occupancy::classify(&image, &file("trinary", 0));
        assert_eq!(trinary.pixels, [Pixel::Free, Pixel::Occupied, Pixel::Unknown, Pixel::Unknown]);
        let negated = Occupancy::classify(&image, &file("trinary", 1));
        assert_eq!(negated.pixels, [Pixel::Occupied, Pixel::Free, Pixel::Occupied, Pixel::Unknown]);
        // Scale: 100 is a cost of (0.608 - 0.196) / (0.65 - 0.196) = 91, occupied; 205 a
        // cost of 0.02, which rounds to 0: free.
        let scale = Occupancy::classify(&image, &file("scale", 0));
        assert_eq!(scale.pixels, [Pixel::Free, Pixel::Occupied, Pixel::Free, Pixel::Occupied]);
        // Raw: the value is the occupancy in percent.
        let raw = DynamicImage::ImageLuma8(GrayImage::from_fn(4, 1, |x, _| Luma([[0, 1, 100, 101][x as usize]])));
        let raw = Occupancy::classify(&raw, &file("raw", 0));
        assert_eq!(raw.pixels, [Pixel::Free, Pixel::Occupied, Pixel::Occupied, Pixel::Unknown]);
    }

    #[test]
    fn colour_and_transparency_count_as_map_server_counts_them() {
        let rgba = RgbaImage::from_fn(3, 1, |x, _| match x {
            0 => Rgba([255, 255, 255, 255]),
            // Opaque mid grey: unknown in trinary.
            1 => Rgba([255, 0, 150, 255]),
            _ => Rgba([255, 255, 255, 0]),
        });
        let image = DynamicImage::ImageRgba8(rgba);
        let trinary = Occupancy::classify(&image, &file("trinary", 0));
        // The transparent white pixel: shade (3 * 255 + 0) / 4 = 0.75, occupancy 0.25.
        assert_eq!(trinary.pixels, [Pixel::Free, Pixel::Unknown, Pixel::Unknown]);
        let scale = Occupancy::classify(&image, &file("scale", 0));
        assert_eq!(scale.pixels[2], Pixel::Unknown, "a pixel that is not opaque is unknown in scale mode");
    }
}
