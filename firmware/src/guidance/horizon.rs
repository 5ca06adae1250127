//! Horizon policies: how far ahead each solve plans.
//!
//! - **Receding** (thesis §3.4.1): always `t_h` ahead. The target recedes
//!   with the vehicle, which therefore never arrives (it hovers).
//! - **Decreasing with TPUF** (thesis §3.4.2): fly `t_h` for `TPUF x
//!   t_sim_max`, then multiply both by `1 - TPUF`, and so on; when `t_h`
//!   falls below the guidance period, fly the last plan to its end.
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
/// problem is infeasible: a coarse grid of `grid` points finds the best
/// feasible one, then golden-section search refines between its neighbours
/// to `tol`. Returns the argument and value, or `None` if no grid point is
/// feasible.
pub fn minimise(lo: f64, hi: f64, grid: usize, tol: f64, mut f: impl FnMut(f64) -> Option<f64>) -> Option<(f64, f64)> {
    let grid = grid.max(3);
    let step = (hi - lo) / (grid - 1) as f64;
    let mut best: Option<(usize, f64)> = None;
    for i in 0..grid {
        if let Some(v) = f(lo + step * i as f64)
            && best.is_none_or(|(_, b)| v < b)
        {
            best = Some((i, v));
        }
    }
    let (i, v) = best?;
    let x_best = lo + step * i as f64;
    let mut a = lo + step * i.saturating_sub(1) as f64;
    let mut b = (lo + step * (i + 1) as f64).min(hi);
    let value = |f: &mut dyn FnMut(f64) -> Option<f64>, x: f64| f(x).unwrap_or(f64::INFINITY);
    let ratio = 0.618_033_988_749_894_9;
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut fc, mut fd) = (value(&mut f, c), value(&mut f, d));
    for _ in 0..100 {
        if b - a <= tol {
            break;
        }
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - ratio * (b - a);
            fc = value(&mut f, c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + ratio * (b - a);
            fd = value(&mut f, d);
        }
    }
    let (x, fx) = if fc <= fd { (c, fc) } else { (d, fd) };
    if fx < v { Some((x, fx)) } else { Some((x_best, v)) }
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
}
