//! Packaging of the FMU (`weirsph fmu`): the archive layout in [`package`],
//! the deflated ZIP writer in [`zip`].

pub mod package;
pub mod platforms;
pub mod zip;
