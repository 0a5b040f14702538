//! Length units of BVH files and their detection from the skeleton's leg length.

use std::fmt;
use std::str::FromStr;

use super::roles::JointMap;
use super::skeleton::Skeleton;

/// A length unit of a BVH file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Units {
    /// Metres.
    Metres,
    /// Centimetres.
    Centimetres,
    /// Millimetres.
    Millimetres,
    /// CMU (cgspeed conversion) units: 1 unit = 0.056444 m = (1/0.45) · 2.54 cm.
    Cmu,
    /// Inches.
    Inches,
}

impl Units {
    /// Metres per file unit.
    pub fn metres_per_unit(self) -> f32 {
        match self {
            Units::Metres => 1.0,
            Units::Centimetres => 0.01,
            Units::Millimetres => 0.001,
            Units::Cmu => 0.056444,
            Units::Inches => 0.0254,
        }
    }

    /// The short name used on the command line and in JSON (`m`, `cm`, `mm`, `cmu`, `in`).
    pub fn short_name(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Centimetres => "cm",
            Units::Millimetres => "mm",
            Units::Cmu => "cmu",
            Units::Inches => "in",
        }
    }

    /// Guesses the unit from a hip-to-ankle leg length in file units.
    ///
    /// An adult leg (hip joint to ankle) is 0.7–1.0 m, a child's from about 0.4 m. Accepted
    /// ranges, in metres after conversion 0.4–1.3: metres 0.4–1.3, CMU units 7–23 (0.40–1.30 m),
    /// centimetres 40–130, millimetres 400–1300. Inches (16–51) overlap centimetres and are never
    /// guessed: name them explicitly. `None` if the length fits none.
    pub fn guess_from_leg_length(leg: f32) -> Option<Units> {
        const MIN_M: f32 = 0.4;
        const MAX_M: f32 = 1.3;
        [
            Units::Metres,
            Units::Cmu,
            Units::Centimetres,
            Units::Millimetres,
        ]
        .into_iter()
        .find(|u| {
            let m = leg * u.metres_per_unit();
            (MIN_M..=MAX_M).contains(&m)
        })
    }
}

impl fmt::Display for Units {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

/// The unit to read a file in: detected, or named.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum UnitsChoice {
    /// Detect from the leg length (see [`Units::guess_from_leg_length`]).
    #[default]
    Auto,
    /// Use this unit.
    Fixed(Units),
}

impl FromStr for UnitsChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<UnitsChoice, String> {
        Ok(match s.to_ascii_lowercase().as_str() {
            "auto" => UnitsChoice::Auto,
            "m" | "metres" | "meters" => UnitsChoice::Fixed(Units::Metres),
            "cm" => UnitsChoice::Fixed(Units::Centimetres),
            "mm" => UnitsChoice::Fixed(Units::Millimetres),
            "cmu" => UnitsChoice::Fixed(Units::Cmu),
            "in" | "inch" | "inches" => UnitsChoice::Fixed(Units::Inches),
            _ => {
                return Err(format!(
                    "unknown units `{s}`: use auto, m, cm, mm, cmu or in"
                ));
            }
        })
    }
}

/// Length of the leg (hip → knee → ankle bones, averaged over both sides) in the skeleton's
/// units, from the rest offsets.
pub fn leg_length(skeleton: &Skeleton, joints: &JointMap) -> f32 {
    let side = |s: &super::roles::SideJoints| {
        let bone = |a: usize, b: usize| {
            // Sum of offsets along the path a → b (rest pose, rotations ignored).
            let mut len = 0.0;
            let mut j = b;
            while j != a {
                len += skeleton.joint(j).offset.length();
                match skeleton.parent(j) {
                    Some(p) => j = p,
                    None => break,
                }
            }
            len
        };
        bone(s.hip, s.knee) + bone(s.knee, s.ankle)
    };
    0.5 * (side(&joints.left) + side(&joints.right))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guesses_common_units() {
        assert_eq!(Units::guess_from_leg_length(0.9), Some(Units::Metres));
        assert_eq!(Units::guess_from_leg_length(15.3), Some(Units::Cmu));
        assert_eq!(Units::guess_from_leg_length(88.0), Some(Units::Centimetres));
        assert_eq!(
            Units::guess_from_leg_length(880.0),
            Some(Units::Millimetres)
        );
        assert_eq!(Units::guess_from_leg_length(3.0), None);
        assert_eq!(Units::guess_from_leg_length(0.0), None);
    }

    #[test]
    fn parses_choices() {
        assert_eq!("auto".parse(), Ok(UnitsChoice::Auto));
        assert_eq!("CM".parse(), Ok(UnitsChoice::Fixed(Units::Centimetres)));
        assert!("furlong".parse::<UnitsChoice>().is_err());
    }
}
