//! Segmentation statistics and clean-up are the image-quality features and the detectors'
//! input: they must match values computed by hand on synthetic frames.

use camera::{ColourSpace, Frame};
use vision::colour::{ColourClass, ColourTables, Lut};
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
