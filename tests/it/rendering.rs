//! What frames show: a known object's colour at the centre, segmentation naming it, nothing
//! behind a wall, the AI2-THOR horizontal field of view, depth in metres.

use mujoco_rs::prelude::{MjData, MjModel};
use promptnav::house::{fixture, HouseSpec, Pose};
use promptnav::mjcf::{robot::Robot, EmitOptions};
use promptnav::render::camera::{Renderer, View};
use promptnav::sim::{GeomOwner, World};
use std::sync::Arc;

const RED: [f32; 4] = [0.9, 0.1, 0.1, 1.0];

fn build(h: HouseSpec) -> World {
    World::build(h, &Robot::builtin(), &EmitOptions::default()).unwrap()
}

/// Ids of objects with at least one pixel in the segmentation of `pose`.
fn seen(w: &World, r: &mut Renderer, pose: Pose) -> Vec<String> {
    let mut d = w.make_data();
    w.set_pose(&mut d, pose);
    let mut seg = Vec::new();
    r.segmentation(&mut d, View::Robot, &mut seg).unwrap();
    let mut ids: Vec<String> = seg
        .iter()
        .filter_map(|&g| match w.geom_owner.get(usize::try_from(g).ok()?) {
            Some(GeomOwner::Object(i)) => Some(w.house.objects[*i].id.clone()),
            _ => None,
        })
        .collect();
    ids.sort();
    ids.dedup();
    ids
}

#[test]
fn facing_a_known_object_shows_its_colour_and_segmentation_names_it() {
    let mut h = fixture::single_room();
    // a red pillar 2 m ahead of the camera, taller than the camera
    let id = fixture::with_box(&mut h, "Vase", 1, 3.2, 1.5, 0.0, [0.2, 0.2, 1.2], RED);
    let w = build(h);
    let mut r = Renderer::new(&w.model, 224, 224).unwrap();
    let mut d = w.make_data();
    let rgb = r.rgb(&mut d, View::Robot).unwrap();
    let c = &rgb[(112 * 224 + 112) * 3..][..3];
    assert!(
        c[0] > 120 && c[1] < 60 && c[2] < 60,
        "centre pixel {c:?} is not red"
    );
    let mut seg = Vec::new();
    r.segmentation(&mut d, View::Robot, &mut seg).unwrap();
    let g = seg[112 * 224 + 112];
    assert_eq!(w.geom_owner[g as usize], GeomOwner::Object(0));
    assert_eq!(w.house.objects[0].id, id);
    // a corner pixel sees the room, not the object
    assert!(!matches!(
        w.geom_owner.get(seg[0] as usize),
        Some(GeomOwner::Object(_))
    ));
}

#[test]
fn an_object_behind_a_wall_does_not_appear_but_one_seen_through_the_door_does() {
    let mut h = fixture::two_rooms();
    // behind the solid part of the wall x = 4 (the doorway spans y ∈ [1, 2])
    let hidden = fixture::with_box(&mut h, "Vase", 2, 5.5, 0.6, 0.0, [0.2, 0.2, 1.0], RED);
    // in line with the doorway
    let through = fixture::with_box(&mut h, "Mug", 2, 5.5, 1.9, 0.0, [0.2, 0.2, 1.0], RED);
    let w = build(h);
    let mut r = Renderer::new(&w.model, 224, 224).unwrap();
    let pose = Pose {
        x: 1.0,
        y: 0.6,
        yaw_deg: 0.0,
        pitch_deg: 0.0,
    };
    let ids = seen(&w, &mut r, pose);
    assert!(!ids.contains(&hidden), "{ids:?}");
    assert!(ids.contains(&through), "{ids:?}");
}

#[test]
fn horizontal_field_of_view_is_ai2thors_79_degrees_at_any_resolution() {
    let mut h = fixture::single_room();
    // thin posts 1.5 m from the camera at ±35° (inside a 79° view) and ±45° (outside)
    let cam = [1.0 + 0.02, 1.5];
    let mut at = |deg: f64| {
        let a = deg.to_radians();
        let (x, y) = (cam[0] + 1.5 * a.cos(), cam[1] + 1.5 * a.sin());
        fixture::with_box(&mut h, "Vase", 1, x, y, 0.0, [0.03, 0.03, 1.2], RED)
    };
    let inside = [at(35.0), at(-35.0)];
    let outside = [at(45.0), at(-45.0)];
    let w = build(h);
    for (width, height) in [(224, 224), (400, 300), (96, 64)] {
        let mut r = Renderer::new(&w.model, width, height).unwrap();
        let ids = seen(&w, &mut r, w.house.start_pose);
        for id in &inside {
            assert!(
                ids.contains(id),
                "{width}x{height}: {id} at ±35° not seen: {ids:?}"
            );
        }
        for id in &outside {
            assert!(
                !ids.contains(id),
                "{width}x{height}: {id} at ±45° seen: {ids:?}"
            );
        }
    }
}

#[test]
fn depth_is_metric_distance_along_the_optical_axis() {
    let w = build(fixture::single_room());
    let mut r = Renderer::new(&w.model, 64, 64).unwrap();
    let mut d = w.make_data();
    let depth = r.depth(&mut d, View::Robot).unwrap();
    // camera 0.02 m ahead of x = 1, wall face at x = 4 − 0.06
    let centre = depth[32 * 64 + 32];
    assert!((centre - 2.92).abs() < 0.02, "depth {centre}");
}

#[test]
fn renders_are_deterministic() {
    let mut h = fixture::single_room();
    fixture::with_box(&mut h, "Vase", 1, 3.0, 1.0, 0.0, [0.2, 0.3, 0.5], RED);
    let w = build(h);
    let mut r = Renderer::new(&w.model, 128, 96).unwrap();
    let mut d = w.make_data();
    let a = r.rgb(&mut d, View::Robot).unwrap().to_vec();
    let b = r.rgb(&mut d, View::Robot).unwrap().to_vec();
    assert_eq!(a, b);
    assert!(a.iter().any(|&v| v != a[0]), "frame is uniform");
}

#[test]
fn dropping_one_renderer_leaves_another_on_the_same_thread_intact() {
    let mut h = fixture::single_room();
    fixture::with_box(&mut h, "Vase", 1, 3.2, 1.5, 0.0, [0.2, 0.2, 1.2], RED);
    let w = build(h);
    let other = build(fixture::two_rooms());
    let mut d = w.make_data();
    let mut r = Renderer::new(&w.model, 64, 64).unwrap();
    let before = r.rgb(&mut d, View::Robot).unwrap().to_vec();
    let mut seg_before = Vec::new();
    r.segmentation(&mut d, View::Robot, &mut seg_before)
        .unwrap();
    {
        // a second renderer, used, then dropped while the first one's context is current (as
        // when an env switches house)
        let mut o = Renderer::new(&other.model, 64, 64).unwrap();
        let mut od = other.make_data();
        o.rgb(&mut od, View::Robot).unwrap();
        r.rgb(&mut d, View::Robot).unwrap();
    }
    assert_eq!(r.rgb(&mut d, View::Robot).unwrap(), &before[..]);
    let mut seg_after = Vec::new();
    r.segmentation(&mut d, View::Robot, &mut seg_after).unwrap();
    assert_eq!(seg_after, seg_before);
}

#[test]
fn a_renderer_switched_to_another_house_draws_what_a_fresh_one_does() {
    let mut h = fixture::single_room();
    fixture::with_box(&mut h, "Vase", 1, 3.2, 1.5, 0.0, [0.2, 0.2, 1.2], RED);
    let first = build(h);
    let mut h2 = fixture::two_rooms();
    fixture::with_box(&mut h2, "Apple", 1, 2.6, 1.5, 0.0, [0.3, 0.3, 0.4], RED);
    let second = build(h2);
    let frames = |r: &mut Renderer, w: &World| {
        let mut d = w.make_data();
        let rgb = r.rgb(&mut d, View::Robot).unwrap().to_vec();
        let depth = r.depth(&mut d, View::Robot).unwrap().to_vec();
        let mut seg = Vec::new();
        r.segmentation(&mut d, View::Robot, &mut seg).unwrap();
        (rgb, depth, seg)
    };
    let mut fresh = Renderer::new(&second.model, 96, 72).unwrap();
    let want = frames(&mut fresh, &second);
    let mut r = Renderer::new(&first.model, 96, 72).unwrap();
    let before = frames(&mut r, &first);
    r.set_model(&second.model).unwrap();
    let got = frames(&mut r, &second);
    assert!(got == want, "the switched renderer draws another frame");
    assert!(got.2.iter().any(|&g| matches!(
        second.geom_owner.get(g as usize),
        Some(GeomOwner::Object(_))
    )));
    // and back: the first house again, as at first
    r.set_model(&first.model).unwrap();
    assert!(frames(&mut r, &first) == before);
}

/// A pose at a uniformly random point of `w`'s rooms, any heading, one of `pitches`.
fn random_pose_in_a_room(w: &World, rng: &mut impl rand::Rng, pitches: &[f64]) -> Pose {
    let [x0, y0, x1, y1] = w.house.bounds();
    loop {
        let (x, y) = (rng.random_range(x0..x1), rng.random_range(y0..y1));
        if w.house.room_containing(x, y).is_some() {
            return Pose {
                x,
                y,
                yaw_deg: rng.random_range(0.0..360.0),
                pitch_deg: pitches[rng.random_range(0..pitches.len())],
            };
        }
    }
}

/// A free camera looking at the middle of `w`'s house from `distance` m at `elevation`°.
fn free_view(w: &World, distance: f64, elevation: f64) -> View {
    let [x0, y0, x1, y1] = w.house.bounds();
    View::Free {
        lookat: [(x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.5],
        distance,
        azimuth: 35.0,
        elevation,
    }
}

/// Asserts that two renderers of one model draw the same robot-view RGB, depth and
/// segmentation of `d` (the first is left with its counts of what it culled).
fn assert_same_frames(a: &mut Renderer, b: &mut Renderer, d: &mut MjData<Arc<MjModel>>, at: &str) {
    let (mut sa, mut sb) = (Vec::new(), Vec::new());
    b.segmentation(d, View::Robot, &mut sb).unwrap();
    a.segmentation(d, View::Robot, &mut sa).unwrap();
    assert!(sa == sb, "segmentation differs at {at}");
    let (rgb, depth) = b.rgb_depth(d, View::Robot).unwrap();
    let (rgb, depth) = (rgb.to_vec(), depth.to_vec());
    let (ra, da) = a.rgb_depth(d, View::Robot).unwrap();
    let differ = ra.iter().zip(&rgb).filter(|(p, q)| p != q).count();
    assert!(differ == 0, "rgb: {differ} bytes differ at {at}");
    assert!(da == &depth[..], "depth differs at {at}");
}

#[test]
fn frustum_culling_changes_no_pixel_of_rgb_depth_or_segmentation() {
    use promptnav::house::assets::AssetLibrary;
    use promptnav::house::generate::generate;
    use promptnav::house::HouseConfig;
    use rand::SeedableRng;
    let cfg = HouseConfig {
        rooms_min: 2,
        rooms_max: 5,
        ..HouseConfig::default()
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let (mut frames, mut culled) = (0, 0);
    for seed in 0..3 {
        let spec = generate(
            &format!("cull-{seed}"),
            900 + seed,
            &cfg,
            AssetLibrary::builtin(),
        )
        .unwrap();
        let w = build(spec);
        let mut on = Renderer::new(&w.model, 80, 60).unwrap();
        let mut off = Renderer::new(&w.model, 80, 60).unwrap();
        off.set_frustum_culling(false);
        let mut d = w.make_data();
        for _ in 0..10 {
            let pose = random_pose_in_a_room(&w, &mut rng, &[-30.0, 0.0, 30.0]);
            w.set_pose(&mut d, pose);
            assert_same_frames(&mut on, &mut off, &mut d, &format!("{pose:?}"));
            culled += on.culled();
            assert_eq!(off.culled(), 0);
            frames += 1;
        }
        // a free camera (trajectory pictures) too: its frustum comes from the viewport
        let view = free_view(&w, 3.0, -25.0);
        let a = on.rgb(&mut d, view).unwrap().to_vec();
        culled += on.culled();
        assert!(a == off.rgb(&mut d, view).unwrap(), "free view differs");
    }
    // culling did drop geoms (most of a house is outside a 79° view)
    assert!(
        culled > frames * 10,
        "{culled} geoms culled in {frames} frames"
    );
}

#[test]
fn room_culling_drops_the_next_room_only_when_its_doorway_is_out_of_view() {
    use promptnav::render::cull::RoomCulling;
    // two 4 × 3 m rooms side by side, joined by a doorway in the wall x = 4 at y 1–2 m
    let w = build(fixture::two_rooms());
    let mut r = Renderer::new(&w.model, 80, 60).unwrap();
    r.set_room_culling(RoomCulling::new(&w));
    let mut plain = Renderer::new(&w.model, 80, 60).unwrap();
    let mut d = w.make_data();
    let mut look = |x: f64, y: f64, yaw_deg: f64| {
        w.set_pose(
            &mut d,
            Pose {
                x,
                y,
                yaw_deg,
                pitch_deg: 0.0,
            },
        );
        let a = r.rgb(&mut d, View::Robot).unwrap().to_vec();
        assert!(
            a == plain.rgb(&mut d, View::Robot).unwrap(),
            "frames differ"
        );
        (r.culled_by_room(), r.drawn(), plain.drawn())
    };
    // from (2, 2.5) facing −y, the view's right edge (39.5° off the axis) meets x = 4 only
    // within the wall's thickness and the doorway lies 52° or more off the axis: room 2's
    // floor and ceiling tiles and its walls are in the frustum, yet behind the wall
    let (by_room, drawn, frustum_only) = look(2.0, 2.5, -90.0);
    assert!(by_room >= 2, "{by_room} dropped by room");
    assert_eq!(drawn + by_room, frustum_only);
    // facing the doorway from room 1, room 2 shows through it: nothing is dropped by room
    let (by_room, drawn, frustum_only) = look(2.0, 1.5, 0.0);
    assert_eq!(by_room, 0);
    assert_eq!(drawn, frustum_only);
}

#[test]
fn room_culling_changes_no_pixel_of_rgb_depth_or_segmentation() {
    use promptnav::house::assets::AssetLibrary;
    use promptnav::house::generate::generate;
    use promptnav::house::{HouseConfig, LayoutFamily};
    use promptnav::render::cull::RoomCulling;
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (mut frames, mut by_room) = (0, 0);
    // many-room houses of both layout families, so that rooms, windows and doorways meet
    let houses = [
        (LayoutFamily::Procthor, 4, 8),
        (LayoutFamily::Procthor, 6, 10),
        (LayoutFamily::Procthor, 2, 4),
        (LayoutFamily::RobothorLike, 3, 5),
    ];
    for (k, (layout, lo, hi)) in houses.into_iter().enumerate() {
        let cfg = HouseConfig {
            rooms_min: lo,
            rooms_max: hi,
            layout,
            ..HouseConfig::default()
        };
        let spec = generate(
            &format!("rooms-{k}"),
            1700 + k as u64,
            &cfg,
            AssetLibrary::builtin(),
        )
        .unwrap();
        let w = build(spec);
        let mut on = Renderer::new(&w.model, 80, 60).unwrap();
        on.set_room_culling(RoomCulling::new(&w));
        let mut off = Renderer::new(&w.model, 80, 60).unwrap();
        let mut d = w.make_data();
        for _ in 0..50 {
            let pose = random_pose_in_a_room(&w, &mut rng, &[-30.0, 0.0, 30.0, 60.0]);
            w.set_pose(&mut d, pose);
            assert_same_frames(&mut on, &mut off, &mut d, &format!("{pose:?} in house {k}"));
            by_room += on.culled_by_room();
            assert_eq!(off.culled_by_room(), 0);
            frames += 1;
        }
        // a free camera sees over the walls: no room culling there
        let view = free_view(&w, 6.0, -45.0);
        let a = on.rgb(&mut d, view).unwrap().to_vec();
        assert_eq!(on.culled_by_room(), 0);
        assert!(a == off.rgb(&mut d, view).unwrap(), "free view differs");
    }
    // the room test did drop geoms the frustum kept (most frames face a wall of the camera's
    // room, where the frustum alone already drops nearly everything else)
    assert!(
        by_room > frames * 2,
        "{by_room} geoms culled by room in {frames} frames"
    );
}

/// The MJCF of `h` with its eighth light written in too, after the seven the emitter writes.
fn with_eighth_light(h: &HouseSpec) -> String {
    use promptnav::mjcf::{emit, DRAWN_LIGHTS};
    let xml = emit(h, &Robot::builtin(), &EmitOptions::default());
    let l = &h.lights[DRAWN_LIGHTS];
    let seventh = format!("name=\"light_{}\"", DRAWN_LIGHTS - 1);
    let at = xml.find(&seventh).expect("the seventh light");
    let end = at + xml[at..].find("/>").unwrap() + 2;
    let start = xml[..at].rfind('<').unwrap();
    let (line, p) = (&xml[start..end], l.pos);
    let pos_at = line.find("pos=\"").unwrap() + 5;
    let pos_end = pos_at + line[pos_at..].find('"').unwrap();
    let eighth = format!(
        "{}{} {} {}{}",
        &line[..pos_at],
        p[0],
        p[1],
        p[2],
        &line[pos_end..]
    )
    .replace(&seventh, &format!("name=\"light_{DRAWN_LIGHTS}\""));
    format!("{}{}{}", &xml[..end], eighth, &xml[end..])
}

#[test]
fn an_eighth_light_is_left_out_it_never_lit_a_pixel_and_raised_a_gl_error() {
    use promptnav::house::{assets::AssetLibrary, generate::generate, HouseConfig};
    use promptnav::mjcf::{emit, DRAWN_LIGHTS};
    use promptnav::sim::warnings::WarningCount;
    let config = HouseConfig {
        rooms_min: 8,
        rooms_max: 8,
        ..HouseConfig::default()
    };
    let h = generate("eight-rooms", 3, &config, AssetLibrary::builtin()).unwrap();
    assert_eq!(
        h.lights.len(),
        DRAWN_LIGHTS + 1,
        "a sun and a light per room, capped"
    );
    let xml = emit(&h, &Robot::builtin(), &EmitOptions::default());
    assert_eq!(xml.matches("<light ").count(), DRAWN_LIGHTS);
    let eight = with_eighth_light(&h);
    assert_eq!(eight.matches("<light ").count(), DRAWN_LIGHTS + 1);
    let seven = build(h.clone());
    let eight = World::from_xml(h.clone(), Robot::builtin().spec, &eight).unwrap();
    let other = build(fixture::two_rooms());
    // frames from where each light hangs, four headings: the same with or without the eighth
    let frames = |w: &World| {
        let count = WarningCount::start();
        let mut r = Renderer::new(&w.model, 96, 96).unwrap();
        let mut all = Vec::new();
        for l in &h.lights {
            for yaw_deg in [0.0, 90.0, 180.0, 270.0] {
                let mut d = w.make_data();
                let pose = Pose {
                    x: l.pos[0],
                    y: l.pos[1],
                    yaw_deg,
                    pitch_deg: 0.0,
                };
                w.set_pose(&mut d, pose);
                all.extend_from_slice(r.rgb(&mut d, View::Robot).unwrap());
            }
        }
        // MuJoCo checks glGetError when it uploads the next model
        r.set_model(&other.model).unwrap();
        (all, count.count())
    };
    let (with_seven, warnings_seven) = frames(&seven);
    let (with_eight, warnings_eight) = frames(&eight);
    assert!(with_seven == with_eight, "the eighth light changed a frame");
    assert_eq!(warnings_seven, 0, "seven lights raise no GL error");
    assert!(
        warnings_eight >= 1,
        "MuJoCo reported the eighth light's GL error"
    );
}
