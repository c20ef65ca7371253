//! MJCF emission: compiles without warnings, names map every geom to its owner, same input →
//! byte-identical text.

use promptnav::house::fixture;
use promptnav::mjcf::{emit, robot::Robot, EmitOptions, Quality};
use promptnav::sim::{compile_check, GeomOwner, World};

#[test]
fn fixture_houses_compile_without_warnings_in_every_quality() {
    let robot = Robot::builtin();
    for mut h in [fixture::single_room(), fixture::two_rooms()] {
        fixture::with_box(
            &mut h,
            "Bed",
            1,
            2.0,
            1.0,
            0.0,
            [0.5, 0.9, 0.3],
            [0.5, 0.5, 0.9, 1.0],
        );
        for quality in [Quality::Fast, Quality::MujocoDefault, Quality::Pretty] {
            let xml = emit(
                &h,
                &robot,
                &EmitOptions {
                    quality,
                    ..EmitOptions::default()
                },
            );
            assert_eq!(compile_check(&xml), Ok(None), "{} {quality:?}", h.id);
        }
    }
    assert!(compile_check("<mujoco><worldbody><geom type='box'/></worldbody></mujoco>").is_err());
}

#[test]
fn every_geom_maps_to_its_owner() {
    let mut h = fixture::two_rooms();
    fixture::with_box(
        &mut h,
        "Bed",
        2,
        6.0,
        1.0,
        0.0,
        [0.5, 0.9, 0.3],
        [0.5, 0.5, 0.9, 1.0],
    );
    let w = World::build(h, &Robot::builtin(), &EmitOptions::default()).unwrap();
    let count = |f: &dyn Fn(&GeomOwner) -> bool| w.geom_owner.iter().filter(|o| f(o)).count();
    assert_eq!(count(&|o| *o == GeomOwner::Object(0)), 1);
    // 7 walls; wall_001 has a 1 m doorway: two side pieces and a lintel
    assert_eq!(count(&|o| *o == GeomOwner::Wall("wall_001".into())), 3);
    assert_eq!(count(&|o| matches!(o, GeomOwner::Wall(_))), 6 + 3);
    // floor plane + one tile per rectangular room; one ceiling tile per room
    assert_eq!(count(&|o| *o == GeomOwner::Floor), 3);
    assert_eq!(count(&|o| *o == GeomOwner::Ceiling), 2);
    assert!(count(&|o| *o == GeomOwner::Robot) >= 7);
}

#[test]
fn same_house_gives_byte_identical_mjcf() {
    let robot = Robot::builtin();
    let a = emit(&fixture::two_rooms(), &robot, &EmitOptions::default());
    let b = emit(&fixture::two_rooms(), &robot, &EmitOptions::default());
    assert_eq!(a, b);
    assert!(a.contains("<camera name=\"robot_camera\""));
    assert!(
        a.contains("sensorsize=\"1.648673 1.236505\""),
        "AI2-THOR 79° × 63.453° sensor"
    );
}
