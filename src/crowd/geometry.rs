//! Walls and obstacles on the ground plane: line segments, in ground coordinates (x, y) = Bevy's
//! (X, Z), metres.
//!
//! A corridor is two walls, a corner four, an obstacle (a bench) the four sides of its footprint.
//! [`Walls`] answers the two questions the pedestrian model asks: which wall points lie within
//! reach of a position ([`Walls::near`], through a uniform grid, so a query costs the walls nearby,
//! not all of them) and whether a step crossed a wall ([`Walls::crossed`]).

use glam::Vec2;

/// A wall: the segment from `a` to `b` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// One end.
    pub a: Vec2,
    /// The other end.
    pub b: Vec2,
}

impl Segment {
    /// The segment from `a` to `b`.
    pub fn new(a: Vec2, b: Vec2) -> Segment {
        Segment { a, b }
    }

    /// The segment of length zero at `p` (a route's point waypoint).
    pub fn point(p: Vec2) -> Segment {
        Segment { a: p, b: p }
    }

    /// The point of the segment closest to `p`.
    pub fn closest_point(&self, p: Vec2) -> Vec2 {
        let ab = self.b - self.a;
        let len2 = ab.length_squared();
        if len2 <= f32::EPSILON {
            return self.a;
        }
        let t = ((p - self.a).dot(ab) / len2).clamp(0.0, 1.0);
        self.a + ab * t
    }

    /// Distance from `p` to the segment.
    pub fn distance(&self, p: Vec2) -> f32 {
        self.closest_point(p).distance(p)
    }

    /// How far along the ray from `p` in the unit direction `d` it meets the segment, if it does
    /// (parallel rays never do).
    pub fn ray_hit(&self, p: Vec2, d: Vec2) -> Option<f32> {
        let e = self.b - self.a;
        let den = d.perp_dot(e);
        if den.abs() < 1e-9 {
            return None;
        }
        let ap = self.a - p;
        let t = ap.perp_dot(e) / den;
        let u = ap.perp_dot(d) / den;
        (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
    }

    /// How far a disc of radius `r` centred at `p` moves in the unit direction `d` before it
    /// touches the segment, if it does: 0 if it already overlaps it and moves closer to it.
    /// The exact sweep (the segment's sides and its end caps), so a walker at a shallow angle to
    /// a wall is given the way it really has, not a shoulder ray's shorter one.
    pub fn disc_hit(&self, p: Vec2, d: Vec2, r: f32) -> Option<f32> {
        let c = self.closest_point(p);
        let to = c - p;
        if to.length_squared() <= r * r {
            return (to.dot(d) > 0.0).then_some(0.0);
        }
        let mut best: Option<f32> = None;
        let mut keep = |t: f32| {
            if t >= 0.0 && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        };
        // The side facing the disc, moved towards it by r.
        let e = self.b - self.a;
        if e.length_squared() > 1e-12 {
            let mut n = e.perp().normalize();
            if n.dot(p - self.a) < 0.0 {
                n = -n;
            }
            let shifted = Segment::new(self.a + n * r, self.b + n * r);
            if let Some(t) = shifted.ray_hit(p, d) {
                keep(t);
            }
        }
        // The end caps: the ray against a circle of radius r round each end.
        for q in [self.a, self.b] {
            let m = p - q;
            let b = m.dot(d);
            let disc = b * b - (m.length_squared() - r * r);
            if disc >= 0.0 {
                keep(-b - disc.sqrt());
            }
        }
        best
    }

    /// Whether the segment from `p` to `q` crosses this one (touching counts).
    pub fn intersects(&self, p: Vec2, q: Vec2) -> bool {
        let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
        let d1 = cross(self.a, self.b, p);
        let d2 = cross(self.a, self.b, q);
        let d3 = cross(p, q, self.a);
        let d4 = cross(p, q, self.b);
        if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
            && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
        {
            return true;
        }
        let on = |o: Vec2, a: Vec2, b: Vec2, d: f32| {
            d.abs() <= 1e-9
                && b.x >= o.x.min(a.x) - 1e-6
                && b.x <= o.x.max(a.x) + 1e-6
                && b.y >= o.y.min(a.y) - 1e-6
                && b.y <= o.y.max(a.y) + 1e-6
        };
        on(self.a, self.b, p, d1)
            || on(self.a, self.b, q, d2)
            || on(p, q, self.a, d3)
            || on(p, q, self.b, d4)
    }
}

/// The closed polygon through `points` as segments (the last point joins the first).
pub fn polygon(points: &[Vec2]) -> Vec<Segment> {
    (0..points.len())
        .map(|i| Segment::new(points[i], points[(i + 1) % points.len()]))
        .collect()
}

/// The open polyline through `points` as segments.
pub fn polyline(points: &[Vec2]) -> Vec<Segment> {
    points
        .windows(2)
        .map(|w| Segment::new(w[0], w[1]))
        .collect()
}

/// A circle of radius `r` about `centre` as a closed polygon of `n` sides whose edges lie
/// outside the circle by at most `r · (1 − cos(π/n))`.
pub fn circle(centre: Vec2, r: f32, n: usize) -> Vec<Segment> {
    let n = n.max(3);
    let points: Vec<Vec2> = (0..n)
        .map(|k| {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            centre + Vec2::new(a.cos(), a.sin()) * r
        })
        .collect();
    polygon(&points)
}

/// The footprint of a box `size` (x, y) centred on `centre`, turned by `angle` radians
/// (counter-clockwise seen from +y), as four segments.
pub fn rectangle(centre: Vec2, size: Vec2, angle: f32) -> Vec<Segment> {
    let h = size * 0.5;
    let rot = Vec2::from_angle(angle);
    let corners = [
        Vec2::new(-h.x, -h.y),
        Vec2::new(h.x, -h.y),
        Vec2::new(h.x, h.y),
        Vec2::new(-h.x, h.y),
    ]
    .map(|c| centre + rot.rotate(c));
    polygon(&corners)
}

/// All the walls of a scene, with a grid that finds the ones near a point.
#[derive(Clone, Debug, Default)]
pub struct Walls {
    segments: Vec<Segment>,
    cell: f32,
    origin: Vec2,
    dims: (usize, usize),
    /// Per cell, the segments that pass within `cell` of it.
    cells: Vec<Vec<u32>>,
}

impl Walls {
    /// Walls from segments, indexed for queries up to `reach` metres away. Segments with a
    /// non-finite end are dropped.
    pub fn new(segments: Vec<Segment>, reach: f32) -> Walls {
        let segments: Vec<Segment> = segments
            .into_iter()
            .filter(|s| s.a.is_finite() && s.b.is_finite())
            .collect();
        let cell = reach.max(0.25);
        if segments.is_empty() {
            return Walls {
                segments,
                cell,
                ..Walls::default()
            };
        }
        let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
        for s in &segments {
            lo = lo.min(s.a.min(s.b));
            hi = hi.max(s.a.max(s.b));
        }
        let origin = lo - Vec2::splat(cell);
        let size = hi - origin + Vec2::splat(cell);
        // Cap the grid at about a million cells: a huge scene gets coarser cells.
        let mut cell = cell;
        while (size.x / cell).ceil() * (size.y / cell).ceil() > 1.0e6 {
            cell *= 2.0;
        }
        let dims = (
            ((size.x / cell).ceil() as usize).max(1),
            ((size.y / cell).ceil() as usize).max(1),
        );
        let mut cells = vec![Vec::new(); dims.0 * dims.1];
        for (k, s) in segments.iter().enumerate() {
            let (a, b) = (
                s.a.min(s.b) - Vec2::splat(cell),
                s.a.max(s.b) + Vec2::splat(cell),
            );
            let (x0, y0) = Self::cell_of(origin, cell, dims, a);
            let (x1, y1) = Self::cell_of(origin, cell, dims, b);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let centre = origin + (Vec2::new(x as f32, y as f32) + 0.5) * cell;
                    // Within a cell's half diagonal plus one cell of the segment.
                    if s.distance(centre) <= cell * (1.0 + std::f32::consts::FRAC_1_SQRT_2) {
                        cells[y * dims.0 + x].push(k as u32);
                    }
                }
            }
        }
        Walls {
            segments,
            cell,
            origin,
            dims,
            cells,
        }
    }

    fn cell_of(origin: Vec2, cell: f32, dims: (usize, usize), p: Vec2) -> (usize, usize) {
        // Truncating the clamped value is flooring it (without a call to `floorf`).
        let c = (p - origin) / cell;
        (
            (c.x.max(0.0) as usize).min(dims.0 - 1),
            (c.y.max(0.0) as usize).min(dims.1 - 1),
        )
    }

    /// Every segment.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Whether there are no walls.
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// The segments that may lie within the grid's reach of `p` (a superset; the caller measures
    /// the distance). Far outside the walls' extent, none.
    pub fn near(&self, p: Vec2) -> &[u32] {
        if self.segments.is_empty() || !p.is_finite() {
            return &[];
        }
        // Unfloored: `c < 0` and `c ≥ dims` (an integer) as for its floor, and truncating a
        // value inside is flooring it.
        let c = (p - self.origin) / self.cell;
        if c.x < 0.0 || c.y < 0.0 || c.x >= self.dims.0 as f32 || c.y >= self.dims.1 as f32 {
            return &[];
        }
        &self.cells[c.y as usize * self.dims.0 + c.x as usize]
    }

    /// The segment with index `k`.
    pub fn segment(&self, k: u32) -> &Segment {
        &self.segments[k as usize]
    }

    /// The nearest wall point to `p` within the grid's reach, and its distance.
    pub fn nearest(&self, p: Vec2) -> Option<(Vec2, f32)> {
        self.near(p)
            .iter()
            .map(|&k| {
                let c = self.segment(k).closest_point(p);
                (c, c.distance(p))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// How far (m) a disc of radius `r` at `p` walks along the unit `d` before it touches a wall
    /// within the grid's reach ([`Segment::disc_hit`]); infinite if it touches none.
    pub fn disc_reach(&self, p: Vec2, d: Vec2, r: f32) -> f32 {
        self.near(p)
            .iter()
            .filter_map(|&k| self.segment(k).disc_hit(p, d, r))
            .fold(f32::INFINITY, f32::min)
    }

    /// Whether the straight step from `p` to `q` crosses a wall. Checks every segment, so it is
    /// for measuring, not for the inner loop.
    pub fn crossed(&self, p: Vec2, q: Vec2) -> bool {
        self.segments.iter().any(|s| s.intersects(p, q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_disc_sweeps_to_a_wall_exactly() {
        let wall = Segment::new(Vec2::new(0.0, 2.0), Vec2::new(10.0, 2.0));
        let r = 0.17;
        // Head on from 1 m: it moves 1 - r.
        let t = wall.disc_hit(Vec2::new(5.0, 1.0), Vec2::Y, r).unwrap();
        assert!((t - 0.83).abs() < 1e-5, "{t}");
        // At 21 degrees to the wall from 0.222 m off it: (0.222 - r) / sin 21°.
        let d = Vec2::from_angle(21f32.to_radians());
        let t = wall.disc_hit(Vec2::new(2.8, 1.778), d, r).unwrap();
        let expected = (0.222 - r) / 21f32.to_radians().sin();
        assert!((t - expected).abs() < 1e-4, "{t} vs {expected}");
        // Along it, or away from it: never.
        assert_eq!(wall.disc_hit(Vec2::new(2.0, 1.7), Vec2::X, r), None);
        assert_eq!(wall.disc_hit(Vec2::new(2.0, 1.7), -Vec2::Y, r), None);
        // Past its end, the cap: from (11, 1.9) moving -x the disc meets the end (10, 2) when
        // its centre is r from it.
        let t = wall.disc_hit(Vec2::new(11.0, 1.9), -Vec2::X, r).unwrap();
        let expected = 1.0 - (r * r - 0.01f32).sqrt();
        assert!((t - expected).abs() < 1e-4, "{t} vs {expected}");
        // Already overlapping: 0 towards it, none away from it.
        assert_eq!(wall.disc_hit(Vec2::new(5.0, 1.9), Vec2::Y, r), Some(0.0));
        assert_eq!(wall.disc_hit(Vec2::new(5.0, 1.9), -Vec2::Y, r), None);
    }

    #[test]
    fn closest_points_and_crossings() {
        let s = Segment::new(Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0));
        assert_eq!(s.closest_point(Vec2::new(2.0, 3.0)), Vec2::new(2.0, 0.0));
        assert_eq!(s.closest_point(Vec2::new(-2.0, 1.0)), Vec2::ZERO);
        assert!((s.distance(Vec2::new(5.0, 0.0)) - 1.0).abs() < 1e-6);
        assert!(s.intersects(Vec2::new(1.0, -1.0), Vec2::new(1.0, 1.0)));
        assert!(!s.intersects(Vec2::new(5.0, -1.0), Vec2::new(5.0, 1.0)));
        assert!(!s.intersects(Vec2::new(1.0, 0.5), Vec2::new(3.0, 0.5)));
        assert!(
            s.intersects(Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0)),
            "touching"
        );
        let hit = s
            .ray_hit(Vec2::new(1.0, 2.0), Vec2::new(0.0, -1.0))
            .unwrap();
        assert!((hit - 2.0).abs() < 1e-6);
        assert!(
            s.ray_hit(Vec2::new(1.0, 2.0), Vec2::new(0.0, 1.0))
                .is_none()
        );
        assert!(
            s.ray_hit(Vec2::new(5.0, 2.0), Vec2::new(0.0, -1.0))
                .is_none()
        );
        assert!(s.ray_hit(Vec2::new(1.0, 2.0), Vec2::X).is_none());
    }

    #[test]
    fn the_grid_finds_every_wall_within_reach() {
        let mut segs = circle(Vec2::ZERO, 10.0, 64);
        segs.extend(rectangle(Vec2::new(3.0, 1.0), Vec2::new(3.0, 0.6), 0.7));
        let walls = Walls::new(segs.clone(), 1.0);
        let mut rng = 7u64;
        for _ in 0..2000 {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = ((rng >> 33) as f32 / (1u64 << 31) as f32) * 26.0 - 13.0;
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let y = ((rng >> 33) as f32 / (1u64 << 31) as f32) * 26.0 - 13.0;
            let p = Vec2::new(x, y);
            let near = walls.near(p);
            for (k, s) in segs.iter().enumerate() {
                if s.distance(p) <= 1.0 {
                    assert!(near.contains(&(k as u32)), "segment {k} missed at {p}");
                }
            }
        }
        assert!(walls.near(Vec2::new(100.0, 0.0)).is_empty());
        assert!(walls.crossed(Vec2::ZERO, Vec2::new(20.0, 0.0)));
        assert!(!walls.crossed(Vec2::ZERO, Vec2::new(1.0, 5.0)));
    }
}
