//! `sensor-resetting` never puts a particle off the carpet. On the symmetric spl-2020
//! field every post percept has four candidate posts, so most pairs of randomly picked
//! candidates put the two range circles' intersection outside the field (behind a goal,
//! where the same ranges and bearings are seen with the posts swapped); before this test,
//! a particle whose five draws all fell off the carpet took the last of them, and the
//! estimate of runs with many resets settled metres beyond the carpet's edge.

#[path = "sampling_driver.rs"]
mod driver;

use driver::{make, params, percepts, tour};
use field::{FieldMap, ParamValue, Pose2};

/// Half a metre of slack beyond the carpet for particles that motion noise carried there.
const SLACK_M: f64 = 0.5;

#[test]
fn sensor_resetting_keeps_every_particle_on_the_carpet_through_kidnaps() {
    for f in [
        FieldMap::spl_2020(),
        FieldMap::spl_2008(),
        FieldMap::four_legged_2007(),
    ] {
        let half = f.carpet_half_extent();
        let lap = tour(&f, 600);
        // kidnapped every 150 frames to a point of the lap 300 frames on, odometry silent
        let truth: Vec<Pose2> = (0..600).map(|i| lap[(i + (i / 150) * 300) % 600]).collect();
        let p = params(&[("known_start", ParamValue::Bool(true))]);
        let mut loc = make("sensor-resetting", &f, truth[0], 3, &p);
        let mut worst = 0.0f64;
        for i in 0..truth.len() {
            if i > 0 {
                let odo = if i % 150 == 0 {
                    Pose2::IDENTITY
                } else {
                    truth[i - 1].between(&truth[i])
                };
                loc.predict(&odo);
            }
            loc.update(&percepts(&f, &truth[i]));
            for (q, _) in loc.belief().samples {
                worst = worst.max(q.x.abs() - half.x).max(q.y.abs() - half.y);
            }
        }
        assert!(loc.stats().resets > 0, "{}: no reset happened", f.name);
        assert!(
            worst <= SLACK_M,
            "{}: a particle {worst:.2} m beyond the carpet's edge",
            f.name
        );
    }
}
