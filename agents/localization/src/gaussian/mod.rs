//! The Gaussian family: `vision` (triangulation), `ekf`, `ukf-mht`.

use crate::Registration;

/// This family's localizers, in registry order.
pub(crate) const REGISTRATIONS: &[Registration] = &[];
