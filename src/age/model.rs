//! The age model: an age in years (and optionally sex and a seed) to [`AgeParams`].
//!
//! - **Speed** relative to a 20–29-year-old of the same sex follows Bohannon & Andrews 2011
//!   (comfortable walking speed by decade, `LITERATURE.md`), placed at the decade midpoints (25,
//!   35, … 75; the 80–99 row at 85) and joined by a monotone cubic (Fritsch–Carlson), flat
//!   outside 25–85. Without a sex, the mean of the men's and women's rows.
//! - **Double support** grows from about 20 % of the cycle in young adults to 26–30 % over 70
//!   (Hollman et al. 2011), at the same cadence ([`norm_double_support`]); **step width** grows a
//!   little (a labelled design choice, [`added_step_width_m`]) and **foot clearance** in swing
//!   falls (Winter 1991, [`clearance_factor`]). Arm swing is reduced as much as the stride, which
//!   is what the only quantitative statement found says (Elble et al. 1991: "comparable
//!   reductions"; Mirelman et al. 2015 found it falls with age but gives no figure beyond it).
//! - **Cadence** does not change with age (Öberg et al. 1993; Samson et al. 2001): tempo stays 1,
//!   so the stride carries the whole change of speed.
//! - **Posture** (our design choice, labelled as such: no prevalence by type is published):
//!   curvature grows as a smoothstep from 0 at age 50 to 1 at 90 (0.5 at 70, matching thoracic
//!   kyphosis rising from about 41° in the 20s to 60° over 70), and the type is drawn from a mix
//!   that shifts with age towards the flexed and hand-on-knee types (Takai 2017: the flexed type
//!   progresses with age). Without a seed the most likely type is used.
//! - **Calibrated by measurement**: the posture changes the stride too (bent knees), so the
//!   stride reduction that gives the norm's speed is found by generating walks and measuring them
//!   with [`crate::gait`] ([`AgeModel::calibrate`]), not from the formula's intent.

use super::params::{AgeParams, PostureType, REDUCTION_RANGE};
use crate::gait;
use crate::locomotion::WalkGenerator;

/// Sex, for the speed norms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sex {
    /// Women's norms.
    Female,
    /// Men's norms.
    Male,
}

impl std::str::FromStr for Sex {
    type Err = String;

    fn from_str(s: &str) -> Result<Sex, String> {
        match s.to_ascii_lowercase().as_str() {
            "female" | "f" | "woman" | "women" => Ok(Sex::Female),
            "male" | "m" | "man" | "men" => Ok(Sex::Male),
            _ => Err(format!("unknown sex `{s}`: use female or male")),
        }
    }
}

/// Decade midpoints of the speed table.
const NORM_AGES: [f32; 7] = [25.0, 35.0, 45.0, 55.0, 65.0, 75.0, 85.0];
/// Bohannon & Andrews 2011, comfortable walking speed (m/s) by decade, men.
pub const SPEED_MEN: [f32; 7] = [1.36, 1.43, 1.43, 1.43, 1.34, 1.26, 0.97];
/// Bohannon & Andrews 2011, comfortable walking speed (m/s) by decade, women.
pub const SPEED_WOMEN: [f32; 7] = [1.34, 1.34, 1.39, 1.31, 1.24, 1.13, 0.94];

/// Monotone cubic (Fritsch–Carlson) interpolation through `(xs, ys)`, flat outside.
fn monotone_cubic(xs: &[f32], ys: &[f32], x: f32) -> f32 {
    let n = xs.len();
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let d: Vec<f32> = (0..n - 1)
        .map(|i| (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i]))
        .collect();
    let mut m = vec![0.0; n];
    m[0] = d[0];
    m[n - 1] = d[n - 2];
    for i in 1..n - 1 {
        m[i] = if d[i - 1] * d[i] <= 0.0 {
            0.0
        } else {
            (d[i - 1] + d[i]) / 2.0
        };
    }
    for i in 0..n - 1 {
        if d[i] == 0.0 {
            m[i] = 0.0;
            m[i + 1] = 0.0;
        } else {
            let (a, b) = (m[i] / d[i], m[i + 1] / d[i]);
            let s = a * a + b * b;
            if s > 9.0 {
                let t = 3.0 / s.sqrt();
                m[i] = t * a * d[i];
                m[i + 1] = t * b * d[i];
            }
        }
    }
    let i = (0..n - 1).find(|&i| x < xs[i + 1]).unwrap_or(n - 2);
    let h = xs[i + 1] - xs[i];
    let t = (x - xs[i]) / h;
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * ys[i]
        + (t3 - 2.0 * t2 + t) * h * m[i]
        + (-2.0 * t3 + 3.0 * t2) * ys[i + 1]
        + (t3 - t2) * h * m[i + 1]
}

/// Comfortable walking speed at `age` (m/s), from the norms.
pub fn norm_speed(age: f32, sex: Option<Sex>) -> f32 {
    let men = monotone_cubic(&NORM_AGES, &SPEED_MEN, age);
    let women = monotone_cubic(&NORM_AGES, &SPEED_WOMEN, age);
    match sex {
        Some(Sex::Male) => men,
        Some(Sex::Female) => women,
        None => 0.5 * (men + women),
    }
}

/// Walking speed at `age` relative to a 20–29-year-old of the same sex.
pub fn speed_ratio(age: f32, sex: Option<Sex>) -> f32 {
    norm_speed(age, sex) / norm_speed(25.0, sex)
}

/// Ages of the double-support table: young adults, then Hollman's decades (70–74 … 85+).
const DS_AGES: [f32; 6] = [25.0, 60.0, 72.0, 77.0, 82.0, 87.0];
/// Double support (% of the cycle, both periods) of men: about 20 % in young adults (the
/// textbook split of 60 % stance, 40 % swing, e.g. Whittle's *Gait Analysis*; the shipped CMU
/// walk of a young man measures 20.1 %), held to 60 (Nagano et al. 2021, *BMC Geriatr*, found
/// no difference between the 50s, 60s and 70s: our reading, labelled), then Hollman et al.
/// 2011, *Gait Posture* 34:111 (294 adults over 70, the `GAITRite` walkway; decade means read
/// from a secondary transcription of its tables).
pub const DOUBLE_SUPPORT_MEN: [f32; 6] = [20.0, 20.0, 26.3, 26.5, 27.4, 30.3];
/// The same for women.
pub const DOUBLE_SUPPORT_WOMEN: [f32; 6] = [20.0, 20.0, 27.1, 28.4, 29.0, 28.7];

/// Double support at `age` (% of the gait cycle), by the table above, linear between its ages.
pub fn norm_double_support(age: f32, sex: Option<Sex>) -> f32 {
    let at = |table: &[f32; 6]| {
        let age = if age.is_finite() { age } else { 25.0 };
        if age <= DS_AGES[0] {
            return table[0];
        }
        for i in 0..DS_AGES.len() - 1 {
            if age <= DS_AGES[i + 1] {
                let w = (age - DS_AGES[i]) / (DS_AGES[i + 1] - DS_AGES[i]);
                return table[i] + (table[i + 1] - table[i]) * w;
            }
        }
        table[DS_AGES.len() - 1]
    };
    match sex {
        Some(Sex::Male) => at(&DOUBLE_SUPPORT_MEN),
        Some(Sex::Female) => at(&DOUBLE_SUPPORT_WOMEN),
        None => 0.5 * (at(&DOUBLE_SUPPORT_MEN) + at(&DOUBLE_SUPPORT_WOMEN)),
    }
}

/// The double-support factor at `age`: its norm over a 20–29-year-old's.
pub fn double_support_factor(age: f32, sex: Option<Sex>) -> f32 {
    norm_double_support(age, sex) / norm_double_support(25.0, sex)
}

/// The added step width at `age` (m), a design choice labelled as such: 0 to 60, rising
/// linearly to 1 cm at 85 and flat after. The evidence: mean step width changes little with
/// healthy ageing (Nagano et al. 2021; a split-belt study of 75 adults 18–80), while its
/// variability rises (Skiadopoulos et al. 2020, *J. Neuroeng. Rehabil.* 17:41) and reviews speak of
/// a broader base of support in old age; Hollman et al. 2011 measured 10.0 cm (men) and 7.9 cm
/// (women) over 70.
pub fn added_step_width_m(age: f32) -> f32 {
    let age = if age.is_finite() { age } else { 25.0 };
    0.01 * ((age - 60.0) / 25.0).clamp(0.0, 1.0)
}

/// The foot-clearance factor at `age`: minimum toe clearance 13 mm in young and 11 mm in
/// elderly adults (Winter 1991, *The Biomechanics and Motor Control of Human Gait*, 2nd ed.,
/// p. 9; secondary transcription), placed at 25 and 70 (Winter's elderly were in their 60s and
/// 70s) and extended linearly to 85 (our extrapolation), 1 below 25. A systematic review
/// (Barrett, Mills & Begg 2010, *Gait Posture* 32:429) found the central tendency unchanged
/// with age and its variability larger: the lower swing here is the literature's smaller effect.
pub fn clearance_factor(age: f32) -> f32 {
    let age = if age.is_finite() { age } else { 25.0 };
    let per_year = (1.0 - 11.0 / 13.0) / 45.0;
    (1.0 - per_year * (age.clamp(25.0, 85.0) - 25.0)).max(0.3)
}

/// Mean curvature at `age` (design choice): smoothstep from 0 at 50 to 1 at 90.
pub fn mean_curvature(age: f32) -> f32 {
    let x = ((age - 50.0) / 40.0).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The posture mix at `age` (design choice): probabilities of none, extended, S-shaped, flexed,
/// hand-on-knee.
pub fn posture_mix(age: f32) -> [f32; 5] {
    if age < 50.0 {
        [1.0, 0.0, 0.0, 0.0, 0.0]
    } else if age < 65.0 {
        [0.6, 0.3, 0.1, 0.0, 0.0]
    } else if age < 75.0 {
        [0.25, 0.3, 0.25, 0.2, 0.0]
    } else if age < 85.0 {
        [0.1, 0.2, 0.25, 0.35, 0.1]
    } else {
        [0.0, 0.1, 0.2, 0.45, 0.25]
    }
}

const MIX_TYPES: [Option<PostureType>; 5] = [
    None,
    Some(PostureType::Extended),
    Some(PostureType::SShaped),
    Some(PostureType::Flexed),
    Some(PostureType::HandOnKnee),
];

/// `SplitMix64`: a tiny, stable generator, so a seed gives the same crowd on every platform and
/// every version of any random-number crate.
fn splitmix(state: &mut u64) -> f32 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

/// Posture type and curvature for `age`: the most likely type and the mean curvature without a
/// seed, a draw from the mix (and a curvature of 0.75–1.25 × the mean) with one.
pub fn posture_for_age(age: f32, seed: Option<u64>) -> (Option<PostureType>, f32) {
    let mix = posture_mix(age);
    let c = mean_curvature(age);
    match seed {
        None => {
            let k = (0..5)
                .max_by(|&a, &b| mix[a].total_cmp(&mix[b]).then(b.cmp(&a)))
                .unwrap_or(0);
            (MIX_TYPES[k], if MIX_TYPES[k].is_some() { c } else { 0.0 })
        }
        Some(s) => {
            let mut state = s ^ (age.to_bits() as u64).rotate_left(17);
            let u = splitmix(&mut state);
            let mut acc = 0.0;
            let mut k = 0;
            for (i, p) in mix.iter().enumerate() {
                acc += p;
                if u < acc {
                    k = i;
                    break;
                }
                k = i;
            }
            let spread = 0.75 + 0.5 * splitmix(&mut state);
            let t = MIX_TYPES[k];
            (
                t,
                if t.is_some() {
                    (c * spread).clamp(0.0, 1.0)
                } else {
                    0.0
                },
            )
        }
    }
}

/// Curvatures at which the calibration measures each posture type.
const CAL_CURVATURES: [f32; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
/// Stride reductions at which it measures.
const CAL_REDUCTIONS: [f32; 2] = [0.0, 0.4];

/// Maps an age to parameters, with a calibration of measured speed against stride reduction
/// for each posture type and curvature.
#[derive(Clone, Debug, PartialEq)]
pub struct AgeModel {
    /// Per posture (none, then the four types), per calibration curvature: the measured speed
    /// ratio (to the unchanged walk) at each calibration stride reduction.
    table: Vec<[[f32; 2]; 5]>,
    /// The measured speed of the unchanged walk (m/s), feet locked; `None` uncalibrated.
    base_speed: Option<f32>,
}

impl AgeModel {
    /// The model without measurement: speed ratio taken as `1 − stride reduction`.
    pub fn uncalibrated() -> AgeModel {
        let row = CAL_REDUCTIONS.map(|r| 1.0 - r);
        AgeModel {
            table: vec![[row; 5]; 5],
            base_speed: None,
        }
    }

    /// Measures the generated walks of `generator` (two cycles each, with `gait::analyze`) to
    /// calibrate the stride reduction against speed.
    pub fn calibrate(generator: &WalkGenerator) -> AgeModel {
        let measure = |p: &AgeParams| {
            let clip = generator.generate(p, 3);
            gait::analyze(
                &clip,
                generator.base.joints(),
                &generator.base.contact_params(),
            )
            .map(|r| r.speed_mps)
            .unwrap_or(f32::NAN)
        };
        let base = measure(&AgeParams::default());
        let mut table = Vec::with_capacity(5);
        for posture in MIX_TYPES {
            let mut rows = [[0.0; 2]; 5];
            for (ci, &c) in CAL_CURVATURES.iter().enumerate() {
                for (ri, &r) in CAL_REDUCTIONS.iter().enumerate() {
                    let p = AgeParams {
                        posture,
                        curvature: c,
                        stride_reduction: r,
                        ..Default::default()
                    };
                    let s = measure(&p) / base;
                    rows[ci][ri] = if s.is_finite() { s } else { 1.0 - r };
                }
            }
            table.push(rows);
        }
        AgeModel {
            table,
            base_speed: base.is_finite().then_some(base),
        }
    }

    /// The measured speed of the clip's unchanged walk, feet locked (m/s), when calibrated.
    pub fn base_speed(&self) -> Option<f32> {
        self.base_speed
    }

    /// The speed a walk with these parameters has at the clip's size (m/s): the calibration's
    /// speed ratio for its posture, curvature and stride reduction (linear in the reduction
    /// between the calibration points, as [`AgeModel::stride_reduction_for`] assumes) times
    /// the unchanged walk's speed and the tempo. `fallback_speed` stands in for the unchanged
    /// walk's speed when the model is uncalibrated.
    pub fn speed_of(&self, p: &AgeParams, fallback_speed: f32) -> f32 {
        let [s0, s1] = self.speed_line(p.posture, p.effective_curvature());
        let w = (p.stride_reduction - CAL_REDUCTIONS[0]) / (CAL_REDUCTIONS[1] - CAL_REDUCTIONS[0]);
        let ratio = (s0 + (s1 - s0) * w).max(0.0);
        self.base_speed.unwrap_or(fallback_speed) * ratio * p.tempo
    }

    /// Measured speed ratio at stride reduction 0 and 0.4 for a posture and curvature
    /// (interpolated between the calibration curvatures).
    fn speed_line(&self, posture: Option<PostureType>, curvature: f32) -> [f32; 2] {
        let k = MIX_TYPES.iter().position(|t| *t == posture).unwrap_or(0);
        let x = curvature.clamp(0.0, 1.0) * (CAL_CURVATURES.len() - 1) as f32;
        let i = (x as usize).min(CAL_CURVATURES.len() - 2);
        let w = x - i as f32;
        let (a, b) = (self.table[k][i], self.table[k][i + 1]);
        [a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w]
    }

    /// The stride reduction that gives `target` speed ratio with this posture (linear in the
    /// reduction between the two calibration points), clamped to the allowed range.
    pub fn stride_reduction_for(
        &self,
        target: f32,
        posture: Option<PostureType>,
        curvature: f32,
    ) -> f32 {
        let [s0, s1] = self.speed_line(posture, curvature);
        let slope = (s1 - s0) / (CAL_REDUCTIONS[1] - CAL_REDUCTIONS[0]);
        let r = if slope.abs() > 1e-4 {
            (target - s0) / slope
        } else {
            1.0 - target
        };
        if r.is_finite() {
            r.clamp(REDUCTION_RANGE.0, REDUCTION_RANGE.1)
        } else {
            0.0
        }
    }

    /// Parameters for a person of `age` years: the posture from [`posture_for_age`], the stride
    /// reduction that gives the norm's speed ratio, constant cadence.
    pub fn params(&self, age: f32, sex: Option<Sex>, seed: Option<u64>) -> AgeParams {
        let age = if age.is_finite() {
            age.clamp(0.0, 120.0)
        } else {
            25.0
        };
        let (posture, curvature) = posture_for_age(age, seed);
        self.params_with_posture(age, sex, posture, curvature)
    }

    /// Parameters for a person of `age` years whose body is `scale` times the clip's size, so
    /// that (walking at the clip's Froude number, [`super::stature`]) they walk at the speed
    /// norm of their age and sex relative to a person of the same sex aged 20–29 whose body is
    /// `reference_scale` times the clip's size: the stride reduction is found for the target
    /// speed ratio times `√(reference_scale / scale)`. Every member of a decade and sex then
    /// walks at the same speed whatever their own height, as the norms (measured on people of
    /// every height) say.
    pub fn params_at_scale(
        &self,
        age: f32,
        sex: Option<Sex>,
        seed: Option<u64>,
        scale: f32,
        reference_scale: f32,
    ) -> AgeParams {
        let age = if age.is_finite() {
            age.clamp(0.0, 120.0)
        } else {
            25.0
        };
        let (posture, curvature) = posture_for_age(age, seed);
        self.params_scaled(age, sex, posture, curvature, scale, reference_scale)
    }

    /// Parameters for a person of `age` years with a given posture and curvature (a user's
    /// choice instead of the age's mix); the stride still gives the norm's speed.
    pub fn params_with_posture(
        &self,
        age: f32,
        sex: Option<Sex>,
        posture: Option<PostureType>,
        curvature: f32,
    ) -> AgeParams {
        self.params_scaled(age, sex, posture, curvature, 1.0, 1.0)
    }

    /// [`AgeModel::params_with_posture`] for a body `scale` times the clip's size, against a
    /// reference body `reference_scale` times it (see [`AgeModel::params_at_scale`]).
    pub fn params_scaled(
        &self,
        age: f32,
        sex: Option<Sex>,
        posture: Option<PostureType>,
        curvature: f32,
        scale: f32,
        reference_scale: f32,
    ) -> AgeParams {
        let froude = if scale.is_finite() && reference_scale.is_finite() && scale > 0.0 {
            (reference_scale.max(1e-3) / scale).sqrt()
        } else {
            1.0
        };
        let age = if age.is_finite() {
            age.clamp(0.0, 120.0)
        } else {
            25.0
        };
        let curvature = if curvature.is_finite() && posture.is_some() {
            curvature.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let target = speed_ratio(age, sex) * froude;
        AgeParams {
            posture,
            curvature,
            stride_reduction: self.stride_reduction_for(target, posture, curvature),
            arm_reduction: None,
            tempo: 1.0,
            double_support: double_support_factor(age, sex),
            step_width: added_step_width_m(age),
            foot_clearance: clearance_factor(age),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norms_pass_through_the_table_and_stay_monotone_between() {
        for (i, &a) in NORM_AGES.iter().enumerate() {
            assert!((norm_speed(a, Some(Sex::Male)) - SPEED_MEN[i]).abs() < 1e-5);
            assert!((norm_speed(a, Some(Sex::Female)) - SPEED_WOMEN[i]).abs() < 1e-5);
        }
        // Between 65 and 85 the speed only falls.
        let v: Vec<f32> = (65..=85).map(|a| norm_speed(a as f32, None)).collect();
        assert!(v.windows(2).all(|w| w[1] <= w[0] + 1e-6), "{v:?}");
        assert!((speed_ratio(85.0, Some(Sex::Male)) - 0.97 / 1.36).abs() < 1e-5);
        assert_eq!(speed_ratio(10.0, None), 1.0);
    }

    #[test]
    fn posture_follows_age_and_seeds_are_deterministic() {
        assert_eq!(posture_for_age(30.0, Some(7)), (None, 0.0));
        assert_eq!(posture_for_age(80.0, None).0, Some(PostureType::Flexed));
        assert_eq!(
            posture_for_age(80.0, Some(3)),
            posture_for_age(80.0, Some(3))
        );
        let kinds: std::collections::HashSet<_> =
            (0..200).map(|s| posture_for_age(88.0, Some(s)).0).collect();
        assert!(kinds.len() >= 3, "{kinds:?}");
        assert!(mean_curvature(70.0) == 0.5 && mean_curvature(40.0) == 0.0);
    }

    #[test]
    fn uncalibrated_model_inverts_one_minus_r() {
        let m = AgeModel::uncalibrated();
        let p = m.params(85.0, Some(Sex::Male), None);
        assert!(
            (p.stride_reduction - (1.0 - 0.97 / 1.36)).abs() < 1e-4,
            "{p:?}"
        );
        assert!(p.validate().is_ok());
        assert_eq!(m.params(f32::NAN, None, None).stride_reduction, 0.0);
    }
}
