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
//! included. The image carries line tables (not loaded, so its HEX is the
//! same without them), so each sample is also attributed to the source line
//! it executes (`arm-none-eabi-addr2line`, innermost inlined frame in the
//! workspace): the hottest files and lines of an inlined solver loop.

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
/// Its address-to-line translator, from the same package.
const ADDR2LINE: &str = "arm-none-eabi-addr2line";
/// Lines in the printed table of hottest source lines.
const HOT_LINES: usize = 25;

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
    let mut by_pc: BTreeMap<u32, u64> = BTreeMap::new();
    let mut total = 0u64;
    for word in bytes.chunks_exact(4) {
        let pc = u32::from_le_bytes([word[0], word[1], word[2], word[3]]) & !1;
        total += 1;
        *by_pc.entry(pc).or_default() += 1;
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
    match source_lines(elf, &by_pc) {
        Ok(lines) => print_lines(&lines, total, &samples.with_file_name(format!("{case}-lines.csv")))?,
        Err(why) => println!("  (no source lines: {why})"),
    }
    Ok(())
}

/// Samples per source line (`file:line`, relative to the workspace root).
fn source_lines(elf: &Path, by_pc: &BTreeMap<u32, u64>) -> Result<BTreeMap<String, u64>, String> {
    use std::io::Write as _;
    let mut child = Command::new(ADDR2LINE)
        .args(["-a", "-i", "-e"])
        .arg(elf)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run {ADDR2LINE} (apt-get install binutils-arm-none-eabi): {e}"))?;
    let input: String = by_pc.keys().map(|pc| format!("{pc:#x}\n")).collect();
    // addr2line answers each address as it reads it: write from a thread so
    // a full output pipe cannot stall the input.
    let mut stdin = child.stdin.take().ok_or("no stdin")?;
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let _ = writer.join();
    if !out.status.success() {
        return Err(format!("{ADDR2LINE} failed ({})", out.status));
    }
    let root = crate::cross::workspace_root();
    let frames = parse_addr2line(&String::from_utf8_lossy(&out.stdout));
    let mut by_line: BTreeMap<String, u64> = BTreeMap::new();
    for (pc, count) in by_pc {
        let chain = frames.get(pc).map_or(&[][..], Vec::as_slice);
        *by_line.entry(innermost_in(chain, &root)).or_default() += count;
    }
    if by_line.keys().all(|l| l.starts_with("??")) {
        return Err("the image has no line tables".into());
    }
    Ok(by_line)
}

/// addr2line's `-a -i` answer: for each address, its frames, innermost
/// (the inlined callee) first, as `file:line`.
fn parse_addr2line(text: &str) -> BTreeMap<u32, Vec<String>> {
    let mut frames: BTreeMap<u32, Vec<String>> = BTreeMap::new();
    let mut current = None;
    for line in text.lines() {
        let line = line.trim();
        if let Some(hex) = line.strip_prefix("0x") {
            current = u32::from_str_radix(hex, 16).ok();
            if let Some(pc) = current {
                frames.entry(pc).or_default();
            }
        } else if let (Some(pc), false) = (current, line.is_empty()) {
            let loc = line.split(" (discriminator").next().unwrap_or(line);
            frames.entry(pc).or_default().push(loc.to_string());
        }
    }
    frames
}

/// The innermost frame of `chain` in a file under `root` (relative to it),
/// else the innermost frame (core, compiler-builtins), else `??:?`.
fn innermost_in(chain: &[String], root: &Path) -> String {
    let root = format!("{}/", root.display());
    chain
        .iter()
        .find_map(|f| f.strip_prefix(root.as_str()).map(str::to_string))
        .or_else(|| chain.first().cloned())
        .unwrap_or_else(|| "??:?".into())
}

/// Prints the hottest source files and lines and writes every line's count
/// to `csv`.
fn print_lines(by_line: &BTreeMap<String, u64>, total: u64, csv: &Path) -> Result<(), Failure> {
    let share = |n: u64| 100.0 * n as f64 / total as f64;
    let mut by_file: BTreeMap<&str, u64> = BTreeMap::new();
    for (loc, &n) in by_line {
        let file = loc.rsplit_once(':').map_or(loc.as_str(), |(f, _)| f);
        *by_file.entry(file).or_default() += n;
    }
    let mut files: Vec<(&str, u64)> = by_file.into_iter().collect();
    files.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    println!("  by source file (innermost inlined frame in the workspace):");
    for (file, n) in files.iter().take(12) {
        println!("  {:>6.1}% {:>9}           {file}", share(*n), n);
    }
    let mut lines: Vec<(&String, u64)> = by_line.iter().map(|(l, &n)| (l, n)).collect();
    lines.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    println!("  hottest source lines:");
    let root = crate::cross::workspace_root();
    for (loc, n) in lines.iter().take(HOT_LINES) {
        println!("  {:>6.2}% {:>9}  {loc}  {}", share(*n), n, source_text(&root, loc));
    }
    let mut out = String::from("line,samples,share\n");
    for (loc, n) in &lines {
        let _ = writeln!(out, "\"{}\",{n},{:.6}", loc.replace('"', "'"), *n as f64 / total as f64);
    }
    std::fs::write(csv, out).map_err(|e| Failure::Failed(format!("cannot write {}: {e}", csv.display())))?;
    println!("  every line: {}", csv.display());
    Ok(())
}

/// The text of source line `file:line` under `root`, trimmed (empty if it
/// cannot be read).
fn source_text(root: &Path, loc: &str) -> String {
    let Some((file, line)) = loc.rsplit_once(':') else {
        return String::new();
    };
    let Ok(n) = line.parse::<usize>() else {
        return String::new();
    };
    std::fs::read_to_string(root.join(file))
        .ok()
        .and_then(|text| {
            text.lines()
                .nth(n.saturating_sub(1))
                .map(|l| l.trim().chars().take(90).collect())
        })
        .unwrap_or_default()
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

    #[test]
    fn samples_go_to_the_innermost_frame_in_the_workspace() {
        let text = "0x00001000\n\
            /rustlib/src/core/slice/iter.rs:100\n\
            /ws/generated-solver/src/ipm/linalg.rs:25 (discriminator 3)\n\
            /ws/generated-solver/src/ipm/kkt.rs:90\n\
            0x00001004\n\
            ??:0\n\
            0x00001008\n\
            /rustlib/compiler-builtins/src/arm.rs:107\n";
        let frames = parse_addr2line(text);
        let root = Path::new("/ws");
        let at = |pc: u32| innermost_in(frames.get(&pc).map_or(&[][..], Vec::as_slice), root);
        assert_eq!(at(0x1000), "generated-solver/src/ipm/linalg.rs:25");
        assert_eq!(at(0x1004), "??:0");
        assert_eq!(at(0x1008), "/rustlib/compiler-builtins/src/arm.rs:107");
        assert_eq!(at(0x2000), "??:?");
    }
}
