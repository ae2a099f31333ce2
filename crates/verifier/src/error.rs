//! The errors of the verifier crate.

use crate::parser::ParseError;

/// Anything that can go wrong building registries, monitors and property sets.
#[derive(Debug, thiserror::Error)]
pub enum VerifierError {
    /// A formula does not parse.
    #[error("{0}")]
    Parse(#[from] ParseError),
    /// An AP name is not a valid identifier or is a keyword.
    #[error("invalid atomic proposition name `{name}`: {reason}")]
    InvalidApName {
        /// The offending name.
        name: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The same AP name was registered twice.
    #[error("atomic proposition `{name}` is registered twice")]
    DuplicateAp {
        /// The repeated name.
        name: String,
    },
    /// More APs than fit in a [`Valuation`](crate::Valuation).
    #[error("more than {max} atomic propositions")]
    TooManyAps {
        /// The limit.
        max: usize,
    },
    /// A formula refers to an AP index or name that the registry does not have.
    #[error("the formula's atomic proposition `{name}` (index {index}) is not in the registry")]
    ApMismatch {
        /// The AP's name in the formula.
        name: String,
        /// Its index in the formula.
        index: usize,
    },
    /// The formula's monitor or satisfiability check would exceed a size limit.
    #[error("formula too complex: {what} exceeds {limit}")]
    TooComplex {
        /// Which quantity overflowed.
        what: &'static str,
        /// Its limit.
        limit: usize,
    },
    /// A property of a set is invalid.
    #[error("property `{name}`: {source}")]
    Property {
        /// The property's name.
        name: String,
        /// Its formula as written.
        formula: String,
        /// What is wrong with it.
        #[source]
        source: Box<VerifierError>,
    },
    /// A property's value is out of range (e.g. a non-finite reward).
    #[error("{0}")]
    InvalidValue(String),
    /// Two properties of a set share a name.
    #[error("property name `{name}` is used twice")]
    DuplicateProperty {
        /// The repeated name.
        name: String,
    },
    /// More properties than fit in the `fired` bit set of a step.
    #[error("a property set holds at most {max} properties, got {count}")]
    TooManyProperties {
        /// Properties given.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// No property belongs to the group.
    #[error("no property belongs to group `{group}` (groups: {known})")]
    UnknownGroup {
        /// The group asked for.
        group: String,
        /// The groups that exist, comma-separated.
        known: String,
    },
}

impl VerifierError {
    /// The message for a person: like `Display`, but a formula that does not parse
    /// inside a property is shown with a caret line under the error (see
    /// [`ParseError::render`]).
    pub fn render(&self) -> String {
        match self {
            VerifierError::Property {
                name,
                formula,
                source,
            } => match source.as_ref() {
                VerifierError::Parse(e) => {
                    format!(
                        "property `{name}`: formula does not parse:\n{}",
                        e.render(formula)
                    )
                }
                other => format!("property `{name}`: {}", other.render()),
            },
            other => other.to_string(),
        }
    }
}
