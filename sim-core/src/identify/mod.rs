//! Identification from step-response data (thesis chapter 4 and section 5.1) and from sine
//! sweeps in the frequency domain (`sweep`): the data format, models with parameters to fit, the estimators (Nelder–Mead with the thesis's
//! coefficients, Levenberg–Marquardt with confidence intervals), initial estimates, a virtual
//! jig that generates experiments, and decoupling.

pub mod data;
pub mod fit;
pub mod initial;
pub mod models;
pub mod sweep;
