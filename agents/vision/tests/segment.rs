//! Segmentation statistics and clean-up are the image-quality features and the detectors'
//! input: they must match values computed by hand on synthetic frames, and rendered frames
//! must segment exactly as they did through the former 3-D look-up table.

mod common;

use camera::{ColourSpace, Frame};
use common::Shot;
use field::Pose2;
use field::preset::FieldMap;
use vision::calibration::CalibrationTable;
use vision::colour::{ColourClass, ColourTable, ColourTables, Lut};
use vision::segment::Segmenter;

fn centre(b: [u8; 2]) -> u8 {
    ((b[0] as u16 + b[1] as u16) / 2) as u8
}

fn colour_of(class: ColourClass, t: &vision::ColourTable) -> [u8; 3] {
    let b = t.get(class).unwrap();
    [centre(b.y), centre(b.u), centre(b.v)]
}

fn setup() -> (Lut, vision::ColourTable) {
    let t = ColourTables::defaults().ycbcr;
    (Lut::build(&t), t)
}

#[test]
fn statistics_of_a_rectangle_match_hand_computed_values() {
    let (lut, t) = setup();
    let mut f = Frame::new(20, 10, ColourSpace::YCbCr);
    // orange rectangle x 4..=7 (4 wide), y 2..=4 (3 high)
    for y in 2..=4 {
        for x in 4..=7 {
            f.set_pixel(x, y, colour_of(ColourClass::Orange, &t));
        }
    }
    let mut s = Segmenter::new(20, 10, 2);
    s.segment(&f, &lut);
    let st = s.stats(ColourClass::Orange);
    assert_eq!(st.count, 12);
    assert_eq!(st.removed, 0);
    // pixel centres: x 4.5..7.5 → mean 6.0; y 2.5..4.5 → mean 3.5
    assert!((st.mean_x - 6.0).abs() < 1e-12);
    assert!((st.mean_y - 3.5).abs() < 1e-12);
    // population σ of {0,1,2,3} = sqrt(1.25); of {0,1,2} = sqrt(2/3)
    assert!((st.sigma_x - 1.25f64.sqrt()).abs() < 1e-12);
    assert!((st.sigma_y - (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert_eq!(s.stats(ColourClass::Green).count, 0);
}

#[test]
fn cleanup_removes_an_isolated_pixel_and_keeps_a_solid_blob() {
    let (lut, t) = setup();
    let mut f = Frame::new(16, 16, ColourSpace::YCbCr);
    let y = colour_of(ColourClass::Yellow, &t);
    f.set_pixel(2, 2, y); // isolated
    for yy in 8..12 {
        for xx in 8..12 {
            f.set_pixel(xx, yy, y);
        }
    }
    let mut s = Segmenter::new(16, 16, 2);
    s.segment(&f, &lut);
    assert_eq!(s.class_at(2, 2), ColourClass::None);
    assert_eq!(s.raw()[2 * 16 + 2], ColourClass::Yellow as u8);
    let st = s.stats(ColourClass::Yellow);
    assert_eq!(st.removed, 1);
    assert_eq!(
        st.count, 16,
        "every blob pixel (corners have 3 neighbours) is kept"
    );
    assert!((st.kept_share() - 16.0 / 17.0).abs() < 1e-12);
    // with the clean-up off the isolated pixel stays
    let mut off = Segmenter::new(16, 16, 0);
    off.segment(&f, &lut);
    assert_eq!(off.stats(ColourClass::Yellow).count, 17);
}

#[test]
fn a_one_pixel_line_survives_the_default_cleanup() {
    let (lut, t) = setup();
    let mut f = Frame::new(12, 12, ColourSpace::YCbCr);
    for yy in 1..11 {
        f.set_pixel(5, yy, colour_of(ColourClass::White, &t));
    }
    let mut s = Segmenter::new(12, 12, vision::segment::DEFAULT_CLEANUP_K);
    s.segment(&f, &lut);
    // the two end pixels have one neighbour only
    assert_eq!(s.stats(ColourClass::White).count, 8);
    assert_eq!(s.stats(ColourClass::White).removed, 2);
}

/// The naive clean-up of the module docs: count the 8 neighbours of every pixel.
fn reference_cleanup(raw: &[u8], w: usize, h: usize, k: u8) -> Vec<u8> {
    let mut out = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let c = raw[y * w + x];
            let mut same = 0u8;
            for yy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for xx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    if (xx, yy) != (x, y) && raw[yy * w + xx] == c {
                        same += 1;
                    }
                }
            }
            out[y * w + x] = if c != 0 && same >= k { c } else { 0 };
        }
    }
    out
}

#[test]
fn run_based_cleanup_matches_the_naive_neighbour_count_for_every_k() {
    use rand::{RngExt, SeedableRng};
    let (lut, t) = setup();
    let colours: Vec<[u8; 3]> = ColourClass::PRIORITY
        .iter()
        .map(|&c| colour_of(c, &t))
        .chain([[0, 0, 0]])
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::from_seed([3; 32]);
    for (w, h) in [(37u32, 23u32), (8, 3), (1, 5), (64, 2)] {
        let mut f = Frame::new(w, h, ColourSpace::YCbCr);
        // blobs of a few classes with salt noise: long runs, short runs and isolated pixels
        for y in 0..h {
            for x in 0..w {
                let base = ((x / 7 + y / 5) % colours.len() as u32) as usize;
                let i = if rng.random_range(0..10) < 2 {
                    rng.random_range(0..colours.len())
                } else {
                    base
                };
                f.set_pixel(x, y, colours[i]);
            }
        }
        for k in 0..=9u8 {
            let mut s = Segmenter::new(w, h, k);
            s.segment(&f, &lut);
            let want = reference_cleanup(s.raw(), w as usize, h as usize, k);
            assert_eq!(s.cleaned(), &want[..], "{w}x{h}, k = {k}");
            for c in ColourClass::PRIORITY {
                let id = c as u8;
                let kept: Vec<(f64, f64)> = (0..(w * h) as usize)
                    .filter(|&i| want[i] == id)
                    .map(|i| ((i % w as usize) as f64 + 0.5, (i / w as usize) as f64 + 0.5))
                    .collect();
                let raw_n = s.raw().iter().filter(|&&v| v == id).count() as u32;
                let st = s.stats(c);
                assert_eq!(st.count as usize, kept.len(), "{w}x{h} k {k} {c:?}");
                assert_eq!(st.removed, raw_n - kept.len() as u32);
                if !kept.is_empty() {
                    let n = kept.len() as f64;
                    let mx = kept.iter().map(|p| p.0).sum::<f64>() / n;
                    let sx = (kept.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum::<f64>() / n).sqrt();
                    assert!((st.mean_x - mx).abs() < 1e-9);
                    assert!((st.sigma_x - sx).abs() < 1e-6);
                }
            }
        }
    }
}

/// The classification before the per-channel masks (main at a2e71d4): a 3-D table of 6 bits
/// per channel, each cell classified at its lowest colour (exact for cell-aligned boxes),
/// looked up pixel by pixel.
fn former_3d_table_pass(t: &ColourTable, frame: &Frame) -> Vec<u8> {
    let index = |px: [u8; 3]| {
        ((px[0] as usize >> 2) << 12) | ((px[1] as usize >> 2) << 6) | (px[2] as usize >> 2)
    };
    let mut cells = vec![0u8; 1 << 18];
    for y in 0..64u8 {
        for u in 0..64u8 {
            for v in 0..64u8 {
                let px = [y << 2, u << 2, v << 2];
                cells[index(px)] = t.classify(px) as u8;
            }
        }
    }
    frame
        .data
        .chunks_exact(3)
        .map(|p| cells[index([p[0], p[1], p[2]])])
        .collect()
}

#[test]
fn rendered_frames_of_every_field_segment_as_through_the_former_3d_table() {
    let cal = CalibrationTable::committed();
    let defaults = ColourTables::defaults();
    let fields = [
        (FieldMap::four_legged_2007(), "aibo-ers7", None),
        (FieldMap::spl_2008(), "nao-v3", None),
        (FieldMap::spl_2020(), "nao-v6", Some((320, 240))),
    ];
    let mut seen = [0u64; 6];
    for (field, robot, size) in &fields {
        // towards the opponent goal, the own goal, and across the field past a corner
        for pose in [
            Pose2::new(0.3, 0.4, 0.4),
            Pose2::new(-0.5, 0.2, std::f64::consts::PI),
            Pose2::new(0.0, -0.8, 1.2),
        ] {
            let ahead = glam::DVec3::new(
                pose.x + 0.8 * libm::cos(pose.theta),
                pose.y + 0.8 * libm::sin(pose.theta),
                field.ball_diameter_m / 2.0,
            );
            for illuminance in [0.35, 1.0, 1.8] {
                let shot = Shot {
                    robot,
                    size: *size,
                    illuminance,
                    ball: Some(ahead),
                    ..Shot::default()
                };
                let (frame, _) = common::render(field, &pose, &shot);
                let cs = frame.colour_space;
                // the static tables and the calibration entries the auto front end uses
                let entries = cal.entries(cs);
                let tables = [
                    *defaults.for_space(cs),
                    entries[0].table,
                    entries[entries.len() / 2].table,
                    entries[entries.len() - 1].table,
                ];
                for t in &tables {
                    let want = former_3d_table_pass(t, &frame);
                    let mut s = Segmenter::new(frame.width, frame.height, 2);
                    s.segment(&frame, &Lut::build(t));
                    let first_bad = s.raw().iter().zip(&want).position(|(a, b)| a != b);
                    assert_eq!(first_bad, None, "{robot} {pose:?} light {illuminance}");
                    for id in want {
                        seen[id as usize] += 1;
                    }
                }
            }
        }
    }
    // the frames exercise every class
    assert!(seen.iter().all(|&n| n > 0), "pixels per class: {seen:?}");
}
