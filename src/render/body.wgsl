// The crowd's bodies, skinned on the GPU: one storage buffer holds every agent's slot (a header
// of scale and region colours, then a rotation and a translation per joint that take a
// bind-pose vertex to the agent's root space); the entity's `MeshTag` says which slot. The same
// vertex stage serves the main pass and the prepass/shadow passes (`PREPASS_PIPELINE`), so
// shadows and depth follow the pose. Fragments are `StandardMaterial`'s, coloured by the
// per-vertex colour this stage looks up for the vertex's region. The CPU reference of this
// skinning is `agewalk::body::skinning::skin_point`.

#import bevy_pbr::{
    mesh_functions,
    view_transformations::position_world_to_clip,
}
#ifdef PREPASS_PIPELINE
#import bevy_pbr::prepass_io::VertexOutput
#else
#import bevy_pbr::forward_io::VertexOutput
#endif

struct BodyLayout {
    // vec4s per agent slot
    stride: u32,
    // vec4s before the joints in a slot
    header: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<storage, read> agents: array<vec4<f32>>;
@group(#{MATERIAL_BIND_GROUP}) @binding(101) var<uniform> body_layout: BodyLayout;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(10) joints: vec4<u32>,
    @location(11) weights: vec4<f32>,
    @location(12) region: u32,
};

fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

@vertex
fn vertex(vertex: Vertex) -> VertexOutput {
    var out: VertexOutput;
    let tag = mesh_functions::get_tag(vertex.instance_index);
    let base = tag * body_layout.stride;
    let scale = agents[base].x;
    let joints_at = base + body_layout.header;

    var position = vec3<f32>(0.0);
    var normal = vec3<f32>(0.0);
    for (var i = 0u; i < 4u; i++) {
        let w = vertex.weights[i];
        if (w > 0.0) {
            let at = joints_at + 2u * vertex.joints[i];
            let r = agents[at];
            let t = agents[at + 1u].xyz;
            position += w * (t + scale * quat_rotate(r, vertex.position));
            normal += w * quat_rotate(r, vertex.normal);
        }
    }

    let world_from_local = mesh_functions::get_world_from_local(vertex.instance_index);
    out.world_position = world_from_local * vec4<f32>(position, 1.0);
    out.position = position_world_to_clip(out.world_position.xyz);
    // The root turns about +Y and has no scale: its 3×3 turns normals too.
    let world_normal = normalize((world_from_local * vec4<f32>(normal, 0.0)).xyz);

#ifdef PREPASS_PIPELINE
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    out.unclipped_depth = out.position.z;
    out.position.z = min(out.position.z, 1.0);
#endif
#ifdef NORMAL_PREPASS_OR_DEFERRED_PREPASS
    out.world_normal = world_normal;
#endif
#ifdef MOTION_VECTOR_PREPASS
    // No previous pose is kept: motion vectors see the body as rigid this frame.
    out.previous_world_position = mesh_functions::get_previous_world_from_local(vertex.instance_index)
        * vec4<f32>(position, 1.0);
#endif
#else
    out.world_normal = world_normal;
#endif

#ifdef VERTEX_COLORS
    out.color = agents[base + 1u + min(vertex.region, 4u)];
#endif
#ifdef VERTEX_OUTPUT_INSTANCE_INDEX
    out.instance_index = vertex.instance_index;
#endif
#ifdef VISIBILITY_RANGE_DITHER
    out.visibility_range_dither = mesh_functions::get_visibility_range_dither_level(
        vertex.instance_index, world_from_local[3]);
#endif
    return out;
}
