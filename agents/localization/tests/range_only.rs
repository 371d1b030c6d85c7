//! `sensor_model = "range-only"` (issue 14 item 4): every localizer that reads landmark
//! percepts follows the shared sensor model's choice. With range-only, a bearing error in
//! the percepts changes no position estimate (the likelihood ignores it); with the default
//! range-bearing model the same error does change it (so the test can fail); and every
//! localizer still localizes on a tour with range-only percepts.

mod sampling_driver;

use field::{FieldMap, Landmark, ParamValue, Params, Percept, Percepts, Pose2};
use localization::sensor::SensorModel;
use localization::{Localizer, names};

/// Every registered localizer that reads landmark percepts (`odometry` reads none).
fn percept_localizers() -> Vec<&'static str> {
    let all = names();
    for want in [
        "vision",
        "ekf",
        "ukf-mht",
        "markov",
        "iqe-markov",
        "markov-ga-grid",
        "mcl",
        "mcl-reinit",
        "mcl-restarts",
        "augmented-mcl",
        "sensor-resetting",
    ] {
        assert!(all.contains(&want), "{want} is no longer registered");
    }
    all.into_iter().filter(|n| *n != "odometry").collect()
}

fn params(range_only: bool, name: &str) -> Params {
    let mut kv = vec![(
        "sensor_model",
        ParamValue::Str(
            if range_only {
                "range-only"
            } else {
                "range-bearing"
            }
            .into(),
        ),
    )];
    if name == "ukf-mht" {
        // its percept-derived resets take their heading from the bearings (documented);
        // without resets the filter itself must ignore them
        kv.push(("reset_distance_m", ParamValue::Float(100.0)));
        kv.push(("reset_angle_deg", ParamValue::Float(180.0)));
    }
    sampling_driver::params(&kv)
}

/// The driver's percepts with every bearing turned by `db` radians.
fn turned(field: &FieldMap, truth: &Pose2, db: f64) -> Percepts {
    let mut ps = sampling_driver::percepts(field, truth);
    for p in &mut ps.items {
        p.bearing_rad = field::wrap_angle(p.bearing_rad + db);
    }
    ps
}

/// Positions (bits) along the tour, fed percepts with bearings turned by `db`.
fn positions(loc: &mut dyn Localizer, field: &FieldMap, truth: &[Pose2], db: f64) -> Vec<[u64; 2]> {
    let mut out = Vec::new();
    for i in 0..truth.len() {
        if i > 0 {
            loc.predict(&truth[i - 1].between(&truth[i]));
        }
        loc.update(&turned(field, &truth[i], db));
        let p = loc.estimate().pose;
        assert!(p.is_finite());
        out.push([p.x.to_bits(), p.y.to_bits()]);
    }
    out
}

#[test]
fn the_shared_model_ignores_the_bearing_only_when_range_only() {
    let f = FieldMap::four_legged_2007();
    let lm: Vec<Landmark> = f.landmarks();
    let pose = Pose2::new(0.4, -0.3, 0.7);
    let (r, b) = pose.range_bearing_to(lm[0].position);
    let exact = Percept::of_landmark(&lm[0], r * 1.05, b, true);
    let off = Percept {
        bearing_rad: b + 0.5,
        ..exact.clone()
    };
    let rb = SensorModel::default();
    let ro = SensorModel {
        range_only: true,
        ..rb
    };
    assert!(rb.likelihood(&pose, &off, &lm) < rb.likelihood(&pose, &exact, &lm));
    assert_eq!(
        ro.likelihood(&pose, &off, &lm).to_bits(),
        ro.likelihood(&pose, &exact, &lm).to_bits()
    );
    // the range still counts
    let far = Percept {
        range_m: r * 1.5,
        ..exact.clone()
    };
    assert!(ro.likelihood(&pose, &far, &lm) < ro.likelihood(&pose, &exact, &lm));
    // and the parameter selects it
    let p = sampling_driver::params(&[("sensor_model", ParamValue::Str("range-only".into()))]);
    assert!(SensorModel::from_params(&p).unwrap().range_only);
    assert!(!SensorModel::from_params(&Params::new()).unwrap().range_only);
    let bad = sampling_driver::params(&[("sensor_model", ParamValue::Str("bearing-only".into()))]);
    assert!(SensorModel::from_params(&bad).is_err());
}

#[test]
fn with_range_only_a_bearing_error_changes_no_localizers_position() {
    let field = FieldMap::four_legged_2007();
    let truth = sampling_driver::tour(&field, 240);
    let start = truth[0];
    for name in percept_localizers() {
        let p = params(true, name);
        let mut a = sampling_driver::make(name, &field, start, 7, &p);
        let mut b = sampling_driver::make(name, &field, start, 7, &p);
        let exact = positions(a.as_mut(), &field, &truth, 0.0);
        let bent = positions(b.as_mut(), &field, &truth, 0.35);
        assert!(
            exact == bent,
            "{name}: with range-only, a 20° bearing error moved the position estimate"
        );
    }
}

#[test]
fn with_range_and_bearing_the_same_error_does_change_them() {
    let field = FieldMap::four_legged_2007();
    let truth = sampling_driver::tour(&field, 240);
    for name in percept_localizers() {
        let p = params(false, name);
        let mut a = sampling_driver::make(name, &field, truth[0], 7, &p);
        let mut b = sampling_driver::make(name, &field, truth[0], 7, &p);
        let exact = positions(a.as_mut(), &field, &truth, 0.0);
        let bent = positions(b.as_mut(), &field, &truth, 0.35);
        assert!(exact != bent, "{name}: the bearing made no difference");
    }
}

#[test]
fn every_localizer_localizes_from_ranges_alone() {
    // 40 s of the driver's tour at 30 Hz with exact odometry and range-only percepts:
    // the median position error over the last 10 s must be small for every localizer
    let field = FieldMap::four_legged_2007();
    let truth = sampling_driver::tour(&field, 1200);
    for name in percept_localizers() {
        let p = params(true, name);
        let mut loc = sampling_driver::make(name, &field, truth[0], 3, &p);
        let err = sampling_driver::run(loc.as_mut(), &field, &truth, None);
        let mut tail: Vec<f64> = err[900..].to_vec();
        tail.sort_by(f64::total_cmp);
        let median = tail[tail.len() / 2];
        // vision has no memory, and one landmark in view now leaves its whole range ring
        // on the carpet (1.65 m here; the frame-alone estimate pays for dropping bearings)
        let bound = if name == "vision" { 2.5 } else { 0.3 };
        assert!(
            median < bound,
            "{name}: median error {median:.3} m over the last 10 s with range-only percepts"
        );
    }
}
