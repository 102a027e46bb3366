//! One module per command, each with its `run` function and the helpers only it uses. They
//! import `crate::args` and `crate::common`, never each other.

pub(crate) mod decouple;
pub(crate) mod export;
pub(crate) mod force_law;
pub(crate) mod generate;
pub(crate) mod identify;
pub(crate) mod margins;
pub(crate) mod model;
pub(crate) mod robust;
pub(crate) mod simulate;
pub(crate) mod sweep;
pub(crate) mod tune;
