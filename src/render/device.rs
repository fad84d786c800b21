//! The GPU the renderer opens: the Vulkan instance (offscreen or for a
//! window), adapter and device, and the supersampled reference's downsampling.
#[allow(clippy::wildcard_imports)]
use super::*;

/// A supersampled RGBA8 frame (sRGB-encoded) of `factor`·`width` ×
/// `factor`·`height` pixels box-filtered in linear light down to `width` ×
/// `height`, as RGB8: the reference anti-aliasing is judged against (the
/// render bench, the golden tests).
pub fn downsample_srgb(rgba: &[u8], (width, height): (u32, u32), factor: u32) -> Vec<u8> {
    let to_linear = |c: u8| {
        let c = f32::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let to_srgb = |c: f32| {
        let c = if c <= 0.003_130_8 {
            c * 12.92
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (c * 255.0).round().clamp(0.0, 255.0) as u8
    };
    let (w, h, s) = (width as usize, height as usize, factor as usize);
    let mut out = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            for ch in 0..3 {
                let mut sum = 0.0;
                for dy in 0..s {
                    for dx in 0..s {
                        sum += rgba
                            .get(((y * s + dy) * w * s + x * s + dx) * 4 + ch)
                            .map_or(0.0, |&c| to_linear(c));
                    }
                }
                out.push(to_srgb(sum / (s * s) as f32));
            }
        }
    }
    out
}

/// Keeps Mesa's device-selection layer from probing window systems in a
/// process without a usable one: with `XDG_RUNTIME_DIR` unset or not a
/// directory (a headless shell, a container, CI), that implicit Vulkan layer
/// connects to Wayland while wgpu's instance starts, and libwayland prints
/// `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` twice,
/// although an offscreen render never uses a window system. The layer only
/// orders GPUs for a display; it is switched off (`NODEVICE_SELECT=1`) there
/// and nowhere else, and an explicit `NODEVICE_SELECT` is left alone.
///
/// # Safety
/// Sets an environment variable: call it before any other thread exists
/// (first thing in `main`), as [`std::env::set_var`] requires.
#[allow(unsafe_code)]
pub unsafe fn quiet_window_system_probe() {
    let runtime_dir_ok =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| Path::new(&d).is_dir());
    if !runtime_dir_ok && std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: the caller guarantees no other thread exists.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

/// The Vulkan instance of offscreen rendering (no window system).
pub fn headless_instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    })
}

/// Opens the adapter and device every renderer uses (same features and limits).
pub fn open_device(
    instance: &wgpu::Instance,
    surface: Option<&wgpu::Surface<'_>>,
) -> Result<(wgpu::Adapter, wgpu::Device, wgpu::Queue)> {
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: surface,
        apply_limit_buckets: false,
    }))
    .map_err(|e| {
        anyhow!(
            "no Vulkan adapter found ({e}); install a GPU driver or Mesa's lavapipe \
             (Debian/Ubuntu: apt-get install mesa-vulkan-drivers), or run `make demo`, which installs it"
        )
    })?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("cranetwin"),
        required_features: wgpu::Features::empty(),
        required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
        ..Default::default()
    }))
    .context("cannot open the GPU device")?;
    Ok((adapter, device, queue))
}
