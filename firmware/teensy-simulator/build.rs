//! The link script for the simulation board (`t4simulator.x`), made by
//! imxrt-rt for the Teensy 4.1's i.MX RT1062. The board holds no solver:
//! code runs from ITCM (256 KiB), data, `.bss` and a 64 KiB stack live in
//! DTCM (256 KiB), OCRAM2 keeps the USB logger's buffers.

use imxrt_rt::{Family, FlexRamBanks, Memory, RuntimeBuilder};

fn main() {
    let built = RuntimeBuilder::from_flexspi(Family::Imxrt1060, 7936 * 1024)
        .flexram_banks(FlexRamBanks {
            ocram: 0,
            itcm: 8,
            dtcm: 8,
        })
        .stack(Memory::Dtcm)
        .stack_size(64 * 1024)
        .vectors(Memory::Dtcm)
        .text(Memory::Itcm)
        .rodata(Memory::Dtcm)
        .data(Memory::Dtcm)
        .bss(Memory::Dtcm)
        .uninit(Memory::Ocram)
        .heap_size(0)
        .linker_script_name("t4simulator.x")
        .build();
    if let Err(e) = built {
        eprintln!("cannot write the simulation board's link script: {e}");
        std::process::exit(1);
    }
    println!("cargo::rustc-link-arg-bins=-Tt4simulator.x");
    println!("cargo::rerun-if-changed=build.rs");
}
