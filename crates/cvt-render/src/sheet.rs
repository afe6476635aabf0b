//! A contact sheet: pictures of one size, each shrunk by a whole factor (box filter), tiled in
//! rows on white.

use crate::RenderError;

/// One RGB picture: bytes row by row, width, height.
pub type Picture = (Vec<u8>, u32, u32);

/// The pictures `frames` (all of one size) shrunk by `shrink` and tiled `columns` to a row,
/// with a white gap of 4 pixels. An error for no pictures, pictures of different sizes or a
/// zero `columns` / `shrink`.
pub fn contact_sheet(
    frames: &[Picture],
    columns: u32,
    shrink: u32,
) -> Result<Picture, RenderError> {
    let Some((_, w, h)) = frames.first().map(|f| (0, f.1, f.2)) else {
        return Err(RenderError::Input("a contact sheet of no pictures".into()));
    };
    if columns == 0
        || shrink == 0
        || frames
            .iter()
            .any(|f| f.1 != w || f.2 != h || f.0.len() != (3 * w * h) as usize)
    {
        return Err(RenderError::Input(
            "contact sheet: pictures of different sizes, or no columns".into(),
        ));
    }
    let (tw, th, gap) = (w / shrink, h / shrink, 4u32);
    let rows = (frames.len() as u32).div_ceil(columns);
    let cols = columns.min(frames.len() as u32);
    let (sw, sh) = (cols * tw + (cols + 1) * gap, rows * th + (rows + 1) * gap);
    let mut out = vec![255u8; (3 * sw * sh) as usize];
    for (k, (rgb, _, _)) in frames.iter().enumerate() {
        let (cx, cy) = (k as u32 % columns, k as u32 / columns);
        let (x0, y0) = (gap + cx * (tw + gap), gap + cy * (th + gap));
        for y in 0..th {
            for x in 0..tw {
                let px = box_mean(rgb, w, x * shrink, y * shrink, shrink);
                let o = (3 * ((y0 + y) * sw + x0 + x)) as usize;
                out[o..o + 3].copy_from_slice(&px);
            }
        }
    }
    Ok((out, sw, sh))
}

/// The mean colour of the `n × n` block at `(x, y)` of a picture `w` wide.
fn box_mean(rgb: &[u8], w: u32, x: u32, y: u32, n: u32) -> [u8; 3] {
    let mut sum = [0u32; 3];
    for dy in 0..n {
        for dx in 0..n {
            let o = (3 * ((y + dy) * w + x + dx)) as usize;
            for c in 0..3 {
                sum[c] += u32::from(rgb[o + c]);
            }
        }
    }
    sum.map(|s| (s / (n * n)) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_shrunk_pictures_in_rows() {
        let red = ([200u8, 0, 0].repeat(16), 4, 4);
        let blue = ([0u8, 0, 100].repeat(16), 4, 4);
        let (rgb, w, h) = contact_sheet(&[red.clone(), blue, red], 2, 2).unwrap();
        // 2 columns of 2 px + 3 gaps of 4; 2 rows
        assert_eq!((w, h), (16, 16));
        let at = |x: u32, y: u32| &rgb[(3 * (y * w + x)) as usize..(3 * (y * w + x) + 3) as usize];
        assert_eq!(at(4, 4), &[200, 0, 0]);
        assert_eq!(at(10, 4), &[0, 0, 100]);
        assert_eq!(at(4, 10), &[200, 0, 0]);
        assert_eq!(at(10, 10), &[255, 255, 255]);
        assert!(contact_sheet(&[], 2, 2).is_err());
    }
}
