//! The expression language of specs: syntax ([`ast`], [`parse`]) and
//! resolved scalar expressions with evaluation and linearisation ([`sym`]).

pub mod ast;
pub mod parse;
pub mod sym;
