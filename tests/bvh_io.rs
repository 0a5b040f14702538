//! BVH reading and writing on the shipped CMU clips and on small hand-made files: what real files
//! contain parses, a written clip reads back to itself, and malformed text gives a typed error
//! with the right line.

use agewalk::motion::bvh::{self, BvhError, BvhErrorKind as K};
use agewalk::motion::{Clip, ModelPose, Skeleton, forward_kinematics};
use glam::{Quat, Vec3};

fn shipped(name: &str) -> (String, Clip) {
    let path = agewalk::asset_path(&format!("assets/mocap/{name}"));
    let text = std::fs::read_to_string(&path).unwrap();
    let clip = bvh::read_file(&path).unwrap_or_else(|e| panic!("{e}"));
    (text, clip)
}

/// Joint names as the file lists them, read without the parser.
fn names_in_text(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| {
            let l = l.trim();
            l.strip_prefix("ROOT ")
                .or_else(|| l.strip_prefix("JOINT "))
                .map(|n| n.trim().to_string())
        })
        .collect()
}

#[test]
fn shipped_clips_parse_with_the_files_counts_and_names() {
    for (name, frames, channels) in [("35_01.bvh", 359, 96), ("07_01.bvh", 317, 96)] {
        let (text, clip) = shipped(name);
        assert_eq!(clip.frame_count(), frames, "{name}");
        assert!((clip.frame_time() - 0.0083333).abs() < 1e-9, "{name}");
        assert_eq!(clip.skeleton().channel_count(), channels, "{name}");
        let names: Vec<String> = clip
            .skeleton()
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect();
        assert_eq!(names, names_in_text(&text), "{name}");
        assert_eq!(names.len(), 31);
        // First value of the second frame line (frame 1) is the Hips Xposition.
        let frame1: f32 = text
            .lines()
            .skip_while(|l| !l.starts_with("Frame Time"))
            .nth(2)
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!((clip.translations(1)[0].x - frame1).abs() < 1e-5);
    }
}

/// Largest rotation difference between two clips, degrees, and largest translation difference.
fn clip_difference(a: &Clip, b: &Clip) -> (f64, f32) {
    assert_eq!(a.frame_count(), b.frame_count());
    assert_eq!(a.skeleton(), b.skeleton());
    let mut rot: f64 = 0.0;
    let mut pos: f32 = 0.0;
    for f in 0..a.frame_count() {
        for (qa, qb) in a.rotations(f).iter().zip(b.rotations(f)) {
            // In f64: the tolerance (1e-4 degrees) is near f32's resolution.
            let d = qa.as_dquat().inverse() * qb.as_dquat();
            let angle = 2.0 * d.xyz().length().min(1.0).asin();
            rot = rot.max(angle.to_degrees());
        }
        for (ta, tb) in a.translations(f).iter().zip(b.translations(f)) {
            pos = pos.max((*ta - *tb).abs().max_element());
        }
    }
    (rot, pos)
}

#[test]
fn shipped_clip_round_trips_through_the_writer() {
    let (_, clip) = shipped("35_01.bvh");
    let again = bvh::parse(&bvh::write(&clip)).unwrap();
    let (rot, pos) = clip_difference(&clip, &again);
    assert!(rot < 1e-4, "rotation differs by {rot} degrees");
    assert!(pos < 1e-5, "translation differs by {pos}");
    assert_eq!(again.frame_time(), clip.frame_time());
}

#[test]
fn six_channel_joints_and_mixed_orders_round_trip() {
    let text =
        std::fs::read_to_string(agewalk::asset_path("tests/data/mixed_channels.bvh")).unwrap();
    let clip = bvh::parse(&text).unwrap();
    assert_eq!(clip.frame_count(), 3);
    assert_eq!(clip.skeleton().channel_count(), 21);
    // Position channels on a non-root joint and in an interleaved order are read.
    assert_eq!(clip.translations(0)[1], Vec3::new(0.01, 0.1, 0.002));
    assert_eq!(clip.translations(0)[3], Vec3::new(0.1, -0.05, 0.001));
    assert!((clip.translations(1)[0].x - 1.87e-5).abs() < 1e-10);
    // Rotation order as listed: root is Zrotation Xrotation Yrotation = Rz·Rx·Ry.
    let r = |a: f32| a.to_radians();
    let want = Quat::from_rotation_z(r(10.0))
        * Quat::from_rotation_x(r(20.0))
        * Quat::from_rotation_y(r(30.0));
    assert!(clip.rotations(0)[0].dot(want).abs() > 1.0 - 1e-6);
    let want_leg = Quat::from_rotation_z(r(-30.0))
        * Quat::from_rotation_y(r(45.0))
        * Quat::from_rotation_x(r(60.0));
    assert!(clip.rotations(0)[3].dot(want_leg).abs() > 1.0 - 1e-6);
    let again = bvh::parse(&bvh::write(&clip)).unwrap();
    let (rot, pos) = clip_difference(&clip, &again);
    assert!(rot < 1e-4, "rotation differs by {rot} degrees");
    assert!(pos < 1e-5, "translation differs by {pos}");
}

#[test]
fn random_rotations_round_trip_in_every_order() {
    // Every three-axis order, with angles over the whole range including near gimbal lock.
    let orders = [
        "Xrotation Yrotation Zrotation",
        "Xrotation Zrotation Yrotation",
        "Yrotation Xrotation Zrotation",
        "Yrotation Zrotation Xrotation",
        "Zrotation Xrotation Yrotation",
        "Zrotation Yrotation Xrotation",
    ];
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for order in orders {
        let mut text = format!(
            "HIERARCHY\nROOT a\n{{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition {order}\n\
             JOINT b\n{{\nOFFSET 0 1 0\nCHANNELS 3 {order}\nEnd Site\n{{\nOFFSET 0 1 0\n}}\n}}\n}}\n\
             MOTION\nFrames: 200\nFrame Time: 0.01\n"
        );
        for i in 0..200 {
            let mut v: Vec<f64> = (0..9).map(|_| rnd() * 360.0 - 180.0).collect();
            if i % 10 == 0 {
                v[4] = 90.0 - rnd() * 1e-3; // middle angle at gimbal lock
            }
            for x in &v[..3] {
                text.push_str(&format!("{:.4} ", x / 100.0));
            }
            for x in &v[3..] {
                text.push_str(&format!("{x:.4} "));
            }
            text.push('\n');
        }
        let clip = bvh::parse(&text).unwrap();
        let again = bvh::parse(&bvh::write(&clip)).unwrap();
        let (rot, pos) = clip_difference(&clip, &again);
        assert!(rot < 1e-4, "{order}: rotation differs by {rot} degrees");
        assert!(pos < 1e-5, "{order}: translation differs by {pos}");
    }
}

const SMALL: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n  JOINT Leg\n  {\n    OFFSET 0 -1 0\n    CHANNELS 3 Zrotation Yrotation Xrotation\n    End Site\n    {\n      OFFSET 0 -1 0\n    }\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n0 2 0 0 0 0 0 0 0\n1 2 0 0 0 0 10 0 0\n";

#[test]
fn tolerates_whitespace_line_ends_and_number_forms() {
    let base = bvh::parse(SMALL).unwrap();
    let variants = [
        SMALL.replace('\n', "\r\n"),
        SMALL.replace("  ", "\t"),
        SMALL.replace('\n', "   \t\n"),
        SMALL.trim_end().to_string(),
        format!("\u{feff}{SMALL}"),
        SMALL
            .replace("0 2 0 0", "0e0 2.0E+00 -0.0 0")
            .replace("10 0 0", "1e1 0 0"),
        SMALL
            .replace("Frame Time: 0.01\n", "Frame Time: 0.01\n\n")
            .replace("0 0 0\n1", "0 0 0\n\n1"),
        SMALL.replace("ROOT Hips\n{", "ROOT Hips {"),
    ];
    for (i, v) in variants.iter().enumerate() {
        let c = bvh::parse(v).unwrap_or_else(|e| panic!("variant {i}: {e}"));
        assert_eq!(c, base, "variant {i}");
    }
    // A joint name with spaces is kept whole.
    let spaced = bvh::parse(&SMALL.replace("JOINT Leg", "JOINT Left Leg")).unwrap();
    assert_eq!(spaced.skeleton().joint(1).name, "Left Leg");
}

fn fails(text: &str) -> BvhError {
    match bvh::parse(text) {
        Ok(_) => panic!("parsed, but should fail:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn malformed_inputs_give_typed_errors_with_lines() {
    // (description, text, expected line, check on the kind)
    type Check = fn(&K) -> bool;
    let cases: Vec<(&str, String, usize, Check)> =
        vec![
        ("empty file", String::new(), 0, |k| matches!(k, K::Empty)),
        ("blank file", " \r\n\t\n".into(), 0, |k| matches!(k, K::Empty)),
        (
            "no HIERARCHY",
            SMALL.replacen("HIERARCHY", "HIERARCHIE", 1),
            1,
            |k| matches!(k, K::UnknownKeyword { .. }),
        ),
        (
            "unknown keyword in block",
            SMALL.replacen("  OFFSET 0 -1 0", "  OFSET 0 -1 0", 1),
            8,
            |k| matches!(k, K::UnknownKeyword { .. }),
        ),
        (
            "missing opening brace",
            SMALL.replacen("JOINT Leg\n  {", "JOINT Leg\n  OFFSET", 1),
            7,
            |k| matches!(k, K::Expected { .. }),
        ),
        (
            "missing closing brace",
            SMALL.replacen("  }\n}\nMOTION", "  }\nMOTION", 1),
            15,
            |k| matches!(k, K::UnclosedBlock { opened: 3, .. }),
        ),
        (
            "unclosed at end of file",
            SMALL[..SMALL.find("  }\n}").unwrap()].to_string(),
            14,
            |k| matches!(k, K::UnclosedBlock { .. }),
        ),
        (
            "channel count larger than listed",
            SMALL.replacen("CHANNELS 3", "CHANNELS 4", 1),
            9,
            |k| matches!(k, K::ChannelCount { .. }),
        ),
        (
            "channel count not a number",
            SMALL.replacen("CHANNELS 3", "CHANNELS three", 1),
            9,
            |k| matches!(k, K::ChannelCount { .. }),
        ),
        (
            "more than six channels",
            SMALL.replacen(
                "CHANNELS 3 Zrotation Yrotation Xrotation",
                "CHANNELS 7 Zrotation Yrotation Xrotation Xposition Yposition Zposition Xrotation",
                1,
            ),
            9,
            |k| matches!(k, K::ChannelCount { .. }),
        ),
        (
            "unknown channel name",
            SMALL.replacen(
                "Zrotation Yrotation Xrotation\n    End",
                "Zrotation Yrotation Wrotation\n    End",
                1,
            ),
            9,
            |k| matches!(k, K::UnknownChannel(n) if n == "Wrotation"),
        ),
        (
            "duplicate channel",
            SMALL.replacen(
                "Zrotation Yrotation Xrotation\n    End",
                "Zrotation Zrotation Xrotation\n    End",
                1,
            ),
            9,
            |k| matches!(k, K::DuplicateChannel(_)),
        ),
        (
            "frame line with too few numbers",
            SMALL.replacen("1 2 0 0 0 0 10 0 0", "1 2 0 0 0 0 10 0", 1),
            20,
            |k| {
                matches!(
                    k,
                    K::FrameValueCount {
                        frame: 1,
                        expected: 9,
                        found: 8
                    }
                )
            },
        ),
        (
            "frame line with too many numbers",
            SMALL.replacen("0 2 0 0 0 0 0 0 0", "0 2 0 0 0 0 0 0 0 7", 1),
            19,
            |k| {
                matches!(
                    k,
                    K::FrameValueCount {
                        frame: 0,
                        found: 10,
                        ..
                    }
                )
            },
        ),
        (
            "fewer frames than declared",
            SMALL.replacen("Frames: 2", "Frames: 3", 1),
            21,
            |k| {
                matches!(
                    k,
                    K::TooFewFrames {
                        declared: 3,
                        found: 2
                    }
                )
            },
        ),
        (
            "more frames than declared",
            SMALL.replacen("Frames: 2", "Frames: 1", 1),
            20,
            |k| matches!(k, K::TooManyFrames { declared: 1 }),
        ),
        (
            "not a number",
            SMALL.replacen("1 2 0 0 0 0 10", "1 2 0 zero 0 0 10", 1),
            20,
            |k| matches!(k, K::NotANumber(w) if w == "zero"),
        ),
        (
            "NaN value",
            SMALL.replacen("1 2 0 0 0 0 10", "1 2 0 NaN 0 0 10", 1),
            20,
            |k| matches!(k, K::NotFinite(_)),
        ),
        (
            "infinite offset",
            SMALL.replacen("OFFSET 0 -1 0", "OFFSET 0 -inf 0", 1),
            8,
            |k| matches!(k, K::NotFinite(_)),
        ),
        (
            "zero frame time",
            SMALL.replacen("Frame Time: 0.01", "Frame Time: 0", 1),
            18,
            |k| matches!(k, K::BadFrameTime(_)),
        ),
        (
            "negative frame time",
            SMALL.replacen("Frame Time: 0.01", "Frame Time: -0.01", 1),
            18,
            |k| matches!(k, K::BadFrameTime(_)),
        ),
        (
            "no joints",
            "HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 0.01\n".into(),
            2,
            |k| matches!(k, K::NoJoints),
        ),
        (
            "duplicate joint names",
            SMALL.replacen("JOINT Leg", "JOINT Hips", 1),
            6,
            |k| matches!(k, K::DuplicateJoint { first_line: 2, .. }),
        ),
        (
            "absurd frame count",
            SMALL.replacen("Frames: 2", "Frames: 1000000000000", 1),
            17,
            |k| matches!(k, K::TooLarge { .. }),
        ),
        (
            "frame count not a number",
            SMALL.replacen("Frames: 2", "Frames: two", 1),
            17,
            |k| matches!(k, K::BadFrameCount(_)),
        ),
        (
            "negative frame count",
            SMALL.replacen("Frames: 2", "Frames: -2", 1),
            17,
            |k| matches!(k, K::BadFrameCount(_)),
        ),
        (
            "missing Frame Time",
            SMALL.replacen("Frame Time: 0.01\n", "", 1),
            18,
            |k| matches!(k, K::Expected { .. }),
        ),
        (
            "missing MOTION",
            SMALL[..SMALL.find("MOTION").unwrap()].to_string(),
            16,
            |k| matches!(k, K::UnexpectedEof { .. }),
        ),
        (
            "second root",
            SMALL.replacen("MOTION", "ROOT Other\n{\n}\nMOTION", 1),
            16,
            |k| matches!(k, K::SecondRoot),
        ),
        (
            "offset with too few numbers",
            SMALL.replacen(
                "OFFSET 0 -1 0\n    CHANNELS",
                "OFFSET 0 -1\n    CHANNELS",
                1,
            ),
            9,
            |k| matches!(k, K::NotANumber(w) if w == "CHANNELS"),
        ),
        (
            "End without Site",
            SMALL.replacen("End Site", "End Point", 1),
            10,
            |k| matches!(k, K::Expected { .. }),
        ),
        (
            "joint without OFFSET",
            SMALL.replacen("    OFFSET 0 -1 0\n", "", 1),
            9,
            |k| matches!(k, K::MissingOffset(_)),
        ),
        (
            "repeated CHANNELS",
            SMALL.replacen("    CHANNELS 3", "    CHANNELS 0\n    CHANNELS 3", 1),
            10,
            |k| matches!(k, K::Repeated { .. }),
        ),
        (
            "stray closing brace",
            SMALL.replacen("MOTION", "}\nMOTION", 1),
            16,
            |k| matches!(k, K::UnknownKeyword { .. }),
        ),
        (
            "joint name missing",
            SMALL.replacen("JOINT Leg", "JOINT", 1),
            6,
            |k| matches!(k, K::Expected { .. }),
        ),
    ];
    assert!(cases.len() >= 20);
    for (what, text, line, check) in cases {
        let e = fails(&text);
        assert!(check(&e.kind), "{what}: wrong kind {:?} ({e})", e.kind);
        assert_eq!(e.line, line, "{what}: wrong line in `{e}`");
        // The message reads as file:line: problem (file: problem for the whole file).
        let prefix = if line == 0 {
            "<bvh>: ".to_string()
        } else {
            format!("<bvh>:{line}")
        };
        assert!(e.to_string().starts_with(&prefix), "{what}: {e}");
    }
}

#[test]
fn errors_name_the_file_and_column() {
    let dir = std::env::temp_dir().join(format!("agewalk-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.bvh");
    std::fs::write(&path, SMALL.replacen("1 2 0 0 0 0 10", "1 2 0 0 x 0 10", 1)).unwrap();
    let e = bvh::read_file(&path).unwrap_err();
    assert_eq!((e.line, e.column), (20, Some(9)));
    assert_eq!(
        e.to_string(),
        format!("{}:20:9: `x` is not a number", path.display())
    );
    std::fs::write(&path, b"HIERARCHY\nROOT \xff\xfe\n").unwrap();
    let e = bvh::read_file(&path).unwrap_err();
    assert!(matches!(e.kind, K::NotText) && e.line == 2, "{e}");
    let missing = bvh::read_file(dir.join("nope.bvh")).unwrap_err();
    assert!(matches!(missing.kind, K::Io(_)) && missing.to_string().contains("nope.bvh"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn lying_frame_count_does_not_allocate_it() {
    // Under every limit but with only two lines: must fail fast, not reserve the frames.
    let text = SMALL.replacen("Frames: 2", "Frames: 9999", 1);
    let e = bvh::parse(&text).unwrap_err();
    assert!(matches!(
        e.kind,
        K::TooFewFrames {
            declared: 9999,
            found: 2
        }
    ));
    // Under the frame limit but far more samples than a file this short can hold.
    let text = SMALL.replacen("Frames: 2", "Frames: 999999", 1);
    let e = bvh::parse(&text).unwrap_err();
    assert!(
        matches!(e.kind, K::TooLarge { .. }) && e.to_string().contains("file of this size"),
        "{e}"
    );
    let tight = bvh::Limits {
        max_joints: 1,
        ..Default::default()
    };
    let e = bvh::parse_with_limits(SMALL, &tight).unwrap_err();
    assert!(
        matches!(e.kind, K::TooLarge { limit: 1, .. }) && e.line == 6,
        "{e}"
    );
}

#[test]
fn channel_less_joints_cannot_multiply_memory() {
    // A one-channel root over 1000 channel-less joints: 2 bytes of text per frame would be
    // 28 kB of samples. Refused by size before anything is allocated, with the frames' line.
    let mut text = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for i in 0..1000 {
        text.push_str(&format!("JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n}}\n"));
    }
    text.push_str("}\nMOTION\nFrames: 20000\nFrame Time: 0.01\n");
    let frames_line = text.lines().count() - 1;
    for _ in 0..20000 {
        text.push_str("0\n");
    }
    let e = bvh::parse(&text).unwrap_err();
    assert!(matches!(e.kind, K::TooLarge { .. }), "{e}");
    assert_eq!(e.line, frames_line, "{e}");
    // The same skeleton with a few frames is fine.
    let short = text.replacen("Frames: 20000", "Frames: 3", 1);
    let short = &short[..short.len() - 2 * 19997];
    assert_eq!(bvh::parse(short).unwrap().frame_count(), 3);
}

/// The fuzzer's findings (`tests/data/fuzz/`, each a crash once) and its seeds (`fuzz/seeds/`,
/// the test files and the shipped clips): each file ends in
/// a clip or an error, and a clip survives the writer: its text reads back with the same
/// joints and frames.
#[test]
fn fuzz_findings_and_seeds_stay_fixed() {
    let mut files: Vec<_> = [
        "tests/data/fuzz",
        "fuzz/seeds",
        "tests/data",
        "assets/mocap",
    ]
    .iter()
    .flat_map(|d| std::fs::read_dir(agewalk::asset_path(d)).unwrap())
    .map(|e| e.unwrap().path())
    .filter(|p| p.extension().is_some_and(|x| x == "bvh"))
    .collect();
    files.sort();
    assert!(files.len() >= 8, "{files:?}");
    for path in files {
        let bytes = std::fs::read(&path).unwrap();
        let Ok(clip) = bvh::parse_bytes(&bytes) else {
            continue;
        };
        let again = bvh::parse(&bvh::write(&clip)).unwrap_or_else(|e| {
            panic!(
                "{}: the written clip does not read back: {e}",
                path.display()
            )
        });
        assert_eq!(
            again.skeleton().len(),
            clip.skeleton().len(),
            "{}",
            path.display()
        );
        assert_eq!(
            again.frame_count(),
            clip.frame_count(),
            "{}",
            path.display()
        );
    }
    // The first finding: a brace inside a joint name (`JOINT RightArm{ {`) was taken as part
    // of the name, which the writer could not write back. Now it is an error at its line.
    let e = bvh::parse("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nJOINT b{ {\n")
        .unwrap_err();
    assert_eq!(e.line, 6, "{e}");
    assert!(e.to_string().contains("without braces"), "{e}");
}

#[test]
fn no_input_panics() {
    // Every prefix of a valid file, and many single-byte corruptions: an error or a clip, never
    // a panic.
    let text =
        std::fs::read_to_string(agewalk::asset_path("tests/data/mixed_channels.bvh")).unwrap();
    for end in 0..=text.len() {
        if text.is_char_boundary(end) {
            let _ = bvh::parse(&text[..end]);
        }
    }
    let bytes = text.as_bytes();
    let junk = b"{}\n\r\t :-.e0123456789XYZNaNinf#\x00\xff";
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..20_000 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut b = bytes.to_vec();
        let at = (seed >> 33) as usize % b.len();
        b[at] = junk[(seed >> 20) as usize % junk.len()];
        let _ = bvh::parse_bytes(&b);
    }
    // Deep nesting is handled without recursion.
    let mut deep = String::from("HIERARCHY\n");
    for i in 0..5000 {
        deep.push_str(&format!(
            "{} j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n",
            if i == 0 { "ROOT" } else { "JOINT" }
        ));
    }
    assert!(matches!(
        bvh::parse(&deep).unwrap_err().kind,
        K::TooLarge { .. }
    ));
}

#[test]
fn fk_stands_the_cmu_subject_upright_with_feet_at_the_bottom() {
    use agewalk::motion::{LoadOptions, load_file};
    for (name, leg_range) in [("35_01.bvh", 0.80..0.95), ("07_01.bvh", 0.75..0.90)] {
        let l = load_file(
            agewalk::asset_path(&format!("assets/mocap/{name}")),
            &LoadOptions::default(),
        )
        .unwrap();
        assert!(
            leg_range.contains(&l.leg_length_m),
            "{name}: leg {}",
            l.leg_length_m
        );
        let s: &Skeleton = l.clip.skeleton();
        let mut m = ModelPose::default();
        // Frame 0 of a CMU file is its standing T-pose reference.
        forward_kinematics(s, &l.clip.pose(0), &mut m);
        let ys: Vec<f32> = (0..s.len())
            .map(|j| m.end_site(s, j).y)
            .chain(m.positions.iter().map(|p| p.y))
            .collect();
        let floor = ys.iter().copied().fold(f32::INFINITY, f32::min);
        let top = m.end_site(s, l.joints.head).y;
        let height = top - floor;
        // The CMU head end site sits at about eye level, below the crown, so the floor-to-head-tip
        // height of these skeletons is 1.45-1.6 m for subjects whose hip joints are 0.85-0.9 m
        // high (a 1.6-1.75 m stature by the usual hip height = 0.53 stature).
        assert!((1.4..1.9).contains(&height), "{name}: height {height}");
        let hip_y =
            0.5 * (m.positions[l.joints.left.hip].y + m.positions[l.joints.right.hip].y) - floor;
        let stature = hip_y / 0.53;
        assert!(
            (1.5..1.9).contains(&stature),
            "{name}: stature from hip height {stature}"
        );
        // Feet at the bottom: the lowest points are foot or toe points, and the head is above
        // the pelvis above the knees above the ankles.
        let mut feet = vec![];
        for side in [&l.joints.left, &l.joints.right] {
            feet.push(m.positions[side.ankle].y);
            if let Some(t) = side.toe {
                feet.push(m.positions[t].y);
                feet.push(m.end_site(s, t).y);
            }
            assert!(m.positions[side.knee].y > m.positions[side.ankle].y);
            assert!(m.positions[side.hip].y > m.positions[side.knee].y);
        }
        let lowest_foot = feet.iter().copied().fold(f32::INFINITY, f32::min);
        assert!(
            (lowest_foot - floor).abs() < 1e-6,
            "{name}: something is below the feet"
        );
        assert!(m.positions[l.joints.head].y > m.positions[l.joints.pelvis].y + 0.3);
        println!(
            "{name}: head-tip height {height:.3} m, hip joints {hip_y:.3} m, stature ≈ {stature:.2} m"
        );
    }
}
