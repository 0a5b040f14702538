//! Lofting: closed tubes of rings along a path, each ring an ellipse with its own skin weights
//! and region, closed at both ends by rounded caps. The mesh generator builds a body from a few
//! such tubes.

use glam::Vec3;

use super::{BodyMesh, Region, Weights};

/// One ring of a tube.
#[derive(Clone, Debug)]
pub(crate) struct Station {
    /// The ring's centre.
    pub centre: Vec3,
    /// The tube's direction here (unit).
    pub tangent: Vec3,
    /// The ring's first axis (unit, normal to `tangent`); the second is `tangent × u`.
    pub u: Vec3,
    /// Half extent along `u` (m).
    pub a: f32,
    /// Half extent along `tangent × u` (m).
    pub b: f32,
    /// The ring's skin weights.
    pub weights: Weights,
}

impl Station {
    /// A station at `centre` along `tangent`, its first axis `u_hint` made normal to the tangent
    /// (or any normal when the hint is parallel to it).
    pub fn new(
        centre: Vec3,
        tangent: Vec3,
        u_hint: Vec3,
        a: f32,
        b: f32,
        weights: Weights,
    ) -> Self {
        let tangent = tangent.normalize_or(Vec3::Y);
        let mut u = u_hint - tangent * u_hint.dot(tangent);
        if u.length_squared() < 1e-6 {
            u = tangent.any_orthonormal_vector();
        }
        Station {
            centre,
            tangent,
            u: u.normalize(),
            a,
            b,
            weights,
        }
    }

    fn v(&self) -> Vec3 {
        self.tangent.cross(self.u)
    }
}

/// A tube to build: its rings, the length of the rounded caps before the first and after the
/// last ring, and what region each vertex belongs to.
pub(crate) struct Tube<'a> {
    pub stations: Vec<Station>,
    /// Vertices per ring (≥ 3).
    pub sides: usize,
    /// Cap lengths at the start and the end (m): the cap bulges this far along the tube.
    pub caps: (f32, f32),
    /// Extra rings in each cap (0: a cone to the pole).
    pub cap_rings: usize,
    /// The region of a vertex: station index (as a float, caps before 0 and after the last)
    /// and the vertex position.
    pub region: &'a dyn Fn(f32, Vec3) -> Region,
}

impl Tube<'_> {
    /// Appends the tube's vertices and triangles to `mesh` (normals are filled in later by
    /// [`BodyMesh::compute_normals`]).
    pub fn build_into(&self, mesh: &mut BodyMesh) {
        let n = self.sides.max(3);
        let rings = self.with_caps();
        let first = mesh.positions.len() as u32;
        let start_pole = first;
        let (s0, sl) = (&self.stations[0], &self.stations[self.stations.len() - 1]);
        mesh.push(
            s0.centre - s0.tangent * self.caps.0.max(1e-3),
            &s0.weights,
            (self.region)(rings[0].0 - 1.0, s0.centre - s0.tangent * self.caps.0),
        );
        for (k, st) in &rings {
            let v = st.v();
            for i in 0..n {
                let th = -std::f32::consts::FRAC_PI_2 + std::f32::consts::TAU * i as f32 / n as f32;
                let p = st.centre + st.u * (st.a * th.cos()) + v * (st.b * th.sin());
                mesh.push(p, &st.weights, (self.region)(*k, p));
            }
        }
        let end_pole = mesh.positions.len() as u32;
        mesh.push(
            sl.centre + sl.tangent * self.caps.1.max(1e-3),
            &sl.weights,
            (self.region)(
                rings[rings.len() - 1].0 + 1.0,
                sl.centre + sl.tangent * self.caps.1,
            ),
        );
        let ring = |r: usize, i: usize| first + 1 + (r * n + i % n) as u32;
        for i in 0..n {
            mesh.indices
                .extend([start_pole, ring(0, i + 1), ring(0, i)]);
        }
        // Each band between two rings takes the regions of its lower ring, so colours change
        // sharply at a ring: where the upper ring's vertex is of another region, the band uses
        // a copy of it in the lower one's region (a seam whose normals are shared).
        let mut copies: Vec<Option<u32>> = vec![None; rings.len() * n];
        for r in 0..rings.len() - 1 {
            let mut upper = |i: usize, mesh: &mut BodyMesh| -> u32 {
                let (lo, hi) = (ring(r, i) as usize, ring(r + 1, i));
                let region = mesh.regions[lo];
                if mesh.regions[hi as usize] == region {
                    return hi;
                }
                let slot = &mut copies[(r + 1) * n + i % n];
                if let Some(c) = *slot {
                    return c;
                }
                let c = mesh.positions.len() as u32;
                let (p, w) = (mesh.positions[hi as usize], mesh.weights[hi as usize]);
                mesh.push(p, &w, region);
                mesh.seams.push((hi, c));
                *slot = Some(c);
                c
            };
            for i in 0..n {
                let (a, b) = (ring(r, i), ring(r, i + 1));
                let (c, d) = (upper(i + 1, mesh), upper(i, mesh));
                mesh.indices.extend([a, b, d, b, c, d]);
            }
        }
        let last = rings.len() - 1;
        for i in 0..n {
            mesh.indices
                .extend([end_pole, ring(last, i), ring(last, i + 1)]);
        }
    }

    /// The stations with the cap rings added, each with its (fractional) station index.
    fn with_caps(&self) -> Vec<(f32, Station)> {
        let m = self.cap_rings;
        let mut out = Vec::with_capacity(self.stations.len() + 2 * m);
        let cap = |st: &Station, len: f32, sign: f32, i: usize| {
            // Quarter-ellipse profile: ring i of m (1 = next to the station).
            let phi = std::f32::consts::FRAC_PI_2 * i as f32 / (m + 1) as f32;
            Station {
                centre: st.centre + st.tangent * (sign * len * phi.sin()),
                a: st.a * phi.cos(),
                b: st.b * phi.cos(),
                ..st.clone()
            }
        };
        let s0 = &self.stations[0];
        for i in (1..=m).rev() {
            out.push((-(i as f32) / (m + 1) as f32, cap(s0, self.caps.0, -1.0, i)));
        }
        for (k, st) in self.stations.iter().enumerate() {
            out.push((k as f32, st.clone()));
        }
        let sl = &self.stations[self.stations.len() - 1];
        let kl = (self.stations.len() - 1) as f32;
        for i in 1..=m {
            out.push((kl + i as f32 / (m + 1) as f32, cap(sl, self.caps.1, 1.0, i)));
        }
        out
    }
}

/// A polyline measured by arc length, with a rounded tangent.
#[derive(Clone, Debug)]
pub(crate) struct Path {
    points: Vec<Vec3>,
    /// Arc length at each point.
    pub arc: Vec<f32>,
}

impl Path {
    /// A path through `points` (at least two distinct).
    pub fn new(points: Vec<Vec3>) -> Path {
        let mut arc = Vec::with_capacity(points.len());
        let mut s = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                s += p.distance(points[i - 1]);
            }
            arc.push(s);
        }
        Path { points, arc }
    }

    /// Total length.
    pub fn length(&self) -> f32 {
        *self.arc.last().unwrap_or(&0.0)
    }

    /// Arc length of knot `segment + fraction` (fraction may run past 0 or 1 at the ends).
    pub fn at_knot(&self, segment: usize, fraction: f32) -> f32 {
        let k = segment.min(self.points.len() - 2);
        self.arc[k] + fraction * (self.arc[k + 1] - self.arc[k])
    }

    /// The direction of the segment that holds arc length `s`.
    fn segment_dir(&self, s: f32) -> Vec3 {
        let k = self.segment_of(s);
        (self.points[k + 1] - self.points[k]).normalize_or(Vec3::Y)
    }

    fn segment_of(&self, s: f32) -> usize {
        let mut k = 0;
        while k + 2 < self.points.len() && s > self.arc[k + 1] {
            k += 1;
        }
        // Skip zero-length segments.
        while k + 2 < self.points.len() && self.arc[k + 1] - self.arc[k] < 1e-5 {
            k += 1;
        }
        k
    }

    /// The point at arc length `s` (extended straight past the ends).
    pub fn point(&self, s: f32) -> Vec3 {
        let k = self.segment_of(s);
        let len = self.arc[k + 1] - self.arc[k];
        let dir = self.segment_dir(s);
        if len < 1e-6 {
            return self.points[k];
        }
        self.points[k] + dir * (s - self.arc[k])
    }

    /// The tangent at `s`, rounded over `round` either side of a corner.
    pub fn tangent(&self, s: f32, round: f32) -> Vec3 {
        let a = self.point(s - round);
        let b = self.point(s + round);
        (b - a).normalize_or(self.segment_dir(s))
    }
}
