//! `fieldsim params [NAME]`: every parameter of a localizer or detector, from the
//! declarations the loader checks ([`crate::params_doc`]).

use super::args::ParamsArgs;
use super::{Exit, input};
use anyhow::Result;

/// `params`.
pub fn params(a: ParamsArgs) -> Result<Exit> {
    use crate::params_doc;
    let components = match &a.name {
        Some(n) => vec![params_doc::component(n).map_err(input)?],
        None => params_doc::all(),
    };
    let texts: Vec<String> = components.iter().map(params_doc::text).collect();
    out!("{}\n", texts.join("\n").trim_end())?;
    Ok(Exit::Success)
}
