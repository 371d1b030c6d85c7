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
