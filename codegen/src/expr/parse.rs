//! Tokenizer and recursive-descent parser for spec expressions.
//!
//! Grammar (loosest first; `^` binds tighter than unary minus, as in maths,
//! and is right-associative):
//!
//! ```text
//! relation := sum (("==" | "<=" | ">=") sum)?
//! sum      := product (("+" | "-") product)*
//! product  := unary (("*" | "/") unary)*
//! unary    := "-" unary | "+" unary | power
//! power    := postfix ("^" unary)?
//! postfix  := primary ("[" sum "]")*
//! primary  := number | name | name "(" sum ("," sum)* ")" | "(" sum ")"
//!           | "[" sum ("," sum)* "]"
//! ```

use super::ast::{BinOp, Node, NodeKind, RelOp, Relation};
use crate::diag::{Diagnostic, SourceFile, Span};

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(&'static str),
    End,
}

struct Lexer<'a> {
    text: &'a str,
    /// File offset of each byte of `text`, and of its end.
    offsets: &'a [usize],
    src: &'a SourceFile,
}

impl Lexer<'_> {
    fn tokens(&self) -> Result<Vec<(Tok, Span)>, Diagnostic> {
        let bytes = self.text.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        while i < bytes.len() {
            let c = bytes[i];
            let start = i;
            if c.is_ascii_whitespace() {
                i += 1;
                continue;
            }
            if c.is_ascii_digit() || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
                while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.' || bytes[i] == b'_') {
                    i += 1;
                }
                if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                    let mut j = i + 1;
                    if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                        j += 1;
                    }
                    if j < bytes.len() && bytes[j].is_ascii_digit() {
                        i = j;
                        while i < bytes.len() && bytes[i].is_ascii_digit() {
                            i += 1;
                        }
                    }
                }
                let raw: String = self.text[start..i].chars().filter(|&c| c != '_').collect();
                let value: f64 = raw.parse().map_err(|_| {
                    self.src
                        .error(
                            self.span(start, i),
                            format!("`{}` is not a number", &self.text[start..i]),
                        )
                        .with_label("malformed number")
                })?;
                if !value.is_finite() {
                    return Err(self
                        .src
                        .error(self.span(start, i), format!("`{}` is too large", &self.text[start..i]))
                        .with_label("not a finite number")
                        .with_help("numbers must be below about 1.8e308"));
                }
                out.push((Tok::Num(value), self.span(start, i)));
                continue;
            }
            if c.is_ascii_alphabetic() || c == b'_' {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                out.push((Tok::Name(self.text[start..i].to_string()), self.span(start, i)));
                continue;
            }
            let two = self.text.get(i..i + 2).unwrap_or("");
            let op: &'static str = match two {
                "==" => "==",
                "<=" => "<=",
                ">=" => ">=",
                "**" => {
                    return Err(self
                        .src
                        .error(self.span(i, i + 2), "`**` is not an operator here")
                        .with_label("use `^`")
                        .with_help("powers are written `x^2`"));
                }
                _ => match c {
                    b'+' => "+",
                    b'-' => "-",
                    b'*' => "*",
                    b'/' => "/",
                    b'^' => "^",
                    b'(' => "(",
                    b')' => ")",
                    b'[' => "[",
                    b']' => "]",
                    b',' => ",",
                    b'=' => {
                        return Err(self
                            .src
                            .error(self.span(i, i + 1), "a single `=` is not a relation")
                            .with_label("write `==` for an equality")
                            .with_help("constraints are written `lhs == rhs`, `lhs <= rhs` or `lhs >= rhs`"));
                    }
                    b'<' | b'>' => {
                        return Err(self
                            .src
                            .error(self.span(i, i + 1), "strict inequalities are not allowed")
                            .with_label("write `<=` or `>=`")
                            .with_help("a convex solver works on closed sets; strict `<` and `>` cannot be enforced"));
                    }
                    _ => {
                        let ch = self.text[i..].chars().next().unwrap_or('?');
                        return Err(self
                            .src
                            .error(self.span(i, i + ch.len_utf8()), format!("unexpected character `{ch}`"))
                            .with_label("not part of the expression language")
                            .with_help(
                                "expressions use numbers, names, `+ - * / ^`, `( )`, `[ ]`, `,` and `== <= >=`",
                            ));
                    }
                },
            };
            i += op.len();
            out.push((Tok::Op(op), self.span(start, i)));
        }
        out.push((Tok::End, self.span(bytes.len(), bytes.len())));
        Ok(out)
    }

    fn span(&self, a: usize, b: usize) -> Span {
        let at = |i: usize| self.offsets.get(i).or(self.offsets.last()).copied().unwrap_or(0);
        at(a)..at(b).max(at(a))
    }
}

/// The deepest expression tree accepted: far beyond any real constraint,
/// and shallow enough that the recursive passes over it (lowering,
/// linearisation, evaluation) cannot overflow the stack.
const MAX_DEPTH: usize = 200;

struct Parser<'a> {
    toks: Vec<(Tok, Span)>,
    pos: usize,
    src: &'a SourceFile,
    /// Current recursion depth of `unary`, through which every nesting goes.
    nesting: usize,
}

/// A parsed node and the height of its tree.
type Parsed = (Node, usize);

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }

    fn span(&self) -> Span {
        self.toks[self.pos].1.clone()
    }

    fn bump(&mut self) -> (Tok, Span) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }

    fn eat(&mut self, op: &'static str) -> Option<Span> {
        if *self.peek() == Tok::Op(op) {
            Some(self.bump().1)
        } else {
            None
        }
    }

    fn expect(&mut self, op: &'static str, what: &str) -> Result<Span, Diagnostic> {
        self.eat(op).ok_or_else(|| {
            let found = describe(self.peek());
            self.src
                .error(self.span(), format!("expected `{op}` {what}, found {found}"))
                .with_label(format!("expected `{op}`"))
        })
    }

    /// Refuses a tree taller than [`MAX_DEPTH`], pointing at `span`.
    fn check_depth(&self, height: usize, span: Span) -> Result<usize, Diagnostic> {
        if height > MAX_DEPTH {
            return Err(self
                .src
                .error(
                    span,
                    format!("expression nested too deeply (more than {MAX_DEPTH} levels)"),
                )
                .with_label("too deep")
                .with_help("split it with [definitions], or write long sums with `sum(...)`"));
        }
        Ok(height)
    }

    fn node(&self, kind: NodeKind, span: Span, height: usize) -> Result<Parsed, Diagnostic> {
        let height = self.check_depth(height, span.clone())?;
        Ok((Node { kind, span }, height))
    }

    fn bin(&self, op: BinOp, (lhs, hl): Parsed, (rhs, hr): Parsed) -> Result<Parsed, Diagnostic> {
        let span = lhs.span.start..rhs.span.end;
        self.node(NodeKind::Bin(op, Box::new(lhs), Box::new(rhs)), span, hl.max(hr) + 1)
    }

    fn relation(&mut self) -> Result<Relation, Diagnostic> {
        let (lhs, _) = self.sum()?;
        let rel = match self.peek() {
            Tok::Op("==") => Some(RelOp::Eq),
            Tok::Op("<=") => Some(RelOp::Le),
            Tok::Op(">=") => Some(RelOp::Ge),
            _ => None,
        };
        let rel = match rel {
            Some(op) => {
                let span = self.bump().1;
                let (rhs, _) = self.sum()?;
                if matches!(self.peek(), Tok::Op("==" | "<=" | ">=")) {
                    return Err(self
                        .src
                        .error(self.span(), "chained relations are not supported")
                        .with_label("second relation")
                        .with_help("write one relation per constraint, e.g. two constraints `a <= b` and `b <= c`"));
                }
                Some((op, span, rhs))
            }
            None => None,
        };
        self.end()?;
        Ok(Relation { lhs, rel })
    }

    fn end(&mut self) -> Result<(), Diagnostic> {
        if *self.peek() != Tok::End {
            let found = describe(self.peek());
            let err = self
                .src
                .error(
                    self.span(),
                    format!("unexpected {found} after the end of the expression"),
                )
                .with_label("expected an operator or the end of the expression");
            return Err(match self.peek() {
                Tok::Op(close @ (")" | "]")) => {
                    let open = if *close == ")" { "(" } else { "[" };
                    err.with_help(format!(
                        "this `{close}` has no matching `{open}`; remove it or add the `{open}`"
                    ))
                }
                Tok::Name(_) | Tok::Num(_) | Tok::Op("(" | "[") => {
                    err.with_help("an operator is missing here: products are written `a * b`")
                }
                _ => err,
            });
        }
        Ok(())
    }

    fn sum(&mut self) -> Result<Parsed, Diagnostic> {
        let mut lhs = self.product()?;
        loop {
            let op = match self.peek() {
                Tok::Op("+") => BinOp::Add,
                Tok::Op("-") => BinOp::Sub,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.product()?;
            lhs = self.bin(op, lhs, rhs)?;
        }
    }

    fn product(&mut self) -> Result<Parsed, Diagnostic> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek() {
                Tok::Op("*") => BinOp::Mul,
                Tok::Op("/") => BinOp::Div,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.unary()?;
            lhs = self.bin(op, lhs, rhs)?;
        }
    }

    fn unary(&mut self) -> Result<Parsed, Diagnostic> {
        self.nesting += 1;
        self.check_depth(self.nesting, self.span())?;
        let out = self.unary_inner();
        self.nesting -= 1;
        out
    }

    fn unary_inner(&mut self) -> Result<Parsed, Diagnostic> {
        if let Some(span) = self.eat("-") {
            let (inner, h) = self.unary()?;
            let span = span.start..inner.span.end;
            return self.node(NodeKind::Neg(Box::new(inner)), span, h + 1);
        }
        if self.eat("+").is_some() {
            return self.unary();
        }
        self.power()
    }

    fn power(&mut self) -> Result<Parsed, Diagnostic> {
        let base = self.postfix()?;
        if self.eat("^").is_some() {
            let exp = self.unary()?;
            return self.bin(BinOp::Pow, base, exp);
        }
        Ok(base)
    }

    fn postfix(&mut self) -> Result<Parsed, Diagnostic> {
        let (mut node, mut h) = self.primary()?;
        while self.eat("[").is_some() {
            let (index, hi) = self.sum()?;
            let close = self.expect("]", "to close the index")?;
            let span = node.span.start..close.end;
            (node, h) = self.node(NodeKind::Index(Box::new(node), Box::new(index)), span, h.max(hi) + 1)?;
        }
        Ok((node, h))
    }

    fn list(&mut self, close: &'static str, what: &str) -> Result<(Vec<Node>, usize, Span), Diagnostic> {
        let (first, mut h) = self.sum()?;
        let mut items = vec![first];
        while self.eat(",").is_some() {
            let (item, hi) = self.sum()?;
            items.push(item);
            h = h.max(hi);
        }
        let end = self.expect(close, what)?;
        Ok((items, h, end))
    }

    fn primary(&mut self) -> Result<Parsed, Diagnostic> {
        let (tok, span) = self.bump();
        match tok {
            Tok::Num(v) => Ok((
                Node {
                    kind: NodeKind::Num(v),
                    span,
                },
                1,
            )),
            Tok::Name(name) => {
                if self.eat("(").is_some() {
                    let (args, h, end) = self.list(")", "to close the argument list")?;
                    let kind = NodeKind::Call {
                        name,
                        name_span: span.clone(),
                        args,
                    };
                    self.node(kind, span.start..end.end, h + 1)
                } else {
                    Ok((
                        Node {
                            kind: NodeKind::Name(name),
                            span,
                        },
                        1,
                    ))
                }
            }
            Tok::Op("(") => {
                let (inner, h) = self.sum()?;
                let end = self.expect(")", "to close the parenthesis")?;
                Ok((
                    Node {
                        kind: inner.kind,
                        span: span.start..end.end,
                    },
                    h,
                ))
            }
            Tok::Op("[") => {
                let (items, h, end) = self.list("]", "to close the vector")?;
                self.node(NodeKind::Vector(items), span.start..end.end, h + 1)
            }
            other => {
                let found = describe(&other);
                Err(self
                    .src
                    .error(span, format!("expected a value, found {found}"))
                    .with_label("expected a number, a name, `(` or `[`"))
            }
        }
    }
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number `{v}`"),
        Tok::Name(n) => format!("name `{n}`"),
        Tok::Op(o) => format!("`{o}`"),
        Tok::End => "the end of the expression".to_string(),
    }
}

/// Parses `text`, which starts at byte `base` of `src`, as a relation or a
/// bare expression. Spans in the result are byte offsets in `src`.
pub fn parse_relation(src: &SourceFile, text: &str, base: usize) -> Result<Relation, Diagnostic> {
    let offsets: Vec<usize> = (base..=base + text.len()).collect();
    parse_relation_mapped(src, text, &offsets)
}

/// Like [`parse_relation`] for a text that is not a verbatim slice of the
/// file (a TOML string with escapes): `offsets[i]` is the file offset of
/// byte `i` of `text`, `offsets[text.len()]` that of its end.
pub fn parse_relation_mapped(src: &SourceFile, text: &str, offsets: &[usize]) -> Result<Relation, Diagnostic> {
    let toks = Lexer { text, offsets, src }.tokens()?;
    if toks.len() == 1 {
        let start = offsets.first().copied().unwrap_or(0);
        let end = offsets.last().copied().unwrap_or(start).max(start + 1);
        return Err(src
            .error(start..end, "empty expression")
            .with_label("expected an expression here"));
    }
    Parser {
        toks,
        pos: 0,
        src,
        nesting: 0,
    }
    .relation()
}

/// Parses a bare expression (no relation allowed).
pub fn parse_expr(src: &SourceFile, text: &str, base: usize) -> Result<Node, Diagnostic> {
    let offsets: Vec<usize> = (base..=base + text.len()).collect();
    parse_expr_mapped(src, text, &offsets)
}

/// [`parse_expr`] with an offset map, as for [`parse_relation_mapped`].
pub fn parse_expr_mapped(src: &SourceFile, text: &str, offsets: &[usize]) -> Result<Node, Diagnostic> {
    let rel = parse_relation_mapped(src, text, offsets)?;
    match rel.rel {
        None => Ok(rel.lhs),
        Some((_, span, _)) => Err(src
            .error(span, "a relation is not allowed here")
            .with_label("expected a plain expression")
            .with_help("relations (`==`, `<=`, `>=`) belong in `dynamics` and `constraints`")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn show(n: &Node) -> String {
        match &n.kind {
            NodeKind::Num(v) => format!("{v}"),
            NodeKind::Name(s) => s.clone(),
            NodeKind::Call { name, args, .. } => {
                format!("{name}({})", args.iter().map(show).collect::<Vec<_>>().join(", "))
            }
            NodeKind::Index(a, i) => format!("{}[{}]", show(a), show(i)),
            NodeKind::Vector(v) => format!("[{}]", v.iter().map(show).collect::<Vec<_>>().join(", ")),
            NodeKind::Neg(a) => format!("(-{})", show(a)),
            NodeKind::Bin(op, a, b) => {
                let o = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                    BinOp::Pow => "^",
                };
                format!("({} {o} {})", show(a), show(b))
            }
        }
    }

    fn p(text: &str) -> String {
        let src = SourceFile::new("t", text);
        show(&parse_expr(&src, text, 0).unwrap())
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(p("1 + 2*3"), "(1 + (2 * 3))");
        assert_eq!(p("-x^2"), "(-(x ^ 2))");
        assert_eq!(p("2^3^2"), "(2 ^ (3 ^ 2))");
        assert_eq!(p("a - b - c"), "((a - b) - c)");
        assert_eq!(p("a / b * c"), "((a / b) * c)");
        assert_eq!(p("dt^2/2*(u[k] - [0, g])"), "(((dt ^ 2) / 2) * (u[k] - [0, g]))");
        assert_eq!(p("r[k+1][0]"), "r[(k + 1)][0]");
        assert_eq!(p("max(a, 1.5e-3)"), "max(a, 0.0015)");
        assert_eq!(p("2^-1"), "(2 ^ (-1))");
    }

    #[test]
    fn spans_are_file_offsets() {
        let src = SourceFile::new("t", "expr = \"a + bb\"");
        let n = parse_expr(&src, "a + bb", 8).unwrap();
        assert_eq!(n.span, 8..14);
        let NodeKind::Bin(_, _, rhs) = n.kind else { panic!() };
        assert_eq!(rhs.span, 12..14);
    }

    #[test]
    fn errors_name_what_to_write() {
        let src = SourceFile::new("t", "a = b");
        let e = parse_relation(&src, "a = b", 0).unwrap_err();
        assert!(e.message.contains("single `=`"), "{e}");
        let e = parse_relation(&src, "a < b", 0).unwrap_err();
        assert!(e.message.contains("strict"), "{e}");
        let e = parse_relation(&src, "(a + b", 0).unwrap_err();
        assert!(e.message.contains("expected `)`"), "{e}");
        let e = parse_relation(&src, "a +", 0).unwrap_err();
        assert!(e.message.contains("expected a value"), "{e}");
        let e = parse_relation(&src, "a b", 0).unwrap_err();
        assert!(e.message.contains("unexpected name `b`"), "{e}");
        let e = parse_relation(&src, "a <= b <= c", 0).unwrap_err();
        assert!(e.message.contains("chained"), "{e}");
    }
}
