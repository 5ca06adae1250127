//! Horizon policies: how far ahead each solve plans.
//!
//! - **Receding** (thesis §3.4.1): always `t_h` ahead. The target recedes
//!   with the vehicle, which therefore never arrives (it hovers).
//! - **Decreasing with TPUF** (thesis §3.4.2): fly `t_h` for `TPUF x
//!   t_sim_max`, then multiply both by `1 - TPUF`, and so on; when `t_h`
//!   falls below the guidance period, fly the last plan to its end. When
//!   the schedule's horizon turns infeasible (two failed solves in a row),
//!   the controller falls back to time to go for the rest of the phase.
//! - **Time to go** (the thesis's further-work item 2): the arrival time is
//!   fixed once, at the optimal free final time found by a search over the
//!   horizon (as Blackmore et al.), and every later solve plans exactly to
//!   it: `t_h = t_f - t`. With a fixed N, `dt = t_h / N` shrinks as the
//!   vehicle nears the target, so the plan's resolution grows where it
//!   matters.

/// A horizon policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Horizon {
    /// Fixed `t_h` ahead.
    Receding,
    /// Decreasing horizon with this Time Percentage Update Factor (0, 1].
    Tpuf(f64),
    /// Plan to the optimal arrival time, found at the phase start.
    TimeToGo,
}

impl Horizon {
    /// Name as on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Horizon::Receding => "receding",
            Horizon::Tpuf(_) => "tpuf",
            Horizon::TimeToGo => "ttg",
        }
    }
}

/// State of the TPUF schedule: the current `t_h` and window, and when they
/// shrink next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TpufSchedule {
    factor: f64,
    horizon: f64,
    window: f64,
    next_cut: f64,
}

impl TpufSchedule {
    /// Starts the schedule at `t` with horizon `t_h` and window `t_sim_max`.
    pub fn new(factor: f64, t: f64, horizon: f64, window: f64) -> Self {
        let factor = factor.clamp(1e-3, 1.0);
        Self {
            factor,
            horizon,
            window,
            next_cut: t + factor * window,
        }
    }

    /// The horizon in force at `t` (advancing the schedule).
    pub fn horizon_at(&mut self, t: f64) -> f64 {
        // Bounded: the window shrinks geometrically, the cut times converge
        // to start + window, and the horizon to zero.
        for _ in 0..64 {
            if t < self.next_cut || self.horizon <= 0.0 {
                break;
            }
            self.horizon *= 1.0 - self.factor;
            self.window *= 1.0 - self.factor;
            self.next_cut += self.factor * self.window;
        }
        self.horizon
    }
}

/// Minimises `f` over `[lo, hi]` for a function that is `None` where the
/// problem is infeasible, as Blackmore et al. search the free final time:
/// a coarse scan of `grid` evenly spaced points finds the best feasible
/// one, then Brent's method (parabolic interpolation, with golden-section
/// steps where a parabola is not trusted) refines between its neighbours
/// until the bracket is at most `tol` wide. Returns the argument and value,
/// or `None` if no scanned point is feasible.
///
/// Both stages take `f` as unimodal over its feasible interval, so the
/// scan stops at the first feasible point whose value exceeds its feasible
/// predecessor's: that predecessor brackets the minimum with its
/// neighbours.
pub fn minimise(lo: f64, hi: f64, grid: usize, tol: f64, mut f: impl FnMut(f64) -> Option<f64>) -> Option<(f64, f64)> {
    let grid = grid.max(3);
    let step = (hi - lo) / (grid - 1) as f64;
    let mut best: Option<(usize, f64)> = None;
    let mut last: Option<f64> = None;
    for i in 0..grid {
        let Some(v) = f(lo + step * i as f64) else {
            continue;
        };
        if best.is_none_or(|(_, b)| v < b) {
            best = Some((i, v));
        }
        if last.is_some_and(|l| v > l) {
            break;
        }
        last = Some(v);
    }
    let (i, v) = best?;
    let a = lo + step * i.saturating_sub(1) as f64;
    let b = (lo + step * (i + 1) as f64).min(hi);
    let value = |x: f64| f(x).unwrap_or(f64::INFINITY);
    Some(brent(a, b, lo + step * i as f64, v, tol, value))
}

/// Brent's minimisation (Numerical Recipes §10.3) of `f` in `[a, b]`,
/// starting from the interior point `x` where `f(x) = fx`, to a bracket of
/// width `tol`. Infinite values (infeasible points) are allowed: no
/// parabola is fitted through them.
fn brent(mut a: f64, mut b: f64, x: f64, fx: f64, tol: f64, mut f: impl FnMut(f64) -> f64) -> (f64, f64) {
    const GOLD: f64 = 0.381_966_011_250_105_1; // (3 − √5) / 2
    // Half of the bracket's final half-width: the loop stops when the
    // bracket is at most 4 · tol1 = tol wide around x.
    let tol1 = 0.25 * tol.max(0.0) + 1e-12;
    let (mut x, mut w, mut v) = (x, x, x);
    let (mut fx, mut fw, mut fv) = (fx, fx, fx);
    // The step before last (e) and the last step (d).
    let (mut d, mut e) = (0.0_f64, 0.0_f64);
    for _ in 0..100 {
        let xm = 0.5 * (a + b);
        if (x - xm).abs() <= 2.0 * tol1 - 0.5 * (b - a) {
            break;
        }
        let mut parabolic = None;
        if e.abs() > tol1 && fx.is_finite() && fw.is_finite() && fv.is_finite() {
            let r = (x - w) * (fx - fv);
            let q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            // Accept the parabola's minimum only inside the bracket and
            // moving less than half the step before last.
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                let step = p / q;
                let u = x + step;
                let step = if u - a < 2.0 * tol1 || b - u < 2.0 * tol1 {
                    tol1.copysign(xm - x)
                } else {
                    step
                };
                parabolic = Some(step);
            }
        }
        if let Some(step) = parabolic {
            e = d;
            d = step;
        } else {
            e = if x >= xm { a - x } else { b - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol1 { x + d } else { x + tol1.copysign(d) };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tpuf_shrinks_geometrically() {
        let mut s = TpufSchedule::new(0.2, 0.0, 100.0, 200.0);
        assert_eq!(s.horizon_at(0.0), 100.0);
        assert_eq!(s.horizon_at(39.9), 100.0);
        assert!((s.horizon_at(40.0) - 80.0).abs() < 1e-12);
        // next cut at 40 + 0.2 * 160 = 72
        assert!((s.horizon_at(71.9) - 80.0).abs() < 1e-12);
        assert!((s.horizon_at(72.0) - 64.0).abs() < 1e-12);
        // the cut times converge to the window's end
        assert!(s.horizon_at(199.0) < 1.0);
    }

    #[test]
    fn tpuf_one_is_one_window() {
        let mut s = TpufSchedule::new(1.0, 5.0, 30.0, 40.0);
        assert_eq!(s.horizon_at(44.0), 30.0);
        assert_eq!(s.horizon_at(45.0), 0.0);
    }

    #[test]
    fn search_finds_a_minimum_inside_a_feasible_interval() {
        // infeasible below 20 and above 90, minimum at 47.3
        let f = |x: f64| (20.0..=90.0).contains(&x).then_some((x - 47.3) * (x - 47.3) + 1.0);
        let (x, v) = minimise(0.0, 100.0, 11, 1e-3, f).unwrap_or((f64::NAN, f64::NAN));
        assert!((x - 47.3).abs() < 1e-3, "{x}");
        assert!((v - 1.0).abs() < 1e-6);
        // minimum at the feasibility boundary
        let g = |x: f64| (x >= 31.0).then_some(x);
        let (x, _) = minimise(0.0, 100.0, 11, 1e-3, g).unwrap_or((f64::NAN, f64::NAN));
        assert!((31.0..31.01).contains(&x), "{x}");
        assert_eq!(minimise(0.0, 1.0, 5, 1e-3, |_| None), None);
    }

    #[test]
    fn search_stops_scanning_past_the_minimum_and_refines_by_parabolas() {
        let mut calls = 0;
        let f = |x: f64| {
            calls += 1;
            Some((x - 47.3) * (x - 47.3) + 1.0)
        };
        let (x, _) = minimise(0.0, 100.0, 11, 1e-3, f).unwrap_or((f64::NAN, f64::NAN));
        assert!((x - 47.3).abs() < 1e-3, "{x}");
        // The scan stops at 60 (7 points); golden sections alone would need
        // 21 more evaluations to shrink [40, 60] to 1e-3.
        assert!(calls <= 7 + 8, "{calls} evaluations");
        // A minimum at the scan's first point.
        let (x, _) = minimise(0.0, 100.0, 11, 1e-3, |x| Some(x + 1.0)).unwrap_or((f64::NAN, f64::NAN));
        assert!(x < 1e-3, "{x}");
        // and at its last.
        let (x, _) = minimise(0.0, 100.0, 11, 1e-3, |x| Some(-x)).unwrap_or((f64::NAN, f64::NAN));
        assert!(x > 100.0 - 1e-3, "{x}");
    }
}
