//! The thesis's cases A–E (table 5.6 configuration, tables 5.7–5.11
//! results) as scenarios for [`crate::flight::fly`], shared by the host
//! simulations (`cargo xtask sim`, `mc`) and the boards, which fly them too.

use crate::flight::{Leg, Scenario};
use crate::guidance::{Config, Horizon, Ignition, Limits, Mission, Model, Target};
use crate::plant::{self, Planet, PointMass2, State2, Vehicle};

/// One powered phase as the thesis configured it.
#[derive(Clone, Copy, Debug)]
pub struct LegSpec {
    /// MPC horizon t_h, s.
    pub horizon: f64,
    /// Max simulation time t_sim_max, s.
    pub max_time: f64,
    /// Target.
    pub target: Target,
}

/// A state the thesis published: (x, z, vx, vz), mass.
#[derive(Clone, Copy, Debug)]
pub struct Published {
    /// What the row is ("launch", "coast", "landing").
    pub phase: &'static str,
    /// x, z, vx, vz.
    pub state: [f64; 4],
    /// Mass, kg.
    pub mass: f64,
}

/// A case of the thesis.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// Letter, lower case.
    pub id: &'static str,
    /// One-line description.
    pub title: &'static str,
    /// Vehicle.
    pub vehicle: Vehicle,
    /// Planet.
    pub planet: Planet,
    /// Initial state.
    pub initial: State2,
    /// Launch phase, if any.
    pub launch: Option<LegSpec>,
    /// Landing phase, if any.
    pub landing: Option<LegSpec>,
    /// The thesis's final states.
    pub thesis: &'static [Published],
}

/// The pad, at rest.
pub const PAD: Target = Target {
    r: [0.0, 0.0],
    v: [0.0, 0.0],
};

/// Every case, in order.
pub fn all() -> [Case; 5] {
    let f9 = plant::FALCON9;
    let dummy = plant::DUMMY;
    let f9_launch = LegSpec {
        horizon: 150.0,
        max_time: 200.0,
        target: Target {
            r: [19000.0, 80000.0],
            v: [-100.0, 1000.0],
        },
    };
    [
        Case {
            id: "a",
            title: "launch, Falcon 9 first stage, Earth",
            vehicle: f9,
            planet: plant::EARTH,
            initial: State2 {
                x: 20000.0,
                z: 0.0,
                vx: 0.0,
                vz: 0.0,
                m: f9.wet_mass,
            },
            launch: Some(f9_launch),
            landing: None,
            thesis: &[Published {
                phase: "launch",
                state: [18842.0, 81633.0, -76.8, 851.0],
                mass: 154659.0,
            }],
        },
        Case {
            id: "b",
            title: "landing, Falcon 9 first stage, Earth",
            vehicle: f9,
            planet: plant::EARTH,
            initial: State2 {
                x: 10000.0,
                z: 20000.0,
                vx: 0.0,
                vz: 0.0,
                m: f9.wet_mass,
            },
            launch: None,
            landing: Some(LegSpec {
                horizon: 100.0,
                max_time: 200.0,
                target: PAD,
            }),
            thesis: &[Published {
                phase: "landing",
                state: [0.0, 0.68, 0.0, -1.60],
                mass: 218603.0,
            }],
        },
        Case {
            id: "c",
            title: "landing, Falcon 9 first stage, Mars",
            vehicle: f9,
            planet: plant::MARS,
            initial: State2 {
                x: 50000.0,
                z: 50000.0,
                vx: -1500.0,
                vz: -300.0,
                m: f9.wet_mass,
            },
            launch: None,
            landing: Some(LegSpec {
                horizon: 130.0,
                max_time: 200.0,
                target: PAD,
            }),
            thesis: &[Published {
                phase: "landing",
                state: [0.0, 0.3, 0.0, 0.0],
                mass: 39857.0,
            }],
        },
        Case {
            id: "d",
            title: "launch and landing, Falcon 9 first stage, Earth",
            vehicle: f9,
            planet: plant::EARTH,
            initial: State2 {
                x: 20000.0,
                z: 0.0,
                vx: 0.0,
                vz: 0.0,
                m: f9.wet_mass,
            },
            launch: Some(f9_launch),
            landing: Some(LegSpec {
                horizon: 250.0,
                max_time: 500.0,
                target: PAD,
            }),
            thesis: &[
                Published {
                    phase: "launch",
                    state: [18890.0, 81442.0, -71.5, 711.8],
                    mass: 156290.0,
                },
                Published {
                    phase: "coast",
                    state: [13697.0, 107263.0, -71.5, 0.0],
                    mass: 156290.0,
                },
                Published {
                    phase: "landing",
                    state: [0.0, 0.4, 0.0, -1.5],
                    mass: 48373.0,
                },
            ],
        },
        Case {
            id: "e",
            title: "launch and landing, Dummy Rocket, Mars",
            vehicle: dummy,
            planet: plant::MARS,
            initial: State2 {
                x: 10000.0,
                z: 0.0,
                vx: 0.0,
                vz: 0.0,
                m: dummy.wet_mass,
            },
            launch: Some(LegSpec {
                horizon: 23.0,
                max_time: 40.0,
                target: Target {
                    r: [6000.0, 6000.0],
                    v: [-50.0, 150.0],
                },
            }),
            landing: Some(LegSpec {
                horizon: 150.0,
                max_time: 500.0,
                target: PAD,
            }),
            thesis: &[
                Published {
                    phase: "launch",
                    state: [4577.0, 7484.0, -158.0, 169.0],
                    mass: 14506.0,
                },
                Published {
                    phase: "coast",
                    state: [-2442.0, 11274.0, -153.8, 0.0],
                    mass: 14506.0,
                },
                Published {
                    phase: "landing",
                    state: [0.0, 0.0, 0.18, -10.5],
                    mass: 8033.0,
                },
            ],
        },
    ]
}

/// The case with letter `id`.
pub fn find(id: &str) -> Option<Case> {
    all().into_iter().find(|c| c.id == id)
}

/// The guidance model of a vehicle on a planet: the same numbers as the
/// plant, without aerodynamics.
pub fn model(vehicle: &Vehicle, planet: &Planet) -> Model {
    Model {
        g: planet.g,
        isp: vehicle.isp,
        t_max: vehicle.t_max(),
        t_reserve: 0.0,
        t_min: vehicle.t_min(),
        m_dry: vehicle.dry_mass,
        drag: None,
    }
}

/// How the command line configures the controller.
#[derive(Clone, Copy, Debug)]
pub struct Guidance {
    /// Horizon policy.
    pub policy: Horizon,
    /// Guidance period, s.
    pub period: f64,
    /// Fraction of the engine's maximum thrust the guidance plans with: the
    /// rest is authority for the feedback to reject what the model lacks
    /// (drag and lift, mass tracking).
    pub throttle: f64,
    /// Whether the guidance predicts the aerodynamics along its previous
    /// plan and plans with them (else it plans in vacuum).
    pub drag: bool,
    /// When the landing burn lights: at the start of the landing phase, or
    /// at the propellant-optimal instant found by the ignition search (time
    /// to go only).
    pub ignition: Ignition,
}

impl Guidance {
    /// `cargo xtask sim`'s defaults, which the boards and `cargo xtask pil`
    /// fly and the campaigns start from: the time-to-go horizon, a 1 s
    /// period, 95 % throttle, vacuum guidance, the landing burn lit at once.
    pub const DEFAULT: Guidance = Guidance {
        policy: Horizon::TimeToGo,
        period: 1.0,
        throttle: 0.95,
        drag: false,
        ignition: Ignition::Now,
    };
}

fn leg(spec: &LegSpec, g: &Guidance, model: Model) -> Leg {
    let mut config = Config::thesis(spec.horizon, spec.max_time);
    config.policy = g.policy;
    config.period = g.period;
    config.min_horizon = g.period;
    config.ignition = g.ignition;
    if g.policy == Horizon::TimeToGo {
        // The arrival-time search spans the whole window.
        config.horizon = spec.max_time;
    }
    Leg {
        config,
        mission: Mission {
            target: spec.target,
            model,
            limits: Limits::DEFAULT,
        },
    }
}

impl Case {
    /// The case as a scenario flown with `guidance`, aerodynamics in the
    /// plant when `aero`.
    pub fn scenario(&self, guidance: &Guidance, aero: bool) -> Scenario {
        let mut model = model(&self.vehicle, &self.planet);
        // The margin is a reserve: released when no plan exists without it.
        model.t_reserve = model.t_max * (1.0 - guidance.throttle).max(0.0);
        model.t_max *= guidance.throttle;
        let mut plant = PointMass2::new(self.vehicle, self.planet);
        plant.aero = aero;
        if aero && guidance.drag {
            model.drag = Some(plant);
        }
        Scenario {
            plant,
            initial: self.initial,
            launch: self.launch.as_ref().map(|l| leg(l, guidance, model)),
            landing: self.landing.as_ref().map(|l| leg(l, guidance, model)),
            max_step: 0.05,
        }
    }
}
