//! Frame labels on hand-made scenes, through the same camera the dataset writer uses: an
//! object within 1 m is `near` and fills the cells it covers, one 2.5 m away is only in view,
//! one behind a wall is not labelled, the cell map shows a wall where it is, and coarse depth
//! is the known distance to it.

use promptnav::dataset::{FrameCamera, FrameLabels, LabelSet};
use promptnav::env::bank::HouseBank;
use promptnav::house::assets::AssetLibrary;
use promptnav::house::{fixture, HouseSpec, Pose};
use promptnav::mjcf::robot::Robot;

const RED: [f32; 4] = [0.9, 0.1, 0.1, 1.0];
const G: usize = 7;

fn labels() -> LabelSet {
    LabelSet::from_library(AssetLibrary::builtin())
}

/// The labels of one 224 × 224 frame of `house` from `pose`, on a 7 × 7 grid.
fn capture(house: HouseSpec, pose: Pose) -> FrameLabels {
    let id = house.id.clone();
    let bank = HouseBank::from_specs(vec![house], Robot::builtin()).unwrap();
    let mut cam = FrameCamera::new(bank.get(&id).unwrap(), &labels(), 224, 224, G as u32).unwrap();
    let (rgb, l) = cam.capture(pose).unwrap();
    assert_eq!(rgb.len(), 224 * 224 * 3);
    l
}

fn class(name: &str) -> u16 {
    let l = labels();
    let k = l.categories.iter().position(|c| c == name);
    k.or_else(|| l.structure_class(name)).unwrap() as u16
}

fn facing_x(x: f64, y: f64) -> Pose {
    Pose {
        x,
        y,
        yaw_deg: 0.0,
        pitch_deg: 0.0,
    }
}

#[test]
fn an_object_within_1_m_is_near_and_fills_the_cells_it_covers() {
    let mut h = fixture::single_room();
    // a 0.6 m wide, 1.2 m tall pillar whose front face is 0.65 m ahead of the robot at (1, 1.5)
    // (the camera is 0.02 m ahead of the base, so 0.63 m from it): it spans ±0.3 / 0.63 in
    // tangent, 0.58 of the half-width of the 79° view (columns 0.21–0.79 of the frame), from
    // above row 1 down past the bottom edge
    fixture::with_box(&mut h, "Vase", 1, 1.8, 1.5, 0.0, [0.15, 0.3, 0.6], RED);
    let l = capture(h, facing_x(1.0, 1.5));
    let vase = class("Vase");
    assert_eq!(l.near, vec![vase]);
    assert_eq!(l.in_view, vec![vase]);
    for row in 1..G {
        for col in 0..G {
            let c = l.cells[row * G + col];
            if (2..=4).contains(&col) {
                assert_eq!(c, vase, "cell ({row}, {col})");
            }
            if col == 0 || col == 6 {
                assert_ne!(c, vase, "cell ({row}, {col})");
            }
        }
    }
    let centre = l.depth_m[3 * G + 3];
    assert!((centre - 0.63).abs() < 0.02, "centre depth {centre}");
}

#[test]
fn an_object_2_5_m_away_is_in_view_but_not_near() {
    let mut h = fixture::single_room();
    // its near face at x = 3.5: 2.5 m from the robot at x = 1
    fixture::with_box(&mut h, "Vase", 1, 3.6, 1.5, 0.0, [0.1, 0.2, 0.5], RED);
    let l = capture(h, facing_x(1.0, 1.5));
    assert_eq!(l.in_view, vec![class("Vase")]);
    assert!(l.near.is_empty(), "{:?}", l.near);
}

#[test]
fn an_object_behind_a_wall_is_not_labelled_even_within_1_m() {
    let mut h = fixture::two_rooms();
    // behind the solid part of the wall x = 4 (the doorway spans y ∈ [1, 2]), 0.9 m from the
    // robot at x = 3.6
    fixture::with_box(&mut h, "Vase", 2, 4.6, 0.5, 0.0, [0.1, 0.1, 0.5], RED);
    let l = capture(h, facing_x(3.6, 0.5));
    assert!(l.in_view.is_empty() && l.near.is_empty(), "{l:?}");
    let categories = labels().num_categories() as u16;
    assert!(l.cells.iter().all(|&c| c >= categories), "{:?}", l.cells);
}

#[test]
fn the_cell_map_shows_the_wall_where_it_is_and_depth_is_its_distance() {
    // from (1, 1.5) facing +x the far wall's face is 2.92 m from the camera; the camera (0.87 m
    // high, 63.5° vertical view) sees the floor below 16.6° down, i.e. the bottom 26% of the
    // frame in the middle columns and the bottom 10% at the edges, where the side walls are
    let l = capture(fixture::single_room(), facing_x(1.0, 1.5));
    let (wall, floor) = (class("Wall"), class("Floor"));
    for col in 0..G {
        for row in 0..=4 {
            assert_eq!(l.cells[row * G + col], wall, "cell ({row}, {col})");
        }
        assert_eq!(l.cells[6 * G + col], floor, "cell (6, {col})");
    }
    for row in 1..=4 {
        let d = l.depth_m[row * G + 3];
        assert!((d - 2.92).abs() < 0.02, "row {row}: depth {d}");
        assert_eq!(l.depth_valid[row * G + 3], 1.0);
    }
    assert!(l.in_view.is_empty());
}
