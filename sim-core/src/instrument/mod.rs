//! The instrument: the closed loop read as an accelerometer (eqs 1.1–1.2).

pub mod accelerometer;
