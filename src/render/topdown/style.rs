//! How a map is drawn: [`TopDownStyle`] (scale, margin, labels, mark sizes, targets, colours)
//! and the limits its scale is clamped to.

use super::palette::TopDownColours;

/// Default scale in pixels per metre.
pub const DEFAULT_PX_PER_M: f64 = 40.0;
/// Smallest and largest scale accepted, in pixels per metre; others are clamped.
pub const PX_PER_M_RANGE: [f64; 2] = [1.0, 1000.0];
/// Largest image side in pixels (map part); a house that would be larger at the requested
/// scale is drawn at the largest scale that fits.
pub const MAX_SIDE_PX: u32 = 8192;

/// How a map is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct TopDownStyle {
    /// Scale in pixels per metre. Default [`DEFAULT_PX_PER_M`] (40). Values outside
    /// [`PX_PER_M_RANGE`] are clamped and non-finite ones replaced by the default.
    pub px_per_m: f64,
    /// Empty border around the house, in pixels (at most a quarter of [`MAX_SIDE_PX`]).
    /// Default 24.
    pub margin_px: u32,
    /// Whether objects get category labels. Default true.
    pub labels: bool,
    /// Font scale of labels and legend (1 = 5 × 7-pixel capitals; 0 hides labels and the
    /// legend). Default 1.
    pub label_scale: u32,
    /// Size of overlay marks (trajectory lines and dots, arrowheads, collision crosses)
    /// relative to the defaults (a 2.5-px line, 9-px arrowhead, 8-px cross); clamped to
    /// 0.25..=10, non-finite values mean 1. Default 1.
    pub mark_scale: f64,
    /// Whether the legend lists the room types present, besides the trajectories. Default
    /// false.
    pub room_legend: bool,
    /// Object categories or object ids to mark as targets (framed, always labelled). Default
    /// empty.
    pub targets: Vec<String>,
    /// Colours.
    pub colours: TopDownColours,
}

impl Default for TopDownStyle {
    fn default() -> Self {
        TopDownStyle {
            px_per_m: DEFAULT_PX_PER_M,
            margin_px: 24,
            labels: true,
            label_scale: 1,
            mark_scale: 1.0,
            room_legend: false,
            targets: Vec::new(),
            colours: TopDownColours::default(),
        }
    }
}
