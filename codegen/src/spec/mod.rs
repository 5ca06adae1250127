//! The spec language: TOML files describing one stage-structured parametric
//! SOCP. See `spec/README.md` for the language; this module reads a file,
//! checks it and compiles it into a [`ProblemTemplate`].
//!
//! ```
//! let text = r#"
//! [problem]
//! name = "hop"
//! stages = 2
//! [parameters]
//! h = { default = 1.0 }
//! [variables]
//! z = { stages = "all" }
//! [[constraints]]
//! name = "start"
//! expr = "z[0] == h"
//! [[constraints]]
//! name = "floor"
//! stages = "all"
//! expr = "z[k] >= 0"
//! [[objective]]
//! stages = "all"
//! sum_squares = "z[k]"
//! "#;
//! let t = codegen::spec::from_text("hop.toml", text).unwrap();
//! assert_eq!((t.num_cols(), t.num_rows()), (3, 4));
//! ```

mod compile;
mod lower;
pub(crate) mod raw;
pub mod stages;

use std::path::Path;

use crate::diag::{Diagnostic, SourceFile};
use crate::params::toml_error;
use crate::template::ProblemTemplate;

pub use lower::FUNCTIONS;

/// Compiles the spec text `text`, read from the file `name`.
pub fn from_text(name: &str, text: &str) -> Result<ProblemTemplate, Diagnostic> {
    let src = SourceFile::new(name, text);
    let raw: raw::RawSpec = toml::from_str(text).map_err(|e| toml_error(&src, &e))?;
    compile::compile(&src, raw)
}

/// Reads and compiles the spec file at `path`.
pub fn load(path: &Path) -> Result<ProblemTemplate, Diagnostic> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Diagnostic::new(format!("cannot read spec `{}`: {e}", path.display()))
            .with_help("give the path of a spec file, e.g. `spec/landing_n150.toml`")
    })?;
    from_text(&path.display().to_string(), &text)
}
