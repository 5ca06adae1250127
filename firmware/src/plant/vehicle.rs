//! Vehicles (thesis table 5.1): engines, specific impulse, masses and size.

use super::G0;

/// A launcher first stage modelled as a cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle {
    /// Name, for reports.
    pub name: &'static str,
    /// Number of main engines.
    pub engines: u32,
    /// Thrust of one main engine (N).
    pub thrust_per_engine: f64,
    /// Specific impulse of the main engines (s).
    pub isp: f64,
    /// Mass with full tanks (kg).
    pub wet_mass: f64,
    /// Mass with empty tanks (kg); the main engines stop here.
    pub dry_mass: f64,
    /// Length of the cylinder (m).
    pub length: f64,
    /// Diameter of the cylinder (m).
    pub diameter: f64,
    /// Lowest throttle of a lit engine, as a fraction of the maximum thrust
    /// (0 for both thesis vehicles: the thesis's `Tmin = 0`).
    pub min_throttle: f64,
    /// Largest force (N) of each of the two side thrusters at the top of the
    /// rigid body (thesis §3.1.8, which gives no figure): 1 % of one main
    /// engine for both vehicles, 8.45 kN. Unused by the point-mass models.
    pub side_thrust_max: f64,
}

/// The thesis's Dummy Rocket: one engine, 20 t wet, 8 t dry, 25 m × 2 m.
pub const DUMMY: Vehicle = Vehicle {
    name: "Dummy Rocket",
    engines: 1,
    thrust_per_engine: 845e3,
    isp: 311.0,
    wet_mass: 20e3,
    dry_mass: 8e3,
    length: 25.0,
    diameter: 2.0,
    min_throttle: 0.0,
    side_thrust_max: 0.01 * 845e3,
};

/// Falcon 9 first stage: nine engines, 395.7 t wet, 25.6 t dry, 41.2 m × 3.7 m.
pub const FALCON9: Vehicle = Vehicle {
    name: "Falcon 9 1st stage",
    engines: 9,
    thrust_per_engine: 845e3,
    isp: 311.0,
    wet_mass: 395.7e3,
    dry_mass: 25.6e3,
    length: 41.2,
    diameter: 3.7,
    min_throttle: 0.0,
    side_thrust_max: 0.01 * 845e3,
};

impl Vehicle {
    /// Largest main thrust (N): all engines at full throttle.
    pub fn t_max(&self) -> f64 {
        f64::from(self.engines) * self.thrust_per_engine
    }

    /// Smallest main thrust of a lit engine (N): `min_throttle · t_max`.
    pub fn t_min(&self) -> f64 {
        self.min_throttle * self.t_max()
    }

    /// Propellant mass flow (kg/s, positive) for a thrust of the given
    /// magnitude (N, its sign ignored): `|T| / (Isp G0)`.
    pub fn mass_flow(&self, thrust_magnitude: f64) -> f64 {
        libm::fabs(thrust_magnitude) / (self.isp * G0)
    }

    /// Effective exhaust velocity `Isp G0` (m/s).
    pub fn exhaust_velocity(&self) -> f64 {
        self.isp * G0
    }

    /// Aerodynamic reference area (m²) at angle of attack `aoa` (rad): the
    /// cylinder's area projected onto the plane normal to the flow,
    /// `π R² |cos ε| + 2 R L |sin ε|` (end disc plus side silhouette).
    ///
    /// The thesis's eq. 3.6, `2 π R L cos ε + R L sin ε`, is not used: it
    /// puts the lateral surface `2 π R L` where the end disc belongs (at
    /// ε = 0 the flow meets only the disc `π R²`) and half the silhouette
    /// `R L` where the whole `2 R L` belongs.
    pub fn ref_area(&self, aoa: f64) -> f64 {
        let r = 0.5 * self.diameter;
        core::f64::consts::PI * r * r * libm::fabs(libm::cos(aoa)) + 2.0 * r * self.length * libm::fabs(libm::sin(aoa))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falcon9_lifts_off_earth_on_five_of_its_nine_engines() {
        // 395.7 t × 9.81 = 3882 kN: four engines (3380 kN) are not enough.
        let weight = FALCON9.wet_mass * crate::plant::EARTH.g;
        assert!(FALCON9.t_max() > weight);
        assert!(4.0 * FALCON9.thrust_per_engine < weight);
        assert!(5.0 * FALCON9.thrust_per_engine > weight);
        assert_eq!(FALCON9.t_max(), 7605e3);
        assert_eq!(DUMMY.t_min(), 0.0);
    }

    #[test]
    fn mass_flow_and_area() {
        assert!((DUMMY.mass_flow(-845e3) - 845e3 / (311.0 * 9.80665)).abs() < 1e-12);
        let disc = core::f64::consts::PI;
        assert!((DUMMY.ref_area(0.0) - disc).abs() < 1e-12);
        assert!((DUMMY.ref_area(core::f64::consts::PI) - disc).abs() < 1e-12);
        assert!((DUMMY.ref_area(core::f64::consts::FRAC_PI_2) - 2.0 * 25.0).abs() < 1e-12);
    }
}
