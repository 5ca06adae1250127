//! `cargo xtask pil --profile`: a statistical profile of the controller
//! image on the emulated Cortex-M7.
//!
//! With `profile=TICKS` on the semihosting command line the image's SysTick
//! interrupt fires every TICKS ticks (40 instructions each under `-icount
//! shift=0`, so the clock is instruction time, not wall time) and sends the
//! interrupted program counter, four bytes little-endian, on UART1, which
//! QEMU writes to a file. Here each sample is attributed to the function of
//! the image whose address range holds it (symbols and sizes from
//! `arm-none-eabi-nm -C -S`), so a function's share of the samples
//! estimates its share of the executed instructions, inlined callees
//! included.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::Failure;

/// Sampling period in SysTick ticks: a prime, so that no loop of the solver
/// beats with it; 9973 × 40 = 398 920 instructions between samples.
pub const TICKS: u32 = 9973;
/// Instructions per SysTick tick under `-icount shift=0`.
const INSTRUCTIONS_PER_TICK: u64 = 40;
/// The binutils symbol lister (from `binutils-arm-none-eabi`, which the
/// image build installs for `objcopy`).
const NM: &str = "arm-none-eabi-nm";

/// The semihosting argument that turns sampling on.
pub fn semihosting_arg() -> String {
    format!("profile={TICKS}")
}

/// Where a case's samples go.
pub fn samples_path(case: &str) -> PathBuf {
    crate::cross::workspace_root()
        .join("target")
        .join("pil")
        .join(format!("{case}-samples.bin"))
}

/// One function of the image.
struct Symbol {
    start: u32,
    end: u32,
    name: String,
}

/// The image's functions, sorted by address.
fn functions(elf: &Path) -> Result<Vec<Symbol>, Failure> {
    let out = Command::new(NM)
        .args(["-C", "-S", "-n", "--defined-only"])
        .arg(elf)
        .output()
        .map_err(|e| Failure::Failed(format!("cannot run {NM} (apt-get install binutils-arm-none-eabi): {e}")))?;
    if !out.status.success() {
        return Err(Failure::Failed(format!(
            "{NM} {} failed: {}",
            elf.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let mut syms = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        // address size type name…
        let mut parts = line.splitn(4, ' ');
        let (Some(addr), Some(size), Some(kind), Some(name)) = (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        if !matches!(kind, "t" | "T" | "W" | "w") {
            continue;
        }
        let (Ok(addr), Ok(size)) = (u32::from_str_radix(addr, 16), u32::from_str_radix(size, 16)) else {
            continue;
        };
        // Thumb code addresses carry bit 0 in the symbol table.
        let start = addr & !1;
        syms.push(Symbol {
            start,
            end: start.saturating_add(size),
            name: short_name(name),
        });
    }
    syms.sort_by_key(|s| s.start);
    Ok(syms)
}

/// A demangled name without its generic arguments (`f::<f64, 1205>` → `f`,
/// `<T as Tr>::m` kept).
fn short_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    let mut depth = 0usize;
    let mut chars = name.chars().peekable();
    while let Some(c) = chars.next() {
        if depth == 0 && c == ':' && out.ends_with(':') && chars.peek() == Some(&'<') {
            // `::<…>`: skip the turbofish and its `::`.
            out.pop();
            depth = 1;
            chars.next();
            continue;
        }
        if depth > 0 {
            match c {
                '<' => depth += 1,
                '>' => depth -= 1,
                _ => {}
            }
            continue;
        }
        out.push(c);
    }
    out
}

/// The module of a function: its path without the last segment; for a
/// method, its type's module.
fn module_of(name: &str) -> String {
    let path = name.trim_start_matches('<');
    let end = path.find(['<', '>', ' ']).unwrap_or(path.len());
    let path = &path[..end];
    match path.rfind("::") {
        Some(i) => path[..i].to_string(),
        None => "(top level)".into(),
    }
}

/// Attributes the samples in `samples` to the functions of `elf`, prints
/// the functions and modules with the most samples, and writes every
/// function's count to `target/pil/<case>-profile.csv`.
pub fn report(elf: &Path, samples: &Path, case: &str) -> Result<(), Failure> {
    let bytes =
        std::fs::read(samples).map_err(|e| Failure::Failed(format!("cannot read {}: {e}", samples.display())))?;
    let syms = functions(elf)?;
    let mut by_fn: BTreeMap<String, u64> = BTreeMap::new();
    let mut total = 0u64;
    for word in bytes.chunks_exact(4) {
        let pc = u32::from_le_bytes([word[0], word[1], word[2], word[3]]) & !1;
        total += 1;
        let i = syms.partition_point(|s| s.start <= pc);
        let name = match i.checked_sub(1).and_then(|k| syms.get(k)) {
            Some(s) if pc < s.end => s.name.clone(),
            _ => format!("(outside any function: {pc:#010x})"),
        };
        *by_fn.entry(name).or_default() += 1;
    }
    if total == 0 {
        return Err(Failure::Failed(format!(
            "no samples in {}: did the image see `{}` on its semihosting command line?",
            samples.display(),
            semihosting_arg()
        )));
    }
    let per_sample = u64::from(TICKS) * INSTRUCTIONS_PER_TICK;
    let solver: u64 = by_fn
        .iter()
        .filter(|(n, _)| n.contains("generated_solver::"))
        .map(|(_, c)| c)
        .sum();
    println!(
        "profile over the PIL flight: {total} samples of the program counter, one per {TICKS} SysTick ticks \
         ({per_sample} instructions; shares estimate shares of executed instructions, inlined callees in their caller); \
         {solver} samples ({:.1} %) in generated_solver",
        100.0 * solver as f64 / total as f64
    );
    let mut fns: Vec<(&String, &u64)> = by_fn.iter().collect();
    fns.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    println!("  {:>7} {:>9} {:>8}  function", "share", "samples", "solver %");
    for &(name, &count) in fns.iter().take(25) {
        let in_solver = name.contains("generated_solver::");
        println!(
            "  {:>6.1}% {:>9} {:>8}  {}",
            100.0 * count as f64 / total as f64,
            count,
            if in_solver {
                format!("{:.1}%", 100.0 * count as f64 / solver.max(1) as f64)
            } else {
                String::new()
            },
            name
        );
    }
    let mut by_mod: BTreeMap<String, u64> = BTreeMap::new();
    for (name, &count) in &by_fn {
        *by_mod.entry(module_of(name)).or_default() += count;
    }
    let mut mods: Vec<(String, u64)> = by_mod.into_iter().collect();
    mods.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    println!("  by module:");
    for (name, count) in mods.iter().take(12) {
        println!(
            "  {:>6.1}% {:>9}           {name}",
            100.0 * *count as f64 / total as f64,
            count
        );
    }
    let mut csv = String::from("function,module,samples,share\n");
    for &(name, &count) in &fns {
        let _ = writeln!(
            csv,
            "\"{}\",\"{}\",{count},{:.6}",
            name.replace('"', "'"),
            module_of(name).replace('"', "'"),
            count as f64 / total as f64
        );
    }
    let path = samples.with_file_name(format!("{case}-profile.csv"));
    std::fs::write(&path, csv).map_err(|e| Failure::Failed(format!("cannot write {}: {e}", path.display())))?;
    println!("  every function: {}", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_lose_their_generic_arguments_but_keep_their_path() {
        assert_eq!(
            short_name("generated_solver::ipm::kkt::assemble::<f64, 1205, 2559>"),
            "generated_solver::ipm::kkt::assemble"
        );
        assert_eq!(
            short_name("<generated_solver::ipm::linalg::Norm2<f64>>::add_extreme"),
            "<generated_solver::ipm::linalg::Norm2<f64>>::add_extreme"
        );
        assert_eq!(short_name("memcpy"), "memcpy");
        assert_eq!(
            module_of("generated_solver::landing_n150::kkt::factor"),
            "generated_solver::landing_n150::kkt"
        );
        assert_eq!(
            module_of("<generated_solver::ipm::linalg::Norm2<f64>>::add_extreme"),
            "generated_solver::ipm::linalg"
        );
        assert_eq!(
            module_of("<firmware::guidance::planner::GeneratedLanding as firmware::guidance::planner::Planner>::solve"),
            "firmware::guidance::planner"
        );
        assert_eq!(module_of("memcpy"), "(top level)");
    }
}
