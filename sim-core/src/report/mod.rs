//! Reports over the whole model: the reproduction of the thesis's printed numbers.

pub mod reproduction;
