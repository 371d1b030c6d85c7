//! The oracle reports what the robot could see: not what is behind it, beyond range or
//! hidden behind another robot or a panel (by the world's visibility model, the solids
//! as drawn), but what a gap or the side of a robot's bounding circle leaves in view; with the configured noise, dropout and false positives;
//! and without an identity for landmarks that only differ by position (spl-2020).

mod common;
use common::*;
use field::{ObjectKind, Percepts, Pose2};
use glam::DVec2;
use render::Clutter;
use sim::{Command, Oracle, OracleConfig, OtherRobot, World, WorldConfig};

/// Percepts after one standing frame in `cfg`.
fn detect(cfg: WorldConfig, oc: OracleConfig) -> (World, Percepts) {
    let mut world = World::new(cfg, 4).unwrap();
    world.step(&Command::default());
    let mut oracle = Oracle::new(oc, 4);
    let mut out = Percepts::default();
    oracle.detect(&world, &mut out);
    (world, out)
}

#[test]
fn landmark_ahead_is_reported_exactly_and_one_behind_is_not() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    let (world, p) = detect(cfg, exact_oracle());
    let opp = landmark_id(&world, "goal-opp");
    let seen: Vec<_> = p.items.iter().filter_map(|x| x.landmark).collect();
    assert!(seen.contains(&opp), "{p:?}");
    assert!(!seen.contains(&landmark_id(&world, "goal-own")));
    assert!(
        !seen
            .iter()
            .any(|l| world.landmarks()[l.0 as usize].name.starts_with("beacon"))
    );
    let g = p.items.iter().find(|x| x.landmark == Some(opp)).unwrap();
    let truth = world.landmarks()[opp.0 as usize].position.length();
    assert!(
        (g.range_m - truth).abs() < 1e-9 && g.bearing_rad.abs() < 1e-9,
        "{g:?}"
    );
    assert_eq!(g.kind, ObjectKind::Goal);
    // map order
    let ids: Vec<_> = p.items.iter().filter_map(|x| x.landmark).collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn landmark_beyond_range_is_not_reported() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    let (_, p) = detect(
        cfg.clone(),
        OracleConfig {
            max_range_m: 2.0,
            ..exact_oracle()
        },
    );
    assert!(p.items.is_empty(), "{p:?}");
    let (_, p) = detect(
        cfg,
        OracleConfig {
            max_range_m: 3.0,
            ..exact_oracle()
        },
    );
    assert!(!p.items.is_empty());
}

#[test]
fn landmark_behind_another_robot_is_hidden_with_occlusion_only() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    cfg.others.push(OtherRobot {
        name: "blocker".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(1.2, 0.0, 0.0),
        tour: vec![],
        speed_mps: 0.0,
        looping: true,
        start_delay_s: 0.0,
    });
    let (world, p) = detect(cfg.clone(), exact_oracle());
    let opp = landmark_id(&world, "goal-opp");
    assert!(!p.items.iter().any(|x| x.landmark == Some(opp)), "{p:?}");
    let (_, p) = detect(
        cfg,
        OracleConfig {
            use_occlusion: false,
            ..exact_oracle()
        },
    );
    assert!(p.items.iter().any(|x| x.landmark == Some(opp)));
}

/// Names of the landmarks reported in `p`.
fn reported(world: &World, p: &Percepts) -> Vec<String> {
    p.items
        .iter()
        .filter_map(|x| x.landmark)
        .map(|l| world.landmarks()[l.0 as usize].name.clone())
        .collect()
}

#[test]
fn nothing_behind_a_wall_panel_is_reported() {
    // a 4 m wide, 1.5 m tall panel 1 m ahead: the goal, its posts and the beacons beyond
    // it are out of sight (the former oracle ignored panels and reported them)
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    let (world, open) = detect(cfg.clone(), exact_oracle());
    assert!(reported(&world, &open).contains(&"goal-opp".to_string()));
    cfg.clutter.push(Clutter {
        from_m: [1.0, -2.0],
        to_m: [1.0, 2.0],
        bottom_m: 0.0,
        top_m: 1.5,
        material: field::Material::Border,
    });
    let (world, p) = detect(cfg, exact_oracle());
    assert!(p.items.is_empty(), "{:?}", reported(&world, &p));
}

#[test]
fn a_robot_beside_the_sight_line_hides_only_what_its_body_covers() {
    // a box robot (0.30 x 0.18 m) 0.14 m beside the sight line to the goal's centre:
    // inside its bounding circle (0.17 m), which hid the goal before, but its body covers
    // about a third of the goal's width, so the goal is in view
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    cfg.others.push(OtherRobot {
        name: "beside".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(1.9, 0.14, 0.0),
        tour: vec![],
        speed_mps: 0.0,
        looping: true,
        start_delay_s: 0.0,
    });
    let (world, p) = detect(cfg, exact_oracle());
    assert!(
        reported(&world, &p).contains(&"goal-opp".to_string()),
        "{:?}",
        reported(&world, &p)
    );
}

#[test]
fn field_of_view_follows_the_head() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    let mut world = World::new(cfg, 4).unwrap();
    // turn the head fully left: the left beacon (0, 1.95) comes into view
    let cmd = Command {
        head: camera::HeadJoints {
            yaw_rad: std::f64::consts::FRAC_PI_2,
            pitch_rad: 0.0,
        },
        ..Command::default()
    };
    let mut oracle = Oracle::new(exact_oracle(), 4);
    let mut out = Percepts::default();
    world.step(&cmd);
    oracle.detect(&world, &mut out);
    assert!(
        out.items.iter().all(|x| x.kind != ObjectKind::Beacon),
        "head still turning"
    );
    run(&mut world, &cmd, 10);
    oracle.detect(&world, &mut out);
    let left = landmark_id(&world, "beacon-left");
    assert!(
        out.items.iter().any(|x| x.landmark == Some(left)),
        "{out:?}"
    );
    assert!(!out.items.iter().any(|x| x.kind == ObjectKind::Goal));
}

#[test]
fn noise_and_dropout_statistics_match_the_configuration() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    let oc = OracleConfig {
        dropout: 0.2,
        ..OracleConfig::default()
    };
    let mut world = World::new(cfg, 4).unwrap();
    world.step(&Command::default());
    let opp = landmark_id(&world, "goal-opp");
    let truth = world.landmarks()[opp.0 as usize].position.length();
    let sigma_r = oc.range_sigma_rel * truth + oc.range_sigma_m;
    let mut oracle = Oracle::new(oc, 9);
    let mut out = Percepts::default();
    let n = 5000;
    let (mut k, mut sr, mut sr2, mut sb2) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..n {
        oracle.detect(&world, &mut out);
        if let Some(g) = out.items.iter().find(|x| x.landmark == Some(opp)) {
            k += 1.0;
            sr += g.range_m - truth;
            sr2 += (g.range_m - truth).powi(2);
            sb2 += g.bearing_rad.powi(2);
        }
    }
    let rate = k / n as f64;
    assert!(
        (rate - 0.8).abs() < 4.0 * (0.16 / n as f64).sqrt(),
        "detection rate {rate}"
    );
    assert!(
        (sr / k).abs() < 4.0 * sigma_r / k.sqrt(),
        "range bias {}",
        sr / k
    );
    let sd_r = (sr2 / k).sqrt();
    assert!(
        (sd_r / sigma_r - 1.0).abs() < 0.05,
        "range σ {sd_r} vs {sigma_r}"
    );
    let sd_b = (sb2 / k).sqrt();
    assert!(
        (sd_b / oc.bearing_sigma_rad - 1.0).abs() < 0.05,
        "bearing σ {sd_b}"
    );
}

#[test]
fn false_positive_swaps_the_identity_with_the_mirrored_twin() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    let (world, p) = detect(
        cfg,
        OracleConfig {
            false_positive: 1.0,
            ..exact_oracle()
        },
    );
    let g = p.items.iter().find(|x| x.kind == ObjectKind::Goal).unwrap();
    let own = landmark_id(&world, "goal-own");
    assert_eq!(g.landmark, Some(own));
    assert_eq!(g.material, world.landmarks()[own.0 as usize].material);
    // seen where the opp goal is: only its identity is wrong
    assert!(g.bearing_rad.abs() < 1e-9);
}

#[test]
fn spl_2020_goals_and_posts_carry_no_identity() {
    let mut cfg = WorldConfig::example("spl-2020").unwrap();
    cfg.start = Pose2::new(1.0, 0.0, 0.0);
    let (_, p) = detect(cfg, exact_oracle());
    assert!(p.items.iter().any(|x| x.kind == ObjectKind::Post), "{p:?}");
    assert!(p.items.iter().any(|x| x.kind == ObjectKind::Goal));
    assert!(p.items.iter().all(|x| x.landmark.is_none()));
}

#[test]
fn ball_is_reported_when_visible() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    cfg.ball = Some(DVec2::new(1.0, 0.2));
    // the AIBO's camera looks level: pitch down to see a ball 1 m ahead
    let mut world = World::new(cfg, 4).unwrap();
    let cmd = Command {
        head: camera::HeadJoints {
            yaw_rad: 0.0,
            pitch_rad: 0.3,
        },
        ..Command::default()
    };
    run(&mut world, &cmd, 5);
    let mut oracle = Oracle::new(exact_oracle(), 4);
    let mut out = Percepts::default();
    oracle.detect(&world, &mut out);
    let b = out
        .items
        .iter()
        .find(|x| x.kind == ObjectKind::Ball)
        .expect("no ball");
    assert!(
        (b.range_m - DVec2::new(1.0, 0.2).length()).abs() < 1e-6,
        "{b:?}"
    );
    assert!(b.landmark.is_none());
    let mut oracle = Oracle::new(
        OracleConfig {
            report_ball: false,
            ..exact_oracle()
        },
        4,
    );
    oracle.detect(&world, &mut out);
    assert!(out.items.iter().all(|x| x.kind != ObjectKind::Ball));
}
