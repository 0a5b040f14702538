//! The cost of crowd steering per frame, the collision-free speed model against the former
//! separation rule, on the same agents (positions on the plaza at its demo density, 0.12 per
//! m², random goals; walls: the plaza's benches for the model, none for the rule, which has no
//! walls). Both single-threaded, so the figures compare like with like (the ECS system splits
//! the model's agents across threads).
//!
//! - `crowd_steer/speed_model/N`: index the agents and compute every wish;
//! - `crowd_steer/speed_model_plaza/N`: the same keeping clear of neighbours closing in beside
//!   (`SpeedModel::keep_clear_gap`, the plaza's and the demo's);
//! - `crowd_steer/separation/N`: the former rule (grid, separation, look-ahead, tempo cut);
//! - `crowd_steer/speed_model_dense/N`: the model at 2 persons/m², the ring's middle density;
//! - `crowd_steer/speed_model_avm/N`, `crowd_steer/speed_model_avm_dense/N`: the same with the
//!   anticipation velocity model's repulsion (`Repulsion::LATERAL`).
//!
//! - `detour/jam_map/N`: the plaza wanderers' way round people standing
//!   (`agewalk::crowd::detour`), a frame's share as the steering does it: count N agents at
//!   0.4 /m² (every other one standing) on the grid and look along the ways to their goals of
//!   the one in 30 whose turn it is;
//! - `detour/way_round`: one way found round a standing cluster (6 m across) on the demo's 50 m
//!   plaza, from 10 m before it to 10 m beyond.
//!
//! Run with `cargo bench --bench crowd`.

#![allow(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::time::Duration;

use agewalk::crowd::detour::JamMap;
use agewalk::crowd::separation::SeparationRule;
use agewalk::crowd::{
    Avoidance, BODY_RADIUS_M, CrowdConfig, Pedestrian, Repulsion, SpeedModel, Walls,
    plaza_obstacles,
};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::Vec2;

fn agents(n: usize, density: f32, seed: u64) -> (Vec<Pedestrian>, Vec<Vec2>) {
    let half = (n as f32 / density).sqrt() / 2.0;
    let mut s = seed;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    let mut peds = Vec::with_capacity(n);
    let mut goals = Vec::with_capacity(n);
    for _ in 0..n {
        let p = Vec2::new(next(), next()) * half;
        let g = Vec2::new(next(), next()) * half;
        peds.push(Pedestrian {
            position: p,
            radius: BODY_RADIUS_M,
            free_speed: 1.3,
            desired: (g - p).normalize_or(Vec2::X),
            velocity: (g - p).normalize_or(Vec2::X) * 1.2,
            facing: (g - p).normalize_or(Vec2::X),
            stop_at: None,
        });
        goals.push(g);
    }
    (peds, goals)
}

fn steering(c: &mut Criterion) {
    let mut group = c.benchmark_group("crowd_steer");
    group.measurement_time(Duration::from_secs(4));
    let model = SpeedModel::default();
    let benches = Walls::new(
        plaza_obstacles(CrowdConfig::default().half_size),
        model.cutoff,
    );
    for n in [1000usize, 10_000] {
        let (peds, goals) = agents(n, 0.12, 7);
        let mut avoidance = Avoidance::default();
        let mut wishes = Vec::new();
        // The model, and the same without the look-ahead for a way past those coming and
        // without yielding to walkers crossing its way (the baselines of their costs).
        let straight = SpeedModel {
            oncoming_horizon_s: 0.0,
            ..model
        };
        let no_crossing = SpeedModel {
            crossing_horizon_s: 0.0,
            ..model
        };
        // The plaza's: keeping clear of neighbours closing in beside.
        let plaza = SpeedModel::plaza();
        for (name, m) in [
            ("speed_model", &model),
            ("speed_model_plaza", &plaza),
            ("speed_model_no_lookahead", &straight),
            ("speed_model_no_crossing", &no_crossing),
        ] {
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    avoidance.wishes(m, &peds, &benches, &mut wishes);
                    wishes.len()
                });
            });
        }
        let positions: Vec<Vec2> = peds.iter().map(|p| p.position).collect();
        let facings: Vec<Vec2> = peds.iter().map(|p| p.desired).collect();
        let mut rule = SeparationRule::default();
        let mut out = Vec::new();
        group.bench_with_input(BenchmarkId::new("separation", n), &n, |b, _| {
            b.iter(|| {
                rule.steer(&positions, &facings, &goals, &mut out);
                out.len()
            });
        });
        let (dense, _) = agents(n, 2.0, 9);
        group.bench_with_input(BenchmarkId::new("speed_model_dense", n), &n, |b, _| {
            b.iter(|| {
                avoidance.wishes(&model, &dense, &Walls::default(), &mut wishes);
                wishes.len()
            });
        });
        group.bench_with_input(
            BenchmarkId::new("speed_model_dense_no_lookahead", n),
            &n,
            |b, _| {
                b.iter(|| {
                    avoidance.wishes(&straight, &dense, &Walls::default(), &mut wishes);
                    wishes.len()
                });
            },
        );
        let avm = SpeedModel {
            repulsion: Repulsion::LATERAL,
            ..model
        };
        group.bench_with_input(BenchmarkId::new("speed_model_avm", n), &n, |b, _| {
            b.iter(|| {
                avoidance.wishes(&avm, &peds, &benches, &mut wishes);
                wishes.len()
            });
        });
        group.bench_with_input(BenchmarkId::new("speed_model_avm_dense", n), &n, |b, _| {
            b.iter(|| {
                avoidance.wishes(&avm, &dense, &Walls::default(), &mut wishes);
                wishes.len()
            });
        });
    }
    group.finish();
}

fn detour(c: &mut Criterion) {
    let mut group = c.benchmark_group("detour");
    group.measurement_time(Duration::from_secs(4));
    let half = CrowdConfig::default().half_size;
    let mut map = JamMap::default();
    // As the steering does it each frame: every agent counted, and the agents whose turn it is
    // (one in 30) look along their way.
    for n in [1000usize, 10_000] {
        let (peds, goals) = agents(n, 0.4, 11);
        let size = (n as f32 / 0.4).sqrt() / 2.0;
        group.bench_with_input(BenchmarkId::new("jam_map", n), &n, |b, _| {
            b.iter(|| {
                map.reset(size);
                for (k, p) in peds.iter().enumerate() {
                    map.add(p.position, if k % 2 == 0 { 0.0 } else { 1.2 });
                }
                peds.iter()
                    .zip(&goals)
                    .step_by(30)
                    .filter(|(p, g)| map.blocks(p.position, **g))
                    .count()
            });
        });
    }
    map.reset(half);
    for y in -6..=6 {
        for x in -6..=6 {
            let p = Vec2::new(x as f32, y as f32) * 0.5;
            if p.length() <= 3.0 {
                map.add(p, 0.0);
            }
        }
    }
    let (from, to) = (Vec2::new(-10.0, 0.2), Vec2::new(10.0, 0.2));
    let aim = map.way_round(from, to);
    assert!(aim.is_some_and(|a| a.y.abs() > 2.0), "{aim:?}");
    group.bench_function("way_round", |b| b.iter(|| map.way_round(from, to)));
    group.finish();
}

criterion_group!(benches, steering, detour);
criterion_main!(benches);
