//! How an agent looks: a colour per [`Region`] drawn from palettes by a seed — skin tones, hair
//! that greys with age, clothes — or, for the "colour by age" view, the clothes in the colour of
//! the agent's decade. Colours are sRGB here; [`Look::linear`] gives what the shader reads.

use glam::Vec4;

use super::{Outfit, Region};
use crate::age::Sex;

/// Skin tones, light to dark (sRGB), after the Fitzpatrick types I–VI.
pub const SKIN_TONES: [[u8; 3]; 6] = [
    [246, 214, 190],
    [234, 192, 160],
    [212, 164, 124],
    [176, 124, 86],
    [128, 84, 56],
    [82, 54, 38],
];

/// Young hair colours (sRGB): black, dark brown, brown, dark blonde, blonde, auburn.
pub const HAIR: [[u8; 3]; 6] = [
    [28, 24, 22],
    [58, 40, 28],
    [96, 66, 42],
    [140, 110, 70],
    [196, 164, 108],
    [120, 56, 30],
];

/// Hair fully grey (sRGB).
pub const GREY_HAIR: [u8; 3] = [214, 212, 208];

/// Tops (sRGB): muted everyday colours.
pub const TOPS: [[u8; 3]; 12] = [
    [186, 60, 58],
    [52, 92, 156],
    [232, 226, 214],
    [60, 122, 88],
    [214, 164, 62],
    [88, 88, 96],
    [140, 84, 140],
    [30, 40, 60],
    [204, 120, 96],
    [110, 160, 190],
    [160, 40, 70],
    [238, 238, 238],
];

/// Trousers and skirts (sRGB): denim, black, grey, khaki, navy, brown.
pub const BOTTOMS: [[u8; 3]; 6] = [
    [62, 84, 120],
    [32, 32, 36],
    [110, 110, 114],
    [170, 150, 110],
    [36, 44, 72],
    [92, 66, 48],
];

/// Shoes (sRGB).
pub const SHOES: [[u8; 3]; 5] = [
    [24, 22, 22],
    [90, 60, 40],
    [230, 230, 230],
    [60, 60, 66],
    [130, 40, 40],
];

/// One colour per region, sRGB in 0..=1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Look {
    /// Indexed by [`Region`].
    pub srgb: [[f32; 3]; 5],
}

/// A small deterministic hash (`SplitMix64`).
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

fn pick<const N: usize>(palette: &[[u8; 3]; N], seed: u64, salt: u64) -> [f32; 3] {
    let c = palette[(mix(seed ^ salt) % N as u64) as usize];
    c.map(|v| v as f32 / 255.0)
}

/// The share of grey in the hair at `age`: none before 35, most by 75 (a smooth ramp; a
/// design choice, after the common "50 % grey at 50" rule of thumb spread by a seed).
pub fn greying(age: f32, seed: u64) -> f32 {
    let jitter = (mix(seed ^ 0x6772_6579) % 1000) as f32 / 1000.0 * 16.0 - 8.0;
    let x = ((age + jitter - 35.0) / 40.0).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The share of women drawn in skirts (a design choice for variety, not a survey figure).
pub const SKIRT_SHARE: f64 = 0.4;

/// What an agent wears below the waist, by `seed`: [`SKIRT_SHARE`] of women a skirt, everyone
/// else (and anyone of unknown sex) trousers.
pub fn outfit_of(seed: u64, sex: Option<Sex>) -> Outfit {
    let roll = (mix(seed ^ 0x0073_6b69_7274) % 1000) as f64 / 1000.0;
    if sex == Some(Sex::Female) && roll < SKIRT_SHARE {
        Outfit::Skirt
    } else {
        Outfit::Trousers
    }
}

impl Look {
    /// The look of an agent: palettes by `seed`, hair greyed by `age`. Women and men draw
    /// from the same palettes (a skirt, [`outfit_of`], takes the trousers' colour).
    pub fn of(seed: u64, age: f32, sex: Option<Sex>) -> Look {
        let _ = sex;
        let hair = pick(&HAIR, seed, 1);
        let g = greying(age, seed);
        let grey = GREY_HAIR.map(|v| v as f32 / 255.0);
        let hair = [0, 1, 2].map(|i| hair[i] + (grey[i] - hair[i]) * g);
        let mut srgb = [[0.0; 3]; 5];
        srgb[Region::Skin as usize] = pick(&SKIN_TONES, seed, 2);
        srgb[Region::Hair as usize] = hair;
        srgb[Region::Top as usize] = pick(&TOPS, seed, 3);
        srgb[Region::Bottom as usize] = pick(&BOTTOMS, seed, 4);
        srgb[Region::Shoes as usize] = pick(&SHOES, seed, 5);
        Look { srgb }
    }

    /// The same with the clothes (top and bottom) in one colour: "colour by age".
    pub fn with_clothes(mut self, srgb: [u8; 3]) -> Look {
        let c = srgb.map(|v| v as f32 / 255.0);
        self.srgb[Region::Top as usize] = c;
        self.srgb[Region::Bottom as usize] = [c[0] * 0.7, c[1] * 0.7, c[2] * 0.7];
        self
    }

    /// Linear RGBA per region, as the shader multiplies it into the base colour.
    pub fn linear(&self) -> [Vec4; 5] {
        let lin = |c: f32| {
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        self.srgb
            .map(|c| Vec4::new(lin(c[0]), lin(c[1]), lin(c[2]), 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hair_greys_with_age_and_looks_are_deterministic() {
        for seed in 0..50 {
            assert_eq!(greying(25.0, seed), 0.0);
            assert!(greying(85.0, seed) > 0.9);
            assert!(greying(60.0, seed) > greying(45.0, seed));
            assert_eq!(Look::of(seed, 40.0, None), Look::of(seed, 40.0, None));
        }
        let distinct: std::collections::HashSet<[u32; 3]> = (0..200)
            .map(|s| Look::of(s, 30.0, None).srgb[Region::Top as usize].map(|v| (v * 255.0) as u32))
            .collect();
        assert!(distinct.len() >= 10, "{} top colours", distinct.len());
    }

    #[test]
    fn some_women_wear_skirts_and_nobody_else_does() {
        let skirts = |sex| {
            (0..1000)
                .filter(|&s| outfit_of(s, sex) == Outfit::Skirt)
                .count()
        };
        let women = skirts(Some(Sex::Female));
        assert!(
            (330..=470).contains(&women),
            "{women} of 1000 women in skirts"
        );
        assert_eq!(skirts(Some(Sex::Male)), 0);
        assert_eq!(skirts(None), 0);
        assert_eq!(
            outfit_of(7, Some(Sex::Female)),
            outfit_of(7, Some(Sex::Female))
        );
    }
}
