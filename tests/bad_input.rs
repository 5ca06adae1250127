//! Bad input: every kind of mistake in a spec, a parameter value or a
//! parameter file gives a located message saying what to change, never a
//! panic. The rendered messages are kept as insta snapshots
//! (`tests/snapshots/bad_input__*.snap`); each case also checks the
//! `file:line:col` it points at.
//!
//! Most cases edit one line of a small, self-contained spec ([`HOP`]), so
//! their snapshots do not move when the shipped specs change; a few make the
//! same kind of edit to `spec/landing_n150.toml`.

use codegen::diag::SourceFile;
use codegen::params::ParamValues;
use codegen::spec::from_text;
use codegen::template::ProblemTemplate;

/// A small valid spec: a 2-D point mass hopping to the origin in 10 stages.
const HOP: &str = r#"[problem]
name = "hop"
stages = 10

[options]
strategy = "auto"

[parameters]
dt = { default = 0.1, min = 1e-3, max = 10.0, unit = "s" }
g = { default = 9.81 }
umax = { default = 20.0, min = 0.0 }
r0 = { default = [0.0, 10.0] }
w = { default = 1.0, stages = "0..N" }

[definitions]
acc = "[0, g]"

[variables]
r = { dim = 2, stages = "all" }
v = { dim = 2, stages = "all" }
u = { dim = 2, stages = "0..N" }
s = { stages = "0..N" }

[[dynamics]]
name = "position"
stages = "0..N"
expr = "r[k+1] == r[k] + dt * v[k]"

[[dynamics]]
name = "velocity"
stages = "0..N"
expr = "v[k+1] == v[k] + dt * (u[k] - acc)"

[[constraints]]
name = "start"
expr = "r[0] == r0"

[[constraints]]
name = "rest"
expr = "v[0] == [0, 0]"

[[constraints]]
name = "land"
expr = "r[N] == [0, 0]"

[[constraints]]
name = "thrust"
stages = "0..N"
expr = "norm(u[k]) <= s[k]"

[[constraints]]
name = "thrust_max"
stages = "0..N"
expr = "s[k] <= umax"

[[objective]]
name = "fuel"
stages = "0..N"
minimize = "dt * w[k] * s[k]"

[outputs]
final_speed = { expr = "norm(v[N])" }
"#;

const LANDING: &str = include_str!("../spec/landing_n150.toml");

/// `base` with the one occurrence of `from` replaced by `to`.
#[track_caller]
fn edit(base: &str, from: &str, to: &str) -> String {
    assert_eq!(base.matches(from).count(), 1, "`{from}` must occur exactly once");
    base.replacen(from, to, 1)
}

/// [`HOP`] with `from` replaced by `to`.
#[track_caller]
fn hop(from: &str, to: &str) -> String {
    edit(HOP, from, to)
}

/// The rendered error of compiling `text` as `bad.toml`.
#[track_caller]
fn compile_err(text: &str) -> String {
    match from_text("bad.toml", text) {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(d) => d.to_string(),
    }
}

/// `bad.toml:LINE:COL` of the first occurrence of `needle` in `text`, the
/// `nth` (0-based) occurrence when it repeats.
#[track_caller]
fn at_nth(file: &str, text: &str, needle: &str, nth: usize) -> String {
    let (i, _) = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"));
    let (line, col) = SourceFile::new(file, text).line_col(i);
    format!("{file}:{line}:{col}")
}

/// Asserts that the message `e` points at the first occurrence of `needle`.
#[track_caller]
fn assert_at(e: &str, text: &str, needle: &str) {
    assert_at_nth(e, text, needle, 0);
}

#[track_caller]
fn assert_at_nth(e: &str, text: &str, needle: &str, nth: usize) {
    let want = at_nth("bad.toml", text, needle, nth);
    assert!(
        e.contains(&format!("--> {want}\n")),
        "expected the message to point at {want}:\n{e}"
    );
}

#[track_caller]
fn assert_help(e: &str) {
    assert!(e.contains("= help: "), "the message says what to change:\n{e}");
}

/// Snapshots `value`, recording `description` (the edit that caused it).
macro_rules! snap {
    ($description:expr, $value:expr) => {
        insta::with_settings!({ description => $description, omit_expression => true }, {
            insta::assert_snapshot!($value);
        })
    };
}

/// A spec case: edit [`HOP`], check the error points at `needle` (in the
/// edited text) and snapshot it.
#[track_caller]
fn hop_case(from: &str, to: &str, needle: &str) -> String {
    let text = hop(from, to);
    let e = compile_err(&text);
    assert_at(&e, &text, needle);
    e
}

fn template(text: &str) -> ProblemTemplate {
    from_text("bad.toml", text).unwrap_or_else(|d| panic!("{d}"))
}

#[test]
fn the_base_specs_compile() {
    let t = template(HOP);
    assert_eq!(t.stages, 10);
    t.instantiate(&ParamValues::defaults(&t.params)).unwrap();
    template(LANDING);
}

// --- TOML and structure ---------------------------------------------------

#[test]
fn toml_syntax_error() {
    let text = hop(r#"name = "start""#, r#"name = "start"#);
    let e = compile_err(&text);
    assert_at(&e, &text, "\nexpr = \"r[0] == r0\"");
    snap!("unterminated string: name = \"start", e);
}

#[test]
fn toml_missing_equals() {
    let e = hop_case("g = { default", "g { default", "{ default = 9.81");
    snap!("g { default = 9.81 }", e);
}

#[test]
fn empty_file() {
    let e = compile_err("");
    assert!(e.contains("missing"), "{e}");
    assert!(e.contains("bad.toml:1:1"), "{e}");
    assert_help(&e);
    snap!("an empty file", e);
}

#[test]
fn unknown_top_level_key() {
    let e = hop_case("[parameters]", "[parameter]", "parameter]");
    assert!(e.contains("did you mean `parameters`"), "{e}");
    snap!("[parameters] spelled [parameter]", e);
}

#[test]
fn unknown_field() {
    let e = hop_case("minimize =", "minimise =", "minimise");
    assert!(e.contains("did you mean `minimize`"), "{e}");
    snap!("minimize spelled minimise", e);
}

#[test]
fn unknown_field_in_variable() {
    let e = hop_case(r#"s = { stages = "0..N" }"#, r#"s = { stage = "0..N" }"#, "stage =");
    snap!("variable with `stage` instead of `stages`", e);
}

#[test]
fn missing_required_field() {
    let e = hop_case("stages = 10\n", "", "[problem]");
    assert!(e.contains("missing field `stages`"), "{e}");
    assert_help(&e);
    snap!("[problem] without stages", e);
}

#[test]
fn missing_expr() {
    let text = hop("expr = \"v[0] == [0, 0]\"\n", "");
    let e = compile_err(&text);
    assert!(e.contains("missing field `expr`"), "{e}");
    assert_at_nth(&e, &text, "[[constraints]]", 1);
    snap!("constraint `rest` without expr", e);
}

#[test]
fn wrong_toml_type() {
    let e = hop_case("stages = 10", r#"stages = "10""#, r#""10""#);
    snap!("stages = \"10\" (a string)", e);
}

#[test]
fn table_instead_of_array_of_tables() {
    let text = hop("[[objective]]", "[objective]");
    let e = compile_err(&text);
    assert!(e.contains("double brackets"), "{e}");
    assert!(e.contains("bad.toml:"), "{e}");
    snap!("[objective] instead of [[objective]]", e);
}

#[test]
fn problem_stages_out_of_range() {
    let e = hop_case("stages = 10", "stages = 0", "0\n");
    snap!("stages = 0", e);
}

#[test]
fn unknown_option_value() {
    let e = hop_case(r#"strategy = "auto""#, r#"strategy = "fast""#, r#""fast""#);
    snap!("strategy = \"fast\"", e);
}

// --- names ----------------------------------------------------------------

#[test]
fn unknown_name_with_suggestion() {
    let e = hop_case("s[k] <= umax", "s[k] <= umx", "umx");
    assert!(e.contains("did you mean `umax`?"), "{e}");
    snap!("umax spelled umx", e);
}

#[test]
fn unknown_name_without_suggestion() {
    let e = hop_case("s[k] <= umax", "s[k] <= thrust_limit", "thrust_limit");
    assert_help(&e);
    snap!("s[k] <= thrust_limit (never declared)", e);
}

#[test]
fn unknown_name_in_landing() {
    let text = edit(LANDING, "a_hi = \"Tmax *", "a_hi = \"Tmx *");
    let e = compile_err(&text);
    assert_at(&e, &text, "Tmx");
    assert!(e.contains("did you mean `Tmax`?"), "{e}");
    snap!("landing_n150: Tmax spelled Tmx in a_hi", e);
}

#[test]
fn definition_used_before_it_is_defined() {
    let e = hop_case(r#"acc = "[0, g]""#, "acc = \"[0, g2]\"\ng2 = \"g\"", "g2]");
    assert!(e.contains("defined after"), "{e}");
    snap!("acc uses g2, defined on the next line", e);
}

#[test]
fn definition_refers_to_itself() {
    let e = hop_case(r#"acc = "[0, g]""#, r#"acc = "[0, g] + acc""#, "acc\"");
    assert!(e.contains("refers to itself"), "{e}");
    snap!("acc = \"[0, g] + acc\"", e);
}

#[test]
fn unknown_function() {
    let e = hop_case("norm(u[k]) <= s[k]", "nrom(u[k]) <= s[k]", "nrom");
    assert!(e.contains("did you mean `norm`?"), "{e}");
    snap!("norm spelled nrom", e);
}

#[test]
fn function_without_call() {
    let e = hop_case("s[k] <= umax", "s[k] <= umax * exp", "exp\"");
    assert!(e.contains("function"), "{e}");
    snap!("s[k] <= umax * exp", e);
}

#[test]
fn wrong_number_of_arguments() {
    let e = hop_case("s[k] <= umax", "s[k] <= umax * exp(dt, 2)", "exp(dt");
    snap!("exp(dt, 2)", e);
}

#[test]
fn variable_without_stage() {
    let e = hop_case("s[k] <= umax", "s <= umax", "s <=");
    snap!("s <= umax", e);
}

#[test]
fn per_stage_parameter_without_stage() {
    let e = hop_case("dt * w[k] * s[k]", "dt * w * s[k]", "w * s");
    snap!("minimize = \"dt * w * s[k]\"", e);
}

#[test]
fn scalar_parameter_indexed_by_stage() {
    let e = hop_case("dt * w[k] * s[k]", "dt[k] * w[k] * s[k]", "k] * w");
    snap!("minimize = \"dt[k] * w[k] * s[k]\" (dt has no stages)", e);
}

#[test]
fn component_out_of_range() {
    let e = hop_case("r[N] == [0, 0]", "r[N][2] == 0", "2]");
    snap!("r[N][2] == 0 (r has 2 components)", e);
}

#[test]
fn duplicate_name() {
    let e = hop_case(
        "s = { stages",
        "dt = { stages = \"all\" }\ns = { stages",
        "dt = { stages",
    );
    snap!("a variable named dt, like a parameter", e);
}

#[test]
fn duplicate_constraint_name() {
    let e = hop_case(
        r#"name = "rest""#,
        r#"name = "start""#,
        r#""start"
expr = "v[0]"#,
    );
    snap!("two constraints named start", e);
}

#[test]
fn reserved_name_k() {
    let e = hop_case("s = { stages", "k = { stages = \"all\" }\ns = { stages", "k = {");
    snap!("a variable named k", e);
}

#[test]
fn reserved_name_n() {
    let e = hop_case("g = { default", "N = { default = 3 }\ng = { default", "N = {");
    snap!("a parameter named N", e);
}

#[test]
fn invalid_identifier() {
    let e = hop_case("g = { default", "\"2g\" = { default", "\"2g\"");
    snap!("a parameter named \"2g\"", e);
}

#[test]
fn invalid_problem_name() {
    let e = hop_case(r#"name = "hop""#, r#"name = "Hop-1""#, r#""Hop-1""#);
    snap!("name = \"Hop-1\"", e);
}

// --- shapes ---------------------------------------------------------------

#[test]
fn dimension_mismatch_in_sum() {
    let e = hop_case("(u[k] - acc)", "(u[k] - [0, 0, g])", "u[k] - [0, 0, g]");
    assert!(e.contains("2") && e.contains("3"), "{e}");
    snap!("u[k] - [0, 0, g] (2 and 3 components)", e);
}

#[test]
fn dimension_mismatch_between_sides() {
    let e = hop_case("r[N] == [0, 0]", "r[N] == [0, 0, 0]", "r[N] ==");
    assert!(e.contains("left side has 2") && e.contains("right side has 3"), "{e}");
    snap!("r[N] == [0, 0, 0]", e);
}

#[test]
fn dimension_mismatch_between_sides_of_inequality() {
    let e = hop_case("s[k] <= umax", "[s[k], s[k], s[k]] <= u[k]", "[s[k], s[k]");
    assert!(e.contains("left side has 3") && e.contains("right side has 2"), "{e}");
    snap!("[s[k], s[k], s[k]] <= u[k]", e);
}

#[test]
fn cone_bound_not_scalar() {
    let e = hop_case("norm(u[k]) <= s[k]", "norm(u[k]) <= u[k]", "u[k]\"");
    snap!("norm(u[k]) <= u[k]", e);
}

#[test]
fn minimize_a_vector() {
    let e = hop_case("dt * w[k] * s[k]", "dt * u[k]", "dt * u[k]");
    snap!("minimize = \"dt * u[k]\"", e);
}

// --- convexity --------------------------------------------------------------

#[test]
fn norm_bounded_below() {
    let e = hop_case("norm(u[k]) <= s[k]", "norm(u[k]) >= s[k]", "norm(u[k]) >=");
    assert!(e.contains("not convex"), "{e}");
    snap!("norm(u[k]) >= s[k]", e);
}

#[test]
fn norm_bounded_below_in_landing() {
    let text = edit(LANDING, "norm(u[k]) <= sigma[k]", "sigma[k] <= norm(u[k])");
    let e = compile_err(&text);
    assert_at(&e, &text, "norm(u[k])\"");
    snap!("landing_n150: sigma[k] <= norm(u[k])", e);
}

#[test]
fn norm_equality() {
    let e = hop_case("norm(u[k]) <= s[k]", "norm(u[k]) == s[k]", "== s[k]");
    snap!("norm(u[k]) == s[k]", e);
}

#[test]
fn norm_inside_expression() {
    let e = hop_case("norm(u[k]) <= s[k]", "2 * norm(u[k]) <= s[k]", "norm(u[k]) <=");
    snap!("2 * norm(u[k]) <= s[k]", e);
}

#[test]
fn norm_in_objective() {
    let e = hop_case("dt * w[k] * s[k]", "dt * norm(u[k])", "norm(u[k])\"");
    snap!("minimize = \"dt * norm(u[k])\"", e);
}

#[test]
fn product_of_variables() {
    let e = hop_case("r[k] + dt * v[k]", "r[k] + s[k] * v[k]", "s[k] * v[k]");
    assert!(e.contains("product"), "{e}");
    snap!("r[k+1] == r[k] + s[k] * v[k]", e);
}

#[test]
fn exp_of_variable() {
    let e = hop_case("s[k] <= umax", "exp(s[k]) <= umax", "exp(s[k])");
    snap!("exp(s[k]) <= umax", e);
}

#[test]
fn division_by_variable() {
    let e = hop_case("s[k] <= umax", "umax / s[k] >= 1", "s[k] >=");
    snap!("umax / s[k] >= 1", e);
}

#[test]
fn power_of_variable() {
    let e = hop_case("s[k] <= umax", "s[k]^2 <= umax", "s[k]^2");
    snap!("s[k]^2 <= umax", e);
}

#[test]
fn non_affine_inside_norm() {
    let e = hop_case("norm(u[k]) <= s[k]", "norm(u[k] * s[k]) <= s[k]", "u[k] * s[k]");
    snap!("norm(u[k] * s[k]) <= s[k]", e);
}

#[test]
fn dynamics_not_equality() {
    let e = hop_case("r[k+1] == r[k] + dt", "r[k+1] <= r[k] + dt", "<= r[k]");
    snap!("dynamics position with <=", e);
}

#[test]
fn constraint_without_variable() {
    let e = hop_case(
        "[[objective]]",
        "[[constraints]]\nname = \"sane\"\nexpr = \"umax >= 0\"\n\n[[objective]]",
        "\"umax >= 0\"",
    );
    snap!("a constraint umax >= 0", e);
}

#[test]
fn unused_variable() {
    let e = hop_case("s = { stages", "spare = { stages = \"all\" }\ns = { stages", "spare");
    snap!("a variable `spare` that appears nowhere", e);
}

#[test]
fn variable_unused_at_one_stage() {
    let e = hop_case(
        r#"u = { dim = 2, stages = "0..N" }"#,
        r#"u = { dim = 2, stages = "all" }"#,
        "u = {",
    );
    assert!(e.contains("stage 10"), "{e}");
    snap!("u on all stages, used on 0..N only", e);
}

#[test]
fn variable_in_definition() {
    let e = hop_case(r#"acc = "[0, g]""#, r#"acc = "[0, g * s[0]]""#, "s[0]");
    snap!("acc = \"[0, g * s[0]]\"", e);
}

#[test]
fn variable_in_landing_definition() {
    let text = edit(LANDING, "Tmax * exp(-z0)", "Tmax * exp(-eta[k])");
    let e = compile_err(&text);
    assert_at(&e, &text, "eta[k])\"");
    snap!("landing_n150: a_hi = \"Tmax * exp(-eta[k])\"", e);
}

// --- stages -----------------------------------------------------------------

#[test]
fn stage_index_out_of_range() {
    let text = hop(
        "stages = \"0..N\"\nexpr = \"r[k+1]",
        "stages = \"0..=N\"\nexpr = \"r[k+1]",
    );
    let e = compile_err(&text);
    assert_at(&e, &text, "r[k+1]");
    assert!(e.contains("stage 11") && e.contains("k = 10"), "{e}");
    snap!("dynamics position on stages 0..=N", e);
}

#[test]
fn stage_index_out_of_range_in_landing() {
    let text = edit(
        LANDING,
        "stages = \"0..N\"\nexpr = \"v[k+1]",
        "stages = \"0..=N\"\nexpr = \"v[k+1]",
    );
    let e = compile_err(&text);
    assert_at(&e, &text, "v[k+1]");
    snap!("landing_n150: dynamics velocity on stages 0..=N", e);
}

#[test]
fn stage_below_zero() {
    let e = hop_case("r[N] == [0, 0]", "r[-1] == [0, 0]", "r[-1]");
    snap!("r[-1] == [0, 0]", e);
}

#[test]
fn stage_range_out_of_bounds() {
    let text = hop(
        "stages = \"0..N\"\nexpr = \"s[k] <= umax",
        "stages = \"0..=N+1\"\nexpr = \"s[k] <= umax",
    );
    let e = compile_err(&text);
    assert_at(&e, &text, "\"0..=N+1\"");
    snap!("thrust_max on stages 0..=N+1", e);
}

#[test]
fn stage_range_empty() {
    let e = hop_case("s = { stages = \"0..N\"", "s = { stages = \"5..5\"", "\"5..5\"");
    snap!("s on stages 5..5", e);
}

#[test]
fn stage_range_malformed() {
    let e = hop_case("s = { stages = \"0..N\"", "s = { stages = \"0..n\"", "\"0..n\"");
    snap!("s on stages 0..n", e);
}

#[test]
fn stage_index_not_affine_in_k() {
    let e = hop_case("r[k+1] ==", "r[2*k] ==", "2*k");
    snap!("r[2*k] == ...", e);
}

#[test]
fn stage_index_not_whole() {
    let e = hop_case("r[k+1] ==", "r[k+0.5] ==", "k+0.5");
    snap!("r[k+0.5] == ...", e);
}

#[test]
fn huge_stage_offsets_do_not_overflow() {
    for index in [
        "k+1e300",
        "k+9223372036854775807",
        "k-9223372036854775807",
        "1e300",
        "-1e300",
    ] {
        let text = hop("r[k+1] ==", &format!("r[{index}] =="));
        let e = compile_err(&text);
        assert!(e.contains("out of range") || e.contains("stage index"), "{e}");
    }
    for range in [
        "-9223372036854775807..=N",
        "0..=N+9223372036854775807",
        "N-9223372036854775807..N",
        "-9223372036854775808..0",
        "99999999999999999999..N",
    ] {
        let text = hop("s = { stages = \"0..N\"", &format!("s = {{ stages = \"{range}\""));
        let e = compile_err(&text);
        assert!(e.contains("stage"), "{e}");
    }
}

#[test]
fn k_without_stages() {
    let e = hop_case("r[0] == r0", "r[k] == r0", "k] == r0");
    snap!("start: r[k] == r0 without stages", e);
}

#[test]
fn stages_without_k() {
    let e = hop_case(
        "name = \"land\"\n",
        "name = \"land\"\nstages = \"all\"\n",
        "\"all\"\nexpr = \"r[N]",
    );
    snap!("land: r[N] == [0, 0] with stages = \"all\"", e);
}

#[test]
fn objective_stages_without_k() {
    let e = hop_case("dt * w[k] * s[k]", "dt * s[0]", "\"0..N\"\nminimize");
    snap!("fuel: minimize = \"dt * s[0]\" on stages 0..N", e);
}

#[test]
fn per_stage_parameter_out_of_range() {
    let e = hop_case("s[k] <= umax\"", "s[k] <= umax * w[k+1]\"", "w[k+1]");
    snap!("s[k] <= umax * w[k+1] (w on 0..N)", e);
}

// --- expression syntax ------------------------------------------------------

#[test]
fn single_equals() {
    let e = hop_case("r[0] == r0", "r[0] = r0", "= r0");
    snap!("r[0] = r0", e);
}

#[test]
fn strict_inequality() {
    let e = hop_case("s[k] <= umax", "s[k] < umax", "< umax");
    snap!("s[k] < umax", e);
}

#[test]
fn unclosed_parenthesis() {
    let e = hop_case(
        "dt * (u[k] - acc)",
        "dt * (u[k] - acc",
        "\"\n\n[[constraints]]\nname = \"start\"",
    );
    assert!(e.contains("expected `)`"), "{e}");
    snap!("dt * (u[k] - acc", e);
}

#[test]
fn extra_closing_parenthesis() {
    let e = hop_case(
        "dt * (u[k] - acc)",
        "dt * (u[k] - acc))",
        ")\"\n\n[[constraints]]\nname = \"start\"",
    );
    assert!(e.contains("`)`"), "{e}");
    snap!("dt * (u[k] - acc))", e);
}

#[test]
fn unclosed_bracket() {
    let e = hop_case(
        "r[N] == [0, 0]",
        "r[N == [0, 0]",
        "== [0, 0]\"\n\n[[constraints]]\nname = \"thrust\"",
    );
    snap!("r[N == [0, 0]", e);
}

#[test]
fn missing_operand() {
    let e = hop_case("s[k] <= umax", "s[k] <= umax *", "\"\n\n[[objective]]");
    snap!("s[k] <= umax *", e);
}

#[test]
fn missing_operator() {
    let e = hop_case("s[k] <= umax", "s[k] <= 2 umax", "umax\"");
    snap!("s[k] <= 2 umax", e);
}

#[test]
fn chained_relation() {
    let e = hop_case("s[k] <= umax", "0 <= s[k] <= umax", "<= umax");
    snap!("0 <= s[k] <= umax", e);
}

#[test]
fn no_relation() {
    let e = hop_case("s[k] <= umax", "s[k] - umax", "\"s[k] - umax\"");
    snap!("s[k] - umax (no relation)", e);
}

#[test]
fn relation_in_definition() {
    let e = hop_case(r#"acc = "[0, g]""#, r#"acc = "[0, g] == 0""#, "== 0");
    snap!("acc = \"[0, g] == 0\"", e);
}

#[test]
fn empty_expression() {
    let e = hop_case(
        r#"expr = "r[0] == r0""#,
        r#"expr = """#,
        "\"\n\n[[constraints]]\nname = \"rest\"",
    );
    snap!("expr = \"\"", e);
}

#[test]
fn unexpected_character() {
    let e = hop_case("s[k] <= umax", "s[k] <= umax · 2", "·");
    snap!("s[k] <= umax · 2", e);
}

#[test]
fn double_star_power() {
    let e = hop_case("s[k] <= umax", "s[k] <= umax**2", "**");
    snap!("s[k] <= umax**2", e);
}

#[test]
fn malformed_number() {
    let e = hop_case("s[k] <= umax", "s[k] <= 1.2.3", "1.2.3");
    snap!("s[k] <= 1.2.3", e);
}

#[test]
fn literal_string_and_multiline_spans() {
    // Spans stay exact in TOML literal strings and multi-line strings.
    let text = hop(r#"expr = "s[k] <= umax""#, "expr = 's[k] <= umx'");
    assert_at(&compile_err(&text), &text, "umx");
    let text = hop(r#"expr = "s[k] <= umax""#, "expr = \"\"\"\ns[k]\n  <= umx\"\"\"");
    assert_at(&compile_err(&text), &text, "umx");
    let text = hop(r#"expr = "s[k] <= umax""#, "expr = '''s[k] <= umx'''");
    assert_at(&compile_err(&text), &text, "umx");
    // A line continuation and a unicode escape in a multi-line basic string.
    let text = hop(
        r#"expr = "s[k] <= umax""#,
        "expr = \"\"\"\ns[k] \\\n    <= \\u0075max + umx\"\"\"",
    );
    assert_at(&compile_err(&text), &text, "umx");
}

#[test]
fn escaped_string_spans() {
    // An escape before the mistake: the column still points at it.
    let text = hop(r#"expr = "s[k] <= umax""#, r#"expr = "s[k] <=\t umx""#);
    let e = compile_err(&text);
    assert_at(&e, &text, "umx");
    snap!("expr = \"s[k] <=\\t umx\" (an escape before the mistake)", e);
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let deep = format!("s[k] <= {}umax{}", "(".repeat(100_000), ")".repeat(100_000));
    let text = hop("s[k] <= umax", &deep);
    let e = compile_err(&text);
    assert!(e.contains("nested"), "{e}");
    let deep = format!("s[k] <= {}umax", "-".repeat(100_000));
    let e = compile_err(&hop("s[k] <= umax", &deep));
    assert!(e.contains("nested"), "{e}");
}

#[test]
fn deep_but_allowed_nesting_compiles() {
    // Just under the depth limit: accepted, and lowered without trouble.
    let deep = format!("s[k] <= {}umax{}", "(-".repeat(95), ")".repeat(95));
    let _ = from_text("bad.toml", &hop("s[k] <= umax", &deep)).unwrap_or_else(|d| panic!("{d}"));
    let long = format!("s[k] <= umax{}", " + 0 * s[k]".repeat(190));
    template(&hop("s[k] <= umax", &long));
    let e = compile_err(&hop(
        "s[k] <= umax",
        &format!("s[k] <= umax{}", " + 0 * s[k]".repeat(250)),
    ));
    assert!(e.contains("nested too deeply") && e.contains("sum(...)"), "{e}");
}

#[test]
fn garbage_never_panics() {
    // Every prefix of the spec, and the spec with each expression mangled:
    // always a clean error (or a valid spec), never a panic.
    for cut in (0..HOP.len()).filter(|&i| HOP.is_char_boundary(i)) {
        let _ = from_text("bad.toml", &HOP[..cut]);
    }
    for junk in [
        "", "(", ")", "[", "]", "[[", "k", "N", "1e", ".", ",", "norm(", "r[", "r[k][", "^", "-", "==", "é",
    ] {
        for (i, _) in HOP.match_indices("\"") {
            let text = format!("{}{junk}{}", &HOP[..i + 1], &HOP[i + 1..]);
            let _ = from_text("bad.toml", &text);
        }
    }
}

// --- parameter declarations ---------------------------------------------------

#[test]
fn default_nan() {
    let e = hop_case("g = { default = 9.81 }", "g = { default = nan }", "nan");
    assert!(e.contains("NaN"), "{e}");
    snap!("g = { default = nan }", e);
}

#[test]
fn default_wrong_shape() {
    let e = hop_case(
        "r0 = { default = [0.0, 10.0] }",
        "r0 = { default = [0.0, 10.0, 1.0], dim = 2 }",
        "[0.0, 10.0, 1.0]",
    );
    snap!("r0 = { default = [0.0, 10.0, 1.0], dim = 2 }", e);
}

#[test]
fn default_below_min() {
    let e = hop_case("dt = { default = 0.1", "dt = { default = 0.0001", "0.0001");
    assert!(e.contains("below the minimum"), "{e}");
    snap!("dt = { default = 0.0001, min = 1e-3 }", e);
}

#[test]
fn default_not_a_number() {
    let e = hop_case("g = { default = 9.81 }", "g = { default = \"9.81\" }", "\"9.81\"");
    snap!("g = { default = \"9.81\" }", e);
}

#[test]
fn default_nested_list() {
    let e = hop_case(
        "r0 = { default = [0.0, 10.0] }",
        "r0 = { default = [[0.0, 10.0]] }",
        "[[0.0",
    );
    snap!("r0 = { default = [[0.0, 10.0]] }", e);
}

#[test]
fn per_stage_default_wrong_rows() {
    let e = hop_case(
        "w = { default = 1.0, stages = \"0..N\" }",
        "w = { default = [[1.0], [2.0]], stages = \"0..N\" }",
        "[[1.0]",
    );
    snap!("w = { default = [[1.0], [2.0]], stages = \"0..N\" } (10 stages)", e);
}

#[test]
fn min_above_max() {
    let e = hop_case("min = 1e-3, max = 10.0", "min = 10.0, max = 1e-3", "10.0, max");
    snap!("dt: min = 10.0, max = 1e-3", e);
}

#[test]
fn nan_bound() {
    let e = hop_case(
        "umax = { default = 20.0, min = 0.0 }",
        "umax = { default = 20.0, min = nan }",
        "nan",
    );
    snap!("umax: min = nan", e);
}

#[test]
fn variable_dim_zero() {
    let e = hop_case("r = { dim = 2", "r = { dim = 0", "0, stages = \"all\" }\nv");
    snap!("r = { dim = 0, ... }", e);
}

// --- parameter values -----------------------------------------------------------

fn hop_values() -> (ProblemTemplate, ParamValues) {
    let t = template(HOP);
    let v = ParamValues::defaults(&t.params);
    (t, v)
}

#[track_caller]
fn arg_err(arg: &str) -> String {
    let (t, mut v) = hop_values();
    let before = v.clone();
    let e = v.apply_arg(&t.params, arg).expect_err(arg).to_string();
    assert_eq!(v, before, "a refused value leaves the values unchanged");
    e
}

#[track_caller]
fn file_err(text: &str) -> String {
    let (t, mut v) = hop_values();
    v.apply_file(&t.params, &SourceFile::new("params.toml", text))
        .expect_err(text)
        .to_string()
}

#[test]
fn good_values_apply() {
    let (t, mut v) = hop_values();
    v.apply_arg(&t.params, "dt=0.5").unwrap();
    v.apply_arg(&t.params, "r0=[1, 2]").unwrap();
    v.apply_arg(&t.params, " umax = 3 ").unwrap();
    v.apply_file(
        &t.params,
        &SourceFile::new(
            "p.toml",
            "g = 3.71\nw = [[1], [2], [3], [4], [5], [6], [7], [8], [9], [10]]\n",
        ),
    )
    .unwrap();
    assert_eq!(v.values[0], [0.5]);
    assert_eq!(v.values[3], [1.0, 2.0]);
    assert_eq!(v.values[4].len(), 10);
}

#[test]
fn param_wrong_length() {
    let e = arg_err("r0=[1, 2, 3]");
    assert!(e.contains("2 components") && e.contains("got 3"), "{e}");
    snap!("--param r0=[1, 2, 3]", e);
}

#[test]
fn param_scalar_for_vector() {
    let e = arg_err("r0=5");
    snap!("--param r0=5", e);
}

#[test]
fn param_nan() {
    let e = arg_err("g=nan");
    assert!(e.contains("NaN"), "{e}");
    snap!("--param g=nan", e);
}

#[test]
fn param_nan_component() {
    let e = arg_err("r0=[0, nan]");
    assert!(e.contains("component 1"), "{e}");
    snap!("--param r0=[0, nan]", e);
}

#[test]
fn param_infinite() {
    for arg in ["g=inf", "g=-inf", "g=+inf", "g=Infinity", "g=1e400", "g=[inf]"] {
        let e = arg_err(arg);
        assert!(e.contains("infinite") || e.contains("a number"), "{arg}: {e}");
    }
    snap!("--param g=inf", arg_err("g=inf"));
}

#[test]
fn param_unknown_name() {
    let e = arg_err("umx=3");
    assert!(e.contains("did you mean `umax`?"), "{e}");
    snap!("--param umx=3", e);
}

#[test]
fn param_not_name_value() {
    let e = arg_err("umax");
    assert_help(&e);
    snap!("--param umax", e);
}

#[test]
fn param_empty_name_or_value() {
    assert!(arg_err("=3").contains("no parameter"));
    assert!(arg_err("umax=").contains("not a number"));
}

#[test]
fn param_not_a_number() {
    let e = arg_err("umax=fast");
    assert_help(&e);
    snap!("--param umax=fast", e);
}

#[test]
fn param_string_value() {
    let e = arg_err("umax=\"3\"");
    snap!("--param umax=\"3\"", e);
}

#[test]
fn param_above_max() {
    let e = arg_err("dt=100");
    assert!(e.contains("above the maximum 10"), "{e}");
    snap!("--param dt=100", e);
}

#[test]
fn param_below_min() {
    let e = arg_err("umax=-1");
    assert!(e.contains("below the minimum 0"), "{e}");
    snap!("--param umax=-1", e);
}

#[test]
fn param_per_stage_wrong_rows() {
    let e = arg_err("w=[[1], [2]]");
    snap!("--param w=[[1], [2]] (w has 10 stages)", e);
}

#[test]
fn param_file_toml_error() {
    let text = "dt = 0.5\ng = \numax = 3\n";
    let e = file_err(text);
    assert!(e.contains("--> params.toml:2:5"), "{e}");
    snap!("params.toml: g = (no value)", e);
}

#[test]
fn param_file_unknown_key() {
    let text = "dt = 0.5\n\numx = 3\n";
    let e = file_err(text);
    assert!(e.contains("--> params.toml:3:1"), "{e}");
    assert!(e.contains("did you mean `umax`?"), "{e}");
    snap!("params.toml: umx = 3", e);
}

#[test]
fn param_file_bad_value() {
    let text = "dt = 0.5\nr0 = [1, 2, 3]   # x, z\n";
    let e = file_err(text);
    assert!(e.contains("--> params.toml:2:6"), "{e}");
    snap!("params.toml: r0 = [1, 2, 3]", e);
}

#[test]
fn param_file_nan() {
    let text = "g = nan\n";
    let e = file_err(text);
    assert!(e.contains("--> params.toml:1:5"), "{e}");
    snap!("params.toml: g = nan", e);
}

#[test]
fn param_file_table() {
    let text = "[vehicle]\ndt = 0.5\n";
    let e = file_err(text);
    assert!(e.contains("--> params.toml:1:"), "{e}");
    snap!("params.toml: a [vehicle] table", e);
}

// --- data errors: coefficients that evaluate to NaN or infinity -----------------

const LOG_SPEC: &str = include_str!("fixtures/log_bound.toml");

#[test]
fn coefficient_nan_from_parameter() {
    let t = from_text("bad.toml", LOG_SPEC).unwrap();
    let mut v = ParamValues::defaults(&t.params);
    t.instantiate(&v).unwrap();
    v.apply_arg(&t.params, "p=-1").unwrap();
    let e = t.instantiate(&v).unwrap_err().to_string();
    assert_at(&e, LOG_SPEC, "ln(p)");
    assert!(e.contains("NaN") && e.contains("`upper`"), "{e}");
    snap!("x[k] <= ln(p) with p = -1", e);
}

#[test]
fn coefficient_infinite_from_parameter() {
    let t = from_text("bad.toml", LOG_SPEC).unwrap();
    let mut v = ParamValues::defaults(&t.params);
    v.apply_arg(&t.params, "p=0").unwrap();
    let e = t.instantiate(&v).unwrap_err().to_string();
    assert_at(&e, LOG_SPEC, "ln(p)");
    assert!(e.contains("infinite"), "{e}");
}

#[test]
fn coefficient_overflow_in_landing() {
    // Tmin has no upper bound in the spec: at 1e308 N on a 1 kg vehicle the
    // lower thrust bound's coefficients overflow. The message names the
    // constraint and points at the definition that overflows.
    let t = from_text("bad.toml", LANDING).unwrap();
    let mut v = ParamValues::defaults(&t.params);
    for arg in ["Tmin=1e308", "m0=1", "m_dry=1"] {
        v.apply_arg(&t.params, arg).unwrap();
    }
    let e = t.instantiate(&v).unwrap_err().to_string();
    assert!(e.contains("infinite") && e.contains("`thrust_lower`"), "{e}");
    assert_at(&e, LANDING, "Tmin * exp(-z0)");
    snap!("landing_n150 with Tmin = 1e308, m0 = m_dry = 1", e);
}

#[test]
fn coefficient_nan_folded_at_compile_time() {
    let text = edit(LOG_SPEC, "x[k] <= ln(p)", "x[k] <= 2 * sqrt(-1)");
    let e = compile_err(&text);
    assert_at(&e, &text, "sqrt(-1)");
    assert!(e.contains("NaN"), "{e}");
    snap!("x[k] <= 2 * sqrt(-1)", e);
    for (bad, at) in [
        ("1 / 0", "1 / 0"),
        ("1e308 * 10", "1e308"),
        ("ln(0)", "ln"),
        ("0 * ln(-1)", "ln(-1)"),
    ] {
        let text = edit(LOG_SPEC, "x[k] <= ln(p)", &format!("x[k] <= p + {bad}"));
        let e = compile_err(&text);
        assert_at(&e, &text, at);
    }
    let text = edit(LOG_SPEC, "x[k] <= ln(p)", "x[k] <= 1e999");
    assert_at(&compile_err(&text), &text, "1e999");
}
