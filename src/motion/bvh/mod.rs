//! BioVision Hierarchy (BVH) files: reading ([`parse`]) and writing ([`write()`]).
//!
//! What is read, as real exports have it: one `ROOT` with nested `JOINT` and `End Site` blocks;
//! `OFFSET`; `CHANNELS` with 0–6 distinct channels on **any** joint, in any order of positions and
//! rotations; `MOTION`, `Frames:`, `Frame Time:` and one line of numbers per frame. Tabs or
//! spaces, CRLF or LF line ends, trailing blanks, a UTF-8 byte-order mark, scientific notation and
//! a missing final newline are all fine; blank lines between frames are skipped. Joint names may
//! contain spaces (the name is the rest of the `JOINT` line).
//!
//! Semantics: rotation channels compose in the listed order (`Zrotation Xrotation Yrotation` is
//! `Rz·Rx·Ry`); position channels set the joint's local translation on that axis, replacing the
//! `OFFSET` component (the convention of the CMU, Mixamo and Blender exports).
//!
//! Not supported, each an error that says so: more than one `ROOT`, a second `End Site` in one
//! block, `CHANNELS` after a child joint, frames wrapped over several lines.

mod error;
mod parse;
mod write;

pub use error::{BvhError, BvhErrorKind};
pub use parse::{Limits, parse, parse_with_limits};
pub use write::{euler_degrees, write};

use std::path::Path;

use crate::motion::clip::Clip;

/// Largest BVH file [`read_file`] opens: 512 MiB.
pub const MAX_FILE_BYTES: u64 = 512 * 1024 * 1024;

/// Reads and parses a BVH file (in its own units); errors name the file.
pub fn read_file(path: impl AsRef<Path>) -> Result<Clip, BvhError> {
    let path = path.as_ref();
    let fail = |kind| BvhError::at(0, None, kind).in_file(path);
    let meta = std::fs::metadata(path).map_err(|e| fail(BvhErrorKind::Io(e.to_string())))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(fail(BvhErrorKind::TooLarge {
            what: "the file size in bytes",
            found: meta.len(),
            limit: MAX_FILE_BYTES,
        }));
    }
    let bytes = std::fs::read(path).map_err(|e| fail(BvhErrorKind::Io(e.to_string())))?;
    parse_bytes(&bytes).map_err(|e| e.in_file(path))
}

/// Parses BVH bytes; text that is not UTF-8 is an error naming the line where it stops being
/// text.
pub fn parse_bytes(bytes: &[u8]) -> Result<Clip, BvhError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let good = &bytes[..e.valid_up_to()];
        let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
        let col = good.len() - good.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1) + 1;
        BvhError::at(line, Some(col), BvhErrorKind::NotText)
    })?;
    parse(text)
}
