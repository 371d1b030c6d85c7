//! The head moves towards its (range-clamped) targets at a finite speed; other robots walk
//! their tours; blur and occluder events last their duration; the scene accessors the
//! harness draws from reflect the state at the capture.

mod common;
use camera::HeadJoints;
use common::*;
use field::{Material, Pose2};
use glam::DVec2;
use render::Clutter;
use sim::world::{HEAD_PITCH_SPEED_RPS, HEAD_YAW_SPEED_RPS};
use sim::{Command, Event, OtherRobot, TimedEvent, World};

#[test]
fn head_moves_at_finite_speed_and_stops_at_its_range() {
    let cfg = aibo();
    let frame = 1.0 / cfg.frame_rate_hz;
    let [_, yaw_max] = cfg.robot.head_yaw_range_rad;
    let [_, pitch_max] = cfg.robot.head_pitch_range_rad;
    let mut world = World::new(cfg, 1).unwrap();
    let cmd = Command {
        head: HeadJoints {
            yaw_rad: 10.0,
            pitch_rad: 10.0,
        },
        ..Command::default()
    };
    let (o, _) = world.step(&cmd);
    let j = o.camera.joints();
    assert!(
        (j.yaw_rad - HEAD_YAW_SPEED_RPS * frame).abs() < 1e-12,
        "{j:?}"
    );
    assert!(
        (j.pitch_rad - HEAD_PITCH_SPEED_RPS * frame).abs() < 1e-12,
        "{j:?}"
    );
    let steps = run(&mut world, &cmd, 30);
    let j = steps.last().unwrap().0.camera.joints();
    assert_eq!((j.yaw_rad, j.pitch_rad), (yaw_max, pitch_max));
    assert_eq!(world.head(), j);
}

#[test]
fn other_robot_walks_its_tour_in_a_loop() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(-2.5, -1.5, 0.0);
    let tour = vec![DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0)];
    cfg.others.push(OtherRobot {
        name: "walker".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(0.0, 0.0, 0.0),
        tour: tour.iter().map(|&p| p.into()).collect(),
        speed_mps: 0.25,
        looping: true,
        start_delay_s: 0.0,
    });
    let mut world = World::new(cfg, 1).unwrap();
    let steps = run(&mut world, &walk(0.0, 0.0, 0.0), 900);
    // it gets near both waypoints, more than once
    for w in &tour {
        let visits = steps
            .windows(2)
            .filter(|s| {
                let near = |t: &sim::GroundTruth| (t.others[0].position() - *w).length() < 0.06;
                !near(&s[0].1) && near(&s[1].1)
            })
            .count();
        assert!(visits >= 2, "waypoint {w} visited {visits} times");
    }
    let max_step = steps
        .windows(2)
        .map(|s| s[0].1.others[0].distance(&s[1].1.others[0]))
        .fold(0.0, f64::max);
    assert!(
        max_step * 30.0 <= 0.25 * 1.01,
        "too fast: {}",
        max_step * 30.0
    );
    assert_eq!(
        world.scene_robots()[0].pose,
        steps.last().unwrap().1.others[0]
    );
}

#[test]
fn occluder_appears_for_its_duration() {
    let mut cfg = aibo();
    let panel = Clutter {
        from_m: [0.5, -0.2],
        to_m: [0.5, 0.2],
        bottom_m: 0.0,
        top_m: 0.5,
        material: Material::ClutterRed,
    };
    cfg.events.push(TimedEvent {
        frame: 3,
        event: Event::Occluder {
            panel: panel.clone(),
            duration_s: 0.5,
            motion: sim::OccluderMotion::Still,
        },
    });
    let mut world = World::new(cfg, 1).unwrap();
    for f in 0..30 {
        world.step(&Command::default());
        // fired at the start of frame 3 (tick 12), lasts 60 ticks: captures up to tick 72
        let active = (3..=17).contains(&f);
        assert_eq!(world.occluders().len(), usize::from(active), "frame {f}");
        assert_eq!(world.scene().occluders.len(), usize::from(active));
    }
}

#[test]
fn events_fire_in_frame_order_whatever_the_config_order() {
    let mut cfg = aibo();
    cfg.events = vec![
        TimedEvent {
            frame: 5,
            event: Event::Blur {
                px: 3.0,
                duration_s: 0.1,
            },
        },
        TimedEvent {
            frame: 2,
            event: Event::Exposure { exposure_ms: 5.0 },
        },
        TimedEvent {
            frame: 5,
            event: Event::Kidnap {
                to: Pose2::new(0.0, 0.0, 0.0).into(),
            },
        },
    ];
    let mut world = World::new(cfg, 1).unwrap();
    let steps = run(&mut world, &Command::default(), 7);
    let fired: Vec<_> = steps.iter().map(|s| s.1.events.clone()).collect();
    assert_eq!(fired[2], vec!["exposure"]);
    assert_eq!(fired[5], vec!["blur", "kidnap"]);
    assert_eq!(fired.iter().map(Vec::len).sum::<usize>(), 3);
}

/// The head-encoder noise: exact encoders report the true joints; with a σ the robot's
/// camera model is off by about σ per joint (measured spread within 20 % over 600
/// frames), the world's own camera (rendering, visibility) keeps the true joints, the
/// walk and odometry do not change, and the same seed gives the same readings.
#[test]
fn head_encoder_noise_perturbs_only_the_robots_camera() {
    let cmd = Command {
        head: HeadJoints {
            yaw_rad: 0.3,
            pitch_rad: -0.2,
        },
        ..walk(0.1, 0.0, 0.2)
    };
    let exact: Vec<_> = {
        let mut w = World::new(aibo(), 5).unwrap();
        (0..600)
            .map(|_| {
                let (o, t) = w.step(&cmd);
                assert_eq!(o.camera.joints(), w.camera().joints());
                (o, t)
            })
            .collect()
    };
    let sigma = 2f64.to_radians();
    let noisy = |seed| {
        let mut cfg = aibo();
        cfg.head_encoder_sigma_rad = sigma;
        let mut w = World::new(cfg, seed).unwrap();
        let mut out = Vec::new();
        for _ in 0..600 {
            let (o, t) = w.step(&cmd);
            let truth = w.camera().joints();
            out.push((o, t, truth));
        }
        out
    };
    let a = noisy(5);
    let (mut s2y, mut s2p) = (0.0, 0.0);
    for ((o, t, truth), (oe, te)) in a.iter().zip(&exact) {
        assert_eq!(o.odometry, oe.odometry);
        assert_eq!(t.pose, te.pose);
        assert_eq!(*truth, oe.camera.joints());
        s2y += (o.camera.joints().yaw_rad - truth.yaw_rad).powi(2);
        s2p += (o.camera.joints().pitch_rad - truth.pitch_rad).powi(2);
    }
    for s2 in [s2y, s2p] {
        let sd = (s2 / 600.0).sqrt();
        assert!((sd / sigma - 1.0).abs() < 0.2, "measured σ {sd} vs {sigma}");
    }
    let b = noisy(5);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.0.camera.joints(), y.0.camera.joints());
    }
}
