//! The grid and sampling family: `markov`, `iqe-markov`, the MCL variants.

use crate::Registration;

/// This family's localizers, in registry order.
pub(crate) const REGISTRATIONS: &[Registration] = &[];
