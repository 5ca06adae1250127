//! Square roots, correctly rounded everywhere (IEEE 754 requires it of
//! `sqrt`, so every path gives the same bits): the FPU's `vsqrt` on an Arm
//! core with a double-precision FPU (the Cortex-M7 of the Teensy 4.1, with
//! `-C target-cpu=cortex-m7`), `libm` elsewhere. On thumbv7em `libm::sqrt`
//! is a software routine: on the QEMU Cortex-M7 it was 17 % of the
//! instructions of a landing_n150 solve (`cargo xtask pil`).

/// √x (f64).
#[inline(always)]
pub(super) fn sqrt(x: f64) -> f64 {
    #[cfg(all(target_arch = "arm", target_feature = "vfp2"))]
    {
        let r: f64;
        // SAFETY: `vsqrt.f64` reads one D register and writes another; it
        // touches no memory, no stack and no APSR flags (only the FPSCR's
        // cumulative exception bits, as any float operation does). The
        // `vfp2` feature (a double-precision VFP) guarantees the instruction.
        #[allow(unsafe_code)]
        unsafe {
            core::arch::asm!("vsqrt.f64 {r}, {x}", r = lateout(dreg_low16) r, x = in(dreg_low16) x,
                options(pure, nomem, nostack, preserves_flags));
        }
        r
    }
    #[cfg(not(all(target_arch = "arm", target_feature = "vfp2")))]
    {
        libm::sqrt(x)
    }
}

/// √x (f32).
#[inline(always)]
pub(super) fn sqrtf(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_feature = "vfp2"))]
    {
        let r: f32;
        // SAFETY: as in `sqrt`, with S registers.
        #[allow(unsafe_code)]
        unsafe {
            core::arch::asm!("vsqrt.f32 {r}, {x}", r = lateout(sreg) r, x = in(sreg) x,
                options(pure, nomem, nostack, preserves_flags));
        }
        r
    }
    #[cfg(not(all(target_arch = "arm", target_feature = "vfp2")))]
    {
        libm::sqrtf(x)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn matches_libm_bit_for_bit() {
        for x in [0.0, 1e-300, 0.5, 2.0, 3.0, 1e300, f64::MAX, f64::MIN_POSITIVE] {
            assert_eq!(super::sqrt(x).to_bits(), libm::sqrt(x).to_bits());
        }
        assert!(super::sqrt(-1.0).is_nan());
        assert_eq!(super::sqrtf(2.0).to_bits(), libm::sqrtf(2.0).to_bits());
    }
}
