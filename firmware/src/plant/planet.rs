//! Planets: constant gravity and an isothermal exponential atmosphere
//! (thesis §3.1.2–3.1.3, table 5.2).

/// A flat planet with constant gravity and an exponential atmosphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planet {
    /// Name, for reports.
    pub name: &'static str,
    /// Gravity acceleration (m/s²), acting along −z.
    pub g: f64,
    /// Air density at the surface (kg/m³); 0 for no atmosphere.
    pub rho0: f64,
    /// Scale height H of the exponential atmosphere (m).
    pub scale_height: f64,
    /// Speed of sound (m/s), constant with altitude (isothermal air).
    pub speed_of_sound: f64,
}

/// Earth (thesis table 5.2; its scale height 85000 m is a misprint of 8500 m).
pub const EARTH: Planet = Planet {
    name: "Earth",
    g: 9.81,
    rho0: 1.217,
    scale_height: 8500.0,
    speed_of_sound: 340.0,
};

/// Mars (thesis table 5.2).
pub const MARS: Planet = Planet {
    name: "Mars",
    g: 3.7,
    rho0: 0.020,
    scale_height: 11100.0,
    speed_of_sound: 240.0,
};

/// The Moon: no atmosphere, so no aerodynamic force (the scale height and
/// speed of sound are placeholders, finite so that nothing divides by zero).
pub const MOON: Planet = Planet {
    name: "Moon",
    g: 1.62,
    rho0: 0.0,
    scale_height: 1.0,
    speed_of_sound: 1.0,
};

impl Planet {
    /// Air density (kg/m³) at altitude `z` (m): `rho0 exp(−z / H)`.
    ///
    /// Below the surface (z < 0, reached only transiently inside a step that
    /// ends in a located touchdown) the density is held at `rho0` rather than
    /// extrapolated upward. A planet without atmosphere (`rho0 <= 0`) or
    /// with a non-positive scale height gives 0 above the surface.
    pub fn density(&self, z: f64) -> f64 {
        if self.rho0 <= 0.0 {
            return 0.0;
        }
        let z = z.max(0.0);
        if z == 0.0 {
            return self.rho0;
        }
        if self.scale_height <= 0.0 {
            return 0.0;
        }
        self.rho0 * libm::exp(-z / self.scale_height)
    }

    /// Mach number of a speed (m/s); 0 when the speed of sound is not positive.
    pub fn mach(&self, speed: f64) -> f64 {
        if self.speed_of_sound > 0.0 {
            speed / self.speed_of_sound
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_is_exponential_above_ground_and_held_below() {
        let h = EARTH.scale_height;
        assert_eq!(EARTH.density(0.0), 1.217);
        assert!((EARTH.density(h) - 1.217 / core::f64::consts::E).abs() < 1e-12);
        assert_eq!(EARTH.density(-100.0), 1.217);
        assert_eq!(MOON.density(0.0), 0.0);
        assert_eq!(MOON.density(-5.0), 0.0);
        assert!((MARS.density(2.0 * 11100.0) - 0.020 * libm::exp(-2.0)).abs() < 1e-15);
    }
}
