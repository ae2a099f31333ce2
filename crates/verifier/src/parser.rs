//! The parser of the formula syntax (grammar in the crate docs) with precise errors.
//!
//! Hand-written: a lexer that turns the input into tokens with byte spans, then a
//! recursive-descent parser with one function per precedence level. It never
//! panics: every malformed input, including very deep nesting, is a [`ParseError`].

use std::fmt;
use std::ops::Range;

use crate::ap::ApRegistry;
use crate::syntax::Formula;

/// Deepest formula tree the parser builds; deeper input is an error, which keeps
/// every recursive pass over a formula (here and in the compiler) within the stack.
pub const MAX_DEPTH: usize = 200;

/// Why a formula could not be parsed, and where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// Byte range of the offending input (empty at the end of the input).
    pub span: Range<usize>,
    /// What is wrong, e.g. "unknown atomic proposition `foo`".
    pub message: String,
    /// What the parser expected at the span.
    pub expected: String,
    /// For an unknown AP, the closest registered names (best first).
    pub suggestions: Vec<String>,
}

impl ParseError {
    /// The formula on one line, a caret line under the span, and the message.
    pub fn render(&self, src: &str) -> String {
        // Control characters (newlines, tabs) would break the caret alignment.
        let line: String = src
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        let start = self.span.start.min(src.len());
        let end = self.span.end.clamp(start, src.len());
        let before = src.get(..start).map_or(0, |s| s.chars().count());
        let width = src.get(start..end).map_or(0, |s| s.chars().count()).max(1);
        format!(
            "{line}\n{}{}\n{self}",
            " ".repeat(before),
            "^".repeat(width)
        )
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at bytes {}..{}: expected {}",
            self.message, self.span.start, self.span.end, self.expected
        )?;
        if !self.suggestions.is_empty() {
            let names: Vec<String> = self.suggestions.iter().map(|s| format!("`{s}`")).collect();
            write!(f, "; did you mean {}?", names.join(", "))?;
        }
        Ok(())
    }
}

impl std::error::Error for ParseError {}

/// Parses `src`; every AP must be registered in `reg`.
pub fn parse(src: &str, reg: &ApRegistry) -> Result<Formula, ParseError> {
    Parser::new(src, Aps::Fixed(reg))?.run()
}

/// Parses `src`, registering every identifier as an AP in order of first
/// appearance (for checking a formula's syntax without a registry).
pub fn parse_open(src: &str) -> Result<(Formula, ApRegistry), ParseError> {
    let mut reg = ApRegistry::default();
    let f = Parser::new(src, Aps::Open(&mut reg))?.run()?;
    Ok((f, reg))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tok {
    LParen,
    RParen,
    Implies,
    Not,
    And,
    Or,
    Until,
    Eventually,
    Globally,
    Next,
    True,
    False,
    Ident,
    /// A character no token starts with; the lexer stops there, and the parser
    /// reports it with what it expected at that point.
    Invalid,
    End,
}

impl Tok {
    fn describe(self) -> &'static str {
        match self {
            Tok::LParen => "`(`",
            Tok::RParen => "`)`",
            Tok::Implies => "`=>`",
            Tok::Not => "`not`",
            Tok::And => "`and`",
            Tok::Or => "`or`",
            Tok::Until => "`U`",
            Tok::Eventually => "`F`",
            Tok::Globally => "`G`",
            Tok::Next => "`X`",
            Tok::True => "`true`",
            Tok::False => "`false`",
            Tok::Ident => "an atomic proposition",
            Tok::Invalid => "character",
            Tok::End => "end of the formula",
        }
    }
}

const EXPECTED_OPERAND: &str =
    "an atomic proposition, `true`, `false`, `not`, `F`, `G`, `X` or `(`";
const EXPECTED_OPERATOR: &str = "`and`, `or`, `=>`, `U` or the end of the formula";
const EXPECTED_CLOSE: &str = "`and`, `or`, `=>`, `U` or `)`";

fn lex(src: &str) -> Result<Vec<(Tok, Range<usize>)>, ParseError> {
    let bytes = src.as_bytes();
    let mut toks = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c == b'(' {
            toks.push((Tok::LParen, i..i + 1));
            i += 1;
        } else if c == b')' {
            toks.push((Tok::RParen, i..i + 1));
            i += 1;
        } else if c == b'=' && bytes.get(i + 1) == Some(&b'>') {
            toks.push((Tok::Implies, i..i + 2));
            i += 2;
        } else if c.is_ascii_alphabetic() {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            let tok = match &src[start..i] {
                "not" => Tok::Not,
                "and" => Tok::And,
                "or" => Tok::Or,
                "U" => Tok::Until,
                "F" => Tok::Eventually,
                "G" => Tok::Globally,
                "X" => Tok::Next,
                "true" => Tok::True,
                "false" => Tok::False,
                _ => Tok::Ident,
            };
            toks.push((tok, start..i));
        } else {
            // A whole UTF-8 character, so the span is a valid slice of `src`. The
            // parser reports it: only it knows what was expected there.
            let len = src[i..].chars().next().map_or(1, char::len_utf8);
            toks.push((Tok::Invalid, i..i + len));
            toks.push((Tok::End, i + len..i + len));
            return Ok(toks);
        }
    }
    toks.push((Tok::End, src.len()..src.len()));
    Ok(toks)
}

enum Aps<'a> {
    Fixed(&'a ApRegistry),
    Open(&'a mut ApRegistry),
}

struct Parser<'a> {
    src: &'a str,
    toks: Vec<(Tok, Range<usize>)>,
    pos: usize,
    aps: Aps<'a>,
}

/// A subtree and its height.
type Parsed = (Formula, usize);

impl<'a> Parser<'a> {
    fn new(src: &'a str, aps: Aps<'a>) -> Result<Parser<'a>, ParseError> {
        Ok(Parser {
            src,
            toks: lex(src)?,
            pos: 0,
            aps,
        })
    }

    fn run(mut self) -> Result<Formula, ParseError> {
        let (f, _) = self.formula(0)?;
        let (tok, span) = self.peek();
        if tok == Tok::End {
            Ok(f)
        } else {
            Err(self.unexpected(tok, span, EXPECTED_OPERATOR))
        }
    }

    fn peek(&self) -> (Tok, Range<usize>) {
        let (t, s) = &self.toks[self.pos.min(self.toks.len() - 1)];
        (*t, s.clone())
    }

    fn bump(&mut self) {
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
    }

    fn unexpected(&self, tok: Tok, span: Range<usize>, expected: &str) -> ParseError {
        let found = if tok == Tok::Ident {
            format!("atomic proposition `{}`", &self.src[span.clone()])
        } else if tok == Tok::Invalid {
            let ch = &self.src[span.clone()];
            let hint = match ch {
                "!" | "~" => "; write `not`",
                "&" => "; write `and`",
                "|" => "; write `or`",
                "-" | "=" => "; implication is written `=>`",
                _ => "",
            };
            format!("character `{}`{hint}", ch.escape_debug())
        } else {
            tok.describe().to_string()
        };
        ParseError {
            span,
            message: format!("unexpected {found}"),
            expected: expected.to_string(),
            suggestions: Vec::new(),
        }
    }

    fn too_deep(&self, span: Range<usize>) -> ParseError {
        ParseError {
            span,
            message: format!("formula nested more than {MAX_DEPTH} levels deep"),
            expected: "a less deeply nested formula".to_string(),
            suggestions: Vec::new(),
        }
    }

    /// Builds a node of height `1 + max(children)`, refusing trees deeper than MAX_DEPTH.
    fn node(
        &self,
        f: Formula,
        child_height: usize,
        span: Range<usize>,
    ) -> Result<Parsed, ParseError> {
        if child_height + 1 > MAX_DEPTH {
            Err(self.too_deep(span))
        } else {
            Ok((f, child_height + 1))
        }
    }

    /// `formula = implication [ "U" formula ]` (right-associative).
    fn formula(&mut self, depth: usize) -> Result<Parsed, ParseError> {
        if depth > MAX_DEPTH {
            return Err(self.too_deep(self.peek().1));
        }
        let (lhs, hl) = self.implication(depth)?;
        let (tok, span) = self.peek();
        if tok != Tok::Until {
            return Ok((lhs, hl));
        }
        self.bump();
        let (rhs, hr) = self.formula(depth + 1)?;
        self.node(
            Formula::Until(Box::new(lhs), Box::new(rhs)),
            hl.max(hr),
            span,
        )
    }

    /// `implication = disjunction [ "=>" implication ]` (right-associative).
    fn implication(&mut self, depth: usize) -> Result<Parsed, ParseError> {
        if depth > MAX_DEPTH {
            return Err(self.too_deep(self.peek().1));
        }
        let (lhs, hl) = self.disjunction(depth)?;
        let (tok, span) = self.peek();
        if tok != Tok::Implies {
            return Ok((lhs, hl));
        }
        self.bump();
        let (rhs, hr) = self.implication(depth + 1)?;
        self.node(
            Formula::Implies(Box::new(lhs), Box::new(rhs)),
            hl.max(hr),
            span,
        )
    }

    /// `disjunction = conjunction { "or" conjunction }` (left-associative).
    fn disjunction(&mut self, depth: usize) -> Result<Parsed, ParseError> {
        let (mut lhs, mut h) = self.conjunction(depth)?;
        loop {
            let (tok, span) = self.peek();
            if tok != Tok::Or {
                return Ok((lhs, h));
            }
            self.bump();
            let (rhs, hr) = self.conjunction(depth)?;
            (lhs, h) = self.node(Formula::Or(Box::new(lhs), Box::new(rhs)), h.max(hr), span)?;
        }
    }

    /// `conjunction = unary { "and" unary }` (left-associative).
    fn conjunction(&mut self, depth: usize) -> Result<Parsed, ParseError> {
        let (mut lhs, mut h) = self.unary(depth)?;
        loop {
            let (tok, span) = self.peek();
            if tok != Tok::And {
                return Ok((lhs, h));
            }
            self.bump();
            let (rhs, hr) = self.unary(depth)?;
            (lhs, h) = self.node(Formula::And(Box::new(lhs), Box::new(rhs)), h.max(hr), span)?;
        }
    }

    /// `unary = "not" unary | ("F" | "G" | "X") formula | primary`.
    fn unary(&mut self, depth: usize) -> Result<Parsed, ParseError> {
        let (tok, span) = self.peek();
        if depth > MAX_DEPTH {
            return Err(self.too_deep(span));
        }
        match tok {
            Tok::Not => {
                self.bump();
                let (a, h) = self.unary(depth + 1)?;
                self.node(Formula::Not(Box::new(a)), h, span)
            }
            Tok::Eventually | Tok::Globally | Tok::Next => {
                self.bump();
                // A prefix temporal operator takes everything to its right.
                let (a, h) = self.formula(depth + 1)?;
                let a = Box::new(a);
                let f = match tok {
                    Tok::Eventually => Formula::Eventually(a),
                    Tok::Globally => Formula::Globally(a),
                    _ => Formula::Next(a),
                };
                self.node(f, h, span)
            }
            _ => self.primary(depth),
        }
    }

    /// `primary = "true" | "false" | ap | "(" formula ")"`.
    fn primary(&mut self, depth: usize) -> Result<Parsed, ParseError> {
        let (tok, span) = self.peek();
        match tok {
            Tok::True => {
                self.bump();
                Ok((Formula::True, 1))
            }
            Tok::False => {
                self.bump();
                Ok((Formula::False, 1))
            }
            Tok::Ident => {
                let name = &self.src[span.clone()];
                let index = match &mut self.aps {
                    Aps::Fixed(reg) => reg.index(name).ok_or_else(|| ParseError {
                        span: span.clone(),
                        message: format!("unknown atomic proposition `{name}`"),
                        expected: "a registered atomic proposition".to_string(),
                        suggestions: reg.closest(name, 3),
                    })?,
                    Aps::Open(reg) => match reg.index(name) {
                        Some(i) => i,
                        None => reg.push(name.to_string()).map_err(|e| ParseError {
                            span: span.clone(),
                            message: e.to_string(),
                            expected: "fewer distinct atomic propositions".to_string(),
                            suggestions: Vec::new(),
                        })?,
                    },
                };
                self.bump();
                Ok((
                    Formula::Ap {
                        index,
                        name: name.to_string(),
                    },
                    1,
                ))
            }
            Tok::LParen => {
                self.bump();
                let (f, h) = self.formula(depth + 1)?;
                let (close, cspan) = self.peek();
                if close != Tok::RParen {
                    let mut err = self.unexpected(close, cspan, EXPECTED_CLOSE);
                    err.message
                        .push_str(&format!(" (the `(` at byte {} is not closed)", span.start));
                    return Err(err);
                }
                self.bump();
                Ok((f, h))
            }
            _ => Err(self.unexpected(tok, span, EXPECTED_OPERAND)),
        }
    }
}
