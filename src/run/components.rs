//! Building a job's components: the detector, the world (rendering only when someone
//! looks at the frames) and one [`Slot`] per localizer that could be built. A detector or
//! world that cannot be built fails the whole job; a localizer that cannot be built fails
//! alone.

use super::logs::{Logs, Target};
use super::slot::Slot;
use super::{RunError, RunOutput, RunRequest, config_hash};
use crate::detector::Detector;
use crate::scenario::component_params;
use field::Landmark;
use sim::World;

/// Everything a job runs.
pub(super) struct Components {
    /// The detector.
    pub detector: Detector,
    /// The world.
    pub world: World,
    /// The scenario's landmarks, in map order.
    pub landmarks: Vec<Landmark>,
    /// The localizers that were built, in request order.
    pub slots: Vec<Slot>,
    /// One entry per requested localizer, in request order: `None` for a built one
    /// (its slot has the result), the build error otherwise.
    pub results: Vec<(String, Option<Result<RunOutput, RunError>>)>,
}

impl Components {
    /// Builds the components of a job feeding `names`, their logs going to `target`.
    /// Frames are rendered when the scenario renders and either `render_always` or the
    /// detector needs them.
    pub fn build(
        req: &RunRequest<'_>,
        names: &[String],
        render_always: bool,
        target: Target<'_>,
    ) -> Result<Components, RunError> {
        let sc = req.scenario;
        let detector = Detector::build(req.detector, sc, req.seed, req.overrides)?;
        if !sc.world.render && detector.needs_frames() {
            return Err(RunError::Scenario(crate::scenario::frames_refusal(
                sc,
                req.detector,
            )));
        }
        let mut config = sc.world.clone();
        config.render &= render_always || detector.needs_frames();
        let world = World::new(config, crate::boundary::world_root(req.seed))?;
        let landmarks = sc.world.field.landmarks();
        let detector_params = crate::detector::params_for(req.detector, sc, req.overrides);
        let mut slots: Vec<Slot> = Vec::with_capacity(names.len());
        let mut results = Vec::with_capacity(names.len());
        for name in names {
            let params = component_params(&sc.localizer_params, name, req.overrides);
            let setup = crate::boundary::setup(
                sc,
                &landmarks,
                crate::boundary::robot_seed(req.seed),
                &params,
            );
            let built = super::guarded(
                name,
                || "while being built".to_string(),
                || crate::external::build_localizer(name, &setup),
            )
            .and_then(std::convert::identity);
            match built {
                Ok(localizer) => {
                    let hash =
                        config_hash(sc, req.detector, &detector_params, name, &params, req.seed);
                    let dir = match target {
                        Target::Disk(out) => Some(crate::output::run_dir(
                            out,
                            &sc.name,
                            req.detector,
                            name,
                            req.seed,
                        )),
                        _ => None,
                    };
                    let slot = Logs::open(target, dir)
                        .and_then(|logs| Slot::new(name, localizer, hash, logs, target));
                    match slot {
                        Ok(slot) => {
                            slots.push(slot);
                            results.push((name.clone(), None));
                        }
                        Err(e) => results.push((name.clone(), Some(Err(e)))),
                    }
                }
                Err(e) => results.push((name.clone(), Some(Err(e)))),
            }
        }
        Ok(Components {
            detector,
            world,
            landmarks,
            slots,
            results,
        })
    }
}
