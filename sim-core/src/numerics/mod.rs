//! The numerical floor: eigenvalue solvers (`hqr`, `linalg`), the Hessenberg frequency-response
//! form (`hess`), ODE integrators (`ode`), amplitude spectra (`spectrum`) and the argmin-shaped
//! optimisers (`optimise`: Nelder–Mead, Levenberg–Marquardt, confidence intervals) that both
//! identification and controller tuning sit on. Nothing here knows about the jig.

pub mod hess;
pub mod hqr;
pub mod linalg;
pub mod ode;
pub mod optimise;
pub mod spectrum;
