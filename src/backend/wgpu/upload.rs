//! What the wgpu backend uploads once: the mirrors' textures with their mip chains, the
//! samplers, and every mesh in one vertex and one index buffer (the Vulkan backend's
//! `ground_texture`, `vk::samplers` and `vk::upload` in WebGPU's terms).

use wgpu::util::DeviceExt as _;

use crate::assets::SceneAssets;
use crate::gpu_data::{GROUND_INDICES, GROUND_QUAD};
use crate::plan::meshes::{IndexRange, PackedMeshes};
use crate::plan::MeshInfo;
use crate::texture_filter::{self, TextureFilter};

/// The mirrors' textures, flipped in y on upload as the seed does, with the mip chain the
/// Vulkan renderer uploads (`texture_filter::mip_chain`), level after level.
pub(super) fn ground_textures(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    assets: &SceneAssets,
    texture_filter: TextureFilter,
) -> Vec<wgpu::Texture> {
    let max_side = device.limits().max_texture_dimension_2d;
    assets
        .textures
        .iter()
        .map(|texture| {
            let texture = crate::assets::fit_texture(texture, max_side);
            let chain = texture_filter::mip_chain(texture.as_ref(), texture_filter.mipmapped());
            let (tw, th) = chain[0].dimensions();
            let levels: Vec<u8> = chain
                .iter()
                .flat_map(crate::assets::rows_bottom_up)
                .collect();
            device.create_texture_with_data(
                queue,
                &wgpu::TextureDescriptor {
                    label: Some("ground"),
                    size: wgpu::Extent3d {
                        width: tw,
                        height: th,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: chain.len() as u32,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                &levels,
            )
        })
        .collect()
}

/// Repeat addressing and linear filtering, as the seed samples its ground, with the
/// filter's use of the mip chain.
pub(super) fn ground_sampler(
    device: &wgpu::Device,
    texture_filter: TextureFilter,
) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("ground"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: if texture_filter.mipmapped() {
            wgpu::MipmapFilterMode::Linear
        } else {
            wgpu::MipmapFilterMode::Nearest
        },
        anisotropy_clamp: if texture_filter == TextureFilter::Anisotropic {
            texture_filter::MAX_ANISOTROPY as u16
        } else {
            1
        },
        ..Default::default()
    })
}

/// Linear and clamped, trilinear between levels: the reflection texture is read at ground
/// fragments' screen positions, which it covers exactly, at a rough mirror's blur.
pub(super) fn reflection_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("reflection"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    })
}

/// The scene's meshes and the mirrors' quad on the device.
pub(super) struct Geometry {
    pub(super) mesh_vertices: wgpu::Buffer,
    pub(super) mesh_indices: wgpu::Buffer,
    pub(super) meshes: Vec<IndexRange>,
    pub(super) mesh_info: Vec<MeshInfo>,
    pub(super) ground_vertices: wgpu::Buffer,
    pub(super) ground_indices: wgpu::Buffer,
}

pub(super) fn geometry(device: &wgpu::Device, assets: &SceneAssets) -> Geometry {
    let buffer = |label, contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    };
    // Every mesh into one vertex and one index buffer.
    let PackedMeshes {
        vertices,
        indices,
        ranges: meshes,
        info: mesh_info,
    } = PackedMeshes::new(&assets.meshes);
    let mesh_vertices = buffer(
        "mesh vertices",
        bytemuck::cast_slice(&vertices),
        wgpu::BufferUsages::VERTEX,
    );
    let mesh_indices = buffer(
        "mesh indices",
        bytemuck::cast_slice(&indices),
        wgpu::BufferUsages::INDEX,
    );
    let ground_vertices = buffer(
        "ground vertices",
        bytemuck::cast_slice(&GROUND_QUAD),
        wgpu::BufferUsages::VERTEX,
    );
    // Index buffers are padded to 4 bytes in WebGPU.
    let mut ground_index_bytes = bytemuck::cast_slice::<u16, u8>(&GROUND_INDICES).to_vec();
    ground_index_bytes.resize(ground_index_bytes.len().div_ceil(4) * 4, 0);
    let ground_indices = buffer(
        "ground indices",
        &ground_index_bytes,
        wgpu::BufferUsages::INDEX,
    );
    Geometry {
        mesh_vertices,
        mesh_indices,
        meshes,
        mesh_info,
        ground_vertices,
        ground_indices,
    }
}
