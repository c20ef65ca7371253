//! One labelled frame from a pose: the robot is placed at the pose, one segmentation render
//! and one RGB + depth render (a single draw) are taken from its camera, and the labeller turns
//! them into [`FrameLabels`]. One `FrameCamera` per house and worker thread (it owns an EGL
//! context).

use super::labels::{FrameLabels, LabelSet, Labeller};
use super::DatasetError;
use crate::env::bank::LoadedHouse;
use crate::env::nav::objects_near;
use crate::house::Pose;
use crate::render::camera::{Renderer, View};
use mujoco_rs::prelude::{MjData, MjModel};
use std::sync::Arc;

/// A robot camera over one house that returns frames with their labels.
pub struct FrameCamera {
    house: Arc<LoadedHouse>,
    renderer: Renderer,
    data: MjData<Arc<MjModel>>,
    labeller: Labeller,
    seg: Vec<i32>,
}

impl std::fmt::Debug for FrameCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FrameCamera({}, {:?})",
            self.house.world.house.id, self.renderer
        )
    }
}

impl FrameCamera {
    /// A `width × height` camera over `house`, labelling on a `grid × grid` cell map.
    ///
    /// # Errors
    /// No EGL device or a bad size ([`DatasetError::Render`]), or an object whose category is
    /// not in `labels` ([`DatasetError::Category`]).
    pub fn new(
        house: Arc<LoadedHouse>,
        labels: &LabelSet,
        width: u32,
        height: u32,
        grid: u32,
    ) -> Result<FrameCamera, DatasetError> {
        let world = &house.world;
        let labeller = Labeller::new(labels, &world.house, &world.geom_owner, grid as usize)?;
        let renderer = Renderer::new(&world.model, width, height)?;
        let data = world.make_data();
        Ok(FrameCamera {
            house,
            renderer,
            data,
            labeller,
            seg: Vec::new(),
        })
    }

    /// The frame seen from `pose`: RGB `(h × w × 3) u8` and its labels.
    ///
    /// # Errors
    /// A rendering failure.
    pub fn capture(&mut self, pose: Pose) -> Result<(Vec<u8>, FrameLabels), DatasetError> {
        let world = &self.house.world;
        world.set_pose(&mut self.data, pose);
        self.renderer
            .segmentation(&mut self.data, View::Robot, &mut self.seg)?;
        let (w, h) = (self.renderer.width(), self.renderer.height());
        let (rgb, depth) = self.renderer.rgb_depth(&mut self.data, View::Robot)?;
        let near = objects_near(&world.house, pose.x, pose.y);
        let labels = self.labeller.label(&self.seg, depth, w, h, &near);
        Ok((rgb.to_vec(), labels))
    }
}
