//! Diagnostics with file, line and column, rendered like rustc's.
//!
//! Every user mistake in a spec or a parameter file becomes a [`Diagnostic`]:
//! what is wrong, where (a byte span in a [`SourceFile`]), a short label
//! under the offending text and, where we can tell, what to change.
//!
//! ```
//! use codegen::diag::SourceFile;
//! let src = SourceFile::new("demo.toml", "a = 1\nb = \"x +\"\n");
//! let d = src.error(11..14, "expected a value after `+`").with_label("here");
//! let text = d.to_string();
//! assert!(text.contains("demo.toml:2:6"));
//! ```

use std::fmt;
use std::ops::Range;
use std::sync::Arc;

/// A byte range in a source file.
pub type Span = Range<usize>;

/// The text of one input file, shared by the diagnostics that point into it.
#[derive(Clone, Debug)]
pub struct SourceFile {
    name: Arc<str>,
    text: Arc<str>,
}

impl SourceFile {
    /// Wraps `text`, read from the file called `name` (as the user named it).
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        Self {
            name: Arc::from(name.into()),
            text: Arc::from(text.into()),
        }
    }

    /// The file's name as given by the user.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// One-based line and column (in characters) of byte offset `at`.
    pub fn line_col(&self, at: usize) -> (usize, usize) {
        let at = at.min(self.text.len());
        let before = &self.text[..floor_char_boundary(&self.text, at)];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before[line_start..].chars().count() + 1;
        (line, col)
    }

    /// An error located at `span` of this file.
    pub fn error(&self, span: Span, message: impl Into<String>) -> Diagnostic {
        let (line, column) = self.line_col(span.start);
        let text = &self.text;
        let start = floor_char_boundary(text, span.start.min(text.len()));
        let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
        let end = floor_char_boundary(text, span.end.clamp(start, line_end));
        let width = text[start..end].chars().count().max(1);
        Diagnostic {
            message: message.into(),
            location: Some(Box::new(Location {
                file: self.name.to_string(),
                line,
                column,
                line_text: text[line_start..line_end].to_string(),
                width,
            })),
            label: None,
            help: None,
        }
    }
}

fn floor_char_boundary(s: &str, mut at: usize) -> usize {
    while at > 0 && !s.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// Where a diagnostic points.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// File name as the user gave it.
    pub file: String,
    /// One-based line.
    pub line: usize,
    /// One-based column, in characters.
    pub column: usize,
    /// The whole source line, for the snippet.
    pub line_text: String,
    /// Width of the underline, in characters.
    pub width: usize,
}

/// A user-facing error: message, location, label and help.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// What is wrong, one line.
    pub message: String,
    /// Where, when the mistake is in a file.
    pub location: Option<Box<Location>>,
    /// A few words printed under the offending text.
    pub label: Option<String>,
    /// What to change.
    pub help: Option<String>,
}

impl Diagnostic {
    /// An error with no file location (a command-line mistake, say).
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            location: None,
            label: None,
            help: None,
        }
    }

    /// Adds the label printed under the offending text.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// Adds a suggestion of what to change.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "error: {}", self.message)?;
        if let Some(loc) = &self.location {
            let gutter = loc.line.to_string().len();
            let pad = " ".repeat(gutter);
            writeln!(f, "{pad}--> {}:{}:{}", loc.file, loc.line, loc.column)?;
            writeln!(f, "{pad} |")?;
            writeln!(f, "{} | {}", loc.line, loc.line_text)?;
            let indent: String = loc
                .line_text
                .chars()
                .take(loc.column - 1)
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .collect();
            let marks = "^".repeat(loc.width);
            match &self.label {
                Some(label) => writeln!(f, "{pad} | {indent}{marks} {label}")?,
                None => writeln!(f, "{pad} | {indent}{marks}")?,
            }
        } else if let Some(label) = &self.label {
            writeln!(f, "  = note: {label}")?;
        }
        if let Some(help) = &self.help {
            // Aligned under the gutter's `|`, as rustc does.
            let pad = self.location.as_ref().map_or(1, |l| l.line.to_string().len());
            writeln!(f, "{} = help: {help}", " ".repeat(pad))?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostic {}

/// The closest of `candidates` to `name`, if one is close enough to suggest.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        let limit = (name.chars().count().max(c.chars().count()) / 3).max(1);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| format!("did you mean `{c}`?"))
}

/// Edit distance counting an insertion, deletion, substitution or swap of
/// two neighbouring characters as one edit (so `nrom` is one edit from
/// `norm`).
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    // d[i][j]: distance between a[..i] and b[..j].
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, x) in d[0].iter_mut().enumerate() {
        *x = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j - 1] + cost).min(d[i - 1][j] + 1).min(d[i][j - 1] + 1);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_characters() {
        let src = SourceFile::new("f.toml", "x = 1\ny = \"αβ + q\"\n");
        let at = src.text().find('q').unwrap();
        assert_eq!(src.line_col(at), (2, 11));
        assert_eq!(src.line_col(0), (1, 1));
    }

    #[test]
    fn rendering_has_snippet_and_help() {
        let src = SourceFile::new("f.toml", "a = 1\nb = \"Tmx\"\n");
        let d = src
            .error(11..14, "unknown name `Tmx`")
            .with_label("not declared")
            .with_help("did you mean `Tmax`?");
        let text = d.to_string();
        assert_eq!(
            text,
            "error: unknown name `Tmx`\n --> f.toml:2:6\n  |\n2 | b = \"Tmx\"\n  |      ^^^ not declared\n  = help: did you mean `Tmax`?\n"
        );
    }

    #[test]
    fn suggestions_only_when_close() {
        assert_eq!(
            did_you_mean("Tmx", ["Tmax", "Tmin", "dt"]).as_deref(),
            Some("did you mean `Tmax`?")
        );
        assert_eq!(did_you_mean("zzzz", ["Tmax", "dt"]), None);
        assert_eq!(
            did_you_mean("nrom", ["norm", "ln"]).as_deref(),
            Some("did you mean `norm`?")
        );
    }
}
