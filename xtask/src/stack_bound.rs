//! A static bound on a board image's stack, from its ELF: each function's
//! frame from its prologue (`push`, `vpush`, `sub sp`), the call graph
//! from its branches (`bl`, and a `b` out of the function: a tail call),
//! and for an indirect call (`blx rN`) every function whose address the
//! image holds (a word of `.rodata` or `.data` equal to the address with
//! the Thumb bit, or a `movw`/`movt` pair making one), so the bound is an
//! over-estimate where the measured peak (`cargo xtask pil`) is what one
//! flight used. A cycle through an indirect call is taken for the
//! over-approximation it almost always is (an index table's word that
//! equals a function's address) and not followed; recursion by direct
//! calls has no bound. The root is the reset handler (the vector table's second word);
//! on top of it goes the deepest exception handler of the table with the
//! 104 bytes the core stacks for an exception with the FPU's context
//! (handlers of one priority do not nest). Recursion is reported with its
//! cycle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

use object::{Object, ObjectSection, ObjectSymbol, SectionKind, SymbolKind};

use crate::Failure;
use crate::cross;

/// Bytes the Cortex-M7 pushes on entry to an exception with an active FPU
/// context (r0–r3, r12, lr, pc, xPSR, s0–s15, FPSCR and a reserved word).
const EXCEPTION_FRAME: u64 = 104;

/// The bound of one image.
#[derive(Debug)]
pub struct Bound {
    /// Bytes of stack, the deepest chain from the reset handler plus the
    /// deepest exception handler on top.
    pub bytes: u64,
    /// The deepest chain from the reset handler: (function, frame bytes).
    pub chain: Vec<(String, u64)>,
    /// The deepest exception handler and its bound with the exception
    /// frame, if the vector table has one besides the reset handler.
    pub handler: Option<(String, u64)>,
    /// Whether the deepest chain passes through an indirect call.
    pub indirect: bool,
}

impl Bound {
    /// One line: the bound and the chain's largest frames.
    pub fn describe(&self, reserved: Option<u64>) -> String {
        let mut frames: Vec<&(String, u64)> = self.chain.iter().filter(|(_, f)| *f >= 1024).collect();
        frames.sort_by_key(|(_, f)| std::cmp::Reverse(*f));
        let frames: Vec<String> = frames
            .iter()
            .take(5)
            .map(|(n, f)| format!("{} {f}", short(n)))
            .collect();
        let of = reserved.map_or(String::new(), |r| {
            let verdict = if self.bytes <= r {
                "fits"
            } else {
                "over it (an over-estimate: the measured peak says more)"
            };
            format!(" of the {r} reserved: {verdict}")
        });
        let handler = self.handler.as_ref().map_or(String::new(), |(n, b)| {
            format!(
                ", {b} of it the deepest exception handler's ({}) with its frame",
                short(n)
            )
        });
        format!(
            "stack bound (static, from the ELF's call graph): {} bytes{of}; {} frames deep{}{}; \
             its largest frames: {}",
            self.bytes,
            self.chain.len(),
            if self.indirect {
                ", through an indirect call"
            } else {
                ""
            },
            handler,
            frames.join(", ")
        )
    }
}

impl Bound {
    /// The deepest chain, each function with its frame.
    pub fn chain_line(&self) -> String {
        let links: Vec<String> = self.chain.iter().map(|(n, f)| format!("{} {f}", short(n))).collect();
        format!("deepest chain: {}", links.join(" → "))
    }
}

/// A function's name without its generic arguments and path prefix beyond
/// the last two segments, for the one-line summary.
fn short(name: &str) -> String {
    let plain: String = {
        let mut depth = 0usize;
        let mut out = String::new();
        for c in name.chars() {
            match c {
                '<' => depth += 1,
                '>' => depth = depth.saturating_sub(1),
                _ if depth == 0 => out.push(c),
                _ => {}
            }
        }
        out
    };
    let parts: Vec<&str> = plain.split("::").filter(|p| !p.is_empty()).collect();
    let n = parts.len();
    parts[n.saturating_sub(2)..].join("::")
}

/// One function of the disassembly.
#[derive(Default)]
struct Func {
    name: String,
    frame: u64,
    calls: BTreeSet<u64>,
    indirect: bool,
}

/// The static stack bound of the image `elf`: `Ok(Err(cycle))` when
/// recursion leaves it without one; an error when the ELF or its
/// disassembly cannot be read.
pub fn bound(elf: &Path) -> Result<Result<Bound, String>, Failure> {
    let bad = |e: String| Failure::Failed(format!("stack bound of {}: {e}", elf.display()));
    let bytes = std::fs::read(elf).map_err(|e| bad(e.to_string()))?;
    let file = object::File::parse(&*bytes).map_err(|e| bad(e.to_string()))?;
    let out = Command::new(cross::OBJDUMP)
        .args(["-d", "-C", "--no-show-raw-insn"])
        .arg(elf)
        .output()
        .map_err(|e| bad(format!("{} did not run: {e}", cross::OBJDUMP)))?;
    if !out.status.success() {
        return Err(bad(format!("{} failed", cross::OBJDUMP)));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let (mut funcs, made) = parse(&text);
    // function starts: the disassembly's, and the symbol table's functions
    for s in file.symbols() {
        if s.kind() == SymbolKind::Text && s.address() & !1 != 0 {
            funcs.entry(s.address() & !1).or_default();
        }
    }
    let starts: BTreeSet<u64> = funcs.keys().copied().collect();
    let mut vectors = Vec::new();
    let mut taken: BTreeSet<u64> = BTreeSet::new();
    let note_word = |w: u64, taken: &mut BTreeSet<u64>| {
        if w & 1 == 1 && starts.contains(&(w & !1)) {
            taken.insert(w & !1);
        }
    };
    for section in file.sections() {
        let name = section.name().unwrap_or("");
        let Ok(data) = section.data() else { continue };
        let words = data
            .chunks_exact(4)
            .map(|c| u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
        if name == ".vector_table" {
            vectors = words.collect();
        } else if matches!(section.kind(), SectionKind::ReadOnlyData | SectionKind::Data) {
            words.for_each(|w| note_word(w, &mut taken));
        }
    }
    for &w in &made {
        note_word(w, &mut taken);
    }
    let reset = vectors
        .get(1)
        .map(|w| w & !1)
        .filter(|a| funcs.contains_key(a))
        .ok_or_else(|| bad("no reset handler in .vector_table".to_owned()))?;
    let handlers: BTreeSet<u64> = vectors
        .iter()
        .skip(2)
        .map(|w| w & !1)
        .filter(|a| *a != reset && funcs.contains_key(a))
        .collect();
    // an indirect call reaches any function whose address is held, but
    // for the reset and exception handlers, which the core calls
    let targets: Vec<u64> = taken
        .into_iter()
        .filter(|a| *a != reset && !handlers.contains(a))
        .collect();
    let mut solver = Solver {
        funcs: &funcs,
        targets: &targets,
        memo: BTreeMap::new(),
        path: Vec::new(),
    };
    let (root, indirect) = match solver.bound(reset) {
        Ok(b) => b,
        Err(cycle) => return Ok(Err(cycle)),
    };
    let chain = solver.chain(reset);
    let mut handler = None;
    for &h in &handlers {
        let (b, _) = match solver.bound(h) {
            Ok(b) => b,
            Err(cycle) => return Ok(Err(cycle)),
        };
        let b = b + EXCEPTION_FRAME;
        if handler.as_ref().is_none_or(|(_, best)| b > *best) {
            handler = Some((funcs.get(&h).map_or_else(String::new, |f| f.name.clone()), b));
        }
    }
    Ok(Ok(Bound {
        bytes: root + handler.as_ref().map_or(0, |(_, b)| *b),
        chain,
        handler,
        indirect,
    }))
}

/// The memoised depth-first bound over the call graph.
struct Solver<'a> {
    funcs: &'a BTreeMap<u64, Func>,
    targets: &'a [u64],
    /// (bound, through an indirect call, deepest callee)
    memo: BTreeMap<u64, (u64, bool, Option<u64>)>,
    /// The chain being explored: (function, reached by an indirect call).
    path: Vec<(u64, bool)>,
}

impl Solver<'_> {
    fn name(&self, a: u64) -> String {
        self.funcs.get(&a).map_or_else(|| format!("{a:#x}"), |f| f.name.clone())
    }

    /// (bytes, through an indirect call) below and including `a`'s frame.
    fn bound(&mut self, a: u64) -> Result<(u64, bool), String> {
        self.bound_via(a, false).map(|b| b.unwrap_or((0, false)))
    }

    /// [`bound`](Self::bound) of `a`, reached by an indirect call if `via`:
    /// `None` for a cycle through an indirect call (the address-taken set
    /// over-approximates: a table's index can equal a function's address,
    /// and recursion through function pointers is not in these images), an
    /// error for recursion by direct calls.
    fn bound_via(&mut self, a: u64, via: bool) -> Result<Option<(u64, bool)>, String> {
        if let Some(&(b, i, _)) = self.memo.get(&a) {
            return Ok(Some((b, i)));
        }
        if let Some(at) = self.path.iter().position(|&(p, _)| p == a) {
            if via || self.path[at + 1..].iter().any(|&(_, v)| v) {
                return Ok(None);
            }
            let cycle: Vec<String> = self.path[at..]
                .iter()
                .map(|&(p, _)| p)
                .chain([a])
                .map(|p| short(&self.name(p)))
                .collect();
            return Err(format!("recursion, no bound: {}", cycle.join(" → ")));
        }
        let Some(f) = self.funcs.get(&a) else {
            return Ok(Some((0, false)));
        };
        self.path.push((a, via));
        let mut best: (u64, bool, Option<u64>) = (0, false, None);
        let direct = f.calls.iter().map(|&c| (c, false));
        let indirect = self.targets.iter().filter(|_| f.indirect).map(|&c| (c, true));
        let callees: Vec<(u64, bool)> = direct.chain(indirect).collect();
        for (c, via) in callees {
            let Some((b, i)) = self.bound_via(c, via)? else {
                continue;
            };
            if b > best.0 || best.2.is_none() {
                best = (b, i || via, Some(c));
            }
        }
        self.path.pop();
        let total = f.frame + best.0;
        self.memo.insert(a, (total, best.1, best.2));
        Ok(Some((total, best.1)))
    }

    /// The deepest chain from `a` (after [`bound`](Self::bound) of it).
    fn chain(&self, a: u64) -> Vec<(String, u64)> {
        let mut out = Vec::new();
        let mut at = Some(a);
        while let Some(x) = at {
            if out.len() > self.funcs.len() {
                break;
            }
            out.push((self.name(x), self.funcs.get(&x).map_or(0, |f| f.frame)));
            at = self.memo.get(&x).and_then(|m| m.2);
        }
        out
    }
}

/// The functions of an `objdump -d -C --no-show-raw-insn` listing (by
/// start address) and the values its `movw`/`movt` pairs make.
fn parse(text: &str) -> (BTreeMap<u64, Func>, Vec<u64>) {
    let mut funcs: BTreeMap<u64, Func> = BTreeMap::new();
    let mut made = Vec::new();
    // (start, calls as raw targets) of the function being read
    let mut current: Option<u64> = None;
    let mut branches: Vec<(u64, u64)> = Vec::new();
    let mut regs: BTreeMap<String, u64> = BTreeMap::new();
    for line in text.lines() {
        if let Some((addr, name)) = header(line) {
            current = Some(addr);
            regs.clear();
            funcs.insert(
                addr,
                Func {
                    name: name.to_owned(),
                    ..Func::default()
                },
            );
            continue;
        }
        let (Some(start), Some((_, mnemonic, ops))) = (current, instruction(line)) else {
            continue;
        };
        let Some(f) = funcs.get_mut(&start) else { continue };
        f.frame += frame_bytes(mnemonic, ops, &regs);
        match mnemonic {
            "movw" | "movt" => {
                if let Some((reg, imm)) = reg_imm(ops) {
                    let v = if mnemonic == "movw" {
                        imm
                    } else {
                        (regs.get(reg).copied().unwrap_or(0) & 0xffff) | (imm << 16)
                    };
                    regs.insert(reg.to_owned(), v);
                    if mnemonic == "movt" {
                        made.push(v);
                    }
                }
            }
            "blx" | "bx" if !ops.contains('<') => {
                // a register a movw/movt pair loaded (a linker thunk) is a
                // known target; lr is a return; any other is indirect
                match regs.get(ops.trim()) {
                    Some(&v) if v & 1 == 1 => branches.push((start, v & !1)),
                    _ if ops.trim() == "lr" => {}
                    _ => f.indirect = true,
                }
            }
            _ if is_branch(mnemonic) => {
                if let Some(t) = target(ops) {
                    branches.push((start, t));
                }
            }
            // a load or move into pc, but for a return (`ldr pc, [sp], #4`)
            _ if (mnemonic.starts_with("ldr") || mnemonic.starts_with("mov"))
                && ops.split(',').next().is_some_and(|d| d.trim() == "pc")
                && !ops.contains("[sp]") =>
            {
                f.indirect = true;
            }
            _ => {}
        }
    }
    // a branch to another function's start is a call (or a tail call); one
    // into the middle of a function is padding after a function's last
    // instruction, decoded as if it were code
    for (from, to) in branches {
        if to != from
            && funcs.contains_key(&to)
            && let Some(f) = funcs.get_mut(&from)
        {
            f.calls.insert(to);
        }
    }
    (funcs, made)
}

/// `6000b328 <name>:` → (address, name).
fn header(line: &str) -> Option<(u64, &str)> {
    let (addr, rest) = line.split_once(" <")?;
    let name = rest.strip_suffix(">:")?;
    Some((u64::from_str_radix(addr.trim(), 16).ok()?, name))
}

/// `60007828:\tpush\t{r4, lr}` → (address, mnemonic, operands).
fn instruction(line: &str) -> Option<(u64, &str, &str)> {
    let (addr, insn) = line.split_once(":\t")?;
    let addr = u64::from_str_radix(addr.trim(), 16).ok()?;
    let insn = insn.split('@').next().unwrap_or(insn).trim_end();
    let (mnemonic, ops) = insn.split_once('\t').unwrap_or((insn, ""));
    Some((addr, mnemonic.trim(), ops.trim()))
}

/// Whether `m` is a branch with an immediate target (`b`, `bl`, `beq.w`…).
fn is_branch(m: &str) -> bool {
    const CONDS: [&str; 16] = [
        "eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le",
    ];
    let m = m.strip_suffix(".w").or_else(|| m.strip_suffix(".n")).unwrap_or(m);
    match m.strip_prefix('b') {
        Some("" | "l" | "lx") => true,
        Some(c) => CONDS.contains(&c),
        None => false,
    }
}

/// The address a branch's operands name (`6000b328 <name>`).
fn target(ops: &str) -> Option<u64> {
    let hex = ops.split_whitespace().next()?;
    u64::from_str_radix(hex, 16).ok()
}

/// `r3, #1234` → ("r3", 1234).
fn reg_imm(ops: &str) -> Option<(&str, u64)> {
    let (reg, imm) = ops.split_once(", #")?;
    Some((reg.trim(), imm.trim().parse().ok()?))
}

/// Stack bytes one instruction of a prologue reserves: pushes, `sub sp`
/// (by an immediate or by a register a `movw`/`movt` set) and pre-indexed
/// stores through sp with writeback.
fn frame_bytes(mnemonic: &str, ops: &str, regs: &BTreeMap<String, u64>) -> u64 {
    let list = |ops: &str, each: u64| -> u64 {
        let Some(inner) = ops.split_once('{').and_then(|(_, r)| r.split_once('}')).map(|(l, _)| l) else {
            return 0;
        };
        inner
            .split(',')
            .map(|item| match item.trim().split_once('-') {
                Some((a, b)) => {
                    let n = |r: &str| {
                        r.trim_start_matches(|c: char| c.is_ascii_alphabetic())
                            .parse::<u64>()
                            .ok()
                    };
                    match (n(a), n(b)) {
                        (Some(a), Some(b)) if b >= a => (b - a + 1) * each,
                        _ => each,
                    }
                }
                None => each,
            })
            .sum()
    };
    let m = mnemonic.strip_suffix(".w").unwrap_or(mnemonic);
    match m {
        "push" => list(ops, 4),
        "stmdb" if ops.starts_with("sp!") => list(ops, 4),
        "vpush" | "vpush.64" | "vpush.32" => {
            let each = if ops.contains("{d") { 8 } else { 4 };
            list(ops, each)
        }
        "vstmdb" if ops.starts_with("sp!") => {
            let each = if ops.contains("{d") { 8 } else { 4 };
            list(ops, each)
        }
        "sub" | "subw" => {
            let rest = ops
                .strip_prefix("sp, sp, ")
                .or_else(|| ops.strip_prefix("sp, "))
                .unwrap_or("");
            if let Some(imm) = rest.strip_prefix('#') {
                imm.split_whitespace().next().and_then(|n| n.parse().ok()).unwrap_or(0)
            } else if rest.is_empty() {
                0
            } else {
                regs.get(rest.trim()).copied().unwrap_or(0)
            }
        }
        _ => match ops.split_once("[sp, #-").and_then(|(_, r)| r.strip_suffix("]!")) {
            Some(n) => n.parse().unwrap_or(0),
            None => 0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LISTING: &str = "\
00000100 <main>:
     100:\tpush\t{r4, r5, r6, r7, lr}
     102:\tsub.w\tsp, sp, #4096\t@ 0x1000
     106:\tbl\t200 <leaf>
     10a:\tb.w\t300 <tail>
     10e:\tbeq.n\t102 <main+0x2>
00000200 <leaf>:
     200:\tvpush\t{d8-d15}
     204:\tsub\tsp, #8
     206:\tbx\tlr
00000300 <tail>:
     300:\tpush.w\t{r4, r5, r6, r7, r8, r9, r10, r11}
     304:\tmovw\tr12, #20000\t@ 0x4e20
     308:\tsub.w\tsp, sp, r12
     30c:\tblx\tr3
";

    #[test]
    fn frames_and_calls_are_read_from_the_listing() {
        let (funcs, _) = parse(LISTING);
        let f = |a: u64| funcs.get(&a).map(|f| (f.frame, f.calls.clone(), f.indirect));
        // 5 registers and 4096; a call, a tail call, a branch inside
        assert_eq!(f(0x100), Some((20 + 4096, BTreeSet::from([0x200, 0x300]), false)));
        // eight d registers and 8
        assert_eq!(f(0x200), Some((64 + 8, BTreeSet::new(), false)));
        // eight registers and a register-sized frame; an indirect call
        assert_eq!(f(0x300), Some((32 + 20000, BTreeSet::new(), true)));
    }

    #[test]
    fn the_bound_follows_the_deepest_chain_and_indirect_targets() {
        let (funcs, _) = parse(LISTING);
        let targets = [0x200];
        let mut s = Solver {
            funcs: &funcs,
            targets: &targets,
            memo: BTreeMap::new(),
            path: Vec::new(),
        };
        // main → tail → (indirect) leaf
        assert_eq!(s.bound(0x100), Ok((4116 + 20032 + 72, true)));
        let names: Vec<String> = s.chain(0x100).into_iter().map(|(n, _)| n).collect();
        assert_eq!(names, ["main", "tail", "leaf"]);
    }

    #[test]
    fn recursion_is_reported_with_its_cycle() {
        let listing = "\
00000100 <a>:
     100:\tpush\t{r7, lr}
     102:\tbl\t200 <b>
00000200 <b>:
     200:\tpush\t{r7, lr}
     202:\tbl\t100 <a>
";
        let (funcs, _) = parse(listing);
        let mut s = Solver {
            funcs: &funcs,
            targets: &[],
            memo: BTreeMap::new(),
            path: Vec::new(),
        };
        assert_eq!(s.bound(0x100), Err("recursion, no bound: a → b → a".to_owned()));
    }
}
