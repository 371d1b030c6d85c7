//! The look-up table must classify exactly as the threshold boxes do (otherwise the fast
//! path and the documented thresholds disagree), and the committed default tables must
//! parse and describe plausible colours.

use camera::ColourSpace;
use vision::colour::{ColourClass, ColourTables, DEFAULT_TABLES_TOML, Lut};

#[test]
fn lut_agrees_with_the_boxes_over_every_8_bit_colour() {
    let tables = ColourTables::defaults();
    for table in [&tables.ycbcr, &tables.yuv] {
        let lut = Lut::build(table);
        let mut mismatches = 0u64;
        let mut classified = 0u64;
        for y in 0..=255u8 {
            for u in 0..=255u8 {
                for v in 0..=255u8 {
                    let px = [y, u, v];
                    let want = table.classify(px);
                    mismatches += (lut.class(px) != want) as u64;
                    classified += (want != ColourClass::None) as u64;
                }
            }
        }
        assert_eq!(mismatches, 0);
        assert!(classified > 0, "the boxes classify something");
    }
}

#[test]
fn committed_tables_parse_and_the_nominal_colours_fall_in_their_boxes() {
    let t = ColourTables::parse(DEFAULT_TABLES_TOML).expect("committed tables parse");
    for cs in [ColourSpace::YCbCr, ColourSpace::Yuv] {
        let table = t.for_space(cs);
        for class in ColourClass::PRIORITY {
            let b = table.get(class).unwrap();
            // bounds ordered and far from the whole range
            for [lo, hi] in b.channels() {
                assert!(lo < hi && (hi - lo) < 128, "{cs:?} {class:?} [{lo}, {hi}]");
            }
        }
        // yellow and sky-blue lie on opposite sides of neutral blue-difference
        assert!(
            table.yellow.u[1] < 128 && table.sky_blue.u[0] > 128,
            "{cs:?}"
        );
        // orange is red-difference high, green red-difference low
        assert!(
            table.orange.v[0] > 128 && table.green.v[1] < 128 + 16,
            "{cs:?}"
        );
        // black is in no box
        assert_eq!(
            table.classify(cs.from_rgb(0.0, 0.0, 0.0)),
            ColourClass::None
        );
    }
}

#[test]
fn misaligned_bounds_are_refused() {
    let bad = DEFAULT_TABLES_TOML.replacen("y = [100,", "y = [101,", 1);
    assert_ne!(bad, DEFAULT_TABLES_TOML, "the test edits a bound");
    assert!(ColourTables::parse(&bad).is_err());
}
