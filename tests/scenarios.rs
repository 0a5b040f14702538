//! The standard pedestrian scenarios, each walked headless and held to its criterion, measured
//! from the output (trajectories and world joints), never from the lock's or the model's own
//! state; and the recording read back.

mod common;

use agewalk::crowd::record;
use agewalk::crowd::run::{self, Outcome, Report, RunOptions};
use agewalk::crowd::scenario::{self, ScenarioKind, ScenarioOptions};
use agewalk::motion::{ModelPose, bvh, forward_kinematics};

fn walk(kind: ScenarioKind, options: ScenarioOptions, keep: usize) -> (Outcome, Report) {
    let scene = scenario::build(kind, &options).unwrap();
    let out = run::run(
        &scene,
        common::shipped().clone(),
        &RunOptions {
            keep_joints: keep,
            ..RunOptions::default()
        },
    );
    let report = run::evaluate(&scene, &out);
    println!("{kind}:\n{report}");
    (out, report)
}

fn figure(report: &Report, name: &str) -> f32 {
    let v = report
        .get(name)
        .unwrap_or_else(|| panic!("no figure {name}"));
    v.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn rimea1_one_agent_walks_the_corridor_in_the_time_its_free_speed_says() {
    let (out, report) = walk(ScenarioKind::Rimea1, ScenarioOptions::default(), 0);
    assert!(report.passed(), "{report}");
    // Independently of the report: the time between x = 0 and x = 40 from the raw track.
    let t = &out.tracks[0];
    let enter = t.iter().position(|p| p.x >= 0.0).unwrap();
    let leave = t.iter().position(|p| p.x >= 40.0).unwrap();
    let took = (leave - enter) as f32 / out.fps;
    let expected = 40.0 / out.free_speeds[0];
    assert!((took / expected - 1.0).abs() < 0.05, "{took} vs {expected}");
    // RiMEA's own band for a 1.33 m/s walker is 26–34 s; a 25-year-old is near that speed.
    assert!((24.0..36.0).contains(&took), "{took}");
}

#[test]
fn ring_speed_falls_with_density_and_follows_weidmann() {
    // The fundamental diagram holds within 15 % of Weidmann from 0.5 to 3 persons/m², feet
    // planted and no wall crossed (seeds 1-3 in these 40 s runs: 3 /m² 0.233 / 0.238 / 0.233
    // against 0.247, 4-6 % under, since the opening is anticipated over 1 s, 2026-12-25;
    // 0.228 / 0.223 / 0.230 with it over 0.5 s and the margin along ways besides the model's;
    // 0.267 / 0.268 / 0.260 without the margin; 0.251 / 0.271 / 0.256 before the day;
    // 0.265 / 0.224 / 0.236 on 2026-12-22):
    // docs/CROWD.md. (Until 2026-12-22, 3 /m² was
    // 24-44 % under the curve: agents stopped below 0.2 m/s and started again only above 0.3.)
    let mut ratios = Vec::new();
    for density in [0.5, 1.0, 2.0, 3.0] {
        let (_, report) = walk(
            ScenarioKind::Ring,
            ScenarioOptions {
                density: Some(density),
                seconds: Some(40.0),
                ..ScenarioOptions::default()
            },
            0,
        );
        assert!(report.passed(), "density {density}:\n{report}");
        ratios.push(figure(&report, "speed ratio"));
    }
    assert!(ratios.windows(2).all(|w| w[1] < w[0]), "{ratios:?}");
}

#[test]
fn the_jammed_ring_drags_no_landing_foot_in_its_first_seconds() {
    // At 4 /m² agents spawned in mid-stride slow at once to about 0.24 m/s and turn as they
    // jam. Turned in the last part of a slow swing (about a planted foot 27 cm away, at
    // 2 rad/s), a landing foot already within a centimetre of the floor was dragged up to
    // 14 mm a frame: 6.7 mm/frame by the plant check at seed 1, 1.3 s in. A walker no longer
    // turns while the other foot comes down. Measured from the world joints.
    let (_, report) = walk(
        ScenarioKind::Ring,
        ScenarioOptions {
            density: Some(4.0),
            seconds: Some(2.5),
            ..ScenarioOptions::default()
        },
        0,
    );
    let slide = figure(&report, "worst planted-foot slide");
    assert!(slide <= 0.5, "{slide} mm a frame");
}

#[test]
fn rimea6_nobody_crosses_a_wall_round_the_corner() {
    // The whole criterion (everybody round, nobody through a wall, feet planted), and the
    // walls again from the raw tracks: no step of a centre crosses one. (The report counted
    // an agent crowded to x < 10 beyond the leg's end as not round: 19 of 20 until
    // 2026-12-22; every agent was past y = 10.)
    let (out, report) = walk(ScenarioKind::Rimea6, ScenarioOptions::default(), 0);
    assert!(report.passed(), "{report}");
    let walls = run::wall_contacts(&out);
    assert_eq!(walls.crossings, 0);
    assert!(walls.closest_m > 0.05, "{walls:?}");
    // The bodies keep out of the walls but for a little (reported, see docs/CROWD.md).
    assert!(walls.into_wall_share < 0.01, "{walls:?}");
    let round = out
        .tracks
        .iter()
        .filter(|t| t.last().unwrap().y > 10.0)
        .count();
    assert_eq!(round, 20, "{round} of 20 round the corner");
    // Beyond the leg's end each walks on to a goal of its own: bodies overlap in 2.2 % of
    // agent-frames at seed 1 (8.8 % when all 20 had one goal point and stood pressed round it).
    let overlap = run::overlaps(&out).share;
    assert!(overlap < 0.05, "{:.2} % overlapping", overlap * 100.0);
    // Each stands where it was going (measured from its last tracked point): 0.06 m from its
    // goal at the median at seed 1 (0.07 m over seeds 1-40) since the model slows a walker to a stop at the end of
    // its route and counts it there within 0.2 m (2026-12-25; before, it counted as there
    // within 0.8 m and stopped at full speed, coasting on, and those arriving later stood
    // jammed behind others standing at the nearer goals).
    let ends = run::goal_ends(
        &scenario::build(ScenarioKind::Rimea6, &ScenarioOptions::default()).unwrap(),
        &out,
    )
    .unwrap();
    // A few stand stuck on the way behind others standing at theirs (the model has no way
    // round people standing in the way; seeds 1-40: 8 of 800 agents more than 0.5 m from
    // their goal at the end, on 7 seeds; none at seed 1).
    assert_eq!(ends.agents, 20);
    assert!(ends.median_m < 0.15 && ends.over_half_m <= 2, "{ends:?}");
}

/// Two groups of 20 through a 2 m corridor from opposite ends: everybody through, nobody
/// into a wall, feet planted (the scenario's whole criterion), counted from the tracks. Until
/// agents looked ahead for a way past those coming towards them
/// (`SpeedModel::oncoming_horizon_s`) the two fronts met head-on and stood: 0 of 40 through.
#[test]
fn counterflow_both_groups_get_through_the_corridor_in_lanes() {
    let (out, report) = walk(ScenarioKind::Counterflow, ScenarioOptions::default(), 0);
    let through = out
        .tracks
        .iter()
        .zip(&out.groups)
        .filter(|(t, g)| {
            let x = t.last().unwrap().x;
            if **g == 0 { x > 10.0 } else { x < 0.0 }
        })
        .count();
    assert_eq!(through, 40, "{through} of 40 through");
    assert_eq!(run::wall_contacts(&out).crossings, 0);
    // Lanes: in the corridor's middle, each group keeps to its own right half (the right of
    // +x is +z, ground y), most of the time.
    let (mut own, mut all) = (0usize, 0usize);
    for (t, g) in out.tracks.iter().zip(&out.groups) {
        for p in t.iter().filter(|p| (3.0..7.0).contains(&p.x)) {
            all += 1;
            own += usize::from(if *g == 0 { p.y > 0.0 } else { p.y < 0.0 });
        }
    }
    let share = own as f32 / all.max(1) as f32;
    println!(
        "in their own lane: {:.1} % of {all} agent-frames",
        share * 100.0
    );
    assert!(share > 0.8, "{:.1} % in their own lane", share * 100.0);
    // Bodies overlap in few agent-frames: 4.9 % at seed 1 since the arrived agents' goals are
    // spread over the far rooms (`GOAL_GAP_M`); 9.6 % when they were 20 points on a 5 m line,
    // where most of the overlapping agent-frames stood pressed round them.
    let overlap = run::overlaps(&out).share;
    assert!(overlap < 0.07, "{:.2} % overlapping", overlap * 100.0);
    // Each stands at its goal in the far room, not past it against the room's wall: from the
    // tracks, 0.08 m from it at the median at seed 1 (0.42 m over seeds 1-40 when a walker
    // stopped only once there, at full speed, and coasted on; some circled their goal for
    // good, unable to turn tightly enough at speed).
    let scene = scenario::build(ScenarioKind::Counterflow, &ScenarioOptions::default()).unwrap();
    let ends = run::goal_ends(&scene, &out).unwrap();
    // (Seeds 1-40: 16 of 1,600 more than 0.5 m from their goal at the end, stuck on the way
    // behind people standing, on 8 seeds; 1 at seed 1.)
    assert_eq!(ends.agents, 40);
    assert!(ends.median_m < 0.15 && ends.over_half_m <= 2, "{ends:?}");
    assert_eq!(run::wall_contacts(&out).into_wall_share, 0.0);
    // No ground point pops (second difference of a track over three frames, from the tracks):
    // 9.9 mm at seed 1 since a stop turning into a turn on the spot late in a swing shrinks the
    // landing step no faster than the swing lands it and a stop's steps never lengthen; 17.7
    // mm before that (a start's stride growth already capped per swing, a gait state's cadence
    // changing at a limited rate); 30.0 mm before those (a start's stride taken up in the last
    // frames of a swing).
    let worst_jolt = run::jolts(&out).worst_m;
    assert!(
        worst_jolt < 0.014,
        "a ground point jolted {:.1} mm a frame per frame",
        worst_jolt * 1e3
    );
    assert!(report.passed(), "{report}");
}

/// 50 agents through a 1 m door: everybody through in 60 s (the scenario's criterion, at the
/// default seed), no centre over a wall, feet planted, from the tracks. Seeds 6, 29 and 34 each
/// had one centre cross a wall's line beside a door post until 2026-12-24 (a turn, on the spot
/// or while slowing, swung a body pressed against the post over it: `crowd::wall_turn`); 29 and
/// 34 also jammed once the turn took the long way round (18 and 47 of 50 through), until one
/// pressed against another side by side no longer counted as ahead of it
/// (`SpeedModel::overlap_ahead`). On those seeds the test asks for no crossing and no jam:
/// everybody through in the scenario's 60 s, as on seed 1. The 60 s criterion is a rate: these
/// runs are chaotic (a change of rounding anywhere moves every agent), and until the gap to one
/// moving off was anticipated (2026-12-25) the door passed
/// 0.9 persons a second, the last through at 53-63 s, and 175-189 of seeds 1-200 held it (the
/// test gave these seeds 75 s); 1.13 /s with it, the last through after 51.6 s at most; 1.03 /s
/// once the ways besides the model's kept a margin (`SpeedModel::alternative_margin`), the last
/// through after 55.9 s at most; now, the opening anticipated over 1 s
/// (`SpeedModel::opening_anticipation_s`), 1.17 /s, seeds 6, 29, 34 through after 43.9, 41.1,
/// 45.1 s, the slowest of seeds 1-200 (163) after 58.9 s, and all 200 hold it; since a body
/// pressed into another takes no way that presses on into it (2026-12-25, seventh session),
/// 1.14 /s, seeds 6, 29, 34 through after 46.7, 44.0, 42.6 s, the two of lowest flow of seeds
/// 1-200 (126, 196) after 49.4 and 56.2 s, and all 200 hold it (docs/CROWD.md, "The door's
/// flow", "Overlaps").
#[test]
fn bottleneck_everybody_goes_through_the_door_and_no_body_crosses_a_post() {
    let (out, report) = walk(ScenarioKind::Bottleneck, ScenarioOptions::default(), 0);
    assert_eq!(through_door(&out), 50, "seed 1");
    assert!(report.passed(), "seed 1: {report}");
    for seed in [6, 29, 34] {
        let options = ScenarioOptions {
            seed,
            ..ScenarioOptions::default()
        };
        let (out, report) = walk(ScenarioKind::Bottleneck, options, 0);
        let through = through_door(&out);
        assert_eq!(through, 50, "seed {seed}: {through} of 50 through in 60 s");
        let walls = run::wall_contacts(&out);
        assert_eq!(walls.crossings, 0, "seed {seed}: {walls:?}");
        assert!(report.passed(), "seed {seed}: {report}");
    }
}

/// How many agents ended past the door's line (x > 0).
fn through_door(out: &Outcome) -> usize {
    out.tracks
        .iter()
        .filter(|t| t.last().unwrap().x > 0.0)
        .count()
}

#[test]
fn rimea7_each_age_walks_at_its_free_speed_in_the_norms_ratios() {
    let (_, report) = walk(ScenarioKind::Rimea7, ScenarioOptions::default(), 0);
    assert!(report.passed(), "{report}");
    // Walking free (lanes 1 m apart), every agent's speed is its own free speed well inside the
    // criterion's 5 %: 0.3-0.4 % on seeds 1-7 (at 0.6 m apart, where neighbours slowed each
    // other, up to 5.4 %).
    let worst = figure(&report, "worst speed error vs free speed");
    assert!(worst < 1.5, "worst speed error {worst} %");
}

#[test]
fn the_recording_reads_back_as_the_agents_world_joints() {
    let (out, _) = walk(
        ScenarioKind::Counterflow,
        ScenarioOptions {
            agents: Some(4),
            seconds: Some(6.0),
            ..ScenarioOptions::default()
        },
        2,
    );
    let dir = std::env::temp_dir().join(format!("agewalk-record-{}", std::process::id()));
    let files = record::write(&dir, &out).unwrap();
    assert_eq!(files.len(), 4, "{files:?}");
    // Who walked: one line per agent, its group, age, free speed and radius.
    let text = std::fs::read_to_string(dir.join("agents.txt")).unwrap();
    let who = common::numeric_rows(&text);
    assert_eq!(who.len(), out.ids.len());
    for (k, row) in who.iter().enumerate() {
        assert_eq!(row[0], out.ids[k] as f32);
        assert_eq!(row[1], f32::from(out.groups[k]));
        assert!((row[2] - out.ages[k]).abs() < 0.01, "{row:?}");
        assert!(
            (row[3] - out.free_speeds[k]).abs() < 1e-3 && row[3] > 0.3,
            "{row:?}"
        );
        assert!((row[4] - out.radii[k]).abs() < 1e-3, "{row:?}");
    }
    // Trajectories: PedPy's header and one line per agent and frame, equal to the tracks.
    let text = std::fs::read_to_string(dir.join("trajectories.txt")).unwrap();
    assert_eq!(text.lines().next().unwrap(), "# framerate: 60.00");
    let rows = common::numeric_rows(&text);
    assert_eq!(rows.len(), out.ids.len() * out.frames());
    for row in &rows {
        let k = out.ids.iter().position(|&i| i as f32 == row[0]).unwrap();
        let p = out.tracks[k][row[1] as usize];
        assert!(
            (p.x - row[2]).abs() < 1e-3 && (p.y - row[3]).abs() < 1e-3,
            "{row:?}"
        );
        assert!((p.z - row[4]).abs() < 1e-3);
    }
    // The BVH, parsed by our own reader and put through forward kinematics, gives the world
    // joints the ECS produced.
    for (id, _, poses) in &out.joints {
        let clip = bvh::read_file(dir.join(format!("agent_{id}.bvh"))).unwrap();
        assert_eq!(clip.frame_count(), poses.len());
        let mut fk = ModelPose::default();
        let mut worst_pos: f32 = 0.0;
        let mut worst_rot: f32 = 0.0;
        for (f, want) in poses.iter().enumerate() {
            forward_kinematics(clip.skeleton(), &clip.pose(f), &mut fk);
            for j in 0..want.positions.len() {
                worst_pos = worst_pos.max(fk.positions[j].distance(want.positions[j]));
                worst_rot = worst_rot.max(agewalk::motion::rotation_angle(
                    fk.rotations[j],
                    want.rotations[j],
                ));
            }
        }
        assert!(worst_pos < 1e-3, "agent {id}: joints off by {worst_pos} m");
        assert!(
            worst_rot < 1e-3,
            "agent {id}: rotations off by {worst_rot} rad"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_crowded_plaza_on_the_speed_model_does_not_jam() {
    // 500 wanderers at 0.4 /m² with random goals crossing every way, a dense centre (about
    // 1.9 /m² within 5 m of it). Walking into those standing in the way, they jam for good:
    // 57 held in place for the last 10 s of the first minute (seed 1; the same in a test build,
    // a release build and with 1, 2 or 3 threads; on the 50 m plaza at 1,000 agents, 352
    // standing after 120 s); routing round them, 2 (3 since the lock's legs are solved once a
    // frame, a change of rounding that moves every agent in these chaotic runs, and since turns
    // beside walls are judged the way the walk keeps).
    let options = ScenarioOptions {
        agents: Some(500),
        density: Some(0.4),
        seconds: Some(60.0),
        ..ScenarioOptions::default()
    };
    let (out, report) = walk(ScenarioKind::Plaza, options, 0);
    assert!(report.passed(), "{report}");
    let held = run::held_at_end(&out, 10.0, 0.5);
    assert!(
        held <= 10,
        "{held} of 500 held in place for 10 s:\n{report}"
    );
    // The plaza is as dense as asked: its walking area is 500 / 0.4 m².
    let extent = out
        .tracks
        .iter()
        .flat_map(|t| t.iter())
        .fold(0.0f32, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    assert!((14.5..18.0).contains(&extent), "{extent} m");
}
