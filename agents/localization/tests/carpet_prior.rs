//! Every filter that keeps a map of the field keeps its state on the carpet: the robot
//! cannot pass the walls around it. Driven by odometry alone (no percepts) that walks
//! 12 m straight on, more than the length of any carpet, the estimate and every particle
//! or hypothesis of `ekf`, `ukf-mht` and the particle filters stay within the carpet's
//! half extents; before the carpet prior they followed the odometry off the field (the
//! fuzzed scenarios of 2026-12-24 had particle-filter estimates up to 3 m, `ukf-mht` 5.6
//! m beyond the edge under false percepts).

#[path = "sampling_driver.rs"]
mod driver;

use driver::{PARTICLE_FILTERS, make, params};
use field::{FieldMap, Percepts, Pose2};

#[test]
fn odometry_that_walks_off_the_field_leaves_every_filter_on_the_carpet() {
    for f in [
        FieldMap::four_legged_2007(),
        FieldMap::spl_2008(),
        FieldMap::spl_2020(),
    ] {
        let half = f.carpet_half_extent();
        for name in ["ekf", "ukf-mht"].into_iter().chain(PARTICLE_FILTERS) {
            // start facing +x, 30° off the axis so both x and y run into the edge
            let start = Pose2::new(0.5, 0.3, 30f64.to_radians());
            let mut loc = make(name, &f, start, 5, &params(&[]));
            let step = Pose2::new(0.02, 0.0, 0.0);
            let (mut worst_est, mut worst_belief) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
            for _ in 0..600 {
                loc.predict(&step);
                loc.update(&Percepts::default());
                let e = loc.estimate().pose;
                assert!(e.is_finite(), "{} / {name}: estimate {e:?}", f.name);
                worst_est = worst_est.max(e.x.abs() - half.x).max(e.y.abs() - half.y);
                let b = loc.belief();
                let points = b.samples.iter().map(|(q, _)| *q);
                let means = b.hypotheses.iter().map(|(q, _, _)| *q);
                for q in points.chain(means) {
                    worst_belief = worst_belief.max(q.x.abs() - half.x).max(q.y.abs() - half.y);
                }
            }
            assert!(
                worst_est <= 1e-9,
                "{} / {name}: the estimate went {worst_est:.2} m beyond the carpet's edge",
                f.name
            );
            assert!(
                worst_belief <= 1e-9,
                "{} / {name}: a particle or hypothesis went {worst_belief:.2} m beyond the edge",
                f.name
            );
            // and it did walk to the edge: the odometry was followed up to it
            assert!(
                worst_est > -0.5,
                "{} / {name}: the estimate never neared the edge ({worst_est:.2} m)",
                f.name
            );
        }
    }
}
