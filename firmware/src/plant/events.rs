//! Events that end a propagation, and what a propagation returns.

use super::integrate::Crossing;

/// Which events stop a propagation (all off by default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Events {
    /// Stop when the altitude crosses 0 going down (z > 0 at a step's start,
    /// z <= 0 at its end).
    pub touchdown: bool,
    /// Stop when the vertical velocity crosses from > 0 to <= 0.
    pub apogee: bool,
    /// Stop when the mass reaches the dry mass. The main thrust is cut there
    /// whether or not this is set.
    pub burnout: bool,
}

/// The event that stopped a propagation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// Altitude crossed 0 going down.
    Touchdown,
    /// Vertical velocity crossed 0 going from up to down.
    Apogee,
    /// Mass reached the dry mass.
    Burnout,
}

/// The end of a propagation: its time and state and, when it stopped early,
/// the event that stopped it.
#[derive(Clone, Copy, Debug)]
pub struct Propagation<S> {
    /// Time (s) at the end.
    pub t: f64,
    /// State at the end.
    pub state: S,
    /// The event located at `t`, or `None` when the full duration ran.
    pub event: Option<Event>,
}

/// The crossings watched for `events` on a state vector whose altitude,
/// vertical velocity and mass sit at `z`, `vz` and `m`. Burnout is always
/// watched (the step is split there and the mass snapped to `dry`), and
/// stops only when asked.
pub(crate) fn crossings(events: Events, z: usize, vz: usize, m: usize, dry: f64) -> [Crossing<Event>; 3] {
    [
        Crossing {
            index: z,
            level: 0.0,
            watch: events.touchdown,
            stop: true,
            snap: false,
            event: Event::Touchdown,
        },
        Crossing {
            index: vz,
            level: 0.0,
            watch: events.apogee,
            stop: true,
            snap: false,
            event: Event::Apogee,
        },
        Crossing {
            index: m,
            level: dry,
            watch: true,
            stop: events.burnout,
            snap: true,
            event: Event::Burnout,
        },
    ]
}
