//! The BVH reader: a small iterative parser over lines and words, so that any input (deep
//! nesting, huge declared sizes, binary garbage) ends in a [`BvhError`] and never a panic.

use std::collections::HashMap;

use glam::{DQuat, DVec3, Quat, Vec3};

use super::error::{BvhError, BvhErrorKind as K};
use crate::motion::clip::Clip;
use crate::motion::skeleton::{Channel, Channels, Joint, Skeleton};

/// Sizes the reader accepts; anything larger is an error that names the limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Most joints in a hierarchy.
    pub max_joints: usize,
    /// Most frames.
    pub max_frames: usize,
    /// Most samples, frames × joints (each sample costs 28 bytes in memory).
    pub max_samples: usize,
}

impl Default for Limits {
    /// 1024 joints, 1,000,000 frames (2.3 h at 120 fps), 40,000,000 samples (about 1.1 GB).
    fn default() -> Limits {
        Limits {
            max_joints: 1024,
            max_frames: 1_000_000,
            max_samples: 40_000_000,
        }
    }
}

/// A word of the input with its 1-based line and column.
#[derive(Clone, Copy, Debug)]
struct Word<'a> {
    text: &'a str,
    line: usize,
    col: usize,
}

/// Walks the text line by line and word by word. Lines end at `\n`; a `\r` before it and any
/// trailing blanks are ignored.
struct Cursor<'a> {
    lines: std::str::Split<'a, char>,
    line_no: usize,
    line: &'a str,
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn new(src: &'a str) -> Cursor<'a> {
        let src = src.strip_prefix('\u{feff}').unwrap_or(src);
        Cursor {
            lines: src.split('\n'),
            line_no: 0,
            line: "",
            pos: 0,
        }
    }

    fn advance_line(&mut self) -> bool {
        match self.lines.next() {
            Some(l) => {
                self.line_no += 1;
                self.line = l.strip_suffix('\r').unwrap_or(l);
                self.pos = 0;
                true
            }
            None => false,
        }
    }

    fn col_of(&self, byte: usize) -> usize {
        self.line[..byte].chars().count() + 1
    }

    /// The next word, crossing lines as needed.
    fn word(&mut self) -> Option<Word<'a>> {
        loop {
            let rest = &self.line[self.pos..];
            if let Some(start) = rest.find(|c: char| !c.is_whitespace()) {
                let begin = self.pos + start;
                let len = self.line[begin..]
                    .find(char::is_whitespace)
                    .unwrap_or(self.line.len() - begin);
                self.pos = begin + len;
                return Some(Word {
                    text: &self.line[begin..begin + len],
                    line: self.line_no,
                    col: self.col_of(begin),
                });
            }
            if !self.advance_line() {
                return None;
            }
        }
    }

    /// The rest of the current line, trimmed (possibly empty), and its column.
    fn rest_of_line(&mut self) -> (&'a str, usize) {
        let rest = &self.line[self.pos..];
        let start = rest
            .find(|c: char| !c.is_whitespace())
            .unwrap_or(rest.len());
        let col = self.col_of(self.pos + start);
        self.pos = self.line.len();
        (rest[start..].trim_end(), col)
    }

    /// The next whole line (the rest of the current one first, if it is not blank).
    fn next_line(&mut self) -> Option<(usize, &'a str)> {
        let (rest, _) = self.rest_of_line();
        if !rest.is_empty() {
            return Some((self.line_no, rest));
        }
        if !self.advance_line() {
            return None;
        }
        self.pos = self.line.len();
        Some((self.line_no, self.line))
    }

    fn line_no(&self) -> usize {
        self.line_no.max(1)
    }
}

fn err(line: usize, col: Option<usize>, kind: K) -> BvhError {
    BvhError::at(line, col, kind)
}

fn eof(cur: &Cursor, expected: &str) -> BvhError {
    err(
        cur.line_no(),
        None,
        K::UnexpectedEof {
            expected: expected.into(),
        },
    )
}

fn number(w: Word) -> Result<f64, BvhError> {
    let v: f64 = w
        .text
        .parse()
        .map_err(|_| err(w.line, Some(w.col), K::NotANumber(w.text.into())))?;
    // Values are stored as f32: a number past its range is as unusable as infinity.
    if !(v as f32).is_finite() {
        return Err(err(w.line, Some(w.col), K::NotFinite(w.text.into())));
    }
    Ok(v)
}

fn expect_word<'a>(cur: &mut Cursor<'a>, expected: &str) -> Result<Word<'a>, BvhError> {
    cur.word().ok_or_else(|| eof(cur, expected))
}

fn expect_exact(cur: &mut Cursor, text: &str, expected: &str) -> Result<(), BvhError> {
    let w = expect_word(cur, expected)?;
    if w.text != text {
        return Err(err(
            w.line,
            Some(w.col),
            K::Expected {
                expected: expected.into(),
                found: w.text.into(),
            },
        ));
    }
    Ok(())
}

fn read_vec3(cur: &mut Cursor) -> Result<DVec3, BvhError> {
    let mut v = [0.0; 3];
    for x in &mut v {
        let w = expect_word(cur, "three numbers after OFFSET")?;
        *x = number(w)?;
    }
    Ok(DVec3::from_array(v))
}

/// A joint while its block is being read.
struct Building {
    name: String,
    parent: Option<usize>,
    offset: Option<Vec3>,
    channels: Option<Channels>,
    end_site: Option<Vec3>,
    line: usize,
    opened: usize,
    has_children: bool,
}

fn too_large(line: usize, what: &'static str, found: u64, limit: usize) -> BvhError {
    err(
        line,
        None,
        K::TooLarge {
            what,
            found,
            limit: limit as u64,
        },
    )
}

/// Reads `ROOT name` / `JOINT name` up to and including its `{`.
fn open_joint(
    cur: &mut Cursor,
    keyword: Word,
    parent: Option<usize>,
    joints: &mut Vec<Building>,
    names: &mut HashMap<String, usize>,
    limits: &Limits,
) -> Result<(), BvhError> {
    let (rest, col) = cur.rest_of_line();
    let (name, brace_here) = match rest.strip_suffix('{') {
        Some(n) => (n.trim_end(), true),
        None => (rest, false),
    };
    if name.is_empty() {
        return Err(err(
            keyword.line,
            Some(col),
            K::Expected {
                expected: format!("a joint name after {}", keyword.text),
                found: if brace_here {
                    "{".into()
                } else {
                    "end of line".into()
                },
            },
        ));
    }
    // Braces are structure: a name holding one could not be written back and read the same.
    if name.contains(['{', '}']) {
        return Err(err(
            keyword.line,
            Some(col),
            K::Expected {
                expected: format!("a joint name (without braces) after {}", keyword.text),
                found: name.into(),
            },
        ));
    }
    if let Some(&first) = names.get(name) {
        return Err(err(
            keyword.line,
            Some(col),
            K::DuplicateJoint {
                name: name.into(),
                first_line: joints[first].line,
            },
        ));
    }
    if joints.len() >= limits.max_joints {
        return Err(too_large(
            keyword.line,
            "the number of joints",
            joints.len() as u64 + 1,
            limits.max_joints,
        ));
    }
    let opened = if brace_here {
        keyword.line
    } else {
        let w = expect_word(cur, &format!("`{{` to open the block of `{name}`"))?;
        if w.text != "{" {
            return Err(err(
                w.line,
                Some(w.col),
                K::Expected {
                    expected: format!("`{{` to open the block of `{name}`"),
                    found: w.text.into(),
                },
            ));
        }
        w.line
    };
    names.insert(name.into(), joints.len());
    joints.push(Building {
        name: name.into(),
        parent,
        offset: None,
        channels: None,
        end_site: None,
        line: keyword.line,
        opened,
        has_children: false,
    });
    Ok(())
}

fn read_channels(cur: &mut Cursor, keyword: Word) -> Result<Channels, BvhError> {
    let (rest, col) = cur.rest_of_line();
    let mut words = rest.split_whitespace();
    let count_text = words.next().ok_or_else(|| {
        err(
            keyword.line,
            Some(col),
            K::Expected {
                expected: "a channel count after CHANNELS".into(),
                found: "end of line".into(),
            },
        )
    })?;
    let declared: usize = count_text.parse().map_err(|_| {
        err(
            keyword.line,
            Some(col),
            K::ChannelCount {
                declared: count_text.into(),
                found: "that is not a whole number".into(),
            },
        )
    })?;
    if declared > Channels::MAX {
        return Err(err(
            keyword.line,
            Some(col),
            K::ChannelCount {
                declared: count_text.into(),
                found: "a joint can have at most 6".into(),
            },
        ));
    }
    let names: Vec<&str> = words.collect();
    if names.len() != declared {
        return Err(err(
            keyword.line,
            Some(col),
            K::ChannelCount {
                declared: count_text.into(),
                found: format!("the line names {}", names.len()),
            },
        ));
    }
    let mut list = Vec::with_capacity(declared);
    for name in names {
        let c = Channel::from_name(name)
            .ok_or_else(|| err(keyword.line, None, K::UnknownChannel(name.into())))?;
        if list.contains(&c) {
            return Err(err(keyword.line, None, K::DuplicateChannel(name.into())));
        }
        list.push(c);
    }
    Ok(Channels::new(list).expect("checked length and duplicates"))
}

/// Reads the `HIERARCHY` section up to and including `MOTION`.
fn read_hierarchy(cur: &mut Cursor, limits: &Limits) -> Result<Vec<Building>, BvhError> {
    let first = cur.word().ok_or_else(|| eof(cur, "HIERARCHY"))?;
    if first.text != "HIERARCHY" {
        return Err(err(
            first.line,
            Some(first.col),
            K::UnknownKeyword {
                found: first.text.into(),
                expected: "HIERARCHY at the start of the file".into(),
            },
        ));
    }
    let mut joints: Vec<Building> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut stack: Vec<usize> = Vec::new();
    loop {
        let Some(w) = cur.word() else {
            return Err(match stack.last() {
                Some(&top) => err(
                    cur.line_no(),
                    None,
                    K::UnclosedBlock {
                        joint: joints[top].name.clone(),
                        opened: joints[top].opened,
                    },
                ),
                None if joints.is_empty() => err(cur.line_no(), None, K::NoJoints),
                None => eof(cur, "MOTION"),
            });
        };
        let at = |kind| err(w.line, Some(w.col), kind);
        match (w.text, stack.last().copied()) {
            ("ROOT", None) => {
                if !joints.is_empty() {
                    return Err(at(K::SecondRoot));
                }
                open_joint(cur, w, None, &mut joints, &mut names, limits)?;
                stack.push(0);
            }
            ("MOTION", None) => {
                if joints.is_empty() {
                    return Err(at(K::NoJoints));
                }
                return Ok(joints);
            }
            ("MOTION", Some(top)) => {
                return Err(at(K::UnclosedBlock {
                    joint: joints[top].name.clone(),
                    opened: joints[top].opened,
                }));
            }
            ("JOINT", Some(top)) => {
                if joints[top].offset.is_none() {
                    return Err(at(K::MissingOffset(joints[top].name.clone())));
                }
                joints[top].has_children = true;
                open_joint(cur, w, Some(top), &mut joints, &mut names, limits)?;
                stack.push(joints.len() - 1);
            }
            ("End", Some(top)) => {
                if joints[top].offset.is_none() {
                    return Err(at(K::MissingOffset(joints[top].name.clone())));
                }
                expect_exact(cur, "Site", "`Site` after `End`")?;
                if joints[top].end_site.is_some() {
                    return Err(at(K::Repeated {
                        what: "End Site".into(),
                        joint: joints[top].name.clone(),
                    }));
                }
                expect_exact(cur, "{", "`{` to open the End Site block")?;
                expect_exact(cur, "OFFSET", "OFFSET in the End Site block")?;
                let v = read_vec3(cur)?;
                let close = expect_word(cur, "`}` to close the End Site block")?;
                if close.text != "}" {
                    return Err(err(
                        close.line,
                        Some(close.col),
                        K::Expected {
                            expected: "`}` to close the End Site block".into(),
                            found: close.text.into(),
                        },
                    ));
                }
                joints[top].end_site = Some(v.as_vec3());
            }
            ("OFFSET", Some(top)) => {
                let j = &joints[top];
                if j.offset.is_some() || j.has_children || j.end_site.is_some() {
                    return Err(at(K::Repeated {
                        what: "OFFSET".into(),
                        joint: j.name.clone(),
                    }));
                }
                let v = read_vec3(cur)?;
                joints[top].offset = Some(v.as_vec3());
            }
            ("CHANNELS", Some(top)) => {
                if joints[top].channels.is_some() || joints[top].has_children {
                    return Err(at(K::Repeated {
                        what: "CHANNELS".into(),
                        joint: joints[top].name.clone(),
                    }));
                }
                joints[top].channels = Some(read_channels(cur, w)?);
            }
            ("}", Some(top)) => {
                if joints[top].offset.is_none() {
                    return Err(at(K::MissingOffset(joints[top].name.clone())));
                }
                stack.pop();
            }
            (text, top) => {
                let expected = match top {
                    None if joints.is_empty() => "ROOT".to_string(),
                    None => "MOTION after the hierarchy".to_string(),
                    Some(t) => format!(
                        "OFFSET, CHANNELS, JOINT, End Site or `}}` in the block of `{}`",
                        joints[t].name
                    ),
                };
                return Err(at(K::UnknownKeyword {
                    found: text.into(),
                    expected,
                }));
            }
        }
    }
}

/// Parses BVH text into a [`Clip`] in the file's own units, with the default [`Limits`].
pub fn parse(src: &str) -> Result<Clip, BvhError> {
    parse_with_limits(src, &Limits::default())
}

/// Parses BVH text into a [`Clip`] in the file's own units.
pub fn parse_with_limits(src: &str, limits: &Limits) -> Result<Clip, BvhError> {
    if src.trim_start_matches('\u{feff}').trim().is_empty() {
        return Err(err(0, None, K::Empty));
    }
    let mut cur = Cursor::new(src);
    let built = read_hierarchy(&mut cur, limits)?;

    // Frames: N
    expect_exact(&mut cur, "Frames:", "`Frames:` after MOTION")?;
    let w = expect_word(&mut cur, "the frame count after `Frames:`")?;
    let declared: u64 = w
        .text
        .parse()
        .map_err(|_| err(w.line, Some(w.col), K::BadFrameCount(w.text.into())))?;
    let frames_line = w.line;
    let n_joints = built.len();
    if declared > limits.max_frames as u64 {
        return Err(too_large(
            frames_line,
            "the frame count",
            declared,
            limits.max_frames,
        ));
    }
    let declared = declared as usize;
    // Memory in proportion to the text: each sample (a joint in a frame, 28 bytes) needs at
    // least one character of frame data unless most joints have no channels; a hierarchy of
    // channel-less joints under a one-channel root would otherwise turn 2 bytes per frame into
    // kilobytes.
    let by_size = src.len().saturating_mul(2).saturating_add(1 << 16);
    if declared.saturating_mul(n_joints) > by_size {
        return Err(too_large(
            frames_line,
            "frames × joints for a file of this size (2 per byte)",
            (declared as u64).saturating_mul(n_joints as u64),
            by_size,
        ));
    }
    if declared.saturating_mul(n_joints) > limits.max_samples {
        return Err(too_large(
            frames_line,
            "frames × joints",
            (declared as u64).saturating_mul(n_joints as u64),
            limits.max_samples,
        ));
    }

    // Frame Time: t
    expect_exact(&mut cur, "Frame", "`Frame Time:` after the frame count")?;
    expect_exact(&mut cur, "Time:", "`Time:` after `Frame`")?;
    let w = expect_word(&mut cur, "the frame time after `Frame Time:`")?;
    let frame_time = number(w)?;
    if !(frame_time > 0.0 && frame_time <= 10.0) {
        return Err(err(w.line, Some(w.col), K::BadFrameTime(frame_time)));
    }

    // Skeleton.
    let joints: Vec<Joint> = built
        .into_iter()
        .map(|b| Joint {
            name: b.name,
            parent: b.parent,
            offset: b.offset.unwrap_or(Vec3::ZERO),
            channels: b.channels.unwrap_or_default(),
            end_site: b.end_site,
        })
        .collect();
    let skeleton = Skeleton::new(joints).expect("the parser builds parents before children");
    let n_channels = skeleton.channel_count();

    // Frame lines.
    let reserve = declared.min(100_000) * n_joints;
    let mut rotations: Vec<Quat> = Vec::with_capacity(reserve);
    let mut translations: Vec<Vec3> = Vec::with_capacity(reserve);
    let mut values: Vec<f64> = Vec::with_capacity(n_channels);
    let mut frame = 0usize;
    while let Some((line_no, line)) = cur.next_line() {
        if line.trim().is_empty() {
            continue;
        }
        if frame >= declared {
            return Err(err(line_no, None, K::TooManyFrames { declared }));
        }
        values.clear();
        let mut count = 0usize;
        let col = |byte: usize| line[..byte].chars().count() + 1;
        let mut rest = line;
        while let Some(start) = rest.find(|c: char| !c.is_whitespace()) {
            let len = rest[start..]
                .find(char::is_whitespace)
                .unwrap_or(rest.len() - start);
            let word = &rest[start..start + len];
            let begin = line.len() - rest.len() + start;
            rest = &rest[start + len..];
            count += 1;
            if count > n_channels {
                return Err(err(
                    line_no,
                    Some(col(begin)),
                    K::FrameValueCount {
                        frame,
                        expected: n_channels,
                        found: line.split_whitespace().count(),
                    },
                ));
            }
            // Columns are counted only for an error: counting them per word is quadratic.
            match word.parse::<f64>() {
                Ok(v) if (v as f32).is_finite() => values.push(v),
                _ => {
                    return Err(number(Word {
                        text: word,
                        line: line_no,
                        col: col(begin),
                    })
                    .unwrap_err());
                }
            }
        }
        if count != n_channels {
            return Err(err(
                line_no,
                None,
                K::FrameValueCount {
                    frame,
                    expected: n_channels,
                    found: count,
                },
            ));
        }
        decode_frame(&skeleton, &values, &mut rotations, &mut translations);
        frame += 1;
    }
    if frame < declared {
        return Err(err(
            cur.line_no(),
            None,
            K::TooFewFrames {
                declared,
                found: frame,
            },
        ));
    }
    Clip::new(skeleton, frame_time as f32, rotations, translations).map_err(|e| {
        // Unreachable for checked values; reported rather than trusted.
        err(
            cur.line_no(),
            None,
            K::Expected {
                expected: "a valid clip".into(),
                found: e.to_string(),
            },
        )
    })
}

/// Turns one frame's channel values into local rotations and translations (in f64, so Euler
/// composition adds no visible error).
fn decode_frame(skeleton: &Skeleton, values: &[f64], rots: &mut Vec<Quat>, trans: &mut Vec<Vec3>) {
    let mut k = 0;
    for joint in skeleton.joints() {
        let mut q = DQuat::IDENTITY;
        let mut t = joint.offset.as_dvec3();
        for &c in joint.channels.as_slice() {
            let v = values[k];
            k += 1;
            if c.is_rotation() {
                q *= DQuat::from_axis_angle(c.axis().unit().as_dvec3(), v.to_radians());
            } else {
                t[c.axis().index()] = v;
            }
        }
        rots.push(q.normalize().as_quat());
        trans.push(t.as_vec3());
    }
}
