//! The detector registry: every robot-side detector is built by name from a
//! `robot::RobotSetup`, refuses unknown names and unread or bad parameters like the
//! localizer registry, and sees nothing when the run renders no frame.

use camera::{Frame, SensorControls};
use field::{FieldMap, ParamValue, Params, Percepts, Pose2};
use robot::{RobotSetup, RobotView};

#[test]
fn every_registered_detector_builds_by_name_and_needs_frames() {
    let f = FieldMap::four_legged_2007();
    let lm = f.landmarks();
    let p = Params::new();
    let setup = RobotSetup::example(&f, &lm, Pose2::IDENTITY, &p);
    let names = vision::names();
    assert_eq!(
        names,
        [
            "scanlines",
            "ga-panmictic",
            "ga-panmictic-restarts",
            "ga-cellular",
            "ga-cellular-restarts",
            "ga-ball"
        ]
    );
    for name in names {
        let d = vision::build(name, &setup).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(d.name(), name);
        assert!(d.needs_frames());
    }
}

#[test]
fn unknown_names_and_bad_or_unread_parameters_are_refused() {
    let f = FieldMap::four_legged_2007();
    let lm = f.landmarks();
    let p = Params::new();
    let setup = RobotSetup::example(&f, &lm, Pose2::IDENTITY, &p);
    let e = vision::build("oracle", &setup)
        .err()
        .expect("not a vision detector");
    assert!(e.to_string().contains("unknown detector `oracle`"), "{e}");
    let mut bad = Params::new();
    bad.set("calibration", ParamValue::Str("sometimes".into()));
    let setup = RobotSetup::example(&f, &lm, Pose2::IDENTITY, &bad);
    let e = vision::build("scanlines", &setup).err().expect("bad mode");
    assert!(matches!(e, vision::DetectorError::Param { .. }), "{e}");
    let mut unread = Params::new();
    unread.set("no_such_key", ParamValue::Int(1));
    let setup = RobotSetup::example(&f, &lm, Pose2::IDENTITY, &unread);
    let e = vision::build("ga-cellular", &setup)
        .err()
        .expect("unread key");
    assert!(e.to_string().contains("no_such_key"), "{e}");
}

#[test]
fn a_frame_that_was_not_rendered_yields_no_percepts() {
    let f = FieldMap::four_legged_2007();
    let lm = f.landmarks();
    let p = Params::new();
    let setup = RobotSetup::example(&f, &lm, Pose2::IDENTITY, &p);
    let mut d = vision::build("scanlines", &setup).unwrap();
    let mut out = Percepts::default();
    out.items
        .push(field::Percept::of_landmark(&lm[0], 1.0, 0.0, true));
    let view = RobotView {
        frame_index: 0,
        t_s: 0.0,
        frame: None::<&Frame>,
        camera: &setup.camera,
        head: setup.camera.joints(),
        sensor: SensorControls::default(),
        odometry: Pose2::IDENTITY,
        fallen: false,
        percepts_from: None,
        game_state: robot::GameState::Playing,
        field: &f,
    };
    assert_eq!(d.detect(&view, &mut out), None);
    assert!(out.items.is_empty());
}
