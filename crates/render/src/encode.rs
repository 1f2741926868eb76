//! RGB pictures in memory, the output formats, and PNG / GIF encoding.

use std::path::Path;

use crate::{Error, Result};

/// A picture as 8-bit RGB, row by row from the top left, no padding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes.
    pub rgb: Vec<u8>,
}

impl Image {
    /// A white picture.
    pub(crate) fn white(width: u32, height: u32) -> Image {
        Image { width, height, rgb: vec![255; (width * height * 3) as usize] }
    }

    /// The colour at `(x, y)`, `(0, 0)` the top-left pixel. Panics outside the picture.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(x < self.width && y < self.height, "pixel ({x},{y}) outside {}x{}", self.width, self.height);
        let i = ((y * self.width + x) * 3) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The picture as a PNG file's bytes.
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|e| Error::Encode(e.to_string()))?;
        writer.write_image_data(&self.rgb).map_err(|e| Error::Encode(e.to_string()))?;
        writer.finish().map_err(|e| Error::Encode(e.to_string()))?;
        Ok(out)
    }
}

/// An output format, from a file name's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.png`
    Png,
    /// `.svg`
    Svg,
    /// `.gif` (animated for replays)
    Gif,
    /// `.txt` (a policy map's text form)
    Txt,
}

impl Format {
    /// The format of `path` (by its extension, any case), if it is one of `allowed`;
    /// otherwise an error naming the file and the extensions accepted.
    pub fn of_path(path: &Path, allowed: &[Format]) -> Result<Format> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let format = match ext.as_deref() {
            Some("png") => Some(Format::Png),
            Some("svg") => Some(Format::Svg),
            Some("gif") => Some(Format::Gif),
            Some("txt") => Some(Format::Txt),
            _ => None,
        };
        match format {
            Some(f) if allowed.contains(&f) => Ok(f),
            _ => Err(Error::Format { path: path.to_owned(), allowed: Format::names(allowed) }),
        }
    }

    /// The extension, without the dot.
    pub const fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
            Format::Gif => "gif",
            Format::Txt => "txt",
        }
    }

    fn names(allowed: &[Format]) -> &'static str {
        match allowed {
            [Format::Png, Format::Svg] => "`.png` or `.svg`",
            [Format::Gif, Format::Png, Format::Svg] => "`.gif`, `.png` or `.svg`",
            [Format::Png, Format::Svg, Format::Txt] => "`.png`, `.svg` or `.txt`",
            _ => "`.png`, `.svg` or `.gif`",
        }
    }
}

/// Writes `bytes` to `path`, naming the file in the error.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).map_err(|source| Error::Io { path: path.to_owned(), source })
}

/// An animated GIF that loops forever: each frame shown `delay_cs` hundredths of a
/// second, the last one `last_delay_cs`. All frames must have the first one's size.
pub fn gif_bytes(frames: &[Image], delay_cs: u16, last_delay_cs: u16) -> Result<Vec<u8>> {
    let first = frames.first().ok_or_else(|| Error::Empty("an animation needs at least one frame".to_owned()))?;
    let (w, h) = (first.width, first.height);
    let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
        return Err(Error::TooLargeForGif { width: w, height: h });
    };
    let mut out = Vec::new();
    {
        let encode = |e: gif::EncodingError| Error::Encode(e.to_string());
        let mut encoder = gif::Encoder::new(&mut out, w16, h16, &[]).map_err(encode)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(encode)?;
        for (i, image) in frames.iter().enumerate() {
            assert_eq!((image.width, image.height), (w, h), "every frame has the size of the first");
            // Speed 10 of 1..=30: the pictures are flat colours plus anti-aliased text,
            // which NeuQuant keeps well at this speed.
            let mut frame = gif::Frame::from_rgb_speed(w16, h16, &image.rgb, 10);
            frame.delay = if i + 1 == frames.len() { last_delay_cs } else { delay_cs };
            encoder.write_frame(&frame).map_err(encode)?;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_come_from_the_extension() {
        let both = [Format::Png, Format::Svg];
        assert_eq!(Format::of_path(Path::new("a/b.PNG"), &both).unwrap(), Format::Png);
        assert_eq!(Format::of_path(Path::new("b.svg"), &both).unwrap(), Format::Svg);
        let err = Format::of_path(Path::new("b.gif"), &both).unwrap_err();
        assert_eq!(err.to_string(), "cannot tell the picture format of `b.gif`: its name must end in `.png` or `.svg`");
        assert!(Format::of_path(Path::new("noext"), &both).is_err());
    }

    #[test]
    fn png_round_trips() {
        let mut image = Image::white(3, 2);
        image.rgb[3..6].copy_from_slice(&[1, 2, 3]);
        let bytes = image.to_png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(&buf[..info.buffer_size()], &image.rgb[..]);
        assert_eq!(image.pixel(1, 0), [1, 2, 3]);
    }
}
