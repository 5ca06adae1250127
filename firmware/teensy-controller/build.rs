//! The link scripts of the controller's three images, made by imxrt-rt for
//! the Teensy 4.1's i.MX RT1062 with the memory placed for one large
//! solver: code and constants execute from the 8 MiB flash (through the
//! caches), the solver's storage (`.bss`) goes to OCRAM, which is the
//! chip's 512 KiB OCRAM2 plus FlexRAM banks given to OCRAM; the stack
//! (64 KiB in the f64 images), vectors and `.data` live in DTCM (the other
//! banks). `t4controller.x`
//! (the landing controller, about 512 KiB of solver): four banks (128 KiB)
//! to OCRAM, twelve (384 KiB) to DTCM. `t4flight.x` (whole flights, the
//! two solvers in one region of about 652 KiB): five (160 KiB) to OCRAM,
//! eleven (352 KiB) to DTCM. `t4controller-f32.x` (landings in f32, about
//! 340 KiB of solver, which OCRAM2 holds alone): no bank to OCRAM, all
//! sixteen to DTCM, and a stack cut to what the budget leaves (see
//! [`F32_STACK`]). The
//! BSP's own `t4link.x` puts `.bss` in a 320 KiB DTCM, too small for
//! either f64 solver.

use imxrt_rt::{Family, FlexRamBanks, Memory, RuntimeBuilder};

/// The stack of the f64 images, bytes (64 KiB). `cargo xtask pil landing_n150
/// [--case d|e]` measures the emulated controller's stack high-water mark:
/// 47 068 bytes over case B, 49 624 over each of the whole flights of
/// cases D and E (2026-12-25), since the plans and the server's construction left the
/// guidance's frames (when these images reserved 128 KiB, the peaks were
/// half as large again). These images inline the guidance differently
/// (their frames are not the emulated image's), so 64 KiB keeps a margin
/// of 16 KB over the emulated peak; they send their own peak in every
/// heartbeat, and `cargo xtask firmware` bounds their stacks from the
/// ELF's call graph (45 560 bytes for teensy-controller, 50 192 for
/// teensy-flight, 2026-12-25) and fails when a bound passes its
/// reservation. Keep xtask's CONTROLLER_STACK equal to it.
const STACK: usize = 64 * 1024;

/// The stack of `teensy-controller-f32`, bytes (43.98 KiB): all that the
/// 384 KiB budget leaves beside the solver's 347 776 bytes and the
/// image's other 404, the boot count's `.uninit` words included (45 036,
/// down to a multiple of 8); its static bound from the ELF's call graph
/// is 36 472 bytes (`cargo xtask firmware`, 2026-12-25). `cargo xtask firmware` fails if the bound outgrows it.
/// Keep xtask's CONTROLLER_F32_STACK equal to it.
const F32_STACK: usize = 45_032;

fn main() {
    // (script, FlexRAM banks for OCRAM, for DTCM, stack bytes, the binary
    // it links)
    let images = [
        ("t4controller.x", 4, 12, STACK, "teensy-controller"),
        // Whole flights: OCRAM 512 + 160 KiB for the launch solver, which
        // shares its region with the landing solver (`src/slot.rs`).
        ("t4flight.x", 5, 11, STACK, "teensy-flight"),
        // Landings in f32: the solver (about 340 KiB) fits OCRAM2 alone.
        ("t4controller-f32.x", 0, 16, F32_STACK, "teensy-controller-f32"),
    ];
    for (script, ocram, dtcm, stack, bin) in images {
        let built = RuntimeBuilder::from_flexspi(Family::Imxrt1060, 7936 * 1024)
            .flexram_banks(FlexRamBanks { ocram, itcm: 0, dtcm })
            .stack(Memory::Dtcm)
            .stack_size(stack)
            .vectors(Memory::Dtcm)
            .text(Memory::Flash)
            .rodata(Memory::Flash)
            .data(Memory::Dtcm)
            .bss(Memory::Ocram)
            .uninit(Memory::Ocram)
            .heap_size(0)
            .linker_script_name(script)
            .build();
        if let Err(e) = built {
            eprintln!("cannot write the link script {script}: {e}");
            std::process::exit(1);
        }
        println!("cargo::rustc-link-arg-bin={bin}=-T{script}");
    }
    println!("cargo::rerun-if-changed=build.rs");
}
