//! Bevy's own animation of the shipped walk, for the baselines of `vs_bevy_animation` and
//! `frame`: the base cycle as an `AnimationClip` (a rotation curve per joint and the root's
//! translation, evenly sampled at the capture's 120 Hz) and one skeleton of joint entities per
//! agent (`ChildOf` hierarchy) played by its own `AnimationPlayer`.

use agewalk::ecs::BaseClip;
use bevy::animation::{AnimatedBy, AnimationTargetId, animated_field};
use bevy::prelude::*;

/// The clip and graph made once, the data to spawn rigs from.
pub struct BevyWalk {
    graph: Handle<AnimationGraph>,
    node: AnimationNodeIndex,
    ids: Vec<AnimationTargetId>,
    names: Vec<Name>,
    duration: f32,
}

impl BevyWalk {
    /// The base cycle of `clip` as an animation graph in `world`'s assets.
    pub fn new(world: &mut World, clip: &BaseClip) -> BevyWalk {
        let cycle = clip.cycle();
        let skel = cycle.skeleton();
        // Target ids hash each joint's root-to-joint path of names.
        let paths: Vec<Vec<Name>> = (0..skel.len())
            .map(|j| {
                let mut path = vec![Name::new(skel.joint(j).name.clone())];
                let mut p = skel.parent(j);
                while let Some(q) = p {
                    path.push(Name::new(skel.joint(q).name.clone()));
                    p = skel.parent(q);
                }
                path.reverse();
                path
            })
            .collect();
        let ids: Vec<AnimationTargetId> = paths
            .iter()
            .map(|p| AnimationTargetId::from_names(p.iter()))
            .collect();
        let frames = cycle.frame_count();
        let duration = cycle.duration();
        let domain = Interval::new(0.0, duration).unwrap();
        let mut anim = AnimationClip::default();
        // The loop closes on frame 0.
        let root_t: Vec<Vec3> = (0..=frames)
            .map(|f| cycle.translations(f % frames)[0])
            .collect();
        anim.add_curve_to_target(
            ids[0],
            AnimatableCurve::new(
                animated_field!(Transform::translation),
                SampleAutoCurve::new(domain, root_t).unwrap(),
            ),
        );
        for (j, id) in ids.iter().enumerate() {
            let rot: Vec<Quat> = (0..=frames)
                .map(|f| cycle.rotations(f % frames)[j])
                .collect();
            anim.add_curve_to_target(
                *id,
                AnimatableCurve::new(
                    animated_field!(Transform::rotation),
                    SampleAutoCurve::new(domain, rot).unwrap(),
                ),
            );
        }
        let anim = world.resource_mut::<Assets<AnimationClip>>().add(anim);
        let (graph, node) = AnimationGraph::from_clip(anim);
        let graph = world.resource_mut::<Assets<AnimationGraph>>().add(graph);
        BevyWalk {
            graph,
            node,
            ids,
            names: paths
                .into_iter()
                .map(|p| p.last().unwrap().clone())
                .collect(),
            duration,
        }
    }

    /// Spawns agent `i`'s rig at `pos`: a root with its player (seeked to a phase of its own)
    /// and one entity per joint, in skeleton order.
    pub fn spawn(&self, world: &mut World, clip: &BaseClip, i: usize, pos: Vec3) -> Vec<Entity> {
        let skel = clip.cycle().skeleton();
        let mut player = AnimationPlayer::default();
        player
            .play(self.node)
            .repeat()
            .seek_to((i as f32 * 0.618).fract() * self.duration);
        let root = world
            .spawn((
                player,
                AnimationGraphHandle(self.graph.clone()),
                Transform::from_translation(pos),
            ))
            .id();
        let mut entities: Vec<Entity> = Vec::with_capacity(skel.len());
        for (j, id) in self.ids.iter().enumerate() {
            let parent = skel.parent(j).map_or(root, |p| entities[p]);
            let e = world
                .spawn((
                    Transform::from_translation(skel.joint(j).offset),
                    *id,
                    AnimatedBy(root),
                    ChildOf(parent),
                    self.names[j].clone(),
                ))
                .id();
            entities.push(e);
        }
        entities
    }

    /// Panics unless every one of the `n` rigs moves its left knee between two updates.
    pub fn check_players_play(app: &mut App, clip: &BaseClip, n: usize) {
        let cycle = clip.cycle();
        let knee = cycle.joints().left.knee;
        let name = Name::new(cycle.skeleton().joint(knee).name.clone());
        let mut q = app.world_mut().query::<(&Name, &Transform)>();
        let mut rot = |app: &mut App| -> Vec<Quat> {
            q.iter(app.world())
                .filter(|(nm, _)| **nm == name)
                .map(|(_, t)| t.rotation)
                .collect()
        };
        let before = rot(app);
        app.update();
        let after = rot(app);
        assert_eq!(before.len(), n);
        let moved = before.iter().zip(&after).filter(|(a, b)| a != b).count();
        assert!(moved == n, "only {moved} of {n} players animate their knee");
    }
}
