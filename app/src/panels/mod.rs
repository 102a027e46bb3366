//! One module per panel of the dashboard.

pub mod accelerometer;
pub mod analysis;
pub mod beam;
pub mod bench;
pub mod control;
pub mod decouple;
pub mod identify;
pub mod identify_common;
pub mod identify_cross;
pub mod jig;
pub mod model;
pub mod plant;
pub mod reproduction;
