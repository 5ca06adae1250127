//! Flight software shared by the host simulations and the boards.
//!
//! Modules (see DESIGN.md): [`plant`] (point mass 2-D/3-D, rigid body 2-D,
//! aerodynamics, RK4 with events), guidance (MPC over the generated solver)
//! and, planned, the board link. This crate is `no_std` without `alloc`.

#![no_std]

pub mod attitude;
pub mod flight;
pub mod guidance;
pub mod plant;
pub mod rigid_flight;
