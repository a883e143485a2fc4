//! The vehicle: validated parameters, the inner-loop controller and the
//! rotor model that turn a velocity command into a wrench.

pub mod inner_loop;
pub mod linearisation;
pub mod mixer;
pub mod params;
pub mod stability;
