//! The size-dependent render targets (colour, multisampled colour, depth,
//! shadow map, read-back buffers in flight) and the FXAA post pass.
#[allow(clippy::wildcard_imports)]
use super::*;

/// Samples per pixel of an anti-aliasing choice.
pub(super) fn samples(a: Antialiasing) -> u32 {
    match a {
        Antialiasing::Msaa4 => 4,
        Antialiasing::None | Antialiasing::Fxaa => 1,
    }
}

/// The FXAA pass's pipeline and the layout its frame texture binds with.
pub(super) struct PostPass {
    pub(super) layout: wgpu::BindGroupLayout,
    pub(super) sampler: wgpu::Sampler,
    pub(super) pipeline: wgpu::RenderPipeline,
}

/// The size-dependent render targets.
pub(super) struct Targets {
    pub(super) width: u32,
    pub(super) height: u32,
    /// Where the main pass draws when that is not the output itself: the
    /// multisampled colour (resolved into the output) or FXAA's input frame.
    pub(super) colour_view: Option<wgpu::TextureView>,
    /// FXAA's input frame, bound for the post pass.
    pub(super) post_bind: Option<wgpu::BindGroup>,
    pub(super) depth_view: wgpu::TextureView,
    /// The offscreen output, copied into a readback buffer.
    pub(super) output: wgpu::Texture,
    /// Two, so that a frame renders while the last one is read back.
    pub(super) readbacks: [wgpu::Buffer; FRAMES_IN_FLIGHT],
    pub(super) padded_row_bytes: u32,
}

/// Offscreen frames submitted before the oldest is read back.
pub const FRAMES_IN_FLIGHT: usize = 2;

impl Targets {
    pub(super) fn new(
        device: &wgpu::Device,
        (width, height): (u32, u32),
        format: wgpu::TextureFormat,
        aa: Antialiasing,
        post: Option<&PostPass>,
    ) -> Self {
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let (colour_view, post_bind) = match (aa, post) {
            (Antialiasing::Msaa4, _) => (
                Some(
                    texture(
                        "msaa colour",
                        format,
                        samples(aa),
                        wgpu::TextureUsages::RENDER_ATTACHMENT,
                    )
                    .create_view(&Default::default()),
                ),
                None,
            ),
            (Antialiasing::Fxaa, Some(post)) => {
                let view = texture(
                    "fxaa input",
                    format,
                    1,
                    wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                )
                .create_view(&Default::default());
                let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("fxaa input"),
                    layout: &post.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(&post.sampler),
                        },
                    ],
                });
                (Some(view), Some(bind))
            }
            _ => (None, None),
        };
        let depth_view = texture(
            "depth",
            DEPTH_FORMAT,
            samples(aa),
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        let output = texture(
            "output colour",
            format,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        // bytes_per_row padded to 256 for the copy into the readback buffer
        let padded_row_bytes = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readbacks = std::array::from_fn(|_| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: u64::from(padded_row_bytes) * u64::from(height),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        Self {
            width,
            height,
            colour_view,
            post_bind,
            depth_view,
            output,
            readbacks,
            padded_row_bytes,
        }
    }
}

/// The FXAA pass: a screen triangle sampling the one-sample frame.
pub(super) fn post_pass(device: &wgpu::Device, format: wgpu::TextureFormat) -> PostPass {
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("fxaa"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    });
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("fxaa"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("post.wgsl"),
        source: wgpu::ShaderSource::Wgsl(POST_WGSL.into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("fxaa"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("fxaa"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_post"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_fxaa"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    PostPass {
        layout,
        sampler,
        pipeline,
    }
}
