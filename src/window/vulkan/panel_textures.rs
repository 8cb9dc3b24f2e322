//! The panel's textures (egui's font atlas and any image it shows), uploaded inside the frame's
//! own command buffer.
//!
//! egui-ash-renderer's `set_texture` records each upload into a one-time command buffer, submits
//! it and waits for the whole queue to go idle, in the middle of the frame: the frame in flight
//! must finish before this one can even be recorded. Here each upload is a staging buffer and a
//! copy recorded at the start of the frame's command buffer, between two barriers:
//!
//! - before the copy, `FRAGMENT_SHADER → TRANSFER` (an execution dependency: the earlier frames'
//!   sampling of an image being updated must finish before the copy overwrites it; a new image
//!   goes from `UNDEFINED`);
//! - after it, `TRANSFER_WRITE → SHADER_READ` at `FRAGMENT_SHADER`, so the overlay pass samples
//!   the copied texels.
//!
//! The images are handed to egui-ash-renderer as *user* textures (their descriptor sets stay
//! ours), and the frame's primitives are renamed from egui's managed ids to those user ids
//! before drawing. What a frame replaces or frees (an image, its descriptor set, a staging
//! buffer) may still be read by the frames before it; it is kept in the frame slot's list and
//! destroyed once that slot's fence has signalled, since every earlier submission has then
//! completed too.
//!
//! Ownership: this struct owns every Vulkan object it names and destroys them in `destroy`, which
//! its owner calls once the device is idle.

use std::collections::HashMap;

use ash::vk;
use egui::epaint::Primitive;
use egui::{ClippedPrimitive, ImageData, TextureId, TextureOptions};
use egui_ash_renderer::allocator::DefaultAllocator;

use crate::backend::vulkan::vk::resources::{whole_image_copy, Buffer, Image, ImageDesc};
use crate::backend::vulkan::vk::upload::record_texture_copy;
use crate::backend::vulkan::vk::Context;
use crate::error::VkResultExt;
use crate::{Error, Result};

type EguiRenderer = egui_ash_renderer::Renderer<DefaultAllocator>;

/// Descriptor sets the pool holds: one per live panel texture, with room for those replaced in
/// the frames in flight. egui keeps a handful (the font atlas and the images a panel shows).
const MAX_TEXTURES: u32 = 256;

/// The format egui-ash-renderer's shader expects its textures in (egui's colours are sRGB).
const FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

struct PanelTexture {
    image: Image,
    set: vk::DescriptorSet,
    /// The id egui-ash-renderer knows the texture by.
    user_id: TextureId,
}

/// What a frame let go of, destroyed when its slot comes round again.
enum Retired {
    Texture(PanelTexture),
    Staging(Buffer),
}

pub(super) struct PanelTextures {
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    samplers: HashMap<TextureOptions, vk::Sampler>,
    /// egui's managed ids to their images.
    textures: HashMap<TextureId, PanelTexture>,
    /// Per frame slot: what its last frame retired.
    retired: Vec<Vec<Retired>>,
}

impl PanelTextures {
    pub(super) fn new(ctx: &Context, frames_in_flight: usize) -> Result<PanelTextures> {
        let mut this = PanelTextures {
            set_layout: vk::DescriptorSetLayout::null(),
            pool: vk::DescriptorPool::null(),
            samplers: HashMap::new(),
            textures: HashMap::new(),
            retired: (0..frames_in_flight).map(|_| Vec::new()).collect(),
        };
        // The layout egui-ash-renderer's pipeline is made with: one combined image sampler read
        // by the fragment shader.
        let bindings = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: MAX_TEXTURES,
        }];
        let made = (|| {
            // SAFETY: valid create infos; both destroyed in `destroy`.
            unsafe {
                this.set_layout = ctx
                    .device
                    .create_descriptor_set_layout(
                        &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                        None,
                    )
                    .named("vkCreateDescriptorSetLayout")?;
                this.pool = ctx
                    .device
                    .create_descriptor_pool(
                        &vk::DescriptorPoolCreateInfo::default()
                            .pool_sizes(&sizes)
                            .max_sets(MAX_TEXTURES)
                            .flags(vk::DescriptorPoolCreateFlags::FREE_DESCRIPTOR_SET),
                        None,
                    )
                    .named("vkCreateDescriptorPool")?;
            }
            Ok(())
        })();
        match made {
            Ok(()) => Ok(this),
            Err(err) => {
                this.destroy(ctx);
                Err(err)
            }
        }
    }

    /// Destroys what `slot`'s previous frame retired; call once its fence has signalled.
    pub(super) fn release(&mut self, ctx: &Context, slot: usize, renderer: &mut EguiRenderer) {
        for retired in self.retired[slot].drain(..) {
            match retired {
                Retired::Texture(mut texture) => {
                    renderer.remove_user_texture(texture.user_id);
                    destroy_texture(ctx, self.pool, &mut texture);
                }
                Retired::Staging(mut buffer) => buffer.destroy(ctx),
            }
        }
    }

    /// Records the uploads of `set` (egui's new and changed textures) into `cmd`, which must be
    /// outside a render pass and submitted before anything samples them.
    pub(super) fn record_uploads(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        slot: usize,
        set: impl IntoIterator<Item = (TextureId, egui::epaint::ImageDelta)>,
        renderer: &mut EguiRenderer,
    ) -> Result<()> {
        for (id, delta) in set {
            let ImageData::Color(image) = &delta.image;
            let [width, height] = image.size.map(|s| s as u32);
            let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
            let staging = Buffer::with_data(
                ctx,
                "panel texture staging",
                vk::BufferUsageFlags::TRANSFER_SRC,
                &bytes,
            )?;
            let staging_raw = staging.raw;
            // Owned by the slot from here, so that a failure below leaves nothing behind.
            self.retired[slot].push(Retired::Staging(staging));
            let (target, offset, fresh) = match delta.pos {
                Some([x, y]) => {
                    let texture = self.textures.get(&id).ok_or_else(|| {
                        Error::Unsupported(format!("egui updated texture {id:?} it never made"))
                    })?;
                    (texture.image.raw, [x as i32, y as i32], false)
                }
                None => {
                    let texture = self.make_texture(ctx, width, height, delta.options, renderer)?;
                    let raw = texture.image.raw;
                    if let Some(old) = self.textures.insert(id, texture) {
                        self.retired[slot].push(Retired::Texture(old));
                    }
                    (raw, [0, 0], true)
                }
            };
            let old_layout = if fresh {
                vk::ImageLayout::UNDEFINED
            } else {
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
            };
            let region =
                whole_image_copy(vk::ImageAspectFlags::COLOR, vk::Extent2D { width, height })
                    .image_offset(vk::Offset3D {
                        x: offset[0],
                        y: offset[1],
                        z: 0,
                    });
            record_texture_copy(ctx, cmd, staging_raw, (target, 1), &[region], old_layout);
        }
        Ok(())
    }

    /// Renames egui's managed texture ids in `primitives` to the user ids egui-ash-renderer
    /// knows them by.
    pub(super) fn rename(&self, primitives: &mut [ClippedPrimitive]) {
        for primitive in primitives {
            if let Primitive::Mesh(mesh) = &mut primitive.primitive {
                if let Some(texture) = self.textures.get(&mesh.texture_id) {
                    mesh.texture_id = texture.user_id;
                }
            }
        }
    }

    /// Retires the textures egui freed after this frame (which may still have drawn them).
    pub(super) fn free(&mut self, slot: usize, ids: impl IntoIterator<Item = TextureId>) {
        for id in ids {
            if let Some(texture) = self.textures.remove(&id) {
                self.retired[slot].push(Retired::Texture(texture));
            }
        }
    }

    fn make_texture(
        &mut self,
        ctx: &Context,
        width: u32,
        height: u32,
        options: TextureOptions,
        renderer: &mut EguiRenderer,
    ) -> Result<PanelTexture> {
        let sampler = self.sampler(ctx, options)?;
        let mut image = Image::new(
            ctx,
            &ImageDesc {
                name: "panel texture",
                format: FORMAT,
                extent: vk::Extent2D { width, height },
                samples: vk::SampleCountFlags::TYPE_1,
                usage: vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED,
                aspect: vk::ImageAspectFlags::COLOR,
                mip_levels: 1,
            },
        )?;
        let layouts = [self.set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool and layout are live; the set is freed with the texture.
        let set = match unsafe { ctx.device.allocate_descriptor_sets(&alloc) } {
            Ok(sets) => sets[0],
            Err(result) => {
                image.destroy(ctx);
                return Err(Error::Vulkan {
                    call: "vkAllocateDescriptorSets",
                    result,
                });
            }
        };
        let image_info = [vk::DescriptorImageInfo {
            sampler,
            image_view: image.view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }];
        let write = [vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&image_info)];
        // SAFETY: a new set no submission uses yet.
        unsafe { ctx.device.update_descriptor_sets(&write, &[]) };
        let user_id = renderer.add_user_texture(set);
        Ok(PanelTexture {
            image,
            set,
            user_id,
        })
    }

    /// The sampler of egui's texture options, made on first use. egui's textures have one
    /// level, so a mipmap mode it asks for has nothing to choose between.
    fn sampler(&mut self, ctx: &Context, options: TextureOptions) -> Result<vk::Sampler> {
        if let Some(&sampler) = self.samplers.get(&options) {
            return Ok(sampler);
        }
        let filter = |f| match f {
            egui::TextureFilter::Nearest => vk::Filter::NEAREST,
            egui::TextureFilter::Linear => vk::Filter::LINEAR,
        };
        let address = match options.wrap_mode {
            egui::TextureWrapMode::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
            egui::TextureWrapMode::Repeat => vk::SamplerAddressMode::REPEAT,
            egui::TextureWrapMode::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter(options.magnification))
            .min_filter(filter(options.minification))
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(address)
            .address_mode_v(address)
            .address_mode_w(address)
            .max_lod(0.0);
        // SAFETY: valid create info; destroyed in `destroy`.
        let sampler = unsafe {
            ctx.device
                .create_sampler(&info, None)
                .named("vkCreateSampler")?
        };
        self.samplers.insert(options, sampler);
        Ok(sampler)
    }

    /// Destroys everything; the device must be idle.
    pub(super) fn destroy(&mut self, ctx: &Context) {
        let retired: Vec<Retired> = self.retired.iter_mut().flat_map(|r| r.drain(..)).collect();
        for retired in retired {
            match retired {
                Retired::Texture(mut texture) => destroy_texture(ctx, self.pool, &mut texture),
                Retired::Staging(mut buffer) => buffer.destroy(ctx),
            }
        }
        for (_, mut texture) in self.textures.drain() {
            destroy_texture(ctx, self.pool, &mut texture);
        }
        // SAFETY: the device is idle; these objects are ours alone (null handles are ignored).
        unsafe {
            for (_, sampler) in self.samplers.drain() {
                ctx.device.destroy_sampler(sampler, None);
            }
            ctx.device.destroy_descriptor_pool(self.pool, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
        self.pool = vk::DescriptorPool::null();
        self.set_layout = vk::DescriptorSetLayout::null();
    }
}

fn destroy_texture(ctx: &Context, pool: vk::DescriptorPool, texture: &mut PanelTexture) {
    // SAFETY: no submission in flight uses the set (the caller waited for them).
    unsafe {
        let _ = ctx.device.free_descriptor_sets(pool, &[texture.set]);
    }
    texture.image.destroy(ctx);
}
