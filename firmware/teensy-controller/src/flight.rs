//! Teensy 4.1 controller board for whole flights: the guidance of the host
//! simulations through launch and landing (the plant coasts between them),
//! with both generated solvers, `launch_n150` and `landing_n150`, sharing
//! one region of RAM ([`slot::Shared`]). Missions as the emulated
//! controller's ([`firmware::controller::CASE_MISSIONS`]: 0 case B, 1 C,
//! 2 D, 3 E; a BEGIN state's phase picks the leg), the board loop as the
//! landing controller's (`main.rs`, [`board::serve`]). Its memory map
//! gives OCRAM a fifth FlexRAM bank (32 KiB) for the launch solver.
//! Built by `cargo xtask firmware`, flashed by `cargo xtask flash flight`.
#![no_std]
#![no_main]

use teensy4_bsp as bsp;

use bsp::rt::entry;
use firmware::controller::{Controller, Server};
use generated_solver::{landing_n150, launch_n150};

mod board;
mod clock;
mod slot;
/// The stack high-water mark, shared with the emulated controller.
#[path = "../../qemu-controller/src/stack.rs"]
mod stack;
mod watchdog;

/// `size_of` of the landing and the launch solver (they share one region
/// of [`slot::SIZE`] bytes), read back from the ELF by `cargo xtask
/// firmware`.
#[unsafe(no_mangle)]
#[used]
pub static CONTROLLER_SIZES: [u32; 2] = [
    size_of::<landing_n150::Solver>() as u32,
    size_of::<launch_n150::Solver>() as u32,
];

#[entry]
fn main() -> ! {
    let planner = slot::Shared::take();
    board::serve(server(), planner)
}

/// The server of every case's flight. Never inlined: the missions and the
/// controller it builds the server from are temporaries of this frame,
/// gone before the guidance runs, where in `main`'s they would stay on the
/// stack under every solve.
#[inline(never)]
fn server() -> Server {
    // the cases are compiled in: each of them exists
    let Some(controller) = Controller::for_cases() else {
        board::halt()
    };
    Server::new(controller, board::TIMEOUT_US)
}
