//! Told it is unpenalized (`RobotView::game_state` from `Penalized` back to `Playing`),
//! every localizer with a state restarts on the touchline spots the rules allow
//! (`field::penalty_return_spots`): its estimate is at one of them (the one nearest its
//! old estimate for the single-hypothesis ones); never told, nothing changes.

use camera::SensorControls;
use field::{FieldMap, Params, Percepts, Pose2, angle_diff, penalty_return_spots};
use localization::{RobotSetup, RobotView};
use robot::GameState;

fn view<'a>(
    field: &'a FieldMap,
    camera: &'a camera::CameraModel,
    frame: u64,
    game_state: GameState,
) -> RobotView<'a> {
    RobotView {
        frame_index: frame,
        t_s: frame as f64 / 30.0,
        frame: None,
        camera,
        head: camera.joints(),
        sensor: SensorControls::default(),
        odometry: Pose2::IDENTITY,
        fallen: false,
        percepts_from: None,
        game_state,
        field,
    }
}

/// The estimate after a few frames off the field, then the return frame (`told`: with
/// the game state saying so; else `Playing` throughout).
fn after_return(name: &str, field: &FieldMap, start: Pose2, told: bool) -> Pose2 {
    let landmarks = field.landmarks();
    let params = Params::new();
    let setup = RobotSetup::example(field, &landmarks, start, &params);
    let mut l = localization::build(name, &setup).unwrap();
    let camera = setup.camera;
    let none = Percepts::default();
    for f in 0..6 {
        let state = if told && f < 5 {
            GameState::Penalized
        } else {
            GameState::Playing
        };
        l.observe(&view(field, &camera, f, state));
        l.predict(&Pose2::IDENTITY);
        l.update(&none);
    }
    l.estimate().pose
}

fn near(a: &Pose2, b: &Pose2) -> bool {
    a.distance(b) < 0.3 && angle_diff(a.theta, b.theta).abs() < 15f64.to_radians()
}

#[test]
fn told_it_is_unpenalized_every_stateful_localizer_restarts_on_a_return_spot() {
    for preset in ["spl-2020", "four-legged-2007"] {
        let field = FieldMap::preset(preset).unwrap();
        let spots = penalty_return_spots(&field);
        // picked up nearer the left touchline (+y)
        let start = Pose2::new(-1.0, 1.0, 0.4);
        for name in localization::names() {
            if name == "vision" {
                continue; // no state to restart
            }
            let est = after_return(name, &field, start, true);
            assert!(
                spots.iter().any(|s| near(&est, s)),
                "{preset} {name}: {est:?} is at no spot {spots:?}"
            );
            if ["ekf", "ukf-mht", "odometry"].contains(&name) {
                assert!(
                    near(&est, &spots[0]),
                    "{preset} {name}: {est:?} not the nearer spot"
                );
            }
            let untold = after_return(name, &field, start, false);
            assert!(
                !spots.iter().any(|s| near(&untold, s)),
                "{preset} {name}: {untold:?} moved to a spot untold"
            );
        }
    }
}

/// The `ekf` after a 3-frame penalty under percept latency, handed at frame 9 `percepts`
/// captured at `from` (frame 3 was on the field before the penalty at 5–7; frame 9 is after
/// the return at frame 8).
fn ekf_after_late_percepts(field: &FieldMap, from: u64, percepts: &Percepts) -> Pose2 {
    let landmarks = field.landmarks();
    let params = Params::new();
    let start = Pose2::new(-1.0, 1.0, 0.4);
    let setup = RobotSetup::example(field, &landmarks, start, &params);
    let mut l = localization::build("ekf", &setup).unwrap();
    let camera = setup.camera;
    let none = Percepts::default();
    for f in 0..10 {
        let state = if (5..8).contains(&f) {
            GameState::Penalized
        } else {
            GameState::Playing
        };
        let mut v = view(field, &camera, f, state);
        let late = f == 9;
        if late {
            v.percepts_from = Some(robot::Capture {
                frame_index: from,
                t_s: from as f64 / 30.0,
            });
        }
        l.observe(&v);
        l.predict(&Pose2::IDENTITY);
        l.update(if late { percepts } else { &none });
    }
    l.estimate().pose
}

#[test]
fn the_ekf_drops_percepts_captured_before_its_penalty_reset() {
    let field = FieldMap::preset("spl-2020").unwrap();
    let spot = penalty_return_spots(&field)[0];
    let landmarks = field.landmarks();
    // a landmark seen 0.3 m nearer than from the return spot: consistent enough to pass
    // the gate, so applied it moves the estimate
    let lm = &landmarks[0];
    let d = lm.position - glam::DVec2::new(spot.x, spot.y);
    let bearing = angle_diff(libm::atan2(d.y, d.x), spot.theta);
    let seen = Percepts {
        items: vec![field::Percept::of_landmark(
            lm,
            d.length() - 0.3,
            bearing,
            true,
        )],
        quality: None,
    };
    let untouched = ekf_after_late_percepts(&field, 9, &Percepts::default());
    // captured after the return (frame 9 itself): applied
    let after = ekf_after_late_percepts(&field, 9, &seen);
    assert!(
        after.distance(&untouched) > 0.01,
        "a capture after the return must move the ekf: {after:?} vs {untouched:?}"
    );
    // captured at frame 3, before the robot was picked up: dropped, bit for bit
    let before = ekf_after_late_percepts(&field, 3, &seen);
    assert_eq!(
        before, untouched,
        "a capture from before the penalty must be dropped"
    );
}
