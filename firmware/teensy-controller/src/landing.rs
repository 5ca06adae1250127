//! What the two landing images (`main.rs`, `f32.rs`) fly: case B's landing.

use firmware::cases;
use firmware::controller::{Controller, Server};
use firmware::guidance::Phase;

use crate::board;

/// The server of case B's landing. Never inlined: the scenario and the
/// controller it builds the server from are temporaries of this frame,
/// gone before the guidance runs, where in `main`'s they would stay on the
/// stack under every solve.
#[inline(never)]
pub fn server() -> Server {
    let guidance = cases::Guidance::DEFAULT;
    let leg = cases::find("b").and_then(|c| c.scenario(&guidance, true).landing);
    let Some(leg) = leg else {
        // the cases are compiled in: case B always has a landing
        board::halt()
    };
    Server::new(Controller::new(Phase::Landing, leg), board::TIMEOUT_US)
}
