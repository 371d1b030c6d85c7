//! The classifier must classify exactly as the threshold boxes do (otherwise the fast
//! path and the documented thresholds disagree), with every kernel this machine can run,
//! and the committed default tables must parse and describe plausible colours.

use camera::ColourSpace;
use rand::{RngExt, SeedableRng};
use vision::calibration::CalibrationTable;
use vision::colour::{
    ChannelBox, ColourClass, ColourTable, ColourTables, DEFAULT_TABLES_TOML, Kernel, Lut,
};

/// Every 8-bit colour once, packed (Y-major).
fn every_colour() -> Vec<u8> {
    let mut px = Vec::with_capacity(3 << 24);
    for y in 0..=255u8 {
        for u in 0..=255u8 {
            for v in 0..=255u8 {
                px.extend_from_slice(&[y, u, v]);
            }
        }
    }
    px
}

/// Checks the per-pixel look-up and every available kernel against the boxes on packed
/// `pixels`, also on a slice that starts mid-chunk and leaves a partial chunk at the end;
/// returns how many pixels the boxes classify.
fn check_against_boxes(table: &ColourTable, pixels: &[u8], what: &str) -> usize {
    let lut = Lut::build(table);
    let want: Vec<u8> = pixels
        .chunks_exact(3)
        .map(|p| table.classify([p[0], p[1], p[2]]) as u8)
        .collect();
    let scalar: Vec<u8> = pixels
        .chunks_exact(3)
        .map(|p| lut.class([p[0], p[1], p[2]]) as u8)
        .collect();
    assert!(scalar == want, "{what}: Lut::class differs from the boxes");
    let mut kernels = 0;
    for kernel in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
        kernels += 1;
        let mut got = vec![0xAA; want.len()];
        lut.classify_with(kernel, pixels, &mut got);
        let first_bad = got.iter().zip(&want).position(|(g, w)| g != w);
        assert_eq!(first_bad, None, "{what}: {kernel:?} differs from the boxes");
        // 5 pixels in, 59 short of a chunk of 64 at the end (for these lengths)
        let skip = 5.min(want.len());
        let mut tail = vec![0xAA; want.len() - skip];
        lut.classify_with(kernel, &pixels[3 * skip..], &mut tail);
        assert!(
            tail == want[skip..],
            "{what}: {kernel:?} on an offset slice"
        );
    }
    assert!(
        kernels >= 2,
        "the scalar and the chunked kernels run everywhere"
    );
    want.iter().filter(|&&id| id != 0).count()
}

#[test]
fn the_vector_kernels_run_wherever_the_cpu_has_their_level_and_classify_takes_the_widest() {
    // the exhaustive checks cover only available kernels: a detection that wrongly said
    // "unavailable" would leave the fast kernels untested and the classifier slow
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        let v3 = has!("sse4.2")
            && has!("popcnt")
            && has!("avx")
            && has!("avx2")
            && has!("bmi1")
            && has!("bmi2")
            && has!("fma")
            && has!("lzcnt");
        let v4 = v3
            && has!("avx512f")
            && has!("avx512bw")
            && has!("avx512cd")
            && has!("avx512dq")
            && has!("avx512vl");
        assert_eq!(Kernel::Avx2.is_available(), v3, "AVX2 (x86-64-v3)");
        assert_eq!(Kernel::Avx512.is_available(), v4, "AVX-512 (x86-64-v4)");
        let widest = if v4 {
            Kernel::Avx512
        } else if v3 {
            Kernel::Avx2
        } else {
            Kernel::Scalar
        };
        assert_eq!(Kernel::best(), widest);
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        assert!(!Kernel::Avx2.is_available() && !Kernel::Avx512.is_available());
        assert_eq!(Kernel::best(), Kernel::Chunked);
    }
}

#[test]
fn lut_agrees_with_the_boxes_over_every_8_bit_colour() {
    let all = every_colour();
    let tables = ColourTables::defaults();
    for (name, table) in [("ycbcr", &tables.ycbcr), ("yuv", &tables.yuv)] {
        let classified = check_against_boxes(table, &all, name);
        assert!(classified > 0, "the boxes classify something");
    }
}

fn random_box(rng: &mut rand_chacha::ChaCha8Rng) -> ChannelBox {
    let mut ch = || {
        let a: u8 = rng.random();
        let b: u8 = rng.random();
        // mostly ordered bounds of any width, sometimes an empty range (lo > hi)
        if rng.random_range(0..8) == 0 {
            [a.max(b), a.min(b)]
        } else {
            [a.min(b), a.max(b)]
        }
    };
    ChannelBox {
        y: ch(),
        u: ch(),
        v: ch(),
    }
}

#[test]
fn lut_agrees_with_overlapping_empty_and_unaligned_boxes_over_every_colour() {
    // the classifier must not rely on the cell alignment the committed tables keep, nor on
    // boxes being disjoint: priority decides overlaps, an empty range matches nothing
    let all = every_colour();
    let mut rng = rand_chacha::ChaCha8Rng::from_seed([15; 32]);
    let full = ChannelBox {
        y: [0, 255],
        u: [0, 255],
        v: [0, 255],
    };
    let mut tables = vec![ColourTable {
        green: full,
        white: full,
        yellow: full,
        sky_blue: full,
        orange: ChannelBox { y: [7, 3], ..full },
    }];
    for _ in 0..3 {
        tables.push(ColourTable {
            green: random_box(&mut rng),
            white: random_box(&mut rng),
            yellow: random_box(&mut rng),
            sky_blue: random_box(&mut rng),
            orange: random_box(&mut rng),
        });
    }
    for (i, t) in tables.iter().enumerate() {
        check_against_boxes(t, &all, &format!("table {i}: {t:?}"));
    }
}

#[test]
fn lut_agrees_with_the_boxes_of_every_calibration_entry_at_every_bound() {
    // the classification is constant between box bounds, so the bounds, their neighbours
    // and a few random colours cover every case of a table
    let mut rng = rand_chacha::ChaCha8Rng::from_seed([16; 32]);
    let cal = CalibrationTable::committed();
    for cs in [ColourSpace::YCbCr, ColourSpace::Yuv] {
        for (i, e) in cal.entries(cs).iter().enumerate() {
            let t = &e.table;
            let mut levels: [Vec<u8>; 3] = [vec![0, 255], vec![0, 255], vec![0, 255]];
            for c in ColourClass::PRIORITY {
                for (ch, [lo, hi]) in t.get(c).unwrap().channels().into_iter().enumerate() {
                    levels[ch].extend([lo.saturating_sub(1), lo, hi, hi.saturating_add(1)]);
                }
            }
            let mut px = Vec::new();
            for &y in &levels[0] {
                for &u in &levels[1] {
                    for &v in &levels[2] {
                        px.extend_from_slice(&[y, u, v]);
                    }
                }
            }
            for _ in 0..4096 {
                px.extend_from_slice(&rng.random::<[u8; 3]>());
            }
            check_against_boxes(t, &px, &format!("{cs:?} calibration entry {i}"));
        }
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
