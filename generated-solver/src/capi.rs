//! What every spec's C interface shares (`generated-solver/include/socp.h`):
//! the settings and figures of a solve as C structs, the return codes, and
//! the slot that holds each spec's one solver. Only with the `capi` feature;
//! the functions themselves are generated per spec (`<spec>/capi.rs`, named
//! `<spec>_solve`, `<spec>_default_params`, …) and linked into a static
//! library by `generated-solver/capi/`.
//!
//! As CVXGEN's C code, each spec has one solver, a static in `.bss`; a call
//! made while another is inside it (a solve from an interrupt handler that
//! preempted a solve) returns [`BUSY`] and changes nothing.

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, Ordering};

use crate::ipm::{Float, Info, Settings, Status};

/// Return code of an accessor: the value was written.
pub const OK: i32 = 0;
/// A pointer argument was NULL; nothing was written.
pub const NULL_ARGUMENT: i32 = -1;
/// The spec's solver is in use by another call (an interrupt handler's, or
/// another thread's); nothing was done.
pub const BUSY: i32 = -2;
/// A stage index outside the variable's or output's stages.
pub const OUT_OF_RANGE: i32 = -3;

/// The C code of a status (`socp_status` in `socp.h`): its position in
/// [`Status`], from `SOCP_UNSOLVED = 0` to `SOCP_INVALID_PARAMETERS = 10`.
pub const fn status_code(s: Status) -> i32 {
    match s {
        Status::Unsolved => 0,
        Status::Solved => 1,
        Status::AlmostSolved => 2,
        Status::PrimalInfeasible => 3,
        Status::AlmostPrimalInfeasible => 4,
        Status::DualInfeasible => 5,
        Status::AlmostDualInfeasible => 6,
        Status::MaxIterations => 7,
        Status::NumericalError => 8,
        Status::InsufficientProgress => 9,
        Status::InvalidParameters => 10,
    }
}

/// [`Settings`] as C sees them (`socp_settings`): every tolerance in double
/// whatever the spec's scalar, flags as bytes (0 off, anything else on).
/// The progress callback and the centrality correctors are Rust-only.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CSettings {
    /// [`Settings::max_iter`].
    pub max_iter: u32,
    /// [`Settings::equilibrate_max_iter`].
    pub equilibrate_max_iter: u32,
    /// [`Settings::iterative_refinement_max_iter`].
    pub iterative_refinement_max_iter: u32,
    /// [`Settings::equilibrate_enable`]: 0 off, anything else on.
    pub equilibrate_enable: u8,
    /// [`Settings::iterative_refinement_enable`]: 0 off, anything else on.
    pub iterative_refinement_enable: u8,
    /// [`Settings::max_step_fraction`].
    pub max_step_fraction: f64,
    /// [`Settings::tol_gap_abs`].
    pub tol_gap_abs: f64,
    /// [`Settings::tol_gap_rel`].
    pub tol_gap_rel: f64,
    /// [`Settings::tol_feas`].
    pub tol_feas: f64,
    /// [`Settings::tol_infeas_abs`].
    pub tol_infeas_abs: f64,
    /// [`Settings::tol_infeas_rel`].
    pub tol_infeas_rel: f64,
    /// [`Settings::tol_ktratio`].
    pub tol_ktratio: f64,
    /// [`Settings::reduced_tol_gap_abs`].
    pub reduced_tol_gap_abs: f64,
    /// [`Settings::reduced_tol_gap_rel`].
    pub reduced_tol_gap_rel: f64,
    /// [`Settings::reduced_tol_feas`].
    pub reduced_tol_feas: f64,
    /// [`Settings::reduced_tol_infeas_abs`].
    pub reduced_tol_infeas_abs: f64,
    /// [`Settings::reduced_tol_infeas_rel`].
    pub reduced_tol_infeas_rel: f64,
    /// [`Settings::reduced_tol_ktratio`].
    pub reduced_tol_ktratio: f64,
    /// [`Settings::equilibrate_min_scaling`].
    pub equilibrate_min_scaling: f64,
    /// [`Settings::equilibrate_max_scaling`].
    pub equilibrate_max_scaling: f64,
    /// [`Settings::static_regularization_constant`].
    pub static_regularization_constant: f64,
    /// [`Settings::static_regularization_proportional`].
    pub static_regularization_proportional: f64,
    /// [`Settings::dynamic_regularization_eps`].
    pub dynamic_regularization_eps: f64,
    /// [`Settings::dynamic_regularization_delta`].
    pub dynamic_regularization_delta: f64,
    /// [`Settings::iterative_refinement_reltol`].
    pub iterative_refinement_reltol: f64,
    /// [`Settings::iterative_refinement_abstol`].
    pub iterative_refinement_abstol: f64,
    /// [`Settings::iterative_refinement_stop_ratio`].
    pub iterative_refinement_stop_ratio: f64,
}

impl CSettings {
    /// `s` for C.
    pub fn from_settings<T: Float>(s: &Settings<T>) -> Self {
        let f = |v: T| v.to_f64();
        Self {
            max_iter: s.max_iter,
            equilibrate_max_iter: s.equilibrate_max_iter,
            iterative_refinement_max_iter: s.iterative_refinement_max_iter,
            equilibrate_enable: u8::from(s.equilibrate_enable),
            iterative_refinement_enable: u8::from(s.iterative_refinement_enable),
            max_step_fraction: f(s.max_step_fraction),
            tol_gap_abs: f(s.tol_gap_abs),
            tol_gap_rel: f(s.tol_gap_rel),
            tol_feas: f(s.tol_feas),
            tol_infeas_abs: f(s.tol_infeas_abs),
            tol_infeas_rel: f(s.tol_infeas_rel),
            tol_ktratio: f(s.tol_ktratio),
            reduced_tol_gap_abs: f(s.reduced_tol_gap_abs),
            reduced_tol_gap_rel: f(s.reduced_tol_gap_rel),
            reduced_tol_feas: f(s.reduced_tol_feas),
            reduced_tol_infeas_abs: f(s.reduced_tol_infeas_abs),
            reduced_tol_infeas_rel: f(s.reduced_tol_infeas_rel),
            reduced_tol_ktratio: f(s.reduced_tol_ktratio),
            equilibrate_min_scaling: f(s.equilibrate_min_scaling),
            equilibrate_max_scaling: f(s.equilibrate_max_scaling),
            static_regularization_constant: f(s.static_regularization_constant),
            static_regularization_proportional: f(s.static_regularization_proportional),
            dynamic_regularization_eps: f(s.dynamic_regularization_eps),
            dynamic_regularization_delta: f(s.dynamic_regularization_delta),
            iterative_refinement_reltol: f(s.iterative_refinement_reltol),
            iterative_refinement_abstol: f(s.iterative_refinement_abstol),
            iterative_refinement_stop_ratio: f(s.iterative_refinement_stop_ratio),
        }
    }

    /// These settings in the solver's scalar `T` (rounded for f32), over
    /// `base` for what C does not set (the callback, the correctors).
    pub fn to_settings<T: Float>(&self, base: &Settings<T>) -> Settings<T> {
        let f = T::from_f64;
        Settings {
            max_iter: self.max_iter,
            equilibrate_max_iter: self.equilibrate_max_iter,
            iterative_refinement_max_iter: self.iterative_refinement_max_iter,
            equilibrate_enable: self.equilibrate_enable != 0,
            iterative_refinement_enable: self.iterative_refinement_enable != 0,
            max_step_fraction: f(self.max_step_fraction),
            tol_gap_abs: f(self.tol_gap_abs),
            tol_gap_rel: f(self.tol_gap_rel),
            tol_feas: f(self.tol_feas),
            tol_infeas_abs: f(self.tol_infeas_abs),
            tol_infeas_rel: f(self.tol_infeas_rel),
            tol_ktratio: f(self.tol_ktratio),
            reduced_tol_gap_abs: f(self.reduced_tol_gap_abs),
            reduced_tol_gap_rel: f(self.reduced_tol_gap_rel),
            reduced_tol_feas: f(self.reduced_tol_feas),
            reduced_tol_infeas_abs: f(self.reduced_tol_infeas_abs),
            reduced_tol_infeas_rel: f(self.reduced_tol_infeas_rel),
            reduced_tol_ktratio: f(self.reduced_tol_ktratio),
            equilibrate_min_scaling: f(self.equilibrate_min_scaling),
            equilibrate_max_scaling: f(self.equilibrate_max_scaling),
            static_regularization_constant: f(self.static_regularization_constant),
            static_regularization_proportional: f(self.static_regularization_proportional),
            dynamic_regularization_eps: f(self.dynamic_regularization_eps),
            dynamic_regularization_delta: f(self.dynamic_regularization_delta),
            iterative_refinement_reltol: f(self.iterative_refinement_reltol),
            iterative_refinement_abstol: f(self.iterative_refinement_abstol),
            iterative_refinement_stop_ratio: f(self.iterative_refinement_stop_ratio),
            ..*base
        }
    }
}

/// [`Info`] as C sees it (`socp_info`): the status as its
/// [`status_code`], every figure in double.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CInfo {
    /// [`Info::status`], as its [`status_code`].
    pub status: i32,
    /// [`Info::iterations`].
    pub iterations: u32,
    /// [`Info::cost_primal`].
    pub cost_primal: f64,
    /// [`Info::cost_dual`].
    pub cost_dual: f64,
    /// [`Info::res_primal`].
    pub res_primal: f64,
    /// [`Info::res_dual`].
    pub res_dual: f64,
    /// [`Info::res_primal_inf`].
    pub res_primal_inf: f64,
    /// [`Info::res_dual_inf`].
    pub res_dual_inf: f64,
    /// [`Info::gap_abs`].
    pub gap_abs: f64,
    /// [`Info::gap_rel`].
    pub gap_rel: f64,
    /// [`Info::ktratio`].
    pub ktratio: f64,
    /// [`Info::step_length`].
    pub step_length: f64,
    /// [`Info::mu`].
    pub mu: f64,
}

impl CInfo {
    /// `i` for C.
    pub fn from_info<T: Float>(i: &Info<T>) -> Self {
        let i = i.to_f64();
        Self {
            status: status_code(i.status),
            iterations: i.iterations,
            cost_primal: i.cost_primal,
            cost_dual: i.cost_dual,
            res_primal: i.res_primal,
            res_dual: i.res_dual,
            res_primal_inf: i.res_primal_inf,
            res_dual_inf: i.res_dual_inf,
            gap_abs: i.gap_abs,
            gap_rel: i.gap_rel,
            ktratio: i.ktratio,
            step_length: i.step_length,
            mu: i.mu,
        }
    }
}

/// What a generated `<spec>_solve` does: `run` (the spec's solver, `None`
/// when it is busy) on `params` with `settings` in the spec's scalar
/// (NULL: `defaults`, the spec's) and the C progress callback, if one is
/// set ([`socp_set_progress`]); returns the status code, also written to
/// `info` when the caller gave one.
pub fn solve<T: Float, P>(
    params: Option<&P>,
    settings: Option<&CSettings>,
    info: Option<&mut CInfo>,
    defaults: &Settings<T>,
    run: impl FnOnce(&P, &Settings<T>) -> Option<Info<T>>,
) -> i32 {
    let Some(params) = params else { return NULL_ARGUMENT };
    let mut settings = settings.map_or(*defaults, |s| s.to_settings(defaults));
    settings.on_iteration = on_iteration();
    let Some(i) = run(params, &settings) else { return BUSY };
    let c = CInfo::from_info(&i);
    if let Some(o) = info {
        *o = c;
    }
    c.status
}

/// `value` into `out`: `OK`, or `NULL_ARGUMENT` when there is no `out`.
pub fn put<T>(out: Option<&mut T>, value: T) -> i32 {
    let Some(out) = out else { return NULL_ARGUMENT };
    *out = value;
    OK
}

/// What a generated accessor returns: `got()` (the solver's value, `None`
/// when the solver is busy, `Some(None)` for a stage outside the range)
/// written to `out`, and the code saying whether it was. `got` is not
/// called when `out` is NULL.
pub fn write<T>(out: Option<&mut T>, got: impl FnOnce() -> Option<Option<T>>) -> i32 {
    if out.is_none() {
        return NULL_ARGUMENT;
    }
    match got() {
        Some(Some(v)) => put(out, v),
        Some(None) => OUT_OF_RANGE,
        None => BUSY,
    }
}

/// What a generated vector accessor returns: `fill` (which copies the
/// solver's vector into `out` straight, with no temporary the size of the
/// vector on the stack, and returns `None` when the solver is busy) on
/// `out`, and the code saying whether it was filled.
pub fn copy<T>(out: Option<&mut T>, fill: impl FnOnce(&mut T) -> Option<()>) -> i32 {
    let Some(out) = out else { return NULL_ARGUMENT };
    fill(out).map_or(BUSY, |()| OK)
}

/// The C progress callback (`socp_progress` in `socp.h`): called at every
/// iteration of every solve with its figures (Rust's
/// [`Settings::on_iteration`]) and the pointer given with it.
pub type Progress = extern "C" fn(info: &CInfo, user: *mut core::ffi::c_void);

/// The callback [`socp_set_progress`] set, with its pointer (kept as an
/// address: it is only handed back).
static PROGRESS: Slot<Option<(Progress, usize)>> = Slot::new(None);

/// Sets (or, with NULL, clears) the progress callback of every spec's
/// solves, and the pointer it is called with: `OK`, or `BUSY` when another
/// call is reading or setting it at that moment (an interrupt's). The
/// callback itself may set another: it is copied out before it is called.
#[unsafe(no_mangle)]
#[allow(unsafe_code)] // `no_mangle` only: `socp_` is this crate's prefix, no other symbol's
pub extern "C" fn socp_set_progress(callback: Option<Progress>, user: *mut core::ffi::c_void) -> i32 {
    let set = callback.map(|f| (f, user as usize));
    PROGRESS.with(|p| *p = set).map_or(BUSY, |()| OK)
}

/// The `on_iteration` hook a C solve runs with: the C callback's
/// trampoline when one is set.
fn on_iteration() -> Option<fn(&Info<f64>)> {
    PROGRESS
        .with(|p| p.is_some())
        .unwrap_or(false)
        .then_some(progress as fn(&Info<f64>))
}

fn progress(info: &Info<f64>) {
    // read out of the slot, so that the callback may set another
    if let Some(Some((f, user))) = PROGRESS.with(|p| *p) {
        f(&CInfo::from_info(info), user as *mut core::ffi::c_void);
    }
}

/// One value behind a busy flag: a `static` that C calls reach one at a
/// time, with no lock to wait on (a second caller is refused, not blocked,
/// as an interrupt handler must never wait for the code it preempted).
pub struct Slot<T> {
    busy: AtomicBool,
    value: UnsafeCell<T>,
}

// SAFETY: the value is reached only inside `with`, after the flag has been
// swapped from false to true by this caller alone (an atomic
// compare-exchange), and the flag is cleared only when that access ends; so
// no two threads or interrupt levels ever hold references to it at once.
// `T: Send` because the value may be reached from any of them.
#[allow(unsafe_code)]
unsafe impl<T: Send> Sync for Slot<T> {}

impl<T> Slot<T> {
    /// A free slot holding `value`.
    pub const fn new(value: T) -> Self {
        Self {
            busy: AtomicBool::new(false),
            value: UnsafeCell::new(value),
        }
    }

    /// `f` on the value, or `None` (and `f` not called) while another call
    /// is inside it.
    pub fn with<R>(&self, f: impl FnOnce(&mut T) -> R) -> Option<R> {
        if self
            .busy
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_err()
        {
            return None;
        }
        // SAFETY: the compare-exchange above made this call the only one
        // between here and the store below (see `Sync`), so this is the one
        // reference to the value; `f` cannot keep it past its return.
        #[allow(unsafe_code)]
        let r = f(unsafe { &mut *self.value.get() });
        self.busy.store(false, Ordering::Release);
        Some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_refuses_a_call_made_inside_another() {
        let slot = Slot::new(1_u32);
        let inner = slot.with(|v| {
            *v += 1;
            slot.with(|w| *w += 10)
        });
        assert_eq!(inner, Some(None));
        assert_eq!(slot.with(|v| *v), Some(2));
    }

    #[test]
    fn an_accessor_says_why_it_wrote_nothing() {
        let mut v = 0_u32;
        assert_eq!(write(Some(&mut v), || Some(Some(7))), OK);
        assert_eq!(v, 7);
        assert_eq!(write(Some(&mut v), || Some(None)), OUT_OF_RANGE);
        assert_eq!(write(Some(&mut v), || None), BUSY);
        assert_eq!(v, 7);
        let called = core::cell::Cell::new(false);
        let got = || {
            called.set(true);
            Some(Some(1))
        };
        assert_eq!(write(None, got), NULL_ARGUMENT);
        assert!(!called.get(), "no solver access for a NULL pointer");
        let fill = |o: &mut u32| {
            *o = 9;
            Some(())
        };
        assert_eq!(copy(Some(&mut v), fill), OK);
        assert_eq!(v, 9);
        assert_eq!(copy(Some(&mut v), |_| None), BUSY);
        assert_eq!(copy::<u32>(None, |_| Some(())), NULL_ARGUMENT);
    }

    #[test]
    fn settings_cross_to_c_and_back_unchanged() {
        let s = Settings::<f64>::new();
        let back = CSettings::from_settings(&s).to_settings(&s);
        assert_eq!(CSettings::from_settings(&back), CSettings::from_settings(&s));
        let f = Settings::<f32>::new();
        let c = CSettings::from_settings(&f);
        assert_eq!(CSettings::from_settings(&c.to_settings(&f)), c);
        assert_eq!(c.tol_feas, f64::from(1e-6_f32));
    }

    #[test]
    fn a_c_progress_callback_sees_every_iteration_of_a_c_solve() {
        use core::sync::atomic::{AtomicU32, Ordering};
        static CALLS: AtomicU32 = AtomicU32::new(0);
        extern "C" fn count(info: &CInfo, user: *mut core::ffi::c_void) {
            CALLS.fetch_add(1, Ordering::Relaxed);
            assert_eq!(user as usize, 42);
            assert!(info.iterations < 200);
        }
        use crate::tiny_n3::{Params, capi};
        assert_eq!(socp_set_progress(Some(count), 42 as *mut core::ffi::c_void), OK);
        let mut info = CInfo::from_info(&Info::<f64>::new(Status::Unsolved));
        let st = capi::tiny_n3_solve(Some(&Params::DEFAULT), None, Some(&mut info));
        assert_eq!(socp_set_progress(None, core::ptr::null_mut()), OK);
        assert_eq!(st, status_code(Status::Solved));
        // once per iteration and once at the end, as `on_iteration`
        assert_eq!(CALLS.load(Ordering::Relaxed), info.iterations + 1);
        assert!(on_iteration().is_none(), "cleared");
    }

    #[test]
    fn status_codes_follow_the_declaration_order() {
        assert_eq!(status_code(Status::Unsolved), 0);
        assert_eq!(status_code(Status::Solved), 1);
        assert_eq!(status_code(Status::InvalidParameters), 10);
    }
}
