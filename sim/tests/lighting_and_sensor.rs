//! The lighting schedule ramps linearly in time from the light at the event's start to
//! the target; the robot's sensor settings take effect from the frame after the command;
//! the exposure event forces the exposure at once.

mod common;
use camera::SensorControls;
use common::*;
use render::Lighting;
use sim::{Command, Event, TimedEvent, World};

#[test]
fn lighting_ramp_interpolates_linearly() {
    let mut cfg = aibo();
    let target = Lighting {
        illuminance: 3.0,
        colour_temperature_k: 3000.0,
        gradient: 0.5,
        gradient_direction_rad: 1.0,
    };
    cfg.events.push(TimedEvent {
        frame: 10,
        event: Event::Lighting {
            target,
            ramp_s: 1.0,
        },
    });
    let from = cfg.lighting;
    let fps = cfg.frame_rate_hz;
    let mut world = World::new(cfg, 1).unwrap();
    for f in 0..60u64 {
        world.step(&Command::default());
        // fired at the start of frame 10, captures at the end of each frame
        let a = (((f + 1) as f64 - 10.0) / fps).clamp(0.0, 1.0);
        let l = world.lighting();
        let want = |x: f64, y: f64| x + (y - x) * a;
        assert!(
            (l.illuminance - want(from.illuminance, 3.0)).abs() < 1e-9,
            "frame {f}: {l:?}"
        );
        assert!((l.colour_temperature_k - want(from.colour_temperature_k, 3000.0)).abs() < 1e-6);
        assert!((l.gradient - want(from.gradient, 0.5)).abs() < 1e-9);
        assert!((l.gradient_direction_rad - want(0.0, 1.0)).abs() < 1e-9);
    }
    assert_eq!(world.lighting(), target);
}

#[test]
fn lighting_change_without_ramp_is_immediate() {
    let mut cfg = aibo();
    let target = Lighting {
        illuminance: 0.3,
        ..Lighting::default()
    };
    cfg.events.push(TimedEvent {
        frame: 3,
        event: Event::Lighting {
            target,
            ramp_s: 0.0,
        },
    });
    let mut world = World::new(cfg, 1).unwrap();
    for f in 0..5 {
        world.step(&Command::default());
        assert_eq!(world.lighting().illuminance, if f >= 3 { 0.3 } else { 1.0 });
    }
}

#[test]
fn sensor_command_applies_from_the_next_frame() {
    let mut world = World::new(aibo(), 1).unwrap();
    let new = SensorControls {
        exposure_ms: 20.0,
        gain: 2.0,
    };
    let (o0, _) = world.step(&Command::default());
    let (o1, _) = world.step(&Command {
        sensor: Some(new),
        ..Command::default()
    });
    let (o2, _) = world.step(&Command::default());
    assert_eq!(o0.sensor, SensorControls::default());
    assert_eq!(o1.sensor, SensorControls::default());
    assert_eq!(o2.sensor, new);
}

#[test]
fn exposure_event_forces_the_exposure_at_its_frame() {
    let mut cfg = aibo();
    cfg.events.push(TimedEvent {
        frame: 2,
        event: Event::Exposure { exposure_ms: 40.0 },
    });
    let mut world = World::new(cfg, 1).unwrap();
    let steps = run(&mut world, &Command::default(), 4);
    assert_eq!(steps[1].0.sensor.exposure_ms, 10.0);
    assert_eq!(steps[2].0.sensor.exposure_ms, 40.0);
    assert_eq!(steps[2].1.events, vec!["exposure"]);
}
