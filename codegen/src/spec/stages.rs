//! Stage ranges: `"0..N"`, `"0..=N"`, `"all"`, `"first"`, `"last"`,
//! `"interior"`, `"N-1"`, `"3..=7"`.

use crate::diag::{Diagnostic, SourceFile, Span};

/// An inclusive range of stages `first..=last`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageRange {
    /// First stage.
    pub first: i64,
    /// Last stage (inclusive).
    pub last: i64,
}

impl StageRange {
    /// Number of stages in the range.
    pub fn len(&self) -> usize {
        (i128::from(self.last) - i128::from(self.first) + 1).clamp(0, i128::from(u32::MAX)) as usize
    }

    /// Whether the range is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether `s` is in the range.
    pub fn contains(&self, s: i64) -> bool {
        self.first <= s && s <= self.last
    }

    /// The stages in order.
    pub fn iter(&self) -> impl Iterator<Item = i64> {
        self.first..=self.last
    }
}

impl std::fmt::Display for StageRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.first == self.last {
            write!(f, "{}", self.first)
        } else {
            write!(f, "{}..={}", self.first, self.last)
        }
    }
}

/// Parses a stage range for a problem with `n` stages (stage indices run
/// `0..=n`). `span` is the span of the whole TOML string value.
pub fn parse(src: &SourceFile, text: &str, span: Span, n: i64) -> Result<StageRange, Diagnostic> {
    let t = text.trim();
    let bad = |msg: String| {
        src.error(span.clone(), msg).with_label("not a stage range").with_help(
            "write `all`, `first`, `last`, `interior`, `0..N` (N excluded), `0..=N` (N included), `N` or `3..=7`",
        )
    };
    let range = match t {
        "all" => StageRange { first: 0, last: n },
        "first" => StageRange { first: 0, last: 0 },
        "last" => StageRange { first: n, last: n },
        "interior" => StageRange { first: 1, last: n - 1 },
        _ => {
            if let Some((a, b)) = t.split_once("..=") {
                let first = bound(a, n).ok_or_else(|| bad(format!("`{a}` is not a stage")))?;
                let last = bound(b, n).ok_or_else(|| bad(format!("`{b}` is not a stage")))?;
                StageRange { first, last }
            } else if let Some((a, b)) = t.split_once("..") {
                let first = bound(a, n).ok_or_else(|| bad(format!("`{a}` is not a stage")))?;
                let end = bound(b, n).ok_or_else(|| bad(format!("`{b}` is not a stage")))?;
                StageRange {
                    first,
                    last: end.saturating_sub(1),
                }
            } else {
                let s = bound(t, n).ok_or_else(|| bad(format!("`{t}` is not a stage range")))?;
                StageRange { first: s, last: s }
            }
        }
    };
    if range.is_empty() {
        return Err(src
            .error(span, format!("the stage range `{t}` is empty"))
            .with_label(format!("no stage lies in {}..={}", range.first, range.last))
            .with_help("the first stage must not come after the last; `a..b` excludes b, `a..=b` includes it"));
    }
    if range.first < 0 || range.last > n {
        return Err(src
            .error(span, format!("the stage range `{t}` is out of bounds"))
            .with_label(format!("stages run from 0 to N = {n}"))
            .with_help(format!("keep the range within 0..={n}")));
    }
    Ok(range)
}

fn bound(s: &str, n: i64) -> Option<i64> {
    let s: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    if s == "N" {
        return Some(n);
    }
    if let Some(rest) = s.strip_prefix("N-") {
        return rest.parse::<i64>().ok().and_then(|d| n.checked_sub(d));
    }
    if let Some(rest) = s.strip_prefix("N+") {
        return rest.parse::<i64>().ok().and_then(|d| n.checked_add(d));
    }
    s.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(t: &str) -> Result<StageRange, Diagnostic> {
        let src = SourceFile::new("t", t);
        parse(&src, t, 0..t.len(), 10)
    }

    #[test]
    fn forms() {
        assert_eq!(p("all").unwrap(), StageRange { first: 0, last: 10 });
        assert_eq!(p("0..N").unwrap(), StageRange { first: 0, last: 9 });
        assert_eq!(p("0..=N").unwrap(), StageRange { first: 0, last: 10 });
        assert_eq!(p("interior").unwrap(), StageRange { first: 1, last: 9 });
        assert_eq!(p("N-1").unwrap(), StageRange { first: 9, last: 9 });
        assert_eq!(p("2..=N-2").unwrap(), StageRange { first: 2, last: 8 });
        assert_eq!(p("last").unwrap().len(), 1);
    }

    #[test]
    fn errors() {
        assert!(p("0..=N+1").unwrap_err().message.contains("out of bounds"));
        assert!(p("5..5").unwrap_err().message.contains("empty"));
        assert!(p("zero").unwrap_err().message.contains("not a stage"));
    }
}
