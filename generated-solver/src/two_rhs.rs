//! Each spec's two-right-hand-side solve (`KktLayout::solve2`) against two
//! single solves: [`crate::ipm`] takes the same iterates to the bit either
//! way, with the first iteration's refinement off and on.

/// One test per listed spec module: a solve with the spec's structure and
/// one with `solve2` taken out must agree in every bit of (x, s, z) and of
/// the `Info`.
macro_rules! same_bits_with_one_rhs {
    ($($spec:ident),* $(,)?) => {$(
        #[test]
        fn $spec() {
            use std::boxed::Box;
            use std::format;
            use std::vec::Vec;
            use crate::ipm::Settings;
            use crate::$spec::{Params, R, Solver, structure::STRUCTURE};

            let mut single = STRUCTURE;
            assert!(single.kkt.solve2.is_some(), "the spec has no two-right-hand-side solve");
            single.kkt.solve2 = None;
            // the check of the factorisation's first solve fails against a
            // zero absolute and a tiny relative tolerance, so every step
            // solve is refined; ten iterations keep it short
            let mut refined = Settings::<R>::default();
            refined.iterative_refinement_abstol = 0.0;
            refined.tol_feas = 1e-30;
            refined.max_iter = 10;
            let run = move || {
                for settings in [Settings::<R>::default(), refined] {
                    let (mut a, mut b) = (Box::new(Solver::new()), Box::new(Solver::new()));
                    let ia = a.solve(&Params::DEFAULT, &settings);
                    let ib = b.solve_with(&single, &Params::DEFAULT, &settings);
                    assert_eq!(format!("{ia:?}"), format!("{ib:?}"));
                    let bits = |v: &[R]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(a.primal()), bits(b.primal()), "x");
                    assert_eq!(bits(a.slacks()), bits(b.slacks()), "s");
                    assert_eq!(bits(a.duals()), bits(b.duals()), "z");
                }
            };
            // the solvers are built on the stack before they are boxed
            let t = std::thread::Builder::new().stack_size(256 << 20).spawn(run);
            assert!(t.is_ok_and(|h| h.join().is_ok()), "{} differs", stringify!($spec));
        }
    )*};
}
