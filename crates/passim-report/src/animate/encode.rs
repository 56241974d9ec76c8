//! The animated GIF: one fixed palette for every frame, and each frame after the first
//! stored as the rectangle that changed, with unchanged pixels transparent, so the file
//! stays small. Everything is deterministic: the same frames give the same bytes.

use std::borrow::Cow;
use std::collections::HashMap;

use crate::{OutputError, Result};

/// An [`OutputError::Failed`] with a formatted message.
macro_rules! anyhow {
    ($($arg:tt)*) => {
        OutputError::Failed(format!($($arg)*))
    };
}
use gif::{DisposalMethod, Encoder, Frame, Repeat};
use plotters::style::RGBColor;
use rayon::prelude::*;

use super::draw::{Frames, COLORS, HEIGHT, WIDTH};
use super::{Plan, FINAL_HOLD_CS};

/// Shades between white and each drawing colour (for anti-aliased text and edges).
const BLEND_STEPS: u8 = 8;

/// A fixed palette.
pub struct Palette {
    colors: Vec<[u8; 3]>,
}

impl Palette {
    /// The drawing colours, their blends with white and a grey ramp; the index after the
    /// last colour is the transparent one.
    pub fn new() -> Self {
        let mut colors: Vec<[u8; 3]> = Vec::new();
        let mut add = |c: [u8; 3]| {
            if !colors.contains(&c) {
                colors.push(c);
            }
        };
        for RGBColor(r, g, b) in COLORS {
            add([r, g, b]);
        }
        for RGBColor(r, g, b) in COLORS {
            for k in 1..BLEND_STEPS {
                let f = f64::from(k) / f64::from(BLEND_STEPS);
                let mix = |c: u8| (f * f64::from(c) + (1.0 - f) * 255.0).round() as u8;
                add([mix(r), mix(g), mix(b)]);
            }
        }
        for k in 0..32u16 {
            let v = (k * 255 / 31) as u8;
            add([v, v, v]);
        }
        assert!(
            colors.len() < 256,
            "the palette must leave room for the transparent index"
        );
        Self { colors }
    }

    /// The index that stands for "unchanged since the previous frame".
    pub fn transparent(&self) -> u8 {
        self.colors.len() as u8
    }

    /// The palette as the GIF wants it: RGB triples, the transparent entry last.
    pub fn bytes(&self) -> Vec<u8> {
        let mut out: Vec<u8> = self.colors.iter().flatten().copied().collect();
        out.extend([255, 0, 255]);
        out
    }

    /// The nearest palette entry to `c` (squared RGB distance; the first on a tie).
    pub fn index(&self, c: [u8; 3]) -> u8 {
        let d = |p: &[u8; 3]| -> i32 { (0..3).map(|k| (i32::from(p[k]) - i32::from(c[k])).pow(2)).sum() };
        self.colors
            .iter()
            .enumerate()
            .min_by_key(|(_, p)| d(p))
            .map(|(i, _)| i as u8)
            .unwrap_or(0)
    }

    /// The palette indices of an RGB image.
    pub fn quantize(&self, rgb: &[u8]) -> Vec<u8> {
        let mut cache: HashMap<[u8; 3], u8> = HashMap::new();
        let mut last: Option<([u8; 3], u8)> = None;
        rgb.chunks_exact(3)
            .map(|p| {
                let c = [p[0], p[1], p[2]];
                // Most pixels repeat their left neighbour's colour.
                match last {
                    Some((lc, li)) if lc == c => li,
                    _ => {
                        let i = *cache.entry(c).or_insert_with(|| self.index(c));
                        last = Some((c, i));
                        i
                    }
                }
            })
            .collect()
    }
}

/// Frames rendered and quantized at once (in parallel), then encoded in order.
const BATCH: usize = 16;

/// Encodes every frame of `frames` as one looping GIF.
pub fn encode_gif(frames: &Frames, plan: &Plan) -> Result<Vec<u8>> {
    let (w, h) = (WIDTH as usize, HEIGHT as usize);
    let palette = Palette::new();
    let clear = palette.transparent();
    let mut out = Vec::new();
    {
        let ge = |e: gif::EncodingError| anyhow!("cannot encode the GIF: {e}");
        let mut encoder = Encoder::new(&mut out, WIDTH as u16, HEIGHT as u16, &palette.bytes()).map_err(ge)?;
        encoder.set_repeat(Repeat::Infinite).map_err(ge)?;
        let mut previous: Option<Vec<u8>> = None;
        for batch in (0..frames.len()).collect::<Vec<_>>().chunks(BATCH) {
            let images: Vec<Result<Vec<u8>>> = batch
                .par_iter()
                .map(|&k| {
                    let mut rgb = vec![0u8; w * h * 3];
                    frames.render(k, &mut rgb)?;
                    Ok(palette.quantize(&rgb))
                })
                .collect();
            for (&k, current) in batch.iter().zip(images) {
                let current = current?;
                let delay = if k + 1 == frames.len() {
                    plan.delay_cs.max(FINAL_HOLD_CS)
                } else {
                    plan.delay_cs
                };
                let frame = match &previous {
                    None => Frame {
                        width: WIDTH as u16,
                        height: HEIGHT as u16,
                        buffer: Cow::Borrowed(&current),
                        delay,
                        dispose: DisposalMethod::Keep,
                        ..Frame::default()
                    },
                    Some(prev) => changed_rect(prev, &current, w, clear, delay),
                };
                encoder.write_frame(&frame).map_err(ge)?;
                drop(frame);
                previous = Some(current);
            }
        }
        encoder.into_inner().map_err(ge)?;
    }
    Ok(out)
}

/// The part of `current` that differs from `prev`: its bounding rectangle, with the
/// pixels that did not change set to `clear` (transparent). An unchanged frame is one
/// transparent pixel.
fn changed_rect(prev: &[u8], current: &[u8], w: usize, clear: u8, delay: u16) -> Frame<'static> {
    let h = current.len() / w;
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0usize, 0usize);
    for y in 0..h {
        let row = y * w..(y + 1) * w;
        let (a, b) = (&prev[row.clone()], &current[row]);
        if a == b {
            continue;
        }
        let first = a.iter().zip(b).position(|(p, c)| p != c).unwrap_or(0);
        let last = w - 1 - a.iter().zip(b).rev().position(|(p, c)| p != c).unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut buffer = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * w + x;
            buffer.push(if prev[i] == current[i] { clear } else { current[i] });
        }
    }
    Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        buffer: Cow::Owned(buffer),
        transparent: Some(clear),
        delay,
        dispose: DisposalMethod::Keep,
        ..Frame::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_maps_drawing_colours_exactly_and_others_to_the_nearest() {
        let p = Palette::new();
        for RGBColor(r, g, b) in COLORS {
            let i = p.index([r, g, b]) as usize;
            assert_eq!(p.colors[i], [r, g, b]);
        }
        let near_white = p.index([254, 254, 253]) as usize;
        assert_eq!(p.colors[near_white], [255, 255, 255]);
        assert_eq!(p.bytes().len(), 3 * (p.colors.len() + 1));
        assert!(p.transparent() as usize == p.colors.len());
        let image = [255, 255, 255, 255, 255, 255, 0, 0, 1, 31, 119, 180];
        let expected: Vec<u8> = [[255, 255, 255], [255, 255, 255], [0, 0, 1], [31, 119, 180]]
            .iter()
            .map(|c| p.index(*c))
            .collect();
        assert_eq!(p.quantize(&image), expected);
        assert_eq!(p.colors[expected[2] as usize], [0, 0, 0]);
    }

    #[test]
    fn changed_rect_covers_exactly_the_changed_pixels() {
        let w = 5;
        let prev = vec![0u8; 20];
        let mut cur = prev.clone();
        cur[6] = 3; // (1, 1)
        cur[13] = 4; // (3, 2)
        let f = changed_rect(&prev, &cur, w, 9, 10);
        assert_eq!((f.left, f.top, f.width, f.height), (1, 1, 3, 2));
        assert_eq!(f.buffer.as_ref(), &[3, 9, 9, 9, 9, 4]);
        let same = changed_rect(&prev, &prev, w, 9, 10);
        assert_eq!((same.width, same.height), (1, 1));
        assert_eq!(same.buffer.as_ref(), &[9]);
    }
}
