//! Fixed-step RK4 and event location, shared by the models.
//!
//! A propagation of `duration` seconds takes `n = ceil(duration / max_step)`
//! equal RK4 steps (less 1e-9 before the ceiling, so that a ratio rounding
//! left a hair above an integer adds no step). The command is evaluated at
//! every RK4 stage, so a command that is a function of time (a zero-order
//! hold over plan intervals that line up with the steps) is integrated
//! with RK4's fourth order.
//!
//! Burnout is a discontinuity (the thrust stops at dry mass), so whether the
//! main engine can burn is decided once at the start of each step and held
//! through its RK4 stages and event trials: a step that burns the last of
//! the propellant is integrated with the engine lit (its stages may dip
//! below dry mass), the burnout crossing is located on that smooth
//! trajectory, the step is split there with the mass set to exactly dry,
//! and the rest of the step starts with the engine out.
//!
//! Events are scalar crossings `y[i] − level` going from > 0 to <= 0 over a
//! step. A crossing is located by the Illinois variant of regula falsi on
//! the step length τ ∈ (0, h], each trial re-integrating one RK4 step of
//! length τ from the step's start, until the crossing function is within
//! 1e-12 of the step's change in it, or the bracket is shorter than 1e-12 h.
//! The located point is the bracket's `<= 0` end, so the returned state
//! satisfies the event's condition. When several crossings happen in one
//! step the earliest wins. A crossing that does not stop the propagation
//! (burnout when not asked for) splits the step: the rest of the step is
//! integrated from it with the changed dynamics.

/// Largest number of regula-falsi iterations per located event.
const MAX_LOCATE_ITERATIONS: usize = 100;

/// Most sub-steps one step may be split into by non-stopping crossings.
const MAX_SPLITS: usize = 4;

/// `y + h k`.
fn axpy<const N: usize>(y: &[f64; N], h: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for (o, d) in out.iter_mut().zip(k) {
        *o += h * d;
    }
    out
}

/// One classical fourth-order Runge–Kutta step of length `h` from `(t, y)`
/// for `ẏ = f(t, y)`.
pub fn rk4_step<const N: usize, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
    f: &mut F,
    t: f64,
    y: &[f64; N],
    h: f64,
) -> [f64; N] {
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &axpy(y, 0.5 * h, &k1));
    let k3 = f(t + 0.5 * h, &axpy(y, 0.5 * h, &k2));
    let k4 = f(t + h, &axpy(y, h, &k3));
    let mut out = *y;
    for (o, (((a, b), c), d)) in out.iter_mut().zip(k1.iter().zip(&k2).zip(&k3).zip(&k4)) {
        *o += h / 6.0 * (a + 2.0 * b + 2.0 * c + d);
    }
    out
}

/// A watched scalar crossing of a state component.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Crossing<E> {
    /// Component of the state vector.
    pub index: usize,
    /// The crossing happens when the component falls to this level.
    pub level: f64,
    /// Whether to look for it at all.
    pub watch: bool,
    /// Whether it ends the propagation (otherwise the step is split).
    pub stop: bool,
    /// Whether the component is set to exactly `level` at the crossing.
    pub snap: bool,
    /// What to report.
    pub event: E,
}

impl<E> Crossing<E> {
    fn value<const N: usize>(&self, y: &[f64; N]) -> Option<f64> {
        y.get(self.index).map(|v| v - self.level)
    }
}

/// A model as the integrator sees it: a state packed into `N` numbers, a
/// command, the command actually applied, and the time derivative.
pub(crate) trait Plant<const N: usize> {
    /// The model's state.
    type State: Copy;
    /// The command (and applied force) type.
    type Cmd: Copy;
    /// The state as a vector.
    fn pack(s: &Self::State) -> [f64; N];
    /// The vector as a state.
    fn unpack(y: &[f64; N]) -> Self::State;
    /// Whether the main engine can burn (propellant left) in this state.
    fn lit(&self, s: &Self::State) -> bool;
    /// What the actuators produce for a command, the engine's availability
    /// given by `lit` rather than by the state's own mass.
    fn applied(&self, s: &Self::State, cmd: Self::Cmd, lit: bool) -> Self::Cmd;
    /// Time derivative of the packed state for an applied command.
    fn rate(&self, s: &Self::State, applied: Self::Cmd) -> [f64; N];
}

/// Steps of a propagation: `ceil(duration / max_step − 1e-9)`, at least 1.
fn step_count(duration: f64, max_step: f64) -> u64 {
    if max_step.is_nan() || max_step <= 0.0 {
        return 1;
    }
    let n = libm::ceil(duration / max_step - 1e-9);
    if n >= 1e15 {
        1_000_000_000_000_000
    } else if n >= 1.0 {
        n as u64
    } else {
        1
    }
}

/// Locates a crossing inside the step `(t, y0) → (t + h, y1)`, where the
/// crossing function goes from `g0 > 0` to `g1 <= 0`: the step length τ and
/// the state there (Illinois regula falsi, see the module docs).
fn locate<const N: usize, E, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
    f: &mut F,
    t: f64,
    y0: &[f64; N],
    h: f64,
    (g0, g1, y1): (f64, f64, [f64; N]),
    c: &Crossing<E>,
) -> (f64, [f64; N]) {
    let tol = 1e-12 * (libm::fabs(g0) + libm::fabs(g1));
    let (mut a, mut ga) = (0.0, g0);
    let (mut b, mut gb, mut gb_true, mut yb) = (h, g1, g1, y1);
    let mut kept_b = false;
    let mut kept_a = false;
    for _ in 0..MAX_LOCATE_ITERATIONS {
        if libm::fabs(gb_true) <= tol || b - a <= 1e-12 * h {
            break;
        }
        let mut tau = b - gb * (b - a) / (gb - ga);
        if !(tau > a && tau < b) {
            tau = 0.5 * (a + b);
        }
        let yc = rk4_step(f, t, y0, tau);
        let Some(gc) = c.value(&yc) else { break };
        if gc > 0.0 {
            a = tau;
            ga = gc;
            if kept_b {
                gb *= 0.5;
            }
            kept_b = true;
            kept_a = false;
        } else {
            b = tau;
            gb = gc;
            gb_true = gc;
            yb = yc;
            if kept_a {
                ga *= 0.5;
            }
            kept_a = true;
            kept_b = false;
        }
    }
    (b, yb)
}

/// Integrates `plant` from `(t0, s0)` for `duration` seconds in equal RK4
/// steps no longer than `max_step`, watching `crossings`; `observe` is called
/// after every step (and sub-step) and at a stopping crossing.
#[allow(clippy::too_many_arguments)]
pub(crate) fn propagate<const N: usize, P, C, O, E>(
    plant: &P,
    t0: f64,
    s0: P::State,
    duration: f64,
    max_step: f64,
    crossings: &[Crossing<E>],
    mut cmd: C,
    mut observe: O,
) -> (f64, P::State, Option<E>)
where
    P: Plant<N>,
    C: FnMut(f64, &P::State) -> P::Cmd,
    O: FnMut(f64, &P::State, P::Cmd),
    E: Copy,
{
    // `lit: None` asks the state itself (observations), `Some` is the value
    // locked at a step's start (RK4 stages and event trials).
    let mut eval = |t: f64, y: &[f64; N], lit: Option<bool>| {
        let s = P::unpack(y);
        let lit = lit.unwrap_or_else(|| plant.lit(&s));
        let u = plant.applied(&s, cmd(t, &s), lit);
        (plant.rate(&s, u), s, u)
    };
    let (mut t, mut y) = (t0, P::pack(&s0));
    if duration.is_nan() || duration <= 0.0 {
        return (t, s0, None);
    }
    let n = step_count(duration, max_step);
    for i in 1..=n {
        let t_end = if i == n {
            t0 + duration
        } else {
            t0 + duration * (i as f64 / n as f64)
        };
        for _ in 0..MAX_SPLITS {
            let h = t_end - t;
            if h.is_nan() || h <= 0.0 {
                break;
            }
            let lit = plant.lit(&P::unpack(&y));
            let mut rate = |t: f64, y: &[f64; N]| eval(t, y, Some(lit)).0;
            let y1 = rk4_step(&mut rate, t, &y, h);
            let mut first: Option<(f64, [f64; N], &Crossing<E>)> = None;
            for c in crossings.iter().filter(|c| c.watch) {
                let (Some(g0), Some(g1)) = (c.value(&y), c.value(&y1)) else {
                    continue;
                };
                if g0 > 0.0 && g1 <= 0.0 {
                    let (tau, yc) = locate(&mut rate, t, &y, h, (g0, g1, y1), c);
                    if first.is_none_or(|(best, _, _)| tau < best) {
                        first = Some((tau, yc, c));
                    }
                }
            }
            let Some((tau, yc, c)) = first else {
                t = t_end;
                y = y1;
                break;
            };
            t += tau;
            y = yc;
            if c.snap
                && let Some(v) = y.get_mut(c.index)
            {
                *v = c.level;
            }
            let (_, s, u) = eval(t, &y, None);
            observe(t, &s, u);
            if c.stop {
                return (t, s, Some(c.event));
            }
        }
        let (_, s, u) = eval(t, &y, None);
        observe(t, &s, u);
    }
    (t, P::unpack(&y), None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẏ = y from 1: RK4's error over a fixed interval falls as h⁴.
    #[test]
    fn rk4_is_fourth_order_on_the_exponential() {
        let err = |n: u32| {
            let h = 1.0 / f64::from(n);
            let mut f = |_t: f64, y: &[f64; 1]| *y;
            let mut y = [1.0];
            for k in 0..n {
                y = rk4_step(&mut f, f64::from(k) * h, &y, h);
            }
            (y[0] - core::f64::consts::E).abs()
        };
        let ratio = err(8) / err(16);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }

    /// ẏ = −y from 1 over one step of 1 s, crossing 0.5: the located step
    /// length is the root of RK4's own quartic 1 − τ + τ²/2 − τ³/6 + τ⁴/24.
    #[test]
    fn locate_finds_the_crossing_of_the_rk4_trajectory() {
        let mut f = |_t: f64, y: &[f64; 1]| [-y[0]];
        let y1 = rk4_step(&mut f, 0.0, &[1.0], 1.0);
        let c = Crossing {
            index: 0,
            level: 0.5,
            watch: true,
            stop: true,
            snap: false,
            event: (),
        };
        let (tau, y) = locate(&mut f, 0.0, &[1.0], 1.0, (0.5, y1[0] - 0.5, y1), &c);
        let quartic = |t: f64| 1.0 - t + t * t / 2.0 - t * t * t / 6.0 + t * t * t * t / 24.0 - 0.5;
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if quartic(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        assert!((tau - lo).abs() < 1e-12, "{tau} vs {lo}");
        assert!(y[0] <= 0.5 && y[0] > 0.5 - 1e-12);
    }

    #[test]
    fn step_count_rounds_up_but_ignores_rounding_noise() {
        assert_eq!(step_count(1.0, 0.1), 10);
        assert_eq!(step_count(0.7, 0.1), 7);
        assert_eq!(step_count(1.05, 0.1), 11);
        assert_eq!(step_count(1.0, 0.0), 1);
        assert_eq!(step_count(1.0, f64::NAN), 1);
    }
}
