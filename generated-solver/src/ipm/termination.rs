//! Objective values, relative residuals and the termination tests
//! (clarabel `DefaultInfo::{update, check_termination, check_convergence}`).

use super::workspace::{Residuals, Workspace};
use super::{Float, Info, Settings, Status};

/// Info plus the figures of the previous iterate.
pub(super) struct Progress<T> {
    pub(super) info: Info<T>,
    prev_cost_primal: T,
    prev_cost_dual: T,
    prev_res_primal: T,
    prev_res_dual: T,
    prev_gap_abs: T,
    prev_gap_rel: T,
    prev_ktratio: T,
}

impl<T: Float> Progress<T> {
    /// Unsolved, every figure zero.
    pub(super) fn new() -> Self {
        Self {
            info: Info::new(Status::Unsolved),
            prev_cost_primal: T::ZERO,
            prev_cost_dual: T::ZERO,
            prev_res_primal: T::ZERO,
            prev_res_dual: T::ZERO,
            prev_gap_abs: T::ZERO,
            prev_gap_rel: T::ZERO,
            prev_ktratio: T::ZERO,
        }
    }

    /// Records μ, the step length and the iteration count.
    pub(super) fn save_scalars(&mut self, mu: T, alpha: T, iter: u32) {
        self.info.mu = mu;
        self.info.step_length = alpha;
        self.info.iterations = iter;
    }

    /// Costs, residuals, gaps and κ/τ of the current iterate, in the
    /// caller's units; `normq`, `normb` are ‖q‖∞, ‖b‖∞ of the unscaled data.
    pub(super) fn update<const N: usize, const M: usize, const D: usize, const F: usize, const S: usize>(
        &mut self,
        ws: &Workspace<T, N, M, D, F, S>,
        normq: T,
        normb: T,
    ) {
        let info = &mut self.info;
        let r = &ws.res;
        let eq = &ws.equil;
        let tinv = ws.tau.recip();
        let cinv = eq.c.recip();

        let xpx_half = r.dot_xpx * tinv * tinv / T::from_f64(2.0);
        info.cost_primal = (r.dot_qx * tinv + xpx_half) * cinv;
        info.cost_dual = (-r.dot_bz * tinv - xpx_half) * cinv;

        let mut normx = r.norm_x;
        let mut normz = r.norm_z * cinv;
        let mut norms = r.norm_s;

        info.res_primal_inf = (r.norm_rx_inf * cinv) / T::ONE.fmax(normz);
        info.res_dual_inf = (r.norm_px / T::ONE.fmax(normx)).fmax(r.norm_rz_inf / T::ONE.fmax(normx + norms));

        normx *= tinv;
        normz *= tinv;
        norms *= tinv;

        info.res_primal = r.norm_rz * tinv / T::ONE.fmax(normb + normx + norms);
        info.res_dual = r.norm_rx * tinv * cinv / T::ONE.fmax(normq + normx + normz);

        info.gap_abs = (info.cost_primal - info.cost_dual).abs();
        info.gap_rel = info.gap_abs / T::ONE.fmax(info.cost_primal.abs().fmin(info.cost_dual.abs()));
        info.ktratio = ws.kappa * tinv;
    }

    /// Sets a final status if one applies; true if the solve should stop.
    pub(super) fn check_termination<const N: usize, const M: usize>(
        &mut self,
        res: &Residuals<T, N, M>,
        settings: &Settings<T>,
        iter: u32,
    ) -> bool {
        self.check_convergence_full(res, settings);
        let hundred = T::from_f64(100.0);
        let info = &mut self.info;
        if info.status == Status::Unsolved
            && iter > 1
            && (info.res_dual > self.prev_res_dual || info.res_primal > self.prev_res_primal)
        {
            // poor progress at high accuracy
            if info.ktratio < T::EPSILON * hundred
                && (self.prev_gap_abs < settings.tol_gap_abs || self.prev_gap_rel < settings.tol_gap_rel)
            {
                info.status = Status::InsufficientProgress;
            }
            // going backwards
            if info.ktratio < T::ONE
                && ((info.res_dual > settings.tol_feas * hundred && info.res_dual > self.prev_res_dual * hundred)
                    || (info.res_primal > settings.tol_feas * hundred
                        && info.res_primal > self.prev_res_primal * hundred))
            {
                info.status = Status::InsufficientProgress;
            }
        }
        if info.status == Status::Unsolved && settings.max_iter == info.iterations {
            info.status = Status::MaxIterations;
        }
        info.status != Status::Unsolved
    }

    /// Remembers the current figures as the previous iterate's.
    pub(super) fn save_prev(&mut self) {
        let i = &self.info;
        self.prev_cost_primal = i.cost_primal;
        self.prev_cost_dual = i.cost_dual;
        self.prev_res_primal = i.res_primal;
        self.prev_res_dual = i.res_dual;
        self.prev_gap_abs = i.gap_abs;
        self.prev_gap_rel = i.gap_rel;
        self.prev_ktratio = i.ktratio;
    }

    /// Restores the previous iterate's figures.
    pub(super) fn reset_to_prev(&mut self) {
        let i = &mut self.info;
        i.cost_primal = self.prev_cost_primal;
        i.cost_dual = self.prev_cost_dual;
        i.res_primal = self.prev_res_primal;
        i.res_dual = self.prev_res_dual;
        i.gap_abs = self.prev_gap_abs;
        i.gap_rel = self.prev_gap_rel;
        i.ktratio = self.prev_ktratio;
    }

    fn check_convergence_full<const N: usize, const M: usize>(&mut self, res: &Residuals<T, N, M>, s: &Settings<T>) {
        let tol = Tolerances {
            gap_abs: s.tol_gap_abs,
            gap_rel: s.tol_gap_rel,
            feas: s.tol_feas,
            infeas_abs: s.tol_infeas_abs,
            infeas_rel: s.tol_infeas_rel,
            ktratio: s.tol_ktratio,
        };
        self.check_convergence(
            res,
            &tol,
            [Status::Solved, Status::PrimalInfeasible, Status::DualInfeasible],
        );
    }

    /// After an error or the iteration limit: accept the reduced tolerances.
    pub(super) fn check_convergence_almost<const N: usize, const M: usize>(
        &mut self,
        res: &Residuals<T, N, M>,
        s: &Settings<T>,
    ) {
        let tol = Tolerances {
            gap_abs: s.reduced_tol_gap_abs,
            gap_rel: s.reduced_tol_gap_rel,
            feas: s.reduced_tol_feas,
            infeas_abs: s.reduced_tol_infeas_abs,
            infeas_rel: s.reduced_tol_infeas_rel,
            ktratio: s.reduced_tol_ktratio,
        };
        self.check_convergence(
            res,
            &tol,
            [
                Status::AlmostSolved,
                Status::AlmostPrimalInfeasible,
                Status::AlmostDualInfeasible,
            ],
        );
    }

    fn check_convergence<const N: usize, const M: usize>(
        &mut self,
        res: &Residuals<T, N, M>,
        tol: &Tolerances<T>,
        [solved, pinf, dinf]: [Status; 3],
    ) {
        let info = &mut self.info;
        let is_solved = (info.gap_abs < tol.gap_abs || info.gap_rel < tol.gap_rel)
            && info.res_primal < tol.feas
            && info.res_dual < tol.feas;
        if info.ktratio <= T::ONE && is_solved {
            info.status = solved;
        } else if info.ktratio > tol.ktratio.recip() * T::from_f64(1000.0) {
            if res.dot_bz < -tol.infeas_abs && info.res_primal_inf < -tol.infeas_rel * res.dot_bz {
                info.status = pinf;
            } else if res.dot_qx < -tol.infeas_abs && info.res_dual_inf < -tol.infeas_rel * res.dot_qx {
                info.status = dinf;
            }
        }
    }
}

struct Tolerances<T> {
    gap_abs: T,
    gap_rel: T,
    feas: T,
    infeas_abs: T,
    infeas_rel: T,
    ktratio: T,
}
