//! Typed errors of the BVH reader, each with the line (and column) where the problem is.

use std::fmt;
use std::path::PathBuf;

/// What went wrong while reading a BVH file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BvhErrorKind {
    /// The text ended before something that must come.
    #[error("unexpected end of file: expected {expected}")]
    UnexpectedEof {
        /// What the parser was looking for.
        expected: String,
    },
    /// A word that is not a BVH keyword where a keyword must be.
    #[error("unknown keyword `{found}`: expected {expected}")]
    UnknownKeyword {
        /// The word found.
        found: String,
        /// What may stand here.
        expected: String,
    },
    /// Something other than what must come next (a brace, a name, a number...).
    #[error("expected {expected}, found `{found}`")]
    Expected {
        /// What must come here.
        expected: String,
        /// What was found.
        found: String,
    },
    /// A `{` that is never closed.
    #[error("missing `}}` for the block of `{joint}` opened on line {opened}")]
    UnclosedBlock {
        /// Joint whose block is not closed.
        joint: String,
        /// Line of its opening brace.
        opened: usize,
    },
    /// A `CHANNELS` line whose count is not what it lists, or is out of range.
    #[error("CHANNELS declares {declared} channels but {found}")]
    ChannelCount {
        /// The count written after `CHANNELS`.
        declared: String,
        /// What was wrong with it.
        found: String,
    },
    /// A channel name that is not one of the six BVH channels.
    #[error(
        "unknown channel `{0}`: expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation"
    )]
    UnknownChannel(String),
    /// A channel listed twice on one joint.
    #[error("channel `{0}` is listed twice on one joint")]
    DuplicateChannel(String),
    /// A joint with a second `CHANNELS` or `OFFSET` line, or a second `End Site`.
    #[error("`{what}` appears twice in the block of `{joint}`")]
    Repeated {
        /// The repeated item.
        what: String,
        /// Joint whose block has it twice.
        joint: String,
    },
    /// A joint block without its `OFFSET`.
    #[error("joint `{0}` has no OFFSET")]
    MissingOffset(String),
    /// A word that should be a number.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// A number that is NaN or infinite.
    #[error("`{0}` is not a finite number")]
    NotFinite(String),
    /// A frame count that is not a whole number.
    #[error("`{0}` is not a valid frame count (a whole number >= 0)")]
    BadFrameCount(String),
    /// Zero, negative or absurd frame time.
    #[error("frame time {0} s is not valid: it must be > 0 and at most 10 s")]
    BadFrameTime(f64),
    /// A frame line with the wrong number of values.
    #[error("frame {frame} has {found} values, but the hierarchy has {expected} channels")]
    FrameValueCount {
        /// Frame index (0-based).
        frame: usize,
        /// Channels in the hierarchy.
        expected: usize,
        /// Values on the line.
        found: usize,
    },
    /// Fewer frame lines than `Frames:` declares.
    #[error("`Frames:` declares {declared} frames but the file has only {found}")]
    TooFewFrames {
        /// Declared count.
        declared: usize,
        /// Frame lines found.
        found: usize,
    },
    /// More frame lines than `Frames:` declares.
    #[error("`Frames:` declares {declared} frames but there are more frame lines")]
    TooManyFrames {
        /// Declared count.
        declared: usize,
    },
    /// The hierarchy has no joint.
    #[error("the hierarchy has no joints")]
    NoJoints,
    /// Two joints with one name.
    #[error("joint name `{name}` is used twice (first on line {first_line})")]
    DuplicateJoint {
        /// The name.
        name: String,
        /// Line of the first joint with it.
        first_line: usize,
    },
    /// A second `ROOT`.
    #[error("a second ROOT: only one skeleton per file is supported")]
    SecondRoot,
    /// A size over one of the reader's limits.
    #[error("{what} is {found}, over the limit of {limit} that agewalk accepts")]
    TooLarge {
        /// What is too large.
        what: &'static str,
        /// Its size.
        found: u64,
        /// The limit.
        limit: u64,
    },
    /// Not valid UTF-8 text.
    #[error("the file is not text (invalid UTF-8)")]
    NotText,
    /// Nothing but blanks (or nothing at all).
    #[error("the file is empty: a BVH file starts with HIERARCHY")]
    Empty,
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Io(String),
}

/// A BVH reading error: the file (when known), the line and column (1-based, when known) and
/// what was wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhError {
    /// File the text came from, if any.
    pub path: Option<PathBuf>,
    /// 1-based line; 0 when the error is not about one line.
    pub line: usize,
    /// 1-based column of the offending word, where it helps.
    pub column: Option<usize>,
    /// What was wrong.
    pub kind: BvhErrorKind,
}

impl BvhError {
    /// An error at a line and column.
    pub fn at(line: usize, column: Option<usize>, kind: BvhErrorKind) -> BvhError {
        BvhError {
            path: None,
            line,
            column,
            kind,
        }
    }

    /// The same error, naming the file it came from.
    pub fn in_file(mut self, path: impl Into<PathBuf>) -> BvhError {
        self.path = Some(path.into());
        self
    }
}

impl fmt::Display for BvhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.path {
            Some(p) => write!(f, "{}", p.display())?,
            None => write!(f, "<bvh>")?,
        }
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        write!(f, ": {}", self.kind)
    }
}

impl std::error::Error for BvhError {}
