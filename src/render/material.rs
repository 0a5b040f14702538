//! The body material: Bevy's [`StandardMaterial`] (lights, shadows, tonemapping unchanged)
//! extended with a vertex stage that skins every agent's body from one storage buffer of all
//! agents' joints (`body.wgsl`), in the main pass and in the prepass and shadow passes alike.

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{
    Indices, MeshVertexAttribute, MeshVertexBufferLayoutRef, PrimitiveTopology,
    VertexAttributeValues,
};
use bevy::pbr::{
    ExtendedMaterial, MaterialExtension, MaterialExtensionKey, MaterialExtensionPipeline,
};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, RenderPipelineDescriptor, ShaderType, SpecializedMeshPipelineError, VertexFormat,
};
use bevy::render::storage::ShaderBuffer;
use bevy::shader::ShaderRef;

use crate::body::BodyMesh;

/// The body's joint indices (four per vertex), our own attribute so Bevy's skinning stays off.
pub const ATTRIBUTE_BODY_JOINTS: MeshVertexAttribute =
    MeshVertexAttribute::new("AgewalkBodyJoints", 988_540_917_001, VertexFormat::Uint16x4);
/// The body's skin weights (four per vertex, summing to 1).
pub const ATTRIBUTE_BODY_WEIGHTS: MeshVertexAttribute = MeshVertexAttribute::new(
    "AgewalkBodyWeights",
    988_540_917_002,
    VertexFormat::Float32x4,
);
/// The body region of a vertex ([`crate::body::Region`] as an index).
pub const ATTRIBUTE_BODY_REGION: MeshVertexAttribute =
    MeshVertexAttribute::new("AgewalkBodyRegion", 988_540_917_003, VertexFormat::Uint32);

/// Where the shader is embedded.
pub(crate) const SHADER_PATH: &str = "embedded://agewalk/render/body.wgsl";

/// The layout of the agents' buffer, as the shader reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ShaderType, Reflect)]
pub struct BodyLayout {
    /// `vec4`s per agent slot.
    pub stride: u32,
    /// `vec4`s before the joints in a slot.
    pub header: u32,
    /// Padding.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
}

/// The extension: the agents' buffer and its layout.
#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct BodyExtension {
    /// Every agent's slot (see [`crate::body::skinning`]).
    #[storage(100, read_only)]
    pub agents: Handle<ShaderBuffer>,
    /// Its layout.
    #[uniform(101)]
    pub layout: BodyLayout,
}

/// The material every body is drawn with.
pub type BodyMaterial = ExtendedMaterial<StandardMaterial, BodyExtension>;

impl MaterialExtension for BodyExtension {
    fn vertex_shader() -> ShaderRef {
        SHADER_PATH.into()
    }

    fn prepass_vertex_shader() -> ShaderRef {
        SHADER_PATH.into()
    }

    fn deferred_vertex_shader() -> ShaderRef {
        SHADER_PATH.into()
    }

    fn specialize(
        _pipeline: &MaterialExtensionPipeline,
        descriptor: &mut RenderPipelineDescriptor,
        layout: &MeshVertexBufferLayoutRef,
        _key: MaterialExtensionKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        let vertex_layout = layout.0.get_layout(&[
            Mesh::ATTRIBUTE_POSITION.at_shader_location(0),
            Mesh::ATTRIBUTE_NORMAL.at_shader_location(1),
            ATTRIBUTE_BODY_JOINTS.at_shader_location(10),
            ATTRIBUTE_BODY_WEIGHTS.at_shader_location(11),
            ATTRIBUTE_BODY_REGION.at_shader_location(12),
        ])?;
        descriptor.vertex.buffers = vec![vertex_layout];
        // The region colours reach StandardMaterial's fragment stage as vertex colours.
        descriptor.vertex.shader_defs.push("VERTEX_COLORS".into());
        if let Some(fragment) = descriptor.fragment.as_mut() {
            fragment.shader_defs.push("VERTEX_COLORS".into());
        }
        Ok(())
    }
}

/// A Bevy mesh of a body: positions and normals in the bind pose, our joints, weights and
/// regions.
pub fn body_mesh(body: &BodyMesh) -> Mesh {
    bind_pose_mesh(body)
        .with_inserted_attribute(
            ATTRIBUTE_BODY_JOINTS,
            VertexAttributeValues::Uint16x4(body.weights.iter().map(|w| w.joints).collect()),
        )
        .with_inserted_attribute(
            ATTRIBUTE_BODY_WEIGHTS,
            body.weights.iter().map(|w| w.weights).collect::<Vec<_>>(),
        )
        .with_inserted_attribute(
            ATTRIBUTE_BODY_REGION,
            body.regions.iter().map(|r| *r as u32).collect::<Vec<_>>(),
        )
}

/// The same body for Bevy's own skinning (`SkinnedMesh`): its joints and weights in Bevy's
/// attributes, no regions. The baseline of `benches/frame.rs`.
pub fn bevy_skinned_body_mesh(body: &BodyMesh) -> Mesh {
    bind_pose_mesh(body)
        .with_inserted_attribute(
            Mesh::ATTRIBUTE_JOINT_INDEX,
            VertexAttributeValues::Uint16x4(body.weights.iter().map(|w| w.joints).collect()),
        )
        .with_inserted_attribute(
            Mesh::ATTRIBUTE_JOINT_WEIGHT,
            body.weights.iter().map(|w| w.weights).collect::<Vec<_>>(),
        )
}

/// Positions, normals and triangles of a body in its bind pose.
fn bind_pose_mesh(body: &BodyMesh) -> Mesh {
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(
        Mesh::ATTRIBUTE_POSITION,
        body.positions
            .iter()
            .map(|p| p.to_array())
            .collect::<Vec<_>>(),
    )
    .with_inserted_attribute(
        Mesh::ATTRIBUTE_NORMAL,
        body.normals
            .iter()
            .map(|n| n.to_array())
            .collect::<Vec<_>>(),
    )
    .with_inserted_indices(Indices::U32(body.indices.clone()))
}
