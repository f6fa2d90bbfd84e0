//! Trajectory tracking control of the joints (paper IV): pole-placement gains for the sampled
//! double integrator, the discrete controller, and the time-stamped loop that runs it over any
//! [`crate::plant::Plant`].

mod controller;
mod gains;
mod period;
mod run;
#[cfg(test)]
mod tracking_tests;

pub use controller::{Controller, JointReference, Saturation};
pub use gains::{design_gains, zoh_double_integrator, Gains};
pub use period::mean_period;
pub use run::{run, JointSamples, Reference, Run, RunOptions};
