//! A readable text summary of one house: identity, room spec and size, rooms, doors, objects
//! per category (targets starred) and the reachable area.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::config::layout_name;
use super::geometry::{polygon_area, polygon_bounds};
use super::is_target;
use super::navgrid::NavGrid;
use super::spec::{HouseSpec, OpeningKind};

/// Name of an opening kind as written in summaries.
pub fn opening_name(kind: OpeningKind) -> &'static str {
    match kind {
        OpeningKind::Door => "door",
        OpeningKind::Frame => "frame",
        OpeningKind::Open => "open",
        OpeningKind::Window => "window",
        OpeningKind::ExteriorDoor => "exterior-door",
    }
}

/// Multi-line summary of `spec`, with reachability figures from `grid`.
pub fn summarize(spec: &HouseSpec, grid: &NavGrid) -> String {
    let mut s = String::new();
    let bounds = spec
        .rooms
        .iter()
        .map(|r| polygon_bounds(&r.polygon))
        .reduce(|a, b| {
            [
                a[0].min(b[0]),
                a[1].min(b[1]),
                a[2].max(b[2]),
                a[3].max(b[3]),
            ]
        })
        .unwrap_or([0.0; 4]);
    let floor: f64 = spec.rooms.iter().map(|r| polygon_area(&r.polygon)).sum();
    // writing to a String cannot fail
    let _ = writeln!(
        s,
        "house {} (seed {}, attempt {}, split {}, layout {})",
        spec.id,
        spec.seed,
        spec.attempt,
        spec.config.split.name(),
        layout_name(spec.config.layout)
    );
    let _ = writeln!(
        s,
        "room spec {}: {:.2} × {:.2} m outline, {:.1} m² floor, walls {:.2} m high",
        spec.room_spec,
        bounds[2] - bounds[0],
        bounds[3] - bounds[1],
        floor,
        spec.wall_height_m
    );
    let _ = writeln!(s, "rooms ({}):", spec.rooms.len());
    for r in &spec.rooms {
        let _ = writeln!(
            s,
            "  {:>2} {:<10} {:6.1} m²",
            r.id,
            r.room_type.name(),
            polygon_area(&r.polygon)
        );
    }
    let _ = writeln!(s, "doors ({}):", spec.doors.len());
    let room_name = |r: Option<u32>| r.map_or_else(|| "outside".to_string(), |r| r.to_string());
    for d in &spec.doors {
        let _ = writeln!(
            s,
            "  {} {:<13} rooms {}–{}, {:.2} m wide",
            d.id,
            opening_name(d.kind),
            room_name(d.rooms[0]),
            room_name(d.rooms[1]),
            d.width_m
        );
    }
    let windows = spec
        .walls
        .iter()
        .flat_map(|w| &w.openings)
        .filter(|o| o.kind == OpeningKind::Window)
        .count();
    let _ = writeln!(s, "windows: {windows}; lights: {}", spec.lights.len());
    let mut per_cat: BTreeMap<&str, usize> = BTreeMap::new();
    for o in &spec.objects {
        *per_cat.entry(o.category.as_str()).or_insert(0) += 1;
    }
    let _ = writeln!(s, "objects ({}, * = ObjectNav target):", spec.objects.len());
    for (cat, n) in &per_cat {
        let star = if is_target(cat) { '*' } else { ' ' };
        let _ = writeln!(s, "  {star} {cat:<14} {n}");
    }
    let _ = writeln!(
        s,
        "reachable: {:.2} m², {} lattice points",
        grid.reachable_area_m2(),
        grid.lattice().len()
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::house::fixtures;

    #[test]
    fn summary_lists_rooms_doors_targets_and_reachability() {
        let mut h = fixtures::two_rooms();
        h.objects.push(fixtures::object(
            "obj_0000",
            "Mug",
            vec![fixtures::boxed([1.0, 1.0, 0.05], [0.05; 3])],
        ));
        h.objects.push(fixtures::object(
            "obj_0001",
            "Stool",
            vec![fixtures::boxed([3.0, 1.0, 0.05], [0.05; 3])],
        ));
        let g = NavGrid::build(&h);
        let text = summarize(&h, &g);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "house fixture (seed 0, attempt 0, split train, layout procthor)"
        );
        assert_eq!(
            lines[1],
            "room spec fixture: 8.00 × 3.00 m outline, 24.0 m² floor, walls 2.60 m high"
        );
        assert_eq!(lines[3], "   1 LivingRoom   12.0 m²");
        assert_eq!(lines[6], "  door_00 door          rooms 1–2, 1.00 m wide");
        assert!(lines.contains(&"  * Mug            1"));
        assert!(lines.contains(&"    Stool          1"));
        assert_eq!(
            lines.last().copied(),
            Some(
                format!(
                    "reachable: {:.2} m², {} lattice points",
                    g.reachable_area_m2(),
                    g.lattice().len()
                )
                .as_str()
            )
        );
    }
}
