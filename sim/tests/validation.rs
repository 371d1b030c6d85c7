//! Impossible worlds are refused with a message naming what is wrong.

mod common;
use common::*;
use field::Pose2;
use sim::{Event, SimError, TimedEvent, World, WorldConfig};

fn message(cfg: WorldConfig) -> String {
    match World::new(cfg, 0) {
        Err(SimError::Invalid(m)) => m,
        Ok(_) => panic!("accepted an impossible world"),
    }
}

#[test]
fn impossible_configurations_are_refused_by_name() {
    let mut c = aibo();
    c.frame_rate_hz = 0.0;
    assert!(message(c).contains("frame_rate_hz"));
    let mut c = aibo();
    c.substeps = 0;
    assert!(message(c).contains("substeps"));
    let mut c = aibo();
    c.start = Pose2::new(3.5, 0.0, 0.0);
    assert!(message(c).contains("start"));
    let mut c = aibo();
    c.events.push(TimedEvent {
        frame: 1,
        event: Event::Kidnap {
            to: Pose2::new(0.0, 9.0, 0.0).into(),
        },
    });
    assert!(message(c).contains("kidnap"));
    let mut c = aibo();
    c.events.push(TimedEvent {
        frame: 1,
        event: Event::Blur {
            px: 2.0,
            duration_s: -1.0,
        },
    });
    assert!(message(c).contains("duration_s"));
    let mut c = aibo();
    c.ball_rolling_decel_mps2 = f64::NAN;
    assert!(message(c).contains("ball_rolling_decel_mps2"));
    let mut c = aibo();
    c.robot.mass_kg = 0.0;
    assert!(message(c).contains("mass_kg"));
}

#[test]
fn the_examples_of_every_field_are_valid() {
    for name in field::FieldMap::PRESETS {
        World::new(WorldConfig::example(name).unwrap(), 0).unwrap();
    }
}
