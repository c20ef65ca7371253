//! Trajectory pictures: replay recorded poses through the robot camera into an egocentric
//! filmstrip (PNG grid) or animated GIF, with a box around every visible object drawn from the
//! segmentation render (the target's goal instances in a distinct colour, labelled), and
//! top-down maps with several trajectories overlaid (collision points marked).

use super::camera::{RenderError, Renderer, View};
use super::font::draw_text_with_halo;
use super::raster::fill_rect;
use super::topdown::{render_topdown, TopDownStyle, Trajectory};
use crate::house::{HouseSpec, Pose};
use crate::sim::{GeomOwner, World};
use image::{Rgb, RgbImage};

/// Colour of the target's boxes.
pub const TARGET_BOX: [u8; 3] = [255, 40, 40];
/// Colour of other visible objects' boxes.
pub const OBJECT_BOX: [u8; 3] = [40, 200, 255];

/// A 2-pixel frame around the pixels `x0..=x1` × `y0..=y1`, as raster rectangles: each band is
/// 2 pixels wide even on a box narrower than 4 pixels (it then reaches past the box's far side).
fn frame_box(img: &mut RgbImage, [x0, y0, x1, y1]: [usize; 4], c: [u8; 3]) {
    let [x0, y0, x1, y1] = [x0, y0, x1, y1].map(|v| v as f64);
    fill_rect(img, [x0, y0], [x1 + 1.0, y0 + 2.0], c);
    fill_rect(img, [x0, y1 - 1.0], [x1 + 1.0, y1 + 1.0], c);
    fill_rect(img, [x0, y0], [x0 + 2.0, y1 + 1.0], c);
    fill_rect(img, [x1 - 1.0, y0], [x1 + 1.0, y1 + 1.0], c);
}

/// Renders one egocentric frame at `pose` with boxes around visible objects (pixel extents
/// of each object in the segmentation); `goals` are object indices drawn as targets.
///
/// # Errors
/// A rendering failure.
pub fn annotated_frame(
    world: &World,
    renderer: &mut Renderer,
    pose: Pose,
    goals: &[usize],
) -> Result<RgbImage, RenderError> {
    let mut d = world.make_data();
    world.set_pose(&mut d, pose);
    let (w, h) = (renderer.width(), renderer.height());
    let rgb = renderer.rgb(&mut d, View::Robot)?.to_vec();
    let mut seg = Vec::new();
    renderer.segmentation(&mut d, View::Robot, &mut seg)?;
    let mut img = RgbImage::from_raw(w as u32, h as u32, rgb).expect("frame matches its size");
    // pixel extents per object
    let mut boxes: std::collections::BTreeMap<usize, [usize; 4]> = Default::default();
    for (k, &g) in seg.iter().enumerate() {
        if let Some(GeomOwner::Object(i)) = usize::try_from(g)
            .ok()
            .and_then(|g| world.geom_owner.get(g))
        {
            let (x, y) = (k % w, k / w);
            let b = boxes.entry(*i).or_insert([x, y, x, y]);
            b[0] = b[0].min(x);
            b[1] = b[1].min(y);
            b[2] = b[2].max(x);
            b[3] = b[3].max(y);
        }
    }
    for (i, b) in &boxes {
        let target = goals.contains(i);
        let c = if target { TARGET_BOX } else { OBJECT_BOX };
        frame_box(&mut img, *b, c);
        if target || w >= 200 {
            let label = &world.house.objects[*i].category;
            draw_text_with_halo(
                &mut img,
                b[0] as i32 + 2,
                b[1] as i32 + 2,
                label,
                c,
                [0, 0, 0],
                1,
            );
        }
    }
    Ok(img)
}

/// Frames along `poses` (x, y, yaw_deg, pitch_deg), every `stride`-th plus the last.
///
/// # Errors
/// A rendering failure.
pub fn frames(
    world: &World,
    renderer: &mut Renderer,
    poses: &[[f64; 4]],
    goals: &[usize],
    stride: usize,
) -> Result<Vec<RgbImage>, RenderError> {
    let stride = stride.max(1);
    let mut idx: Vec<usize> = (0..poses.len()).step_by(stride).collect();
    if let Some(&last) = idx.last() {
        if last + 1 != poses.len() && !poses.is_empty() {
            idx.push(poses.len() - 1);
        }
    }
    idx.into_iter()
        .map(|k| {
            let p = poses[k];
            let pose = Pose {
                x: p[0],
                y: p[1],
                yaw_deg: p[2],
                pitch_deg: p[3],
            };
            let mut img = annotated_frame(world, renderer, pose, goals)?;
            let y = img.height() as i32 - 12;
            draw_text_with_halo(
                &mut img,
                3,
                y,
                &format!("t={k}"),
                [255, 255, 255],
                [0, 0, 0],
                1,
            );
            Ok(img)
        })
        .collect()
}

/// About `max_frames` annotated frames along a recorded trajectory (every `len / max_frames`-th
/// pose plus the last), rendered `size × size` with a renderer of its own.
///
/// # Errors
/// A rendering failure.
pub fn trajectory_frames(
    world: &World,
    poses: &[[f64; 4]],
    goals: &[usize],
    size: u32,
    max_frames: usize,
) -> Result<Vec<RgbImage>, RenderError> {
    let mut r = Renderer::new(&world.model, size, size)?;
    let stride = (poses.len() / max_frames.max(1)).max(1);
    frames(world, &mut r, poses, goals, stride)
}

/// A filmstrip: frames in a grid of `columns`, separated by 2 px.
pub fn filmstrip(frames: &[RgbImage], columns: usize) -> RgbImage {
    let Some(first) = frames.first() else {
        return RgbImage::new(1, 1);
    };
    let (w, h) = first.dimensions();
    let cols = columns.clamp(1, frames.len()) as u32;
    let rows = (frames.len() as u32).div_ceil(cols);
    let mut out = RgbImage::from_pixel(cols * (w + 2), rows * (h + 2), Rgb([20, 20, 20]));
    for (k, f) in frames.iter().enumerate() {
        let (c, r) = (k as u32 % cols, k as u32 / cols);
        image::imageops::replace(&mut out, f, (c * (w + 2)) as i64, (r * (h + 2)) as i64);
    }
    out
}

/// Encodes frames as an animated GIF (looping, `delay_ms` per frame).
///
/// # Errors
/// Encoding failed.
pub fn gif(frames: &[RgbImage], delay_ms: u32) -> Result<Vec<u8>, image::ImageError> {
    let mut out = Vec::new();
    {
        let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut out, 10);
        enc.set_repeat(image::codecs::gif::Repeat::Infinite)?;
        for f in frames {
            let rgba = image::DynamicImage::ImageRgb8(f.clone()).to_rgba8();
            let delay = image::Delay::from_numer_denom_ms(delay_ms, 1);
            enc.encode_frame(image::Frame::from_parts(rgba, 0, 0, delay))?;
        }
    }
    Ok(out)
}

/// One labelled run for [`trajectories_map`]: label, poses (x, y, yaw_deg, pitch_deg) and
/// collision points (x, y).
pub type LabelledRun = (String, Vec<[f64; 4]>, Vec<[f64; 2]>);

/// A top-down map of `house` with labelled trajectories (x, y, yaw_deg, pitch_deg poses) and
/// their collision points; `targets` names categories drawn as targets.
pub fn trajectories_map(house: &HouseSpec, runs: &[LabelledRun], targets: &[String]) -> RgbImage {
    let overlays: Vec<Trajectory> = runs
        .iter()
        .map(|(label, poses, collisions)| Trajectory {
            label: label.clone(),
            colour: None,
            poses: poses
                .iter()
                .map(|p| [p[0], p[1], p[2].to_radians()])
                .collect(),
            collisions: collisions.clone(),
        })
        .collect();
    let style = TopDownStyle {
        targets: targets.to_vec(),
        ..TopDownStyle::default()
    };
    render_topdown(house, &overlays, &style)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filmstrip_lays_frames_in_a_grid() {
        let a = RgbImage::from_pixel(4, 3, Rgb([255, 0, 0]));
        let b = RgbImage::from_pixel(4, 3, Rgb([0, 255, 0]));
        let s = filmstrip(&[a.clone(), b.clone(), a], 2);
        assert_eq!(s.dimensions(), (12, 10));
        assert_eq!(s.get_pixel(0, 0).0, [255, 0, 0]);
        assert_eq!(s.get_pixel(6, 0).0, [0, 255, 0]);
        assert_eq!(s.get_pixel(0, 5).0, [255, 0, 0]);
        assert_eq!(s.get_pixel(6, 5).0, [20, 20, 20]);
        let g = gif(&[b], 100).unwrap();
        assert_eq!(&g[..6], b"GIF89a");
    }
}
