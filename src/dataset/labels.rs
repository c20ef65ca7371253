//! Per-frame labels from one segmentation render and one depth render of the same view: which
//! categories are in view (any distance) and visible within 1.0 m (the ObjectNav sense,
//! `docs/decisions.md#visibility`),
//! a coarse G × G map of the class covering most pixels of each cell, and coarse depth on the
//! same grid.
//!
//! Classes: the label set's categories (indices `0..C`, the 16 ObjectNav targets first in their
//! official order, then every other category of the asset library by name), followed by the
//! structure classes `Floor`, `Wall`, `Door`, `Ceiling` and `Nothing` (indices `C..C + 5`).
//! `Nothing` covers pixels where no geom is hit and robot geoms (hidden from the robot camera,
//! so never seen in practice).

use super::DatasetError;
use crate::house::assets::AssetLibrary;
use crate::house::{HouseSpec, TARGET_CATEGORIES};
use crate::sim::GeomOwner;
use serde::{Deserialize, Serialize};

/// The structure classes of the cell map, in class order after the categories.
pub const STRUCTURE_CLASSES: [&str; 5] = ["Floor", "Wall", "Door", "Ceiling", "Nothing"];

/// Offsets of the structure classes after the categories.
const FLOOR: usize = 0;
const WALL: usize = 1;
const DOOR: usize = 2;
const CEILING: usize = 3;
const NOTHING: usize = 4;

/// Depth is stored to the millimetre, valid fractions to 1e-4.
const DEPTH_STEP_M: f64 = 1e-3;
const FRACTION_STEP: f64 = 1e-4;

/// The names behind every class index (recorded in `dataset.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelSet {
    /// Category names, indices `0..C`: the 16 ObjectNav targets in their official order, then
    /// the library's other categories sorted by name.
    pub categories: Vec<String>,
    /// Structure class names, indices `C..C + len` in the cell map ([`STRUCTURE_CLASSES`]).
    pub structure: Vec<String>,
}

impl LabelSet {
    /// The label set of an asset library.
    pub fn from_library(lib: &AssetLibrary) -> LabelSet {
        let mut categories: Vec<String> = TARGET_CATEGORIES.iter().map(|c| c.to_string()).collect();
        categories.extend(
            lib.categories()
                .iter()
                .filter(|c| !crate::house::is_target(&c.name))
                .map(|c| c.name.clone()),
        );
        LabelSet {
            categories,
            structure: STRUCTURE_CLASSES.iter().map(|c| c.to_string()).collect(),
        }
    }

    /// Number of categories (C).
    pub fn num_categories(&self) -> usize {
        self.categories.len()
    }

    /// Number of cell-map classes (categories and structure classes).
    pub fn num_classes(&self) -> usize {
        self.categories.len() + self.structure.len()
    }

    /// Name of a cell-map class.
    pub fn class_name(&self, class: usize) -> Option<&str> {
        self.categories
            .iter()
            .chain(&self.structure)
            .nth(class)
            .map(String::as_str)
    }

    /// Index of a structure class (`Floor`, `Wall`, ...) in the cell map.
    pub fn structure_class(&self, name: &str) -> Option<usize> {
        let k = self.structure.iter().position(|s| s == name)?;
        Some(self.categories.len() + k)
    }
}

/// The labels of one frame. Category lists hold indices into [`LabelSet::categories`],
/// ascending; grids are `(G × G)` row-major, top row first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameLabels {
    /// Categories with ≥ 1 pixel of an instance whose AABB is within 1.0 m (x–y) of the robot.
    pub near: Vec<u16>,
    /// Categories with ≥ 1 pixel at any distance (a superset of `near`).
    pub in_view: Vec<u16>,
    /// Per cell, the class covering most of its pixels (ties: the lower index).
    pub cells: Vec<u16>,
    /// Per cell, the mean depth (m, along the optical axis) of its valid pixels; 0 when none.
    pub depth_m: Vec<f32>,
    /// Per cell, the fraction of its pixels that hit a geom (valid depth).
    pub depth_valid: Vec<f32>,
}

/// Turns a segmentation and a depth render of one house into [`FrameLabels`]; built once per
/// house, since it maps every geom id to its class up front.
#[derive(Debug, Clone)]
pub struct Labeller {
    categories: usize,
    classes: usize,
    grid: usize,
    /// Category of each object.
    object_class: Vec<u16>,
    /// Class of each geom id.
    geom_class: Vec<u16>,
    /// Object index of each geom id (`u32::MAX` for non-objects).
    geom_object: Vec<u32>,
}

impl Labeller {
    /// A labeller for `house`, whose geom ids belong to `owners` (`World::geom_owner`), on a
    /// `grid × grid` cell map.
    ///
    /// # Errors
    /// An object whose category is not in `labels` ([`DatasetError::Category`]).
    pub fn new(
        labels: &LabelSet,
        house: &HouseSpec,
        owners: &[GeomOwner],
        grid: usize,
    ) -> Result<Labeller, DatasetError> {
        let c = labels.num_categories();
        let mut object_class = Vec::with_capacity(house.objects.len());
        for o in &house.objects {
            let k = labels
                .categories
                .iter()
                .position(|n| *n == o.category)
                .ok_or_else(|| DatasetError::Category {
                    house: house.id.clone(),
                    object: o.id.clone(),
                    category: o.category.clone(),
                })?;
            object_class.push(k as u16);
        }
        let mut geom_class = Vec::with_capacity(owners.len());
        let mut geom_object = Vec::with_capacity(owners.len());
        for owner in owners {
            let (class, object) = match owner {
                GeomOwner::Object(i) => (object_class[*i] as usize, *i as u32),
                GeomOwner::Floor => (c + FLOOR, u32::MAX),
                GeomOwner::Wall(_) => (c + WALL, u32::MAX),
                GeomOwner::Door(_) => (c + DOOR, u32::MAX),
                GeomOwner::Ceiling => (c + CEILING, u32::MAX),
                GeomOwner::Robot => (c + NOTHING, u32::MAX),
            };
            geom_class.push(class as u16);
            geom_object.push(object);
        }
        Ok(Labeller {
            categories: c,
            classes: labels.num_classes(),
            grid,
            object_class,
            geom_class,
            geom_object,
        })
    }

    /// The labels of one view: `seg` (geom ids, −1 = nothing) and `depth` (metres) are
    /// `(height × width)` row-major renders of the same pose; `near` are the objects within
    /// 1.0 m of the robot (`env::nav::objects_near`).
    ///
    /// # Panics
    /// If the buffers do not hold `width × height` pixels (a programming error).
    pub fn label(
        &self,
        seg: &[i32],
        depth: &[f32],
        width: usize,
        height: usize,
        near: &[usize],
    ) -> FrameLabels {
        assert_eq!(seg.len(), width * height, "segmentation size");
        assert_eq!(depth.len(), width * height, "depth size");
        let g = self.grid;
        let nothing = (self.categories + NOTHING) as u16;
        let col_of: Vec<usize> = (0..width).map(|x| x * g / width).collect();
        let mut counts = vec![0u32; g * g * self.classes];
        let mut depth_sum = vec![0f64; g * g];
        let mut valid = vec![0u32; g * g];
        let mut pixels = vec![0u32; g * g];
        let mut seen = vec![false; self.object_class.len()];
        for y in 0..height {
            let row = y * g / height;
            for (x, col) in col_of.iter().enumerate() {
                let i = y * width + x;
                let cell = row * g + col;
                let geom = usize::try_from(seg[i])
                    .ok()
                    .filter(|&k| k < self.geom_class.len());
                let class = geom.map_or(nothing, |k| self.geom_class[k]);
                counts[cell * self.classes + class as usize] += 1;
                pixels[cell] += 1;
                if let Some(k) = geom {
                    if let Some(o) = seen.get_mut(self.geom_object[k] as usize) {
                        *o = true;
                    }
                    if depth[i].is_finite() {
                        depth_sum[cell] += f64::from(depth[i]);
                        valid[cell] += 1;
                    }
                }
            }
        }
        // categories: in view at any distance, and seen instances within 1 m
        let mut in_view = vec![false; self.categories];
        for cell_counts in counts.chunks_exact(self.classes) {
            for (k, &n) in cell_counts[..self.categories].iter().enumerate() {
                in_view[k] |= n > 0;
            }
        }
        let mut near_cat = vec![false; self.categories];
        for &o in near {
            if seen.get(o).copied().unwrap_or(false) {
                near_cat[self.object_class[o] as usize] = true;
            }
        }
        let indices = |flags: &[bool]| -> Vec<u16> {
            (0..flags.len())
                .filter(|&k| flags[k])
                .map(|k| k as u16)
                .collect()
        };
        // per cell: majority class, mean valid depth, valid fraction
        let round = |v: f64, step: f64| ((v / step).round() * step) as f32;
        let cells = counts
            .chunks_exact(self.classes)
            .map(|c| {
                let best = (0..c.len()).fold(0, |b, k| if c[k] > c[b] { k } else { b });
                if c[best] == 0 {
                    nothing
                } else {
                    best as u16
                }
            })
            .collect();
        let depth_m = (0..g * g)
            .map(|k| match valid[k] {
                0 => 0.0,
                n => round(depth_sum[k] / f64::from(n), DEPTH_STEP_M),
            })
            .collect();
        let depth_valid = (0..g * g)
            .map(|k| match pixels[k] {
                0 => 0.0,
                n => round(f64::from(valid[k]) / f64::from(n), FRACTION_STEP),
            })
            .collect();
        FrameLabels {
            near: indices(&near_cat),
            in_view: indices(&in_view),
            cells,
            depth_m,
            depth_valid,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixture;

    fn labels() -> LabelSet {
        LabelSet::from_library(AssetLibrary::builtin())
    }

    #[test]
    fn label_set_has_the_targets_first_then_the_rest_sorted_and_the_structure_classes() {
        let l = labels();
        assert_eq!(
            &l.categories[..16],
            &TARGET_CATEGORIES.map(String::from)[..]
        );
        let rest = &l.categories[16..];
        assert!(rest.windows(2).all(|w| w[0] < w[1]), "{rest:?}");
        assert_eq!(
            l.categories.len(),
            AssetLibrary::builtin().categories().len()
        );
        let c = l.num_categories();
        assert_eq!(l.structure_class("Floor"), Some(c));
        assert_eq!(l.structure_class("Nothing"), Some(c + 4));
        assert_eq!(l.class_name(c + 1), Some("Wall"));
        assert_eq!(l.class_name(10), Some("Mug"));
        assert_eq!(l.class_name(c + 5), None);
    }

    /// A 4 × 4 frame on a 2 × 2 grid: geom 0 = wall, 1 = floor, 2 and 3 = the two parts of
    /// object 0 (a Mug), 4 = object 1 (a Vase); −1 = nothing.
    fn labeller() -> (Labeller, LabelSet) {
        let mut h = fixture::single_room();
        let red = [0.9, 0.1, 0.1, 1.0];
        fixture::with_box(&mut h, "Mug", 1, 1.0, 1.0, 0.0, [0.1; 3], red);
        fixture::with_box(&mut h, "Vase", 1, 2.0, 1.0, 0.0, [0.1; 3], red);
        let owners = vec![
            GeomOwner::Wall("wall_000".into()),
            GeomOwner::Floor,
            GeomOwner::Object(0),
            GeomOwner::Object(0),
            GeomOwner::Object(1),
        ];
        let l = labels();
        (Labeller::new(&l, &h, &owners, 2).unwrap(), l)
    }

    #[test]
    fn cells_take_the_majority_class_and_depth_averages_valid_pixels() {
        let (lab, l) = labeller();
        let c = l.num_categories() as u16;
        #[rustfmt::skip]
        let seg = [
            0, 0, 2, 3,
            0, 1, 3, -1,
            1, 1, 4, 4,
            1, 1, 4, 0,
        ];
        #[rustfmt::skip]
        let depth = [
            2.0, 2.0, 1.0, 1.0,
            2.0, 3.0, 1.0, 9.0,
            1.5, 1.5, 2.5, 2.5,
            1.5, 1.5, 2.5, 4.5,
        ];
        let f = lab.label(&seg, &depth, 4, 4, &[0]);
        assert_eq!(f.cells, vec![c + 1, 10, c, 15]);
        assert_eq!(f.in_view, vec![10, 15]);
        // only object 0 (the Mug) is within 1 m
        assert_eq!(f.near, vec![10]);
        assert_eq!(f.depth_m, vec![2.25, 1.0, 1.5, 3.0]);
        assert_eq!(f.depth_valid, vec![1.0, 0.75, 1.0, 1.0]);
    }

    #[test]
    fn an_object_near_but_not_seen_is_not_labelled_and_empty_frames_are_nothing() {
        let (lab, l) = labeller();
        let nothing = l.structure_class("Nothing").unwrap() as u16;
        let f = lab.label(&[-1; 16], &[100.0; 16], 4, 4, &[0, 1]);
        assert!(f.near.is_empty() && f.in_view.is_empty());
        assert_eq!(f.cells, vec![nothing; 4]);
        assert_eq!(f.depth_m, vec![0.0; 4]);
        assert_eq!(f.depth_valid, vec![0.0; 4]);
    }

    #[test]
    fn uneven_sizes_split_cells_by_floor_division() {
        let (lab, _) = labeller();
        // 3 × 1 on a 2 × 2 grid: columns 0–1 → cell column 0 (a Mug–Vase tie goes to the
        // lower index, the Mug), column 2 → 1; the one pixel row → cell row 0
        let f = lab.label(&[2, 4, 4], &[1.0; 3], 3, 1, &[]);
        assert_eq!(&f.cells[..2], &[10, 15]);
        assert_eq!(f.depth_valid, vec![1.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn a_category_outside_the_label_set_is_refused_naming_it() {
        let mut h = fixture::single_room();
        fixture::with_box(&mut h, "Unicorn", 1, 1.0, 1.0, 0.0, [0.1; 3], [1.0; 4]);
        let e = Labeller::new(&labels(), &h, &[], 7).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("Unicorn") && msg.contains("obj_0000"), "{msg}");
    }
}
