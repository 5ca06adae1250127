//! Flight software shared by the host simulations and the boards.
//!
//! Planned modules (see DESIGN.md): the plant (point mass 2-D/3-D, rigid
//! body 2-D, aerodynamics, RK4 with events), guidance (MPC over the
//! generated solver) and the board link. This crate is `no_std` and holds
//! no code yet.

#![no_std]
