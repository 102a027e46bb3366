//! The jig: the one typed description of the rig every consumer takes ([`JigModel`], with
//! its provenance and field table), the thesis's printed numbers its presets are made of, the
//! plant builders, the versioned model file, and the virtual jig that runs experiments on a
//! model.

pub mod file;
pub mod model;
pub mod plant;
pub mod presets;
pub mod virtual_jig;

pub use file::ModelFile;
pub use model::{DecouplerChoice, JigModel, PlantKind, PresetId, Provenance};
