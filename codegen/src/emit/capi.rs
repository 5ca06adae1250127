//! The C interface of one spec: `capi.rs` in its module (the `extern "C"`
//! functions, behind the `capi` feature of `generated-solver`) and the
//! header that declares them, `generated-solver/include/<name>.h`. What
//! every spec shares (settings, figures, return codes) is hand-written:
//! `generated-solver/src/capi.rs` and `generated-solver/include/socp.h`.
//!
//! Every symbol starts with the spec's name: `<name>_solve`,
//! `<name>_default_params`, `<name>_var_<variable>`, `<name>_out_<output>`,
//! so that no two specs, and no variable and function, share a name.

use std::fmt::Write as _;

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::expr::idx;
use crate::params::ParamDecl;
use crate::template::{ProblemTemplate, Scalar};

/// C keywords that are not Rust's, which a parameter may be named: the
/// header's struct field takes a trailing underscore (the layout is the
/// same).
const C_KEYWORDS: &[&str] = &[
    "auto", "case", "char", "default", "double", "float", "goto", "inline", "int", "long", "register", "restrict",
    "short", "signed", "sizeof", "switch", "typedef", "union", "unsigned", "void", "volatile", "bool", "_Bool",
];

fn c_field(name: &str) -> String {
    if C_KEYWORDS.contains(&name) {
        format!("{name}_")
    } else {
        name.to_owned()
    }
}

/// A C comment of `text`, indented by `indent`: `/** … */`, with any `*/`
/// in the text broken up.
fn c_doc(out: &mut String, indent: &str, text: &str) {
    let text = text.replace("*/", "* /");
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() <= 1 {
        let _ = writeln!(out, "{indent}/** {} */", lines.first().copied().unwrap_or(""));
        return;
    }
    let _ = writeln!(out, "{indent}/**");
    for l in lines {
        if l.is_empty() {
            let _ = writeln!(out, "{indent} *");
        } else {
            let _ = writeln!(out, "{indent} * {l}");
        }
    }
    let _ = writeln!(out, "{indent} */");
}

fn with_unit(doc: &Option<String>, fallback: String, unit: &Option<String>) -> String {
    let mut text = doc.clone().unwrap_or(fallback);
    if let Some(u) = unit {
        text.push_str(&format!(" [{u}]"));
    }
    text
}

/// A parameter's array dimensions, outermost first, as `Params` stores it:
/// none for a scalar, `[dim]` for a vector, `[stages]` or `[stages, dim]`
/// for one value per stage.
fn param_shape(d: &ParamDecl) -> Vec<usize> {
    let scalar = d.dim == 1 && !d.is_vector;
    match (d.stages, scalar) {
        (Some(s), true) => vec![s.len()],
        (Some(s), false) => vec![s.len(), d.dim],
        (None, true) => Vec::new(),
        (None, false) => vec![d.dim],
    }
}

/// A parameter's allowed range, in ASCII: `a to b`, `>= a` or `<= b`.
fn allowed_range(d: &ParamDecl) -> Option<String> {
    match (d.min, d.max) {
        (Some(a), Some(b)) => Some(format!("{a} to {b}")),
        (Some(a), None) => Some(format!(">= {a}")),
        (None, Some(b)) => Some(format!("<= {b}")),
        (None, None) => None,
    }
}

/// The Rust type of a value of `len` components: `R` or `[R; len]`.
fn value_type(len: usize) -> TokenStream {
    if len == 1 {
        quote!(R)
    } else {
        let d = idx(len);
        quote!([R; #d])
    }
}

/// One accessor of the C interface: `sym` reads the solver's `name`, by
/// stage when `staged`.
fn accessor(sym: &str, name: &str, len: usize, staged: bool, doc: &str) -> TokenStream {
    let (sym, name, ty) = (format_ident!("{sym}"), format_ident!("{name}"), value_type(len));
    if staged {
        quote! {
            #[doc = #doc]
            #[unsafe(no_mangle)]
            pub extern "C" fn #sym(k: usize, out: Option<&mut #ty>) -> i32 {
                capi::write(out, || SOLVER.with(|s| s.#name(k)))
            }
        }
    } else {
        quote! {
            #[doc = #doc]
            #[unsafe(no_mangle)]
            pub extern "C" fn #sym(out: Option<&mut #ty>) -> i32 {
                capi::write(out, || SOLVER.with(|s| Some(s.#name())))
            }
        }
    }
}

/// `capi.rs` of the spec's module.
pub fn rust(t: &ProblemTemplate) -> TokenStream {
    let p = &t.name;
    let f = |suffix: &str| format_ident!("{p}_{suffix}");
    let (default_params, default_settings, solve) = (f("default_params"), f("default_settings"), f("solve"));
    let (primal, slacks, duals) = (f("primal"), f("slacks"), f("duals"));
    let mut accessors = TokenStream::new();
    for v in &t.vars {
        let doc = format!(
            " `{}` at stage `k` ({}) of the last solve into `out`: `OK`, or `OUT_OF_RANGE` outside its stages.",
            v.name, v.stages
        );
        accessors.extend(accessor(&format!("{p}_var_{}", v.name), &v.name, v.dim, true, &doc));
    }
    for o in &t.outputs {
        let doc = match o.stages {
            Some(s) => format!(
                " Output `{}` at stage `k` ({s}) of the last solve into `out`: `OK`, or `OUT_OF_RANGE` outside its stages.",
                o.name
            ),
            None => format!(" Output `{}` of the last solve into `out`.", o.name),
        };
        let sym = format!("{p}_out_{}", o.name);
        accessors.extend(accessor(&sym, &o.name, o.exprs.len(), o.stages.is_some(), &doc));
    }
    let head = format!(
        " The C interface of `{p}`, declared by `generated-solver/include/{p}.h`: one\n solver, a static in `.bss`, reached by the functions below (see `crate::capi`).\n\n `unsafe_code` is allowed for `#[unsafe(no_mangle)]` alone, which asks that no\n other symbol has the name: every name here starts with the spec's, which no\n other module's does. C's pointers arrive as `Option<&T>` / `Option<&mut T>`\n (NULL is `None`): references C's caller promises valid, aligned and not\n aliased for the call, as the header says."
    );
    let lines = head.lines().map(str::to_owned);
    quote! {
        #(#![doc = #lines])*
        #![allow(unsafe_code)]

        use super::{Params, Solver, R, N, M, SETTINGS};
        use crate::capi::{self, CInfo, CSettings, Slot};

        /// The spec's one solver.
        static SOLVER: Slot<Solver> = Slot::new(Solver::new());

        /// The spec's default parameter values into `out`.
        #[unsafe(no_mangle)]
        pub extern "C" fn #default_params(out: Option<&mut Params>) -> i32 {
            capi::put(out, Params::DEFAULT)
        }

        /// The spec's default settings (its `[options]` over the runtime's) into `out`.
        #[unsafe(no_mangle)]
        pub extern "C" fn #default_settings(out: Option<&mut CSettings>) -> i32 {
            capi::put(out, CSettings::from_settings(&SETTINGS))
        }

        /// Solves for `params` with `settings` (NULL: the spec's defaults);
        /// the status code, also in `info` unless that is NULL; `BUSY` while
        /// another call is inside the solver, `NULL_ARGUMENT` without params.
        #[unsafe(no_mangle)]
        pub extern "C" fn #solve(params: Option<&Params>, settings: Option<&CSettings>, info: Option<&mut CInfo>) -> i32 {
            capi::solve(params, settings, info, &SETTINGS, |p, s| SOLVER.with(|v| v.solve(p, s)))
        }

        /// The primal solution x of the last solve into `out` (`N` values).
        #[unsafe(no_mangle)]
        pub extern "C" fn #primal(out: Option<&mut [R; N]>) -> i32 {
            capi::copy(out, |out| SOLVER.with(|s| *out = *s.primal()))
        }

        /// The slacks s of the last solve into `out` (`M` values).
        #[unsafe(no_mangle)]
        pub extern "C" fn #slacks(out: Option<&mut [R; M]>) -> i32 {
            capi::copy(out, |out| SOLVER.with(|s| *out = *s.slacks()))
        }

        /// The duals z of the last solve into `out` (`M` values).
        #[unsafe(no_mangle)]
        pub extern "C" fn #duals(out: Option<&mut [R; M]>) -> i32 {
            capi::copy(out, |out| SOLVER.with(|s| *out = *s.duals()))
        }

        #accessors
    }
}

/// `generated-solver/include/<name>.h`; `header` is the generated files'
/// first comment, `n` and `m` the problem's size.
pub fn header(t: &ProblemTemplate, generated_by: &str, n: usize, m: usize) -> String {
    let p = &t.name;
    let up = p.to_uppercase();
    let r = match t.options.scalar {
        Scalar::F64 => "double",
        Scalar::F32 => "float",
    };
    let mut h = String::new();
    let _ = writeln!(h, "/* {generated_by} */");
    let _ = writeln!(h);
    let mut top = String::new();
    if let Some(d) = &t.doc {
        top.push_str(d);
        top.push_str("\n\n");
    }
    top.push_str(&format!(
        "The C interface of the `{p}` solver, generated from `spec/{p}.toml`:\n{n} variables, {m} constraint rows, scalars in {r}.\n\nLink with `libsocp_capi.a` (`cargo xtask capi` builds it into\n`target/capi/release/` and checks this interface against the Rust one).\nOne solver per spec, a static in `.bss`: no allocation, no I/O; a call\nmade while another is inside it returns SOCP_BUSY. A pointer argument is NULL (refused with\nSOCP_NULL_ARGUMENT) or points to storage of its declared type, valid for\nthe call. Return codes, `socp_settings` and `socp_info`: `socp.h`."
    ));
    c_doc(&mut h, "", &top);
    let _ = writeln!(h, "#ifndef {up}_H");
    let _ = writeln!(h, "#define {up}_H");
    let _ = writeln!(h);
    let _ = writeln!(h, "#include <stddef.h>");
    let _ = writeln!(h, "#include <stdint.h>");
    let _ = writeln!(h, "#include \"socp.h\"");
    let _ = writeln!(h);
    let _ = writeln!(h, "#ifdef __cplusplus");
    let _ = writeln!(h, "extern \"C\" {{");
    let _ = writeln!(h, "#endif");
    let _ = writeln!(h);
    let _ = writeln!(h, "/** Variables (the length of `{p}_primal`'s array). */");
    let _ = writeln!(h, "#define {up}_N {n}");
    let _ = writeln!(
        h,
        "/** Constraint rows (the length of `{p}_slacks`' and `{p}_duals`' arrays). */"
    );
    let _ = writeln!(h, "#define {up}_M {m}");
    for v in &t.vars {
        let vu = v.name.to_uppercase();
        let _ = writeln!(h, "/** Stages of `{}`: {}. */", v.name, v.stages);
        let _ = writeln!(h, "#define {up}_VAR_{vu}_FIRST {}", v.stages.first);
        let _ = writeln!(h, "#define {up}_VAR_{vu}_LAST {}", v.stages.last);
    }
    let _ = writeln!(h);
    let _ = writeln!(
        h,
        "/** The spec's parameters, in declaration order (Rust's `{p}::Params`, `#[repr(C)]`). */"
    );
    let _ = writeln!(h, "typedef struct {{");
    for d in &t.params {
        let mut text = with_unit(&d.doc, format!("Parameter `{}`.", d.name), &d.unit);
        if let Some(s) = d.stages {
            text.push_str(&format!("\nOne value per stage {s}: index k - {}.", s.first));
        }
        if let Some(range) = allowed_range(d) {
            text.push_str(&format!("\nAllowed range: {range}."));
        }
        c_doc(&mut h, "    ", &text);
        let dims: String = param_shape(d).iter().map(|n| format!("[{n}]")).collect();
        let _ = writeln!(h, "    {r} {}{dims};", c_field(&d.name));
    }
    let _ = writeln!(h, "}} {p}_params;");
    let _ = writeln!(h);
    let _ = writeln!(h, "/** The spec's default parameter values into `out`. */");
    let _ = writeln!(h, "int32_t {p}_default_params({p}_params *out);");
    let _ = writeln!(
        h,
        "/** The spec's default settings (its `[options]` over the runtime's) into `out`. */"
    );
    let _ = writeln!(h, "int32_t {p}_default_settings(socp_settings *out);");
    let _ = writeln!(
        h,
        "/**\n * Solves for `params` with `settings` (NULL: the spec's defaults). Returns\n * the socp_status (SOCP_SOLVED, ...), also written to `info` unless that is\n * NULL; SOCP_INVALID_PARAMETERS for a NaN, infinite or out-of-range\n * parameter; SOCP_BUSY or SOCP_NULL_ARGUMENT (params NULL) without solving.\n */"
    );
    let _ = writeln!(
        h,
        "int32_t {p}_solve(const {p}_params *params, const socp_settings *settings, socp_info *info);"
    );
    let _ = writeln!(h, "/** The primal solution x of the last solve, in column order. */");
    let _ = writeln!(h, "int32_t {p}_primal({r} out[{up}_N]);");
    let _ = writeln!(h, "/** The slacks s of the last solve, in row order. */");
    let _ = writeln!(h, "int32_t {p}_slacks({r} out[{up}_M]);");
    let _ = writeln!(h, "/** The duals z of the last solve, in row order. */");
    let _ = writeln!(h, "int32_t {p}_duals({r} out[{up}_M]);");
    let _ = writeln!(h);
    for v in &t.vars {
        let text = with_unit(&v.doc, format!("Variable `{}`", v.name), &v.unit);
        c_doc(
            &mut h,
            "",
            &format!(
                "{text} at stage k ({}) of the last solve into `out`\n({} value{}); SOCP_OUT_OF_RANGE outside its stages.",
                v.stages,
                v.dim,
                if v.dim == 1 { "" } else { "s" }
            ),
        );
        let out = if v.dim == 1 {
            format!("{r} *out")
        } else {
            format!("{r} out[{}]", v.dim)
        };
        let _ = writeln!(h, "int32_t {p}_var_{}(size_t k, {out});", v.name);
    }
    for o in &t.outputs {
        let text = with_unit(&o.doc, format!("Output `{}`", o.name), &o.unit);
        let len = o.exprs.len();
        let out = if len == 1 {
            format!("{r} *out")
        } else {
            format!("{r} out[{len}]")
        };
        match o.stages {
            Some(s) => {
                c_doc(
                    &mut h,
                    "",
                    &format!("{text} at stage k ({s}) of the last solve; SOCP_OUT_OF_RANGE outside them."),
                );
                let _ = writeln!(h, "int32_t {p}_out_{}(size_t k, {out});", o.name);
            }
            None => {
                c_doc(&mut h, "", &format!("{text} of the last solve."));
                let _ = writeln!(h, "int32_t {p}_out_{}({out});", o.name);
            }
        }
    }
    let _ = writeln!(h);
    let _ = writeln!(h, "#ifdef __cplusplus");
    let _ = writeln!(h, "}}");
    let _ = writeln!(h, "#endif");
    let _ = writeln!(h);
    let _ = writeln!(h, "#endif /* {up}_H */");
    h
}

/// A Python docstring's text: `\` and `"""` escaped.
fn py_text(text: &str) -> String {
    text.replace('\\', "\\\\").replace("\"\"\"", "\\\"\\\"\\\"")
}

/// `generated-solver/python/<name>.py`: the spec from Python through
/// ctypes and the shared library `libsocp_capi.so`, as CVXPYgen wraps its
/// generated C code. `generated_by` is the generated files' first comment.
pub fn python(t: &ProblemTemplate, generated_by: &str, n: usize, m: usize) -> String {
    let p = &t.name;
    let (r, r_name) = match t.options.scalar {
        Scalar::F64 => ("ctypes.c_double", "double"),
        Scalar::F32 => ("ctypes.c_float", "float"),
    };
    let mut h = String::new();
    let mut top = format!("{generated_by}\n\n");
    if let Some(d) = &t.doc {
        top.push_str(d);
        top.push_str("\n\n");
    }
    top.push_str(&format!(
        "The `{p}` solver from Python: ctypes over the C interface (`{p}.h`) in\n\
         `libsocp_capi.so`, which `cargo xtask capi` builds ({n} variables, {m}\n\
         constraint rows, scalars in {r_name}). Only the standard library.\n\n\
         \x20   import {p}\n\
         \x20   p = {p}.default_params()\n\
         \x20   info = {p}.solve(p)   # a socp.Info; info.status_name == \"Solved\"\n\
         \x20   x = {p}.primal()\n\n\
         A call the C interface refuses raises (`IndexError` for a stage out of\n\
         range, `socp.SolverError` while another call is inside the solver); an\n\
         invalid parameter is a status (`InvalidParameters`), not an exception,\n\
         as in C and Rust."
    ));
    let _ = writeln!(h, "\"\"\"{}\n\"\"\"", py_text(&top));
    let _ = writeln!(h);
    let _ = writeln!(h, "import ctypes");
    let _ = writeln!(h);
    let _ = writeln!(h, "import socp");
    let _ = writeln!(h);
    let _ = writeln!(h, "#: The scalar of parameters and solutions.");
    let _ = writeln!(h, "R = {r}");
    let _ = writeln!(h, "#: Variables (the length of `primal()`).");
    let _ = writeln!(h, "N = {n}");
    let _ = writeln!(h, "#: Constraint rows (the length of `slacks()` and `duals()`).");
    let _ = writeln!(h, "M = {m}");
    let _ = writeln!(h, "#: Each variable's stages, (first, last).");
    let _ = writeln!(h, "STAGES = {{");
    for v in &t.vars {
        let _ = writeln!(h, "    \"{}\": ({}, {}),", v.name, v.stages.first, v.stages.last);
    }
    let _ = writeln!(h, "}}");
    let _ = writeln!(h);
    let _ = writeln!(h);
    let _ = writeln!(h, "class Params(ctypes.Structure):");
    let mut doc = format!("The spec's parameters, in declaration order (C's `{p}_params`).\n");
    for d in &t.params {
        let mut text = with_unit(&d.doc, format!("parameter `{}`", d.name), &d.unit);
        if let Some(s) = d.stages {
            text.push_str(&format!("; one value per stage {s} (index k - {})", s.first));
        }
        if let Some(range) = allowed_range(d) {
            text.push_str(&format!("; allowed range {range}"));
        }
        doc.push_str(&format!("\n{}: {text}.", d.name));
    }
    let _ = writeln!(
        h,
        "    \"\"\"{}\n    \"\"\"",
        py_text(&doc).replace('\n', "\n    ").replace("\n    \n", "\n\n")
    );
    let _ = writeln!(h);
    let _ = writeln!(h, "    _fields_ = [");
    for d in &t.params {
        // ctypes nests arrays innermost first: (R * dim) * stages
        let ty = param_shape(d).iter().rev().fold("R".to_owned(), |ty, n| {
            let inner = if ty.contains('*') { format!("({ty})") } else { ty };
            format!("{inner} * {n}")
        });
        let _ = writeln!(h, "        (\"{}\", {ty}),", d.name);
    }
    let _ = writeln!(h, "    ]");
    let _ = writeln!(h);
    let _ = writeln!(h);
    let _ = writeln!(h, "_lib = socp.load()");
    let _ = writeln!(h, "_P = ctypes.POINTER");
    let mut declare = |f: &str, args: &str| {
        let _ = writeln!(h, "socp.declare(_lib.{p}_{f}, {args})");
    };
    declare("default_params", "_P(Params)");
    declare("default_settings", "_P(socp.Settings)");
    declare("solve", "_P(Params), _P(socp.Settings), _P(socp.Info)");
    for f in ["primal", "slacks", "duals"] {
        declare(f, "_P(R)");
    }
    for v in &t.vars {
        declare(&format!("var_{}", v.name), "ctypes.c_size_t, _P(R)");
    }
    for o in &t.outputs {
        let args = if o.stages.is_some() {
            "ctypes.c_size_t, _P(R)"
        } else {
            "_P(R)"
        };
        declare(&format!("out_{}", o.name), args);
    }
    let _ = write!(
        h,
        r#"

def default_params():
    """The spec's default parameter values."""
    return socp.defaults(_lib.{p}_default_params, Params)


def default_settings():
    """The spec's default settings (its `[options]` over the runtime's)."""
    return socp.defaults(_lib.{p}_default_settings, socp.Settings)


def solve(params=None, settings=None):
    """Solves for `params` (None: the defaults) with `settings` (None: the
    spec's); the figures of the solve, a `socp.Info`."""
    return socp.solve(_lib.{p}_solve, default_params() if params is None else params, settings)


def primal():
    """The primal solution x of the last solve, in column order."""
    return list(socp.values(_lib.{p}_primal, R, N))


def slacks():
    """The slacks s of the last solve, in row order."""
    return list(socp.values(_lib.{p}_slacks, R, M))


def duals():
    """The duals z of the last solve, in row order."""
    return list(socp.values(_lib.{p}_duals, R, M))
"#
    );
    // one accessor: `def name(k)` (staged) or `def name()`, a float or a tuple
    let mut accessor = |name: &str, len: usize, staged: bool, doc: &str| {
        let (arg, call) = if staged { ("k", "k") } else { ("", "") };
        let _ = write!(
            h,
            "\n\ndef {name}({arg}):\n    \"\"\"{doc}\"\"\"\n    return socp.value(socp.values(_lib.{p}_{name}, R, {len}{sep}{call}))\n",
            doc = py_text(doc),
            sep = if staged { ", " } else { "" },
        );
    };
    for v in &t.vars {
        let text = with_unit(&v.doc, format!("Variable `{}`", v.name), &v.unit);
        let shape = if v.dim == 1 {
            String::new()
        } else {
            format!(", a tuple of {}", v.dim)
        };
        let doc = format!(
            "{text} at stage `k` ({}) of the last solve{shape}; IndexError\n    outside its stages.",
            v.stages
        );
        accessor(&format!("var_{}", v.name), v.dim, true, &doc);
    }
    for o in &t.outputs {
        let text = with_unit(&o.doc, format!("Output `{}`", o.name), &o.unit);
        let doc = match o.stages {
            Some(s) => format!("{text} at stage `k` ({s}) of the last solve; IndexError outside them."),
            None => format!("{text} of the last solve."),
        };
        accessor(&format!("out_{}", o.name), o.exprs.len(), o.stages.is_some(), &doc);
    }
    h
}

#[cfg(test)]
mod tests {
    use crate::emit::generate;
    use crate::spec;

    fn tiny() -> String {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../spec/tiny_n3.toml");
        std::fs::read_to_string(path).unwrap_or_default()
    }

    /// (header, capi.rs) generated from `text`.
    fn both(text: &str) -> (String, String) {
        let t = spec::from_text("tiny_n3.toml", text).unwrap_or_else(|d| panic!("{d}"));
        let g = generate(&t, "test").unwrap_or_else(|d| panic!("{d}"));
        let rust = g.files.iter().find(|f| f.name == "capi.rs").map(|f| f.text.clone());
        (g.c_header, rust.unwrap_or_default())
    }

    #[test]
    fn every_variable_and_output_has_a_declaration_and_a_definition() {
        let (h, rs) = both(&tiny());
        for (decl, def) in [
            (
                "int32_t tiny_n3_var_u(size_t k, double out[2]);",
                "pub extern \"C\" fn tiny_n3_var_u(",
            ),
            (
                "int32_t tiny_n3_var_s(size_t k, double *out);",
                "pub extern \"C\" fn tiny_n3_var_s(",
            ),
            (
                "int32_t tiny_n3_out_effort(double *out);",
                "pub extern \"C\" fn tiny_n3_out_effort(",
            ),
            (
                "int32_t tiny_n3_out_speed(size_t k, double *out);",
                "pub extern \"C\" fn tiny_n3_out_speed(",
            ),
            (
                "int32_t tiny_n3_solve(const tiny_n3_params *params, const socp_settings *settings, socp_info *info);",
                "pub extern \"C\" fn tiny_n3_solve(",
            ),
        ] {
            assert!(h.contains(decl), "the header lacks `{decl}`");
            assert!(rs.contains(def), "capi.rs lacks `{def}`");
        }
        // the struct's fields in declaration order, shaped as Rust's
        let fields: Vec<&str> = h
            .lines()
            .skip_while(|l| !l.starts_with("typedef struct"))
            .filter(|l| l.starts_with("    double "))
            .collect();
        assert_eq!(
            fields,
            [
                "    double dt;",
                "    double g;",
                "    double umax;",
                "    double w;",
                "    double r0[2];",
                "    double v0[2];",
                "    double bias[3][2];"
            ]
        );
    }

    #[test]
    fn the_python_module_mirrors_the_c_struct_and_declares_every_function() {
        let t = spec::from_text("tiny_n3.toml", &tiny()).unwrap_or_else(|d| panic!("{d}"));
        let g = generate(&t, "test").unwrap_or_else(|d| panic!("{d}"));
        let fields = "        (\"dt\", R),\n        (\"g\", R),\n        (\"umax\", R),\n        (\"w\", R),\n        (\"r0\", R * 2),\n        (\"v0\", R * 2),\n        (\"bias\", (R * 2) * 3),\n";
        assert!(g.python.contains(fields), "{}", g.python);
        for f in [
            "def var_u(k):",
            "def var_s(k):",
            "def out_effort():",
            "def out_speed(k):",
            "def solve(params=None, settings=None):",
        ] {
            assert!(g.python.contains(f), "`{f}` missing");
        }
        for sym in ["tiny_n3_var_u", "tiny_n3_out_speed", "tiny_n3_solve", "tiny_n3_primal"] {
            assert!(
                g.python.contains(&format!("socp.declare(_lib.{sym}, ")),
                "{sym} has no argtypes"
            );
        }
    }

    #[test]
    fn a_parameter_named_as_a_c_keyword_gets_an_underscore_in_c_only() {
        let text = tiny().replace("[parameters]", "[parameters]\nint = { default = 1.0 }");
        let (h, _) = both(&text);
        assert!(h.contains("    double int_;"), "{h}");
    }

    #[test]
    fn an_f32_spec_speaks_float() {
        let text = tiny().replacen("[parameters]", "[options]\nscalar = \"f32\"\n\n[parameters]", 1);
        let (h, _) = both(&text);
        assert!(h.contains("int32_t tiny_n3_primal(float out[TINY_N3_N]);"), "{h}");
        assert!(h.contains("    float dt;"), "{h}");
    }
}
