//! Flight software shared by the host simulations and the boards.
//!
//! Modules (see DESIGN.md): [`plant`] (point mass 2-D/3-D, rigid body 2-D,
//! aerodynamics, RK4 with events), [`guidance`] (MPC over the generated
//! solver), [`cases`] (the thesis's cases A–E, flown by the simulations and
//! the boards), [`link`] (the framed, checksummed board link),
//! [`controller`] (the controller board's guidance loop over the link) and
//! [`remote`] (the plant's side of it: the guidance on a remote controller,
//! for processor-in-the-loop runs). This crate is `no_std` without `alloc`.

#![no_std]

pub mod attitude;
pub mod cases;
pub mod controller;
pub mod flight;
pub mod guidance;
pub mod link;
pub mod plant;
pub mod remote;
pub mod rigid_flight;
