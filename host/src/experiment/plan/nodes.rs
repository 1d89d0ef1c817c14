//! The nodes stage: the model outputs the readout reads each sample.

use super::{select, Context, Reading};
use crate::plugin::Component;
use crate::scenario::ScenarioError;

pub(super) fn resolve(
    cx: &Context,
    model: &Component,
) -> Result<(Vec<Reading>, Vec<String>), ScenarioError> {
    let mut nodes = Vec::new();
    let mut names = Vec::new();
    for (i, text) in cx.point.spec.readout.nodes.iter().enumerate() {
        let (reading, element_names) = select::output(model.desc(), text)
            .map_err(|e| cx.err(&format!("readout.nodes.{i}"), e))?;
        nodes.push(reading);
        names.extend(element_names);
    }
    Ok((nodes, names))
}
