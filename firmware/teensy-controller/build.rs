//! The link script for the controller (`t4controller.x`), made by imxrt-rt
//! for the Teensy 4.1's i.MX RT1062 with the memory placed for one large
//! solver: code and constants execute from the 8 MiB flash (through the
//! caches), the solver's storage (`.bss`, about 512 KiB for landing_n150)
//! goes to OCRAM, which is the chip's 512 KiB OCRAM2 plus four FlexRAM
//! banks (128 KiB) given to OCRAM; the stack, vectors and `.data` live in
//! DTCM (the other twelve banks: 384 KiB). The BSP's own `t4link.x` puts
//! `.bss` in a 320 KiB DTCM, too small for the solver.

use imxrt_rt::{Family, FlexRamBanks, Memory, RuntimeBuilder};

fn main() {
    let built = RuntimeBuilder::from_flexspi(Family::Imxrt1060, 7936 * 1024)
        .flexram_banks(FlexRamBanks {
            ocram: 4,
            itcm: 0,
            dtcm: 12,
        })
        .stack(Memory::Dtcm)
        .stack_size(64 * 1024)
        .vectors(Memory::Dtcm)
        .text(Memory::Flash)
        .rodata(Memory::Flash)
        .data(Memory::Dtcm)
        .bss(Memory::Ocram)
        .uninit(Memory::Ocram)
        .heap_size(0)
        .linker_script_name("t4controller.x")
        .build();
    if let Err(e) = built {
        eprintln!("cannot write the controller's link script: {e}");
        std::process::exit(1);
    }
    println!("cargo::rustc-link-arg-bins=-Tt4controller.x");
    println!("cargo::rerun-if-changed=build.rs");
}
