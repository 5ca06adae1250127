//! The board's large state, in statics (the stack is 64 KiB or less; a
//! landing solver is 340 to 512 KiB), handed out once as `&'static mut`.

/// `pub fn $name() -> &'static mut $ty`: a zeroed `$ty` (so it lands in
/// `.bss`, OCRAM) handed out once; a second call spins forever (a broken
/// contract of the image's single caller, `main`, not a runtime condition).
macro_rules! once {
    ($(#[$doc:meta])* $name:ident: $ty:ty) => {
        $(#[$doc])*
        pub fn $name() -> &'static mut $ty {
            use core::sync::atomic::{AtomicBool, Ordering};
            static mut SLOT: $ty = <$ty>::new();
            static TAKEN: AtomicBool = AtomicBool::new(false);
            if TAKEN.swap(true, Ordering::SeqCst) {
                $crate::board::halt()
            }
            // SAFETY: the flag above lets exactly one caller through, once,
            // and no other code names `SLOT`, so this is the only reference
            // ever made.
            unsafe { &mut *&raw mut SLOT }
        }
    };
}
pub(crate) use once;
