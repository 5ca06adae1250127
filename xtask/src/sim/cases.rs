//! The thesis's cases: they live in `firmware::cases`, where the boards
//! fly them too; re-exported here for the simulations.

pub use firmware::cases::*;
