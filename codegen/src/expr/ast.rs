//! The syntax tree of spec expressions, before names are resolved.

use crate::diag::Span;

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
}

/// A relation between two sides of a constraint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelOp {
    /// `==`
    Eq,
    /// `<=`
    Le,
    /// `>=`
    Ge,
}

/// One node of the tree with its span (byte offsets in the spec file).
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// What the node is.
    pub kind: NodeKind,
    /// Where it is.
    pub span: Span,
}

/// The kinds of nodes.
#[derive(Clone, Debug, PartialEq)]
pub enum NodeKind {
    /// A numeric literal.
    Num(f64),
    /// A name: parameter, variable, definition, `k`, `N` or `pi`.
    Name(String),
    /// A function call `f(a, b)`; the span of the name is kept for messages.
    Call {
        /// Function name.
        name: String,
        /// Span of the name alone.
        name_span: Span,
        /// Arguments.
        args: Vec<Node>,
    },
    /// Indexing `a[i]`: a stage of a variable, or a component of a vector.
    Index(Box<Node>, Box<Node>),
    /// A vector literal `[a, b, c]`.
    Vector(Vec<Node>),
    /// Unary minus.
    Neg(Box<Node>),
    /// A binary operation.
    Bin(BinOp, Box<Node>, Box<Node>),
}

/// A parsed constraint: `lhs op rhs`, or a bare expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Relation {
    /// Left side.
    pub lhs: Node,
    /// The relation and the other side, if there is one.
    pub rel: Option<(RelOp, Span, Node)>,
}
