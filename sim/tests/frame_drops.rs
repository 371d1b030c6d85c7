//! Dropped frames in the world: `drop_rate` draws from a stream of its own (so the rest
//! of the world is bit-identical with and without drops), a `drop_frames` window drops
//! exactly its frames, and a penalized frame is not called dropped.

mod common;
use common::*;
use sim::{Event, TimedEvent, World};

fn drops(cfg: sim::WorldConfig, seed: u64, n: usize) -> (Vec<bool>, Vec<sim::Observation>) {
    let mut world = World::new(cfg, seed).unwrap();
    let steps = run(&mut world, &walk(0.2, 0.0, 0.3), n);
    (
        steps.iter().map(|s| s.0.dropped).collect(),
        steps.into_iter().map(|s| s.0).collect(),
    )
}

#[test]
fn random_drops_change_nothing_else_and_repeat_per_seed() {
    let mut cfg = aibo();
    cfg.odometry = sim::OdometryNoise::default();
    let (none, plain) = drops(cfg.clone(), 7, 600);
    assert!(none.iter().all(|d| !d));
    cfg.drop_rate = 0.5;
    let (d, with) = drops(cfg.clone(), 7, 600);
    let n = d.iter().filter(|d| **d).count();
    assert!((240..=360).contains(&n), "{n} of 600 dropped");
    // odometry (a noisy stream of its own) and every capture are the same
    for (a, b) in plain.iter().zip(&with) {
        assert_eq!((a.odometry, a.t_s, a.sensor), (b.odometry, b.t_s, b.sensor));
    }
    assert_eq!(drops(cfg.clone(), 7, 600).0, d, "same seed, same drops");
    assert_ne!(drops(cfg, 8, 600).0, d, "another seed, other drops");
}

#[test]
fn a_window_drops_its_frames_and_a_penalty_is_no_drop() {
    let mut cfg = aibo();
    cfg.events.push(TimedEvent {
        frame: 20,
        event: Event::DropFrames { duration_s: 0.5 },
    });
    cfg.events.push(TimedEvent {
        frame: 30,
        event: Event::DropFrames { duration_s: 0.1 },
    });
    cfg.events.push(TimedEvent {
        frame: 100,
        event: Event::Penalty {
            duration_s: 1.0,
            side: None,
            x_m: None,
            announced: false,
        },
    });
    cfg.events.push(TimedEvent {
        frame: 110,
        event: Event::DropFrames { duration_s: 0.2 },
    });
    let (d, obs) = drops(cfg, 1, 200);
    let got: Vec<usize> = (0..200).filter(|&i| d[i]).collect();
    // 20..=34 (15 frames), the second window inside it; none while penalized
    assert_eq!(got, (20..35).collect::<Vec<_>>());
    assert!(obs[110].penalized && !obs[110].dropped);
}

#[test]
fn a_drop_rate_of_one_drops_every_frame_and_a_window_that_ends_with_the_run_is_fine() {
    let mut cfg = aibo();
    cfg.drop_rate = 1.0;
    assert!(drops(cfg, 2, 50).0.iter().all(|d| *d));
    let mut cfg = aibo();
    cfg.events.push(TimedEvent {
        frame: 290,
        event: Event::DropFrames { duration_s: 100.0 },
    });
    let (d, _) = drops(cfg, 2, 300);
    assert_eq!(d.iter().filter(|d| **d).count(), 10);
}

#[test]
fn the_world_refuses_a_drop_rate_outside_zero_to_one_and_a_window_of_no_frame() {
    for r in [-0.1, 1.1, f64::NAN] {
        let mut cfg = aibo();
        cfg.drop_rate = r;
        let e = World::new(cfg, 1).err().unwrap().to_string();
        assert!(e.contains("drop_rate"), "{e}");
    }
    let mut cfg = aibo();
    cfg.events.push(TimedEvent {
        frame: 5,
        event: Event::DropFrames { duration_s: 0.01 },
    });
    let e = World::new(cfg, 1).err().unwrap().to_string();
    assert!(e.contains("drops no frame"), "{e}");
}
