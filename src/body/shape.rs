//! The humanoid: where the tubes go, how wide they are, and how their rings are bound.

use glam::Vec3;

use super::loft::{Path, Station, Tube};
use super::{BindInput, BodyMesh, Lod, Outfit, Region, Weights};
use crate::motion::Side;

/// In which levels of detail a ring appears.
const H: u8 = 1;
const M: u8 = 2;
const L: u8 = 4;
const ALL: u8 = H | M | L;

fn mask(lod: Lod) -> u8 {
    match lod {
        Lod::High => H,
        Lod::Medium => M,
        Lod::Low => L,
    }
}

/// Vertices per ring and cap rings, per kind of tube and level of detail.
fn sides(lod: Lod, trunk: bool, small: bool) -> (usize, usize) {
    match (lod, trunk, small) {
        (Lod::High, true, _) => (20, 2),
        (Lod::High, false, _) => (14, 2),
        (Lod::Medium, true, _) => (8, 1),
        (Lod::Medium, false, _) => (6, 0),
        (Lod::Low, _, false) => (4, 0),
        (Lod::Low, _, true) => (3, 0),
    }
}

fn smooth(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Skin weights along a path: segment `k` is moved by `drivers[k]`; at interior point `k` the
/// two segments blend over `blend[k]` either side; before the first point, `lead` (a joint and
/// a half-width) blends in.
struct Chain {
    path: Path,
    drivers: Vec<usize>,
    blend: Vec<f32>,
    lead: Option<(usize, f32)>,
}

impl Chain {
    fn new(points: Vec<Vec3>, drivers: Vec<usize>, lead: Option<(usize, f32)>) -> Chain {
        let path = Path::new(points);
        let n = drivers.len();
        let blend = (0..=n)
            .map(|k| {
                if k == 0 || k >= n {
                    return 0.0;
                }
                let before = path.arc[k] - path.arc[k - 1];
                let after = path.arc[k + 1] - path.arc[k];
                (0.45 * before.min(after)).clamp(0.01, 0.07)
            })
            .collect();
        Chain {
            path,
            drivers,
            blend,
            lead,
        }
    }

    fn with_blend(mut self, k: usize, h: f32) -> Chain {
        if k > 0 && k < self.drivers.len() {
            self.blend[k] = h;
        }
        self
    }

    fn weights(&self, s: f32) -> Weights {
        let n = self.drivers.len();
        let phi = |k: usize| -> f32 {
            if k == 0 {
                return match self.lead {
                    Some((_, h)) => smooth((s - self.path.arc[0] + h) / (2.0 * h)),
                    None => 1.0,
                };
            }
            if k >= n {
                return 0.0;
            }
            let h = self.blend[k];
            smooth((s - self.path.arc[k] + h) / (2.0 * h))
        };
        let mut pairs: Vec<(usize, f32)> = (0..n)
            .map(|k| (self.drivers[k], phi(k) - phi(k + 1)))
            .collect();
        if let Some((j, _)) = self.lead {
            pairs.push((j, 1.0 - phi(0)));
        }
        Weights::from_pairs(&pairs, self.drivers[0])
    }
}

/// A ring of a tube: where along the path (arc length), its half extents, a shift along the
/// body's forward direction, and the levels of detail it appears in.
#[derive(Clone, Copy)]
struct Knot {
    s: f32,
    a: f32,
    b: f32,
    fwd: f32,
    lods: u8,
}

fn knot(s: f32, a: f32, b: f32, fwd: f32, lods: u8) -> Knot {
    Knot { s, a, b, fwd, lods }
}

/// The body's axes in the bind pose.
struct Frame {
    /// Towards the body's left, horizontal.
    lateral: Vec3,
    /// The way the body faces, horizontal.
    forward: Vec3,
}

/// Builds the body mesh of `input` at one level of detail, in trousers.
pub fn build(input: &BindInput, lod: Lod) -> BodyMesh {
    build_dressed(input, lod, Outfit::Trousers)
}

/// Builds the body mesh of `input` at one level of detail, wearing `outfit`.
pub fn build_dressed(input: &BindInput, lod: Lod, outfit: Outfit) -> BodyMesh {
    let skel = input.skeleton;
    let j = input.joints;
    let p = &input.pose.positions;
    let lat = p[j.left.hip] - p[j.right.hip];
    let lateral = Vec3::new(lat.x, 0.0, lat.z).normalize_or(Vec3::X);
    let frame = Frame {
        lateral,
        forward: lateral.cross(Vec3::Y).normalize_or(Vec3::Z),
    };
    let feet = Side::BOTH.map(|side| foot_points(input, side, &frame));
    let sole = feet
        .iter()
        .flat_map(|f| [f.heel.y, f.toe.y, f.tip.y])
        .fold(f32::INFINITY, f32::min);
    let top = top_of_head(input);
    let height = (top.y - sole).max(0.5);
    let k = height / 1.7;
    let m = Measures::of(input, k);

    let mut mesh = BodyMesh::default();
    trunk(input, lod, &frame, &m, top, &mut mesh);
    let hem = (outfit == Outfit::Skirt).then(|| skirt(input, lod, &frame, &m, &mut mesh));
    for side in Side::BOTH {
        leg(input, side, lod, &frame, &m, hem, &mut mesh);
        arm(input, side, lod, &frame, &m, &mut mesh);
    }
    for f in &feet {
        shoe(input, f, lod, &m, &mut mesh);
    }
    mesh.compute_normals();
    debug_assert!(
        mesh.positions.iter().all(|v| v.is_finite()),
        "{}",
        skel.len()
    );
    mesh
}

/// Sizes taken from the skeleton (m).
struct Measures {
    /// Height over 1.7 m.
    k: f32,
    /// Half the distance between the hip joints.
    hip_half: f32,
    /// Half the distance between the shoulder joints.
    shoulder_half: f32,
    /// Thigh radius at the top.
    thigh: f32,
    /// Upper-arm radius at the top.
    arm: f32,
    /// Neck radius.
    neck: f32,
}

impl Measures {
    fn of(input: &BindInput, k: f32) -> Measures {
        let p = &input.pose.positions;
        let j = input.joints;
        let hip_half = (0.5 * p[j.left.hip].distance(p[j.right.hip])).max(0.05 * k);
        let thigh_len = 0.5
            * (p[j.left.hip].distance(p[j.left.knee]) + p[j.right.hip].distance(p[j.right.knee]));
        let shoulders = match (j.left.upper_arm, j.right.upper_arm) {
            (Some(l), Some(r)) => 0.5 * p[l].distance(p[r]),
            _ => 1.9 * hip_half,
        };
        let upper_arm = Side::BOTH
            .iter()
            .filter_map(|&s| {
                let sj = input.joints.side(s);
                let (sh, el) = (sj.upper_arm?, elbow_point(input, s)?);
                Some(p[sh].distance(el))
            })
            .fold(0.0f32, f32::max);
        let upper_arm = if upper_arm > 0.05 {
            upper_arm
        } else {
            0.29 * k
        };
        Measures {
            k,
            hip_half,
            shoulder_half: shoulders.clamp(1.3 * hip_half, 3.0 * hip_half),
            thigh: (0.19 * thigh_len).clamp(0.05 * k, 0.11 * k),
            arm: (0.16 * upper_arm).clamp(0.03 * k, 0.065 * k),
            neck: 0.055 * k,
        }
    }
}

/// The highest point of the head: its end site or the head joint, whichever is higher, or a
/// head's height above the head joint when neither is above the neck.
fn top_of_head(input: &BindInput) -> Vec3 {
    let skel = input.skeleton;
    let head = input.joints.head;
    let pose = input.pose;
    let tip = pose.end_site(skel, head);
    let hp = pose.positions[head];
    let neck = pose.positions[input.joints.neck[0]];
    let top = if tip.y > hp.y { tip } else { hp };
    if top.y - neck.y < 0.12 {
        // A head that ends at its joint: give it the height of a head above the neck.
        return neck + Vec3::Y * 0.25;
    }
    top
}

fn trunk(input: &BindInput, lod: Lod, fr: &Frame, m: &Measures, top: Vec3, mesh: &mut BodyMesh) {
    let j = input.joints;
    let p = &input.pose.positions;
    let mut joints = vec![j.pelvis];
    joints.extend(&j.spine);
    joints.extend(&j.neck);
    joints.push(j.head);
    let mut points: Vec<Vec3> = joints.iter().map(|&i| p[i]).collect();
    points.push(top);
    let k = m.k;
    let hips = 0.5 * (p[j.left.hip] + p[j.right.hip]);
    let drop = (p[j.pelvis].y - hips.y).max(0.03 * k);
    // Below the pelvis joint the body follows the pelvis, even where its first spine bone has
    // no length (CMU's `LowerBack` sits on `Hips`).
    let chain = Chain::new(
        points,
        joints.clone(),
        Some((j.pelvis, 0.6 * drop.max(0.05 * k))),
    );
    let path = &chain.path;
    let neck_s = path.arc[1 + j.spine.len()];
    let top_s = path.length();
    let (tr, hh) = (m.thigh, m.hip_half);
    let sh = m.shoulder_half;
    let head_h = (0.13 * 1.7 * k).min(top_s - neck_s - 0.04).max(0.08);
    let chin = top_s - head_h;
    let (w, d) = (0.075 * k, 0.097 * k);
    let nr = m.neck;
    let hip_a = hh + 0.9 * tr;
    let mut knots = vec![
        knot(-(drop + 0.35 * tr), hh + 0.5 * tr, 0.8 * tr, 0.0, ALL),
        knot(-drop, hh + 0.95 * tr, 1.1 * tr, -0.1 * tr, H | M),
        knot(0.0, hip_a, 1.05 * tr, -0.05 * tr, ALL),
        knot(0.22 * neck_s, 0.92 * hip_a, 0.95 * tr, 0.0, H),
        knot(0.42 * neck_s, 0.85 * hip_a, 0.92 * tr, 0.0, H | M),
        knot(0.62 * neck_s, 0.86 * sh, 1.12 * tr, 0.12 * tr, ALL),
        knot(0.8 * neck_s, 0.93 * sh, 1.08 * tr, 0.08 * tr, H),
        knot(0.93 * neck_s, 0.98 * sh, 0.9 * tr, 0.0, H | M),
        knot(
            neck_s + 0.2 * (chin - neck_s),
            0.45 * sh,
            0.75 * tr,
            -0.1 * tr,
            H,
        ),
        knot(0.5 * (neck_s + chin), nr * 1.15, nr * 1.1, 0.0, ALL),
    ];
    let head = [
        (0.0, 0.6, 0.72, 0.28, ALL),
        (0.15, 0.84, 0.88, 0.2, H),
        (0.32, 0.96, 0.98, 0.12, H | M),
        (0.52, 1.0, 1.0, 0.05, ALL),
        (0.72, 0.93, 0.94, 0.0, H),
        (0.87, 0.72, 0.75, -0.02, H | M),
    ];
    for (f, a, b, fwd, lods) in head {
        knots.push(knot(chin + f * head_h, a * w, b * d, fwd * d, lods));
    }
    let stations = stations(&chain, &knots, lod, fr, fr.lateral, 0.03);
    let arcs: Vec<f32> = knots
        .iter()
        .filter(|k| k.lods & mask(lod) != 0)
        .map(|k| k.s)
        .collect();
    let last = *arcs.last().unwrap_or(&top_s);
    let region = |ki: f32, v: Vec3| -> Region {
        let s = arc_at(&arcs, ki);
        if s < 0.32 * neck_s {
            Region::Bottom
        } else if s < neck_s + 0.12 * (chin - neck_s) {
            Region::Top
        } else if s < chin + 0.08 * head_h {
            Region::Skin
        } else {
            let hf = (s - chin) / head_h;
            let axis = path.point(s.min(top_s));
            let front = (v - axis).normalize_or(Vec3::ZERO).dot(fr.forward);
            if hf > 0.66 || (hf > 0.3 && front < -0.2) || (hf > 0.5 && front < 0.5) {
                Region::Hair
            } else {
                Region::Skin
            }
        }
    };
    let (n, caps) = sides(lod, true, false);
    Tube {
        stations,
        sides: n,
        caps: (0.45 * tr, (top_s - last).max(0.01)),
        cap_rings: caps,
        region: &region,
    }
    .build_into(mesh);
}

/// The arc length of fractional station index `ki` (caps clamp to the ends).
fn arc_at(arcs: &[f32], ki: f32) -> f32 {
    if ki <= 0.0 {
        return arcs[0];
    }
    let i = ki.floor() as usize;
    if i + 1 >= arcs.len() {
        return arcs[arcs.len() - 1];
    }
    let f = ki - i as f32;
    arcs[i] + f * (arcs[i + 1] - arcs[i])
}

fn stations(
    chain: &Chain,
    knots: &[Knot],
    lod: Lod,
    fr: &Frame,
    u_hint: Vec3,
    round: f32,
) -> Vec<Station> {
    knots
        .iter()
        .filter(|k| k.lods & mask(lod) != 0)
        .map(|k| {
            let t = chain.path.tangent(k.s, round);
            let c = chain.path.point(k.s) + fr.forward * k.fwd;
            Station::new(c, t, u_hint, k.a, k.b, chain.weights(k.s))
        })
        .collect()
}

/// The height of a skirt's hem over the knees: this share of the thighs' length below the hips.
const HEM_DOWN_THIGH: f32 = 0.82;

/// A skirt: a tube from the waist to just above the knees, flaring over the hips and thighs,
/// its vertices bound by where they are (not per ring): near the waist to the pelvis, towards
/// the hem more and more to the thighs, each vertex to the thigh on its side (both alike at the
/// front and back), so the hem follows the legs as they swing. At the low level of detail it is
/// left out (the legs' colours still show it). Returns the hem's height (the legs below it are
/// bare).
fn skirt(input: &BindInput, lod: Lod, fr: &Frame, m: &Measures, mesh: &mut BodyMesh) -> f32 {
    let j = input.joints;
    let p = &input.pose.positions;
    let hips = 0.5 * (p[j.left.hip] + p[j.right.hip]);
    let knees = 0.5 * (p[j.left.knee] + p[j.right.knee]);
    let (tr, hh, k) = (m.thigh, m.hip_half, m.k);
    let drop = (p[j.pelvis].y - hips.y).max(0.03 * k);
    let waist = Vec3::new(hips.x, p[j.pelvis].y + 0.06 * k, hips.z);
    let hem = hips.y + HEM_DOWN_THIGH * (knees.y - hips.y);
    if lod == Lod::Low {
        return hem;
    }
    let down = waist.y - hem;
    let rings = [
        // (height below the waist as a share of the skirt's length, lateral, fore-aft,
        // forward shift, levels)
        (0.0, hh + 0.75 * tr, 1.02 * tr, -0.05 * tr, H | M),
        (0.2, hh + 1.0 * tr, 1.25 * tr, -0.08 * tr, H),
        (0.4, hh + 1.12 * tr, 1.45 * tr, -0.06 * tr, H | M),
        (0.7, hh + 1.25 * tr, 1.7 * tr, -0.02 * tr, H),
        (1.0, hh + 1.35 * tr, 1.9 * tr, 0.0, H | M),
    ];
    let stations: Vec<Station> = rings
        .iter()
        .filter(|r| r.4 & mask(lod) != 0)
        .map(|&(f, a, b, fwd, _)| {
            // Centred on the thighs below the hips (a bind pose's thighs may lean).
            let y = waist.y - f * down;
            let t = ((hips.y - y) / (hips.y - knees.y).max(1e-3)).clamp(0.0, 1.0);
            let on = |s: Side| {
                let sj = j.side(s);
                p[sj.hip] + (p[sj.knee] - p[sj.hip]) * t
            };
            let axis = 0.5 * (on(Side::Left) + on(Side::Right));
            let c = Vec3::new(axis.x, y, axis.z) + fr.forward * fwd;
            Station::new(c, -Vec3::Y, fr.lateral, a, b, Weights::one(j.pelvis))
        })
        .collect();
    let first = mesh.positions.len();
    let (n, _) = sides(lod, true, false);
    Tube {
        stations,
        sides: n,
        caps: (0.02 * k, 0.01 * k),
        cap_rings: 0,
        region: &|_, _| Region::Bottom,
    }
    .build_into(mesh);
    let wide = hh + 1.35 * tr;
    let thighs = [j.left.hip, j.right.hip];
    // The crotch's depth below the waist, as a share of the skirt's length.
    let crotch = (drop + 0.35 * tr + (waist.y - p[j.pelvis].y)) / down;
    for i in first..mesh.positions.len() {
        let v = mesh.positions[i];
        // 0 at the waist, 1 at the hem; the thighs take over from the hips to a little below
        // the crotch.
        let depth = ((waist.y - v.y) / down).clamp(0.0, 1.0);
        let legs = smooth((depth - 0.3 * crotch) / (1.5 * crotch));
        let left = smooth(0.5 + (v - hips).dot(fr.lateral) / wide);
        mesh.weights[i] = Weights::from_pairs(
            &[
                (j.pelvis, 1.0 - legs),
                (thighs[0], legs * left),
                (thighs[1], legs * (1.0 - left)),
            ],
            j.pelvis,
        );
    }
    hem
}

fn leg(
    input: &BindInput,
    side: Side,
    lod: Lod,
    fr: &Frame,
    m: &Measures,
    hem: Option<f32>,
    mesh: &mut BodyMesh,
) {
    let sj = input.joints.side(side);
    let p = &input.pose.positions;
    let lead = input
        .skeleton
        .parent(sj.hip)
        .map(|par| (par, 0.7 * m.thigh));
    let chain = Chain::new(
        vec![p[sj.hip], p[sj.knee], p[sj.ankle]],
        vec![sj.hip, sj.knee],
        lead,
    )
    .with_blend(1, 0.055 * m.k);
    let path = &chain.path;
    let tr = m.thigh;
    let at = |seg, f| path.at_knot(seg, f);
    let leg = [
        (0, -0.22, 0.9, 0.9, ALL),
        (0, 0.05, 1.0, 1.0, H | M),
        (0, 0.3, 0.93, 0.93, H),
        (0, 0.55, 0.84, 0.84, H | M),
        (0, 0.8, 0.72, 0.72, H),
        (1, 0.0, 0.62, 0.62, ALL),
        (1, 0.12, 0.62, 0.64, H),
        (1, 0.35, 0.64, 0.7, H | M),
        (1, 0.6, 0.55, 0.58, H),
        (1, 0.85, 0.45, 0.46, H | M),
        (1, 1.0, 0.42, 0.42, ALL),
    ];
    let knots: Vec<Knot> = leg
        .iter()
        .map(|&(seg, f, a, b, lods)| knot(at(seg, f), a * tr, b * tr, 0.0, lods))
        .collect();
    let stations = stations(&chain, &knots, lod, fr, fr.lateral, 0.04);
    let (n, caps) = sides(lod, false, false);
    // Under a skirt, bare below its hem; the colour changes well above it (at a ring, 11 cm
    // above the hem at the clip's size), so a thigh swinging out at the hem shows skin.
    let thigh_len = p[sj.hip].distance(p[sj.knee]);
    let bare_below = hem.map_or(f32::NEG_INFINITY, |h| h + 0.3 * thigh_len);
    let ring_heights: Vec<f32> = stations.iter().map(|s| s.centre.y).collect();
    let region = |ki: f32, _: Vec3| {
        let i = (ki.max(0.0).floor() as usize).min(ring_heights.len() - 1);
        if ring_heights[i] < bare_below {
            Region::Skin
        } else {
            Region::Bottom
        }
    };
    Tube {
        stations,
        sides: n,
        caps: (0.5 * tr, 0.3 * tr),
        cap_rings: caps,
        region: &region,
    }
    .build_into(mesh);
}

/// Where the elbow is: the forearm joint, else the upper arm's end site.
fn elbow_point(input: &BindInput, side: Side) -> Option<Vec3> {
    let sj = input.joints.side(side);
    let ua = sj.upper_arm?;
    Some(match sj.forearm {
        Some(f) => input.pose.positions[f],
        None => input.pose.end_site(input.skeleton, ua),
    })
}

fn arm(input: &BindInput, side: Side, lod: Lod, fr: &Frame, m: &Measures, mesh: &mut BodyMesh) {
    let sj = input.joints.side(side);
    let (Some(ua), Some(elbow)) = (sj.upper_arm, elbow_point(input, side)) else {
        return;
    };
    let pose = input.pose;
    let skel = input.skeleton;
    let shoulder = pose.positions[ua];
    let upper = shoulder.distance(elbow);
    if upper < 0.05 * m.k {
        return;
    }
    let down = (elbow - shoulder) / upper;
    let wrist = match (sj.hand, sj.forearm) {
        (Some(h), _) => pose.positions[h],
        (None, Some(f)) if skel.joint(f).end_site.is_some() => pose.end_site(skel, f),
        _ => elbow + down * 0.85 * upper,
    };
    let fore_dir = (wrist - elbow).normalize_or(down);
    let tip = wrist + fore_dir * 0.68 * wrist.distance(elbow).max(0.15 * m.k);
    let fa = sj.forearm.unwrap_or(ua);
    let hand = sj.hand.unwrap_or(fa);
    let lead = skel.parent(ua).map(|par| (par, 0.8 * m.arm));
    let chain = Chain::new(vec![shoulder, elbow, wrist, tip], vec![ua, fa, hand], lead)
        .with_blend(1, 0.6 * m.arm)
        .with_blend(2, 0.35 * m.arm);
    let path = &chain.path;
    let r = m.arm;
    let at = |seg, f| path.at_knot(seg, f);
    let arm = [
        (0, -0.08, 0.85, 0.85, ALL),
        (0, 0.05, 1.0, 0.95, H | M),
        (0, 0.3, 0.95, 0.92, H),
        (0, 0.6, 0.87, 0.85, H | M),
        (0, 0.85, 0.78, 0.76, H),
        (1, 0.0, 0.72, 0.7, ALL),
        (1, 0.2, 0.78, 0.72, H),
        (1, 0.5, 0.7, 0.64, H | M),
        (1, 0.8, 0.58, 0.52, H),
        (2, 0.0, 0.52, 0.4, H | M),
        (2, 0.35, 0.9, 0.32, H | M),
        (2, 0.6, 0.82, 0.28, L),
        (2, 0.7, 0.8, 0.27, H),
        (2, 0.9, 0.6, 0.22, H | M),
    ];
    let knots: Vec<Knot> = arm
        .iter()
        .map(|&(seg, f, a, b, lods)| knot(at(seg, f), a * r, b * r, 0.0, lods))
        .collect();
    let last = knots
        .iter()
        .filter(|k| k.lods & mask(lod) != 0)
        .map(|k| k.s)
        .fold(0.0f32, f32::max);
    let stations = stations(&chain, &knots, lod, fr, fr.forward, 0.03);
    let sleeve = at(1, 0.3);
    let arcs: Vec<f32> = knots
        .iter()
        .filter(|k| k.lods & mask(lod) != 0)
        .map(|k| k.s)
        .collect();
    let region = |ki: f32, _: Vec3| {
        if arc_at(&arcs, ki) < sleeve {
            Region::Top
        } else {
            Region::Skin
        }
    };
    let (n, caps) = sides(lod, false, true);
    Tube {
        stations,
        sides: n,
        caps: (0.35 * r, (path.length() - last).max(0.1 * r)),
        cap_rings: caps,
        region: &region,
    }
    .build_into(mesh);
}

/// A foot's sole points in the bind pose.
struct FootPoints {
    ankle_joint: usize,
    toe_joint: Option<usize>,
    ankle: Vec3,
    heel: Vec3,
    toe: Vec3,
    tip: Vec3,
}

fn foot_points(input: &BindInput, side: Side, fr: &Frame) -> FootPoints {
    let sj = input.joints.side(side);
    let pose = input.pose;
    let skel = input.skeleton;
    let ankle = pose.positions[sj.ankle];
    let toe = crate::motion::contact::toe_point(skel, pose, sj);
    let tip0 = crate::motion::contact::tip_point(skel, pose, sj);
    let heel = match input.heel_local[side as usize] {
        Some(h) => ankle + pose.rotations[sj.ankle] * h,
        None => Vec3::new(ankle.x, toe.y.min(tip0.y), ankle.z),
    };
    let fwd = {
        let d = toe - heel;
        Vec3::new(d.x, 0.0, d.z).normalize_or(fr.forward)
    };
    let ball = Vec3::new(toe.x - heel.x, 0.0, toe.z - heel.z).length();
    let tip = if tip0.distance(toe) < 0.02 {
        toe + fwd * (0.4 * ball).max(0.03)
    } else {
        tip0
    };
    FootPoints {
        ankle_joint: sj.ankle,
        toe_joint: sj.toe,
        ankle,
        heel,
        toe,
        tip,
    }
}

fn shoe(input: &BindInput, f: &FootPoints, lod: Lod, m: &Measures, mesh: &mut BodyMesh) {
    let _ = input;
    let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    let fwd = flat(f.toe - f.heel).normalize_or(flat(f.tip - f.heel).normalize_or(Vec3::Z));
    let ball = flat(f.toe - f.heel).length().max(0.05 * m.k);
    let back = f.heel - fwd * (0.24 * ball);
    let mut drivers = vec![f.ankle_joint, f.ankle_joint];
    drivers.push(f.toe_joint.unwrap_or(f.ankle_joint));
    let chain = Chain::new(vec![back, f.heel, f.toe, f.tip], drivers, None)
        .with_blend(1, 0.01)
        .with_blend(2, (0.22 * ball).max(0.01));
    let path = &chain.path;
    let h_a = (f.ankle.y - f.heel.y).clamp(0.04 * m.k, 0.12 * m.k);
    let hw = (0.36 * ball).clamp(0.03 * m.k, 0.06 * m.k);
    let at = |seg, fr| path.at_knot(seg, fr);
    let knots = [
        (0, 0.4, 0.72, 0.62, ALL),
        (1, 0.0, 0.85, 1.3, ALL),
        (1, 0.3, 0.95, 1.05, H),
        (1, 0.6, 1.0, 0.82, H | M),
        (2, 0.0, 1.0, 0.55, ALL),
        (2, 0.5, 0.92, 0.46, H),
        (2, 0.85, 0.72, 0.38, ALL),
    ];
    let stations: Vec<Station> = knots
        .iter()
        .filter(|k| k.4 & mask(lod) != 0)
        .map(|&(seg, fr, a, h, _)| {
            let s = at(seg, fr);
            let t = path.tangent(s, 0.0);
            let u = Vec3::Y.cross(t).normalize_or(Vec3::X);
            let v = t.cross(u);
            let half = 0.5 * h * h_a;
            Station::new(
                path.point(s) + v * half,
                t,
                u,
                a * hw,
                half,
                chain.weights(s),
            )
        })
        .collect();
    let last = knots
        .iter()
        .filter(|k| k.4 & mask(lod) != 0)
        .map(|k| at(k.0, k.1))
        .fold(0.0f32, f32::max);
    let (n, caps) = sides(lod, false, true);
    Tube {
        stations,
        sides: n,
        caps: (0.4 * 0.24 * ball, (path.length() - last).max(0.01)),
        cap_rings: caps,
        region: &|_, _| Region::Shoes,
    }
    .build_into(mesh);
}
