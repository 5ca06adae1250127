//! The plant: the vehicle models the guidance flies against, in simulation
//! and on the simulation board.
//!
//! Flat planet, origin at the landing pad, x horizontal, z up (the thesis's
//! §3.1 frame; in 3-D the vertical is index 2). Everything is `f64` and SI.
//!
//! - [`planet`] — [`Planet`] (gravity, exponential atmosphere, speed of sound)
//!   with [`EARTH`], [`MARS`], [`MOON`];
//! - [`vehicle`] — [`Vehicle`] (engines, Isp, masses, size) with [`DUMMY`] and
//!   [`FALCON9`];
//! - [`aero`] — the CD/CL tables and the drag + lift force;
//! - [`point_mass`] — the 2-D point mass of all the thesis's MPC results;
//! - [`point_mass3`] — the same in 3-D;
//! - [`rigid_body`] — the 2-D rigid body with side thrusters (thesis §3.1.8);
//! - [`integrate`] — RK4 and the event location shared by the models;
//! - [`events`] — which events stop a propagation and what it returns.
//!
//! Mass flow uses the standard gravity [`G0`] (the thesis wrote 9.81).

pub mod aero;
pub mod events;
pub mod integrate;
pub mod planet;
pub mod point_mass;
pub mod point_mass3;
pub mod rigid_body;
pub mod vehicle;

mod vec3;

pub use events::{Event, Events, Propagation};
pub use planet::{EARTH, MARS, MOON, Planet};
pub use point_mass::{PointMass2, State2};
pub use point_mass3::{PointMass3, State3};
pub use rigid_body::{RigidBody2, RigidCmd, RigidState2};
pub use vehicle::{DUMMY, FALCON9, Vehicle};

/// Standard gravity (m/s²), used for the mass flow `|T| / (Isp G0)`.
pub const G0: f64 = 9.80665;

/// Below this fraction of the maximum thrust a command means "engine off".
pub const OFF_FRACTION: f64 = 1e-9;

/// Below this speed (m/s) no aerodynamic force acts (the flow direction,
/// hence the angle of attack, is undefined at rest).
pub const MIN_AERO_SPEED: f64 = 1e-6;
