//! Determinism: every localizer of the family gives bit-identical estimates on two runs
//! with the same seed, and the particle filters give different ones for different seeds
//! (their streams really come from the run seed).

#[path = "sampling_driver.rs"]
mod driver;

use driver::{PARTICLE_FILTERS, estimates, make, params, tour};
use field::FieldMap;

const GRIDS: [&str; 3] = ["markov", "iqe-markov", "markov-ga-grid"];

#[test]
fn same_seed_gives_bit_identical_estimates() {
    let f = FieldMap::four_legged_2007();
    let truth = tour(&f, 120);
    let p = params(&[]);
    for name in GRIDS.into_iter().chain(PARTICLE_FILTERS) {
        let a = estimates(make(name, &f, truth[0], 3, &p).as_mut(), &f, &truth);
        let b = estimates(make(name, &f, truth[0], 3, &p).as_mut(), &f, &truth);
        assert_eq!(a, b, "{name}");
    }
}

#[test]
fn particle_filters_differ_between_seeds() {
    let f = FieldMap::four_legged_2007();
    let truth = tour(&f, 30);
    let p = params(&[]);
    for name in PARTICLE_FILTERS {
        let a = estimates(make(name, &f, truth[0], 3, &p).as_mut(), &f, &truth);
        let b = estimates(make(name, &f, truth[0], 4, &p).as_mut(), &f, &truth);
        assert_ne!(a, b, "{name}");
    }
}
