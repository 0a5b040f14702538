//! The headless crowd: spawning from an age mix, steering to goals around each other, re-ageing in
//! place, changing the count.

mod common;

use agewalk::crowd::{AgeMix, CrowdAgent, CrowdConfig, CrowdPlugin};
use bevy::prelude::*;
use common::shipped;

fn app(config: CrowdConfig) -> App {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), 1.0 / 60.0);
    app.add_plugins(CrowdPlugin).insert_resource(config);
    app
}

/// 80 agents on a 20 m plaza (0.2 /m²).
fn eighty_on_a_small_plaza() -> App {
    app(CrowdConfig {
        agents: 80,
        half_size: 10.0,
        ..Default::default()
    })
}

fn agents(app: &mut App) -> Vec<(Entity, CrowdAgent, Vec3)> {
    let mut q = app.world_mut().query::<(Entity, &CrowdAgent, &Transform)>();
    let mut v: Vec<_> = q
        .iter(app.world())
        .map(|(e, a, t)| (e, a.clone(), t.translation))
        .collect();
    v.sort_by_key(|(_, a, _)| a.index);
    v
}

#[test]
fn the_mix_sets_the_ages() {
    for (mix, lo, hi) in [
        (AgeMix::YOUNG_CITY, 20.0, 45.0),
        (AgeMix::RETIREMENT_VILLAGE, 65.0, 90.0),
    ] {
        let mut app = app(CrowdConfig {
            agents: 200,
            mix,
            ..Default::default()
        });
        app.update();
        app.update();
        let a = agents(&mut app);
        assert_eq!(a.len(), 200);
        let mean = a.iter().map(|(_, x, _)| x.age).sum::<f32>() / a.len() as f32;
        assert!((lo..hi).contains(&mean), "mean age {mean} for {mix:?}");
    }
}

#[test]
fn agents_walk_to_goals_around_each_other_with_feet_planted() {
    let mut app = eighty_on_a_small_plaza();
    let mut close = 0usize;
    let mut pairs = 0usize;
    let mut goals_changed = 0usize;
    let mut last_goals: Option<Vec<Vec2>> = None;
    let mut feet = agewalk::ecs::feet::CrowdPlantCheck::default();
    for f in 0..1200 {
        app.update();
        feet.observe(app.world_mut());
        if f < 60 {
            continue;
        }
        let a = agents(&mut app);
        for (_, x, p) in &a {
            assert!(
                p.x.abs() < 10.0 + 2.0 && p.z.abs() < 10.0 + 2.0,
                "agent {} left the plaza: {p}",
                x.index
            );
        }
        for i in 0..a.len() {
            for j in i + 1..a.len() {
                let d = Vec2::new(a[i].2.x - a[j].2.x, a[i].2.z - a[j].2.z).length();
                pairs += 1;
                close += usize::from(d < 0.4);
            }
        }
        let goals: Vec<Vec2> = a.iter().map(|(_, x, _)| x.goal).collect();
        if let Some(l) = &last_goals {
            goals_changed += l.iter().zip(&goals).filter(|(x, y)| x != y).count();
        }
        last_goals = Some(goals);
    }
    let report = feet.finish();
    let worst = report.worst_slide_m;
    let share = close as f32 / pairs as f32;
    println!(
        "pairs closer than 0.4 m: {:.4} %, goals reached: {goals_changed}, worst planted drift {:.3} mm",
        100.0 * share,
        worst * 1000.0
    );
    assert!(
        goals_changed >= 40,
        "agents reach their goals: {goals_changed} new goals in 20 s"
    );
    assert!(
        share < 0.0005,
        "agents avoid each other: {:.3} % of pairs closer than 0.4 m",
        100.0 * share
    );
    assert!(report.plants > 80 * 4 * 10, "{report:?}");
    assert!(
        worst <= 0.0005,
        "steering keeps planted feet fixed: {:.3} mm in a frame",
        worst * 1000.0
    );
}

#[test]
fn switching_the_steering_at_run_time_hands_every_agent_to_the_new_one() {
    use agewalk::crowd::{CrowdDynamics, Steering};
    use agewalk::ecs::WalkSteering;
    let mut app = eighty_on_a_small_plaza();
    assert_eq!(
        app.world().resource::<CrowdDynamics>().steering,
        Steering::SpeedModel,
        "the plaza steers by the speed model by default"
    );
    let factors = |app: &mut App| -> Vec<f32> {
        let world = app.world_mut();
        let mut q = world.query::<&WalkSteering>();
        q.iter(world).map(|s| s.speed_factor).collect()
    };
    for _ in 0..300 {
        app.update();
    }
    let slowed = factors(&mut app).iter().filter(|&&f| f < 0.999).count();
    assert!(slowed > 0, "the speed model slows some agents");
    app.world_mut().resource_mut::<CrowdDynamics>().steering = Steering::Separation;
    app.update();
    let after = factors(&mut app);
    assert!(
        after.iter().all(|&f| f == 1.0),
        "the separation rule does not slow by the speed factor; {} of {} kept the model's",
        after.iter().filter(|&&f| f != 1.0).count(),
        after.len()
    );
    // And back: the model slows them again.
    app.world_mut().resource_mut::<CrowdDynamics>().steering = Steering::SpeedModel;
    for _ in 0..120 {
        app.update();
    }
    let slowed = factors(&mut app).iter().filter(|&&f| f < 0.999).count();
    assert!(slowed > 0, "the speed model slows some agents again");
}

#[test]
fn re_ageing_keeps_the_agents_and_changing_the_count_adds_or_removes() {
    let mut app = app(CrowdConfig {
        agents: 50,
        ..Default::default()
    });
    for _ in 0..60 {
        app.update();
    }
    let before = agents(&mut app);
    app.world_mut().resource_mut::<CrowdConfig>().mix = AgeMix::RETIREMENT_VILLAGE;
    let mut trail: Vec<Vec<Vec3>> = Vec::new();
    for _ in 0..90 {
        app.update();
        trail.push(agents(&mut app).iter().map(|(_, _, p)| *p).collect());
    }
    let after = agents(&mut app);
    assert_eq!(
        before.iter().map(|(e, ..)| *e).collect::<Vec<_>>(),
        after.iter().map(|(e, ..)| *e).collect::<Vec<_>>(),
        "no respawn"
    );
    let mean = |v: &[(Entity, CrowdAgent, Vec3)]| {
        v.iter().map(|(_, a, _)| a.age).sum::<f32>() / v.len() as f32
    };
    assert!(
        mean(&after) > mean(&before) + 10.0,
        "{} -> {}",
        mean(&before),
        mean(&after)
    );
    for k in 0..after.len() {
        let worst = trail
            .windows(3)
            .map(|w| ((w[2][k] - w[1][k]) - (w[1][k] - w[0][k])).length())
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 0.02,
            "agent {k} jumped {:.1} mm while re-ageing",
            worst * 1000.0
        );
    }
    app.world_mut().resource_mut::<CrowdConfig>().agents = 20;
    app.update();
    app.update();
    assert_eq!(agents(&mut app).len(), 20);
    app.world_mut().resource_mut::<CrowdConfig>().agents = 70;
    app.update();
    app.update();
    assert_eq!(agents(&mut app).len(), 70);
}

#[test]
fn same_seed_same_crowd() {
    let run = |seed| {
        let mut app = app(CrowdConfig {
            agents: 40,
            seed,
            ..Default::default()
        });
        for _ in 0..300 {
            app.update();
        }
        agents(&mut app)
            .iter()
            .map(|(_, _, p)| p.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert!(run(5) == run(5));
    assert!(run(5) != run(6));
}

#[test]
fn an_own_posture_mix_sets_the_older_agents_postures() {
    use agewalk::age::PostureType;
    use agewalk::ecs::Walker;
    let only_bent = Some([0.0, 0.0, 0.0, 0.0, 1.0]);
    let mut app = app(CrowdConfig {
        agents: 80,
        mix: AgeMix::RETIREMENT_VILLAGE,
        posture_mix: only_bent,
        ..Default::default()
    });
    for _ in 0..3 {
        app.update();
    }
    let mut q = app.world_mut().query::<(&CrowdAgent, &Walker)>();
    let mut older = 0;
    for (a, w) in q.iter(app.world()) {
        if a.age >= 60.0 {
            older += 1;
            assert_eq!(
                w.current().posture,
                Some(PostureType::HandOnKnee),
                "age {}",
                a.age
            );
        } else {
            assert_ne!(
                w.current().posture,
                Some(PostureType::HandOnKnee),
                "age {}",
                a.age
            );
        }
    }
    assert!(older > 40, "{older} agents over 60");
}

#[test]
fn the_demo_recording_names_each_agents_age_and_free_speed() {
    // The demo's recording (the crowd app with `RecordPlugin`) writes who walked each track:
    // ages and free speeds as the crowd's agents and walks have them, not placeholders.
    let mut app = app(CrowdConfig {
        agents: 12,
        half_size: 8.0,
        ..Default::default()
    });
    let dir = std::env::temp_dir().join(format!("agewalk-demo-record-{}", std::process::id()));
    app.add_plugins(agewalk::crowd::record::RecordPlugin {
        dir: dir.clone(),
        keep: 1,
        fps: 60.0,
    });
    for _ in 0..30 {
        app.update();
    }
    let files = app
        .world()
        .resource::<agewalk::crowd::record::Recording>()
        .write()
        .unwrap();
    assert!(files.iter().any(|f| f.ends_with("agents.txt")), "{files:?}");
    let text = std::fs::read_to_string(dir.join("agents.txt")).unwrap();
    let rows = common::numeric_rows(&text);
    let mut q = app
        .world_mut()
        .query::<(&CrowdAgent, &agewalk::ecs::Walker)>();
    let walkers: Vec<(u32, f32, f32)> = q
        .iter(app.world())
        .map(|(a, w)| (a.index, a.age, w.free_speed()))
        .collect();
    assert_eq!(rows.len(), walkers.len());
    for (id, age, free) in walkers {
        let row = rows.iter().find(|r| r[0] == id as f32).unwrap();
        assert!(
            (row[2] - age).abs() < 0.01,
            "agent {id}: age {} vs {age}",
            row[2]
        );
        assert!(
            free > 0.3 && (row[3] - free).abs() < 1e-3,
            "agent {id}: {row:?} vs {free}"
        );
        assert!(
            row[4] > 0.1 && row[4] < 0.3,
            "agent {id}: radius {}",
            row[4]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
