//! With rendering on, stepping produces a camera image that shows something (not one
//! uniform colour), changes as the robot turns, and is reproducible from the seed.

mod common;
use common::*;
use sim::World;

#[test]
fn rendered_frames_are_not_uniform_and_are_reproducible() {
    let mut cfg = aibo();
    cfg.render = true;
    cfg.ball = Some(glam::DVec2::new(0.0, 0.1));
    let mut a = World::new(cfg.clone(), 3).unwrap();
    let mut b = World::new(cfg, 3).unwrap();
    let cmd = walk(0.1, 0.0, 0.5);
    let mut first = None;
    for _ in 0..20 {
        a.step(&cmd);
        b.step(&cmd);
        let img = a.image();
        assert_eq!(img.data.len(), img.width as usize * img.height as usize * 3);
        let px0 = &img.data[..3];
        assert!(img.data.chunks_exact(3).any(|p| p != px0), "uniform image");
        assert_eq!(img.data, b.image().data, "same seed, different image");
        first.get_or_insert_with(|| img.data.clone());
    }
    assert_ne!(
        first.unwrap(),
        a.image().data,
        "image does not follow the robot's turn"
    );
}
