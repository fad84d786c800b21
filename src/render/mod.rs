//! The wgpu renderer: draws a plain [`FrameDesc`] (mesh instances with world
//! transforms, a camera, the sun, time) offscreen and reads the pixels back.
//! It knows nothing of hydraulics or scenes. (Over 800 lines: the one
//! pipeline's construction and its frame stay together; the device, targets,
//! meshes and frame description are apart.)

mod device;
pub mod frame;
mod meshes;
mod targets;

pub use device::*;
pub use meshes::*;
pub use targets::FRAMES_IN_FLIGHT;
use targets::*;

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

pub use crate::model::render::{Antialiasing, Quality, SHADOW_MAP_PX};
pub use frame::{CameraDesc, FrameDesc, Instance, Waterline};

/// The scene shader, validated by the tests with naga.
pub const SCENE_WGSL: &str = include_str!("../../shaders/scene.wgsl");
/// The post pass's shader (FXAA).
pub const POST_WGSL: &str = include_str!("../../shaders/post.wgsl");

/// Offscreen frames: 8-bit RGBA holding sRGB-encoded values, which the
/// shaders encode themselves (`encode_srgb` in `shaders/scene.wgsl`).
const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Instances one frame may draw.
pub const MAX_INSTANCES: usize = 64;
/// Meshes larger than this (the hulls) are drawn after the others.
const LARGE_MESH_RADIUS_M: f32 = 20.0;
/// Waves the sea surface is displaced with.
pub const MAX_WAVES: usize = 32;
/// Hulls with a foam band.
pub const MAX_WATERLINES: usize = 2;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Waves {
    /// x: number of waves in use.
    count: [u32; 4],
    /// Per wave: (k_x, k_y, ω, a), then (φ, 0, 0, 0).
    data: [[f32; 4]; 2 * MAX_WAVES],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    colour: [f32; 4],
    material: [f32; 2],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    inv_view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    camera_pos: [f32; 4],
    sun_dir: [f32; 4],
    sun_colour: [f32; 4],
    sky_zenith: [f32; 4],
    sky_horizon: [f32; 4],
    water_deep: [f32; 4],
    /// Per hull: (centre x, centre y, cos heading, sin heading), then (half
    /// length, half beam, bow length, 0); a zero half length is no hull.
    waterlines: [[f32; 4]; 2 * MAX_WATERLINES],
}

/// Where a mesh's vertices are in the shared vertex buffer, and its extent.
#[derive(Debug, Clone, Copy)]
struct MeshRange {
    first: u32,
    count: u32,
    /// Bounding radius about the mesh's origin [m] (draw order).
    radius_m: f32,
    /// Radius about the mesh's x axis [m] (a line's widening).
    cross_radius_m: f32,
}

/// The GPU device, pipelines, meshes and targets of one output size.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter_info: wgpu::AdapterInfo,
    meshes: Vec<MeshRange>,
    vertices: wgpu::Buffer,
    sea_vertices: wgpu::Buffer,
    sea_indices: wgpu::Buffer,
    sea_index_count: u32,
    waves: wgpu::Buffer,
    globals: wgpu::Buffer,
    models: wgpu::Buffer,
    shadow_bind: wgpu::BindGroup,
    main_bind: wgpu::BindGroup,
    shadow_pipeline: wgpu::RenderPipeline,
    mesh_pipeline: wgpu::RenderPipeline,
    sea_pipeline: wgpu::RenderPipeline,
    sky_pipeline: wgpu::RenderPipeline,
    post: Option<PostPass>,
    shadow_view: wgpu::TextureView,
    targets: Targets,
    format: wgpu::TextureFormat,
    antialiasing: Antialiasing,
    /// Offscreen frames submitted and not yet collected: readback slot and
    /// submission, oldest first.
    in_flight: std::collections::VecDeque<(usize, wgpu::SubmissionIndex)>,
    /// The readback slot of the next submission.
    next_slot: usize,
}

impl Renderer {
    /// A renderer for `width × height` offscreen frames with the meshes of
    /// `mesh_files` (mesh id = index), at `quality`. Fails
    /// with a clear message when no GPU or software (lavapipe) adapter is
    /// available.
    pub fn new(
        (width, height): (u32, u32),
        mesh_files: &[std::path::PathBuf],
        quality: Quality,
    ) -> Result<Self> {
        let (adapter, device, queue) = open_device(&headless_instance(), None)?;
        Self::with_device(
            (device, queue, adapter.get_info()),
            (width, height),
            mesh_files,
            COLOUR_FORMAT,
            quality,
        )
    }

    /// A renderer on an existing device drawing into targets of `format`
    /// (a window's surface format, say).
    pub fn with_device(
        (device, queue, adapter_info): (wgpu::Device, wgpu::Queue, wgpu::AdapterInfo),
        (width, height): (u32, u32),
        mesh_files: &[std::path::PathBuf],
        format: wgpu::TextureFormat,
        quality: Quality,
    ) -> Result<Self> {
        let antialiasing = quality.antialiasing;
        let shadow_px = quality.shadow_map_px;
        if !SHADOW_MAP_PX.contains(&shadow_px) || !shadow_px.is_power_of_two() {
            bail!(
                "shadow map of {shadow_px} px: a power of two within {}..={} is needed",
                SHADOW_MAP_PX.start(),
                SHADOW_MAP_PX.end()
            );
        }
        if width == 0 || height == 0 || width > 8192 || height > 8192 {
            bail!("frame size {width}×{height} must be within 1..=8192 on each side");
        }
        if format.is_srgb() {
            bail!(
                "the renderer encodes sRGB itself: give it the plain view format {:?}, not {format:?}",
                format.remove_srgb_suffix()
            );
        }
        // meshes
        let mut all = Vec::new();
        let mut meshes = Vec::new();
        for f in mesh_files {
            let v = load_glb(f)?;
            meshes.push(MeshRange {
                first: all.len() as u32,
                count: v.len() as u32,
                radius_m: v
                    .iter()
                    .map(|a| Vec3::new(a[0], a[1], a[2]).length())
                    .fold(0.0, f32::max),
                cross_radius_m: v.iter().map(|a| a[1].hypot(a[2])).fold(0.0, f32::max),
            });
            all.extend(v.into_iter().map(|a| Vertex {
                position: [a[0], a[1], a[2]],
                normal: [a[3], a[4], a[5]],
                colour: [a[6], a[7], a[8], a[9]],
                material: [a[10], a[11]],
            }));
        }
        use wgpu::util::DeviceExt;
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(&all),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let (sea, sea_idx) = sea_grid();
        let sea_vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sea vertices"),
            contents: bytemuck::cast_slice(&sea),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let sea_indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sea indices"),
            contents: bytemuck::cast_slice(&sea_idx),
            usage: wgpu::BufferUsages::INDEX,
        });
        let waves = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("waves"),
            size: std::mem::size_of::<Waves>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let models = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("model matrices"),
            size: (MAX_INSTANCES * 64) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let shadow = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d {
                width: shadow_px,
                height: shadow_px,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let shadow_view = shadow.create_view(&Default::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        // bind groups
        let vis = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let globals_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: vis,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let models_entry = wgpu::BindGroupLayoutEntry {
            binding: 1,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow pass"),
            entries: &[globals_entry, models_entry],
        });
        let main_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("main pass"),
            entries: &[
                globals_entry,
                models_entry,
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let shadow_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow pass"),
            layout: &shadow_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: globals.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: models.as_entire_binding(),
                },
            ],
        });
        let main_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("main pass"),
            layout: &main_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: globals.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: models.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: waves.as_entire_binding(),
                },
            ],
        });

        // pipelines
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SCENE_WGSL.into()),
        });
        let shadow_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&shadow_layout)],
            immediate_size: 0,
        });
        let main_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("main"),
            bind_group_layouts: &[Some(&main_layout)],
            immediate_size: 0,
        });
        let mesh_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2];
        let mesh_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &mesh_attrs,
        };
        let sea_attrs = wgpu::vertex_attr_array![0 => Float32x3];
        let sea_layout = wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &sea_attrs,
        };
        let depth = |write: bool, compare| {
            Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(write),
                depth_compare: Some(compare),
                stencil: Default::default(),
                bias: Default::default(),
            })
        };
        let colour_target = [Some(wgpu::ColorTargetState {
            format,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let msaa = wgpu::MultisampleState {
            count: samples(antialiasing),
            ..Default::default()
        };
        let pipeline = |label: &str,
                        layout: &wgpu::PipelineLayout,
                        vs: &str,
                        fs: Option<&str>,
                        buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                        depth_stencil: Option<wgpu::DepthStencilState>,
                        multisample: wgpu::MultisampleState,
                        cull_mode: Option<wgpu::Face>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil,
                multisample,
                fragment: fs.map(|fs| wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &colour_target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let shadow_pipeline = pipeline(
            "shadow",
            &shadow_pl,
            "vs_shadow",
            None,
            &[Some(mesh_layout.clone())],
            depth(true, wgpu::CompareFunction::LessEqual),
            wgpu::MultisampleState::default(),
            // both faces cast: a deck plate is open underneath
            None,
        );
        let mesh_pipeline = pipeline(
            "meshes",
            &main_pl,
            "vs_mesh",
            Some("fs_mesh"),
            &[Some(mesh_layout.clone())],
            depth(true, wgpu::CompareFunction::Less),
            msaa,
            // every mesh is wound outward (tests/assets_and_shaders.rs): back
            // faces are hidden anyway, and a software rasteriser would still
            // bin, rasterise and depth-test each of them
            Some(wgpu::Face::Back),
        );
        let sea_pipeline = pipeline(
            "sea",
            &main_pl,
            "vs_sea",
            Some("fs_sea"),
            &[Some(sea_layout.clone())],
            depth(true, wgpu::CompareFunction::Less),
            msaa,
            None,
        );
        let sky_pipeline = pipeline(
            "sky",
            &main_pl,
            "vs_sky",
            Some("fs_sky"),
            &[],
            depth(false, wgpu::CompareFunction::LessEqual),
            msaa,
            None,
        );
        let post = (antialiasing == Antialiasing::Fxaa).then(|| post_pass(&device, format));
        let targets = Targets::new(
            &device,
            (width, height),
            format,
            antialiasing,
            post.as_ref(),
        );
        Ok(Self {
            device,
            queue,
            adapter_info,
            meshes,
            vertices,
            sea_vertices,
            sea_indices,
            sea_index_count: sea_idx.len() as u32,
            waves,
            globals,
            models,
            shadow_bind,
            main_bind,
            shadow_pipeline,
            mesh_pipeline,
            sea_pipeline,
            sky_pipeline,
            post,
            shadow_view,
            targets,
            format,
            antialiasing,
            in_flight: Default::default(),
            next_slot: 0,
        })
    }

    /// The adapter in use, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub fn adapter_name(&self) -> String {
        format!(
            "{} ({:?})",
            self.adapter_info.name, self.adapter_info.device_type
        )
    }

    /// Frame size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    fn globals_for(&self, frame: &FrameDesc) -> Globals {
        let aspect = self.targets.width as f32 / self.targets.height as f32;
        let cam = &frame.camera;
        let view = glam::camera::rh::view::look_at_mat4(cam.eye_m, cam.target_m, Vec3::Z);
        let proj =
            glam::camera::rh::proj::directx::perspective(cam.vertical_fov_rad, aspect, 0.5, 6000.0);
        let view_proj = proj * view;
        // the sun's orthographic view around the shadow focus
        let sun = frame.sun_direction.normalize();
        let focus = frame.shadow_focus_m;
        let light_view = glam::camera::rh::view::look_at_mat4(focus + sun * 200.0, focus, Vec3::Z);
        let r = frame.shadow_radius_m;
        let light_proj = glam::camera::rh::proj::directx::orthographic(-r, r, -r, r, 1.0, 400.0);
        Globals {
            view_proj: view_proj.to_cols_array_2d(),
            inv_view_proj: view_proj.inverse().to_cols_array_2d(),
            light_view_proj: (light_proj * light_view).to_cols_array_2d(),
            // w: one pixel's angle [rad] (the sea's ripples fade below it)
            camera_pos: cam
                .eye_m
                .extend(2.0 * (cam.vertical_fov_rad / 2.0).tan() / self.targets.height as f32)
                .to_array(),
            sun_dir: sun.extend(frame.time_s as f32).to_array(),
            sun_colour: [2.6, 2.45, 2.25, 1.0],
            sky_zenith: [0.16, 0.32, 0.62, 1.0],
            sky_horizon: [0.62, 0.70, 0.78, 1.0],
            water_deep: [0.008, 0.035, 0.055, 0.0],
            waterlines: {
                let mut w = [[0.0; 4]; 2 * MAX_WATERLINES];
                for (k, l) in frame.waterlines.iter().take(MAX_WATERLINES).enumerate() {
                    let (s, c) = l.heading_rad.sin_cos();
                    w[2 * k] = [l.centre_m.x, l.centre_m.y, c, s];
                    w[2 * k + 1] = [l.half_size_m.x, l.half_size_m.y, l.bow_length_m, 0.0];
                }
                w
            },
        }
    }

    /// An instance's transform as drawn: a line widened to one pixel at its
    /// far end's distance from the eye (the mesh's own radius when wider).
    fn on_screen(&self, inst: &Instance, camera: &frame::CameraDesc) -> glam::Mat4 {
        let m = inst.world_from_mesh;
        let Some(radius_m) = self
            .meshes
            .get(inst.mesh)
            .filter(|_| inst.line)
            .map(|r| r.cross_radius_m)
        else {
            return m;
        };
        let (a, b) = (m.w_axis.truncate(), (m.x_axis + m.w_axis).truncate());
        let distance_m = a.distance(camera.eye_m).max(b.distance(camera.eye_m));
        let pixel_m =
            distance_m * 2.0 * (camera.vertical_fov_rad / 2.0).tan() / self.targets.height as f32;
        let scale = (0.5 * pixel_m / radius_m.max(1e-6)).max(1.0);
        m * glam::Mat4::from_scale(Vec3::new(1.0, scale, scale))
    }

    /// Records the frame's passes into `enc`: the shadow map, then sky, sea and
    /// meshes multisampled and resolved into `target` (of the renderer's format
    /// and size). The window draws its HMI on top before presenting.
    pub fn encode(
        &mut self,
        frame: &FrameDesc,
        enc: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
    ) -> Result<()> {
        if frame.instances.len() > MAX_INSTANCES {
            bail!(
                "{} instances exceed the renderer's {MAX_INSTANCES}",
                frame.instances.len()
            );
        }
        let globals = self.globals_for(frame);
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let mut waves = Waves::zeroed();
        let used = frame.waves.len().min(MAX_WAVES);
        waves.count[0] = used as u32;
        for (i, w) in frame.waves.iter().take(used).enumerate() {
            waves.data[2 * i] = [w[0], w[1], w[2], w[3]];
            waves.data[2 * i + 1] = [w[4], 0.0, 0.0, 0.0];
        }
        self.queue
            .write_buffer(&self.waves, 0, bytemuck::bytes_of(&waves));
        let matrices: Vec<[[f32; 4]; 4]> = frame
            .instances
            .iter()
            .map(|i| self.on_screen(i, &frame.camera).to_cols_array_2d())
            .collect();
        if !matrices.is_empty() {
            self.queue
                .write_buffer(&self.models, 0, bytemuck::cast_slice(&matrices));
        }
        // front to back, hulls last: the depth test then rejects hidden
        // fragments before they are shaded (a software rasteriser's main cost)
        let mut draws: Vec<(bool, f32, MeshRange, u32)> = frame
            .instances
            .iter()
            .enumerate()
            .filter_map(|(k, inst)| {
                let mesh = *self.meshes.get(inst.mesh)?;
                let origin = inst.world_from_mesh.w_axis.truncate();
                let large = mesh.radius_m > LARGE_MESH_RADIUS_M;
                Some((large, origin.distance(frame.camera.eye_m), mesh, k as u32))
            })
            .collect();
        // a total order (NaN distances included), the instance index last
        draws.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.3.cmp(&b.3)));
        let draws: Vec<(MeshRange, u32)> = draws.into_iter().map(|d| (d.2, d.3)).collect();

        {
            // shadow map from the sun
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_bind_group(0, &self.shadow_bind, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            for (m, k) in &draws {
                pass.draw(m.first..m.first + m.count, *k..*k + 1);
            }
        }
        {
            // meshes, sea and sky: into the target, or multisampled and
            // resolved into it, or into FXAA's input
            let (view, resolve_target, store) = match (self.antialiasing, &self.targets.colour_view)
            {
                (Antialiasing::Msaa4, Some(v)) => (v, Some(target), wgpu::StoreOp::Discard),
                (Antialiasing::Fxaa, Some(v)) => (v, None, wgpu::StoreOp::Store),
                _ => (target, None, wgpu::StoreOp::Store),
            };
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("main"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.targets.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_bind_group(0, &self.main_bind, &[]);
            pass.set_pipeline(&self.mesh_pipeline);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            for (m, k) in &draws {
                pass.draw(m.first..m.first + m.count, *k..*k + 1);
            }
            pass.set_pipeline(&self.sea_pipeline);
            pass.set_vertex_buffer(0, self.sea_vertices.slice(..));
            pass.set_index_buffer(self.sea_indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.sea_index_count, 0, 0..1);
            pass.set_pipeline(&self.sky_pipeline);
            pass.draw(0..3, 0..1);
        }
        if let (Some(post), Some(bind)) = (&self.post, &self.targets.post_bind) {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("fxaa"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        // every pixel is written: nothing to clear
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            pass.set_pipeline(&post.pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.draw(0..3, 0..1);
        }
        Ok(())
    }

    /// Renders a frame offscreen and returns its RGBA8 (sRGB-encoded)
    /// pixels, row by row, top first. Frames still in flight from
    /// [`submit`](Self::submit) must be collected first.
    pub fn render(&mut self, frame: &FrameDesc) -> Result<Vec<u8>> {
        if !self.in_flight.is_empty() {
            bail!("collect the frames in flight before rendering a still");
        }
        self.submit(frame)?;
        self.collect()?
            .ok_or_else(|| anyhow!("the frame just submitted is not in flight"))
    }

    /// Starts rendering a frame offscreen without waiting for it: up to
    /// [`FRAMES_IN_FLIGHT`] frames are in flight, so a clip renders one
    /// while the last is read back and encoded. [`collect`](Self::collect)
    /// returns them in order.
    pub fn submit(&mut self, frame: &FrameDesc) -> Result<()> {
        if self.in_flight.len() >= FRAMES_IN_FLIGHT {
            bail!("{FRAMES_IN_FLIGHT} frames are in flight: collect one first");
        }
        let slot = self.next_slot;
        let mut enc = self.device.create_command_encoder(&Default::default());
        let output_view = self.targets.output.create_view(&Default::default());
        self.encode(frame, &mut enc, &output_view)?;
        let t = &self.targets;
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &t.output,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &t.readbacks[slot],
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(t.padded_row_bytes),
                    rows_per_image: Some(t.height),
                },
            },
            wgpu::Extent3d {
                width: t.width,
                height: t.height,
                depth_or_array_layers: 1,
            },
        );
        let index = self.queue.submit([enc.finish()]);
        // mapped once the submission is done
        t.readbacks[slot]
            .slice(..)
            .map_async(wgpu::MapMode::Read, |_| {});
        self.in_flight.push_back((slot, index));
        self.next_slot = (slot + 1) % FRAMES_IN_FLIGHT;
        Ok(())
    }

    /// Waits for the oldest frame in flight and returns its pixels (as
    /// [`render`](Self::render) does), or `None` when none is in flight.
    pub fn collect(&mut self) -> Result<Option<Vec<u8>>> {
        let mut pixels = Vec::new();
        Ok(self.collect_into(&mut pixels)?.then_some(pixels))
    }

    /// [`collect`](Self::collect) into `pixels` (replacing its contents,
    /// reusing its allocation); false when no frame is in flight.
    pub fn collect_into(&mut self, pixels: &mut Vec<u8>) -> Result<bool> {
        let Some((slot, index)) = self.in_flight.pop_front() else {
            return Ok(false);
        };
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| anyhow!("GPU did not finish the frame: {e}"))?;
        let t = &self.targets;
        let buffer = &t.readbacks[slot];
        pixels.clear();
        pixels.reserve((t.width * t.height * 4) as usize);
        {
            let data = buffer
                .slice(..)
                .get_mapped_range()
                .map_err(|e| anyhow!("cannot read the frame back: {e}"))?;
            for row in 0..t.height as usize {
                let start = row * t.padded_row_bytes as usize;
                pixels.extend_from_slice(&data[start..start + t.width as usize * 4]);
            }
        }
        buffer.unmap();
        Ok(true)
    }

    /// Resizes the targets (a window's new size).
    /// Frames still in flight are dropped.
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width, height) != (self.targets.width, self.targets.height) && width > 0 && height > 0 {
            self.in_flight.clear();
            self.targets = Targets::new(
                &self.device,
                (width, height),
                self.format,
                self.antialiasing,
                self.post.as_ref(),
            );
        }
    }

    /// The device (for a window's surface and its HMI renderer).
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }
}
