//! Figure 13 (to be written).

use anyhow::Result;

use super::{Output, Section};

pub fn run(_out: &Output) -> Result<Section> {
    Ok(Section::new("Figure 13", "(not yet reproduced)"))
}
