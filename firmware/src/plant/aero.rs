//! Aerodynamics (thesis §3.1.3): the VEGA first-stage CD/CL tables and the
//! drag and lift forces.
//!
//! Coefficients are bilinear in Mach and angle of attack over the table
//! grid; Mach is clamped to [0, 1000] (the 1000 row repeats the Mach 4 row,
//! so the coefficients are held beyond Mach 4) and the angle of attack to
//! [0, π].
//!
//! Forces: `D = ½ ρ v² S CD` opposite the velocity and `L = ½ ρ v² S CL`
//! perpendicular to it, with `S` = [`Vehicle::ref_area`]. The lift lies in
//! the plane of the velocity and the body axis; its direction for positive
//! CL is the unit vector of that plane perpendicular to the velocity with a
//! positive z component (the thesis: "perpendicular … and always with the Z
//! component positive"), so negative CL (angles of attack above π/2) pushes
//! it downward. When that vector is horizontal the body axis's side is
//! taken. At angles of attack 0 and π the plane is undefined but the tables
//! give CL = 0 there. Note the convention makes the lift direction flip
//! where the velocity's horizontal component (2-D) changes sign; a purely
//! physical lift would follow the body axis instead.

use super::vec3::{axpy, dot, norm, scale};
use super::{MIN_AERO_SPEED, Planet, Vehicle};
use core::f64::consts::PI;

/// Mach numbers of the table rows.
pub const MACH_GRID: [f64; 9] = [0.0, 0.5, 0.8, 1.0, 1.2, 1.6, 2.0, 4.0, 1000.0];

/// Angles of attack (rad) of the table columns: 0, π/6, …, π.
pub const AOA_GRID: [f64; 7] = [0.0, PI / 6.0, PI / 3.0, PI / 2.0, 2.0 * PI / 3.0, 5.0 * PI / 6.0, PI];

/// Drag coefficient, rows [`MACH_GRID`], columns [`AOA_GRID`].
pub const CD_TABLE: [[f64; 7]; 9] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.9, 1.2, 1.7, 2.0, 1.5, 1.2, 0.4],
    [1.1, 1.4, 2.8, 3.3, 2.9, 1.6, 0.5],
    [1.1, 2.8, 4.2, 4.5, 3.8, 2.2, 1.0],
    [1.4, 2.8, 4.5, 5.5, 5.0, 2.6, 1.2],
    [1.6, 2.8, 4.2, 5.2, 4.5, 2.6, 1.3],
    [1.6, 2.3, 4.3, 5.4, 4.2, 2.2, 1.4],
    [1.7, 2.0, 4.0, 4.9, 3.3, 2.0, 1.3],
    [1.7, 2.0, 4.0, 4.9, 3.3, 2.0, 1.3],
];

/// Lift coefficient, rows [`MACH_GRID`], columns [`AOA_GRID`].
pub const CL_TABLE: [[f64; 7]; 9] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.5, 0.6, 0.0, -0.3, -0.5, 0.0],
    [0.0, 0.7, 1.1, 0.0, -1.1, -1.1, 0.0],
    [0.0, 1.8, 1.5, 0.0, -1.8, -1.8, 0.0],
    [0.0, 1.6, 1.5, 0.0, -1.4, -1.4, 0.0],
    [0.0, 1.3, 1.6, 0.0, -1.6, -1.4, 0.0],
    [0.0, 1.1, 1.6, 0.0, -1.4, -1.2, 0.0],
    [0.0, 0.6, 1.7, 0.0, -1.1, -0.9, 0.0],
    [0.0, 0.6, 1.7, 0.0, -1.1, -0.9, 0.0],
];

/// The interval of `grid` holding `x` (clamped to the grid's range): the
/// index of its lower end and the fraction of the way to the upper end.
fn bracket<const K: usize>(grid: &[f64; K], x: f64) -> (usize, f64) {
    let (first, last) = match (grid.first(), grid.last()) {
        (Some(&f), Some(&l)) => (f, l),
        _ => return (0, 0.0),
    };
    // NaN maps to the first grid point.
    let x = x.max(first).min(last);
    let mut lo = 0;
    for (i, pair) in grid.windows(2).enumerate() {
        if let [a, b] = *pair {
            lo = i;
            if x <= b {
                return (i, if b > a { (x - a) / (b - a) } else { 0.0 });
            }
        }
    }
    (lo, 1.0)
}

fn entry(table: &[[f64; 7]; 9], i: usize, j: usize) -> f64 {
    table.get(i).and_then(|row| row.get(j)).copied().unwrap_or(0.0)
}

/// Bilinear interpolation of a coefficient table at (Mach, angle of attack).
pub fn interpolate(table: &[[f64; 7]; 9], mach: f64, aoa: f64) -> f64 {
    let (i, u) = bracket(&MACH_GRID, mach);
    let (j, w) = bracket(&AOA_GRID, aoa);
    let lo = (1.0 - w) * entry(table, i, j) + w * entry(table, i, j + 1);
    let hi = (1.0 - w) * entry(table, i + 1, j) + w * entry(table, i + 1, j + 1);
    (1.0 - u) * lo + u * hi
}

/// Drag coefficient at a Mach number and angle of attack (rad).
pub fn cd(mach: f64, aoa: f64) -> f64 {
    interpolate(&CD_TABLE, mach, aoa)
}

/// Lift coefficient at a Mach number and angle of attack (rad).
pub fn cl(mach: f64, aoa: f64) -> f64 {
    interpolate(&CL_TABLE, mach, aoa)
}

/// Angle (rad, in [0, π]) between a body axis and a velocity, both non-zero.
pub fn angle_between(body: &[f64; 3], velocity: &[f64; 3]) -> f64 {
    let (nb, nv) = (norm(body), norm(velocity));
    if !(nb > 0.0 && nv > 0.0) {
        return 0.0;
    }
    libm::acos((dot(body, velocity) / (nb * nv)).clamp(-1.0, 1.0))
}

/// The aerodynamic force (N), drag plus lift, on `vehicle` moving with
/// `velocity` (m/s, z up at index 2) at altitude `z` (m) with its body axis
/// along `body` (any non-zero length). Zero without atmosphere or below
/// [`MIN_AERO_SPEED`].
pub fn force(planet: &Planet, vehicle: &Vehicle, z: f64, velocity: &[f64; 3], body: &[f64; 3]) -> [f64; 3] {
    let rho = planet.density(z);
    let speed = norm(velocity);
    if !(rho > 0.0 && speed >= MIN_AERO_SPEED) {
        return [0.0; 3];
    }
    let vhat = scale(velocity, 1.0 / speed);
    let aoa = angle_between(body, velocity);
    let mach = planet.mach(speed);
    let qs = 0.5 * rho * speed * speed * vehicle.ref_area(aoa);
    let drag = scale(&vhat, -qs * cd(mach, aoa));
    // Lift direction: the body axis's component perpendicular to the velocity.
    let nb = norm(body);
    if nb.is_nan() || nb <= 0.0 {
        return drag;
    }
    let bhat = scale(body, 1.0 / nb);
    let perp = axpy(&bhat, -dot(&bhat, &vhat), &vhat);
    let np = norm(&perp);
    if np.is_nan() || np <= 1e-12 {
        return drag;
    }
    let sign = if perp[2] < 0.0 { -1.0 } else { 1.0 };
    axpy(&drag, sign * qs * cl(mach, aoa) / np, &perp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_reproduce_the_table() {
        for (i, &m) in MACH_GRID.iter().enumerate() {
            for (j, &a) in AOA_GRID.iter().enumerate() {
                assert_eq!(cd(m, a), CD_TABLE[i][j]);
                assert_eq!(cl(m, a), CL_TABLE[i][j]);
            }
        }
    }

    #[test]
    fn clamped_outside_the_grid() {
        assert_eq!(cd(5000.0, 0.0), 1.7);
        assert_eq!(cd(-1.0, 1.0), 0.0);
        assert_eq!(cd(0.5, -1.0), 0.9);
        assert_eq!(cd(0.5, 4.0), 0.4);
        assert_eq!(cd(f64::NAN, f64::NAN), 0.0);
    }
}
