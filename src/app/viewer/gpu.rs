//! The window's GPU side: the wgpu surface, the clip renderer and egui's
//! painter, and each frame's redraw (the picture interpolated between the
//! last two physics states).
#[allow(clippy::wildcard_imports)]
use super::*;

impl Viewer {
    pub(super) fn init_gpu(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (w, h) = self.req.size;
        let window = Arc::new(
            event_loop
                .create_window(
                    Window::default_attributes()
                        .with_title(format!("cranetwin — {}", self.model.name))
                        .with_inner_size(winit::dpi::PhysicalSize::new(w, h)),
                )
                .context("cannot open a window (is a display available? try xvfb-run)")?,
        );
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            ..wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
                event_loop.owned_display_handle(),
            ))
        });
        let surface = instance
            .create_surface(window.clone())
            .context("cannot create the window surface")?;
        let (adapter, device, queue) = crate::render::open_device(&instance, Some(&surface))?;
        let caps = surface.get_capabilities(&adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the window surface offers no format"))?;
        let can_copy = caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | if can_copy {
                    wgpu::TextureUsages::COPY_SRC
                } else {
                    wgpu::TextureUsages::empty()
                },
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            // the renderer encodes sRGB itself and draws into a plain view
            view_formats: vec![format.remove_srgb_suffix()],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&device, &config);
        let view_format = format.remove_srgb_suffix();
        let egui_renderer =
            egui_wgpu::Renderer::new(&device, view_format, egui_wgpu::RendererOptions::default());
        let renderer = Renderer::with_device(
            (device, queue, adapter.get_info()),
            (config.width, config.height),
            &asset_files(&self.req.assets),
            view_format,
            self.model.render.quality,
        )?;
        tracing::info!("viewer on {}", renderer.adapter_name());
        let egui_state = egui_winit::State::new(
            self.egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            None,
        );
        self.gpu = Some(Gpu {
            window,
            surface,
            config,
            renderer,
            egui_renderer,
            egui_state,
            can_copy,
        });
        Ok(())
    }

    pub(super) fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let now = Instant::now();
        let wall_dt = self.last_frame.map_or(0.0, |l| (now - l).as_secs_f64());
        self.last_frame = Some(now);
        self.frame_time_ms = 0.9 * self.frame_time_ms + 0.1 * wall_dt * 1e3;
        self.poll_gamepad();
        let frame = self.frames;
        for (_, moves) in self.req.script.iter().filter(|(f, _)| *f == frame) {
            for &(i, u) in moves {
                if let Some(v) = self.valves.get_mut(i) {
                    v.command = u;
                }
            }
        }
        self.advance(wall_dt);
        let alpha = self.clock.alpha();
        let mut poses = self.sim.previous.interpolate(&self.sim.current, alpha);
        if !self.overlays {
            poses.target_m = None;
            poses.impact_m = None;
        }
        let t = self.sim.stepper.time_s();
        let desc = frame_desc(&self.model, &poses, t, &self.camera());

        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        let raw = gpu.egui_state.take_egui_input(&gpu.window);
        let ctx = self.egui_ctx.clone();
        let mut output = ctx.run_ui(raw, |ui| self.ui(ui));
        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        gpu.egui_state
            .handle_platform_output(&gpu.window, output.platform_output);
        let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);

        let device = gpu.renderer.device().clone();
        let queue = gpu.renderer.queue().clone();
        // textures first: a frame that cannot be drawn still keeps egui's atlas current
        let mut textures = std::mem::take(&mut output.textures_delta);
        for (id, deltas) in &textures.set {
            for delta in deltas {
                gpu.egui_renderer
                    .update_texture(&device, &queue, *id, delta);
            }
        }
        let free = std::mem::take(&mut textures.free);
        textures.clear();
        let frame = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            _ => {
                for id in &free {
                    gpu.egui_renderer.free_texture(id);
                }
                gpu.surface.configure(gpu.renderer.device(), &gpu.config);
                return Ok(());
            }
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(gpu.config.format.remove_srgb_suffix()),
            ..Default::default()
        });
        let mut enc = device.create_command_encoder(&Default::default());
        gpu.renderer.encode(&desc, &mut enc, &view)?;
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [gpu.config.width, gpu.config.height],
            pixels_per_point: output.pixels_per_point,
        };
        let extra = gpu
            .egui_renderer
            .update_buffers(&device, &queue, &mut enc, &jobs, &screen);
        {
            let pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("hmi"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            gpu.egui_renderer
                .render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        for id in &free {
            gpu.egui_renderer.free_texture(id);
        }
        self.frames += 1;
        let last_frame = self.req.exit_after_frames.is_some_and(|n| self.frames >= n);
        let shot = match (&self.screenshot_next, last_frame) {
            (Some(p), _) => Some(p.clone()),
            (None, true) => self.req.screenshot.clone(),
            _ => None,
        };
        let readback = shot.as_ref().filter(|_| gpu.can_copy).map(|_| {
            let (w, h) = (gpu.config.width, gpu.config.height);
            let row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
                * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
            let buf = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("screenshot"),
                size: u64::from(row) * u64::from(h),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            enc.copy_texture_to_buffer(
                frame.texture.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &buf,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(h),
                    },
                },
                frame.texture.size(),
            );
            (buf, row, w, h)
        });
        queue.submit(extra.into_iter().chain([enc.finish()]));
        if let (Some(path), Some((buf, row, w, h))) = (&shot, readback) {
            let slice = buf.slice(..);
            slice.map_async(wgpu::MapMode::Read, |_| {});
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| anyhow!("screenshot: {e}"))?;
            let data = slice
                .get_mapped_range()
                .map_err(|e| anyhow!("screenshot: {e}"))?;
            let bgra = matches!(
                gpu.config.format,
                wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
            );
            let mut rgb = Vec::with_capacity((w * h * 3) as usize);
            for y in 0..h as usize {
                for px in data[y * row as usize..y * row as usize + w as usize * 4].chunks_exact(4)
                {
                    if bgra {
                        rgb.extend_from_slice(&[px[2], px[1], px[0]]);
                    } else {
                        rgb.extend_from_slice(&px[..3]);
                    }
                }
            }
            drop(data);
            crate::output::write_png_rgb(path, w, h, &rgb)?;
            crate::output::say(&format!("screenshot {}", path.display()));
        } else if let Some(path) = &shot {
            tracing::warn!(
                "this surface cannot be read back; no screenshot {}",
                path.display()
            );
        }
        self.screenshot_next = None;
        queue.present(frame);
        let idle = self.idle();
        if last_frame {
            event_loop.exit();
        } else if !idle && let Some(gpu) = self.gpu.as_ref() {
            gpu.window.request_redraw();
        }
        Ok(())
    }
}
