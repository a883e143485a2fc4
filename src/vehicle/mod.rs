//! The vehicle: validated parameters, the inner-loop controller and the
//! rotor model that turn a velocity command into a wrench.

pub mod builtin;
pub mod inner_loop;
pub mod lanes;
pub mod linearisation;
pub mod mixer;
pub mod params;
#[doc(hidden)]
pub mod reference;
pub mod stability;
