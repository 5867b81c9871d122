//! Instance, adapters and the device: discovery, ranking, the device request, error scopes,
//! bounded waits and device loss.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use wgpu::{Backends, DeviceType};

use crate::engine::EngineError;

/// How to get an adapter, for the messages that need one.
pub const DRIVER_HINT: &str = "install a Vulkan driver (on Debian, Mesa's software driver is \
the package mesa-vulkan-drivers: apt-get install mesa-vulkan-drivers)";

/// Turns off Mesa's implicit Vulkan layer VK_LAYER_MESA_device_select unless the user set
/// NODEVICE_SELECT: where XDG_RUNTIME_DIR is unset, the layer's Wayland probe prints
/// "error: XDG_RUNTIME_DIR is invalid or not set in the environment." twice whenever
/// adapters are listed. The layer only reorders devices, and the engine ranks adapters
/// itself. Call it first thing in main, while the process has a single thread.
pub fn quiet_vulkan_layers() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// The names wgpu takes in `WGPU_BACKEND` (comma-separated).
pub const BACKEND_NAMES: [&str; 11] = [
    "vulkan", "vk", "dx12", "d3d12", "metal", "mtl", "opengl", "gles", "gl", "webgpu", "noop",
];

/// Refuses a `WGPU_BACKEND` that names a backend wgpu does not know (wgpu itself would skip
/// it silently and then find no adapter).
pub fn check_backend_env() -> Result<(), crate::engine::EngineError> {
    let Ok(value) = std::env::var("WGPU_BACKEND") else {
        return Ok(());
    };
    let bad = value
        .split(',')
        .map(|b| b.trim().to_lowercase())
        .find(|b| !BACKEND_NAMES.contains(&b.as_str()));
    match bad {
        None => Ok(()),
        Some(b) => Err(crate::engine::EngineError::BadEnv(format!(
            "WGPU_BACKEND {}: unknown backend '{}' (one or more of {}, comma-separated)",
            crate::error::short(&value),
            crate::error::short(&b),
            BACKEND_NAMES.join(", ")
        ))),
    }
}

/// Every adapter wgpu offers. `WGPU_BACKEND` (wgpu's own variable) chooses the backends when
/// set; otherwise the primary backends (Vulkan here) are asked first and GL only when they
/// offer nothing (GL through EGL prints noise on stderr where XDG_RUNTIME_DIR is unset), or
/// always with `all`.
pub fn adapters(all: bool) -> Vec<wgpu::Adapter> {
    if Backends::from_env().is_some() {
        return enumerate(None);
    }
    let mut found = enumerate(Some(Backends::PRIMARY));
    if found.is_empty() || all {
        found.extend(enumerate(Some(Backends::SECONDARY)));
    }
    found
}

fn enumerate(backends: Option<Backends>) -> Vec<wgpu::Adapter> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if let Some(b) = backends {
        desc.backends = b;
    }
    let chosen = desc.backends;
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.enumerate_adapters(chosen))
}

/// A real GPU (what `--backend auto` takes).
pub fn is_real_gpu(t: DeviceType) -> bool {
    matches!(t, DeviceType::DiscreteGpu | DeviceType::IntegratedGpu)
}

/// Preference order: discrete, integrated, virtual, software (CPU), other; Vulkan before GL.
fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let t = match info.device_type {
        DeviceType::DiscreteGpu => 0,
        DeviceType::IntegratedGpu => 1,
        DeviceType::VirtualGpu => 2,
        DeviceType::Cpu => 3,
        DeviceType::Other => 4,
    };
    let b = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    (t, b)
}

/// `name (type, backend)`, how adapters are named in messages.
pub fn label(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
}

/// Sorts adapters best first (stable: wgpu's order breaks ties).
pub fn sort(adapters: &mut [wgpu::Adapter]) {
    adapters.sort_by_key(|a| rank(&a.get_info()));
}

/// Keeps the adapters whose name contains `substring`, ignoring case (as wgpu's
/// WGPU_ADAPTER_NAME does).
pub fn matching(adapters: Vec<wgpu::Adapter>, substring: &str) -> Vec<wgpu::Adapter> {
    let s = substring.to_lowercase();
    adapters
        .into_iter()
        .filter(|a| a.get_info().name.to_lowercase().contains(&s))
        .collect()
}

/// Errors the device reported outside any error scope, and its loss.
#[derive(Default)]
struct Health {
    uncaptured: Mutex<Option<String>>,
    lost: Mutex<Option<String>>,
}

/// A device and its queue, with what the engine needs to know about them.
pub struct Context {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    /// TIMESTAMP_QUERY was granted (kernel times in `bench`).
    pub timestamps: bool,
    /// Longest wait for one submission before it counts as a hang.
    pub timeout: Duration,
    health: Arc<Health>,
}

impl Context {
    /// Opens `adapter` with its own limits (wgpu's defaults are lower than most adapters')
    /// and timestamp queries when it has them.
    pub fn new(adapter: &wgpu::Adapter, timeout: Duration) -> Result<Self, EngineError> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let mut features = wgpu::Features::empty();
        if timestamps {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sweetspot"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| EngineError::Device(format!("opening {}: {e}", label(&info))))?;
        let health = Arc::new(Health::default());
        {
            let h = health.clone();
            // wgpu's default handler panics; keep the first message for the next check.
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                let mut u = h.uncaptured.lock().unwrap_or_else(|p| p.into_inner());
                u.get_or_insert_with(|| e.to_string());
            }));
        }
        {
            let h = health.clone();
            device.set_device_lost_callback(move |reason, msg| {
                let mut l = h.lost.lock().unwrap_or_else(|p| p.into_inner());
                l.get_or_insert_with(|| format!("device lost ({reason:?}): {msg}"));
            });
        }
        Ok(Context {
            device,
            queue,
            info,
            limits,
            timestamps,
            timeout,
            health,
        })
    }

    /// The device's loss, or an error it reported outside a scope, as an EngineError.
    pub fn check(&self) -> Result<(), EngineError> {
        let take = |m: &Mutex<Option<String>>| m.lock().unwrap_or_else(|p| p.into_inner()).clone();
        if let Some(l) = take(&self.health.lost) {
            return Err(EngineError::Device(l));
        }
        if let Some(u) = self
            .health
            .uncaptured
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
        {
            return Err(EngineError::Device(u));
        }
        Ok(())
    }

    /// Runs `f` inside validation and out-of-memory error scopes; an error either scope
    /// caught (or the device's loss) is returned in place of `f`'s result.
    pub fn scoped<T>(
        &self,
        what: &str,
        f: impl FnOnce() -> Result<T, EngineError>,
    ) -> Result<T, EngineError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let r = f();
        let v = pollster::block_on(validation.pop());
        let o = pollster::block_on(oom.pop());
        if v.is_some() || o.is_some() || r.is_err() {
            // A lost device shows first as invalid objects; let its callback run so that
            // the loss is what gets reported.
            let _ = self.device.poll(wgpu::PollType::Poll);
        }
        self.check()?;
        if let Some(e) = v.or(o) {
            return Err(EngineError::Device(format!("{what}: {e}")));
        }
        r
    }

    /// Waits for `submission` at most `self.timeout`.
    pub fn wait(&self, submission: wgpu::SubmissionIndex) -> Result<(), EngineError> {
        let r = self.device.poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: Some(self.timeout),
        });
        self.check()?;
        r.map(|_| ())
            .map_err(|e| EngineError::Device(format!("waiting for the device: {e}")))
    }

    /// Maps `slice` for reading and waits for it (bounded), after `submission`.
    pub fn map_read(
        &self,
        slice: wgpu::BufferSlice<'_>,
        submission: wgpu::SubmissionIndex,
    ) -> Result<(), EngineError> {
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait(submission)?;
        let deadline = Instant::now() + self.timeout;
        loop {
            match rx.try_recv() {
                Ok(Ok(())) => return Ok(()),
                Ok(Err(e)) => return Err(EngineError::Device(format!("reading back: {e}"))),
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    self.check()?;
                    return Err(EngineError::Device(
                        "reading back: the map was dropped".into(),
                    ));
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {
                    if Instant::now() > deadline {
                        return Err(EngineError::Device(format!(
                            "reading back: no answer from the device within {:?}",
                            self.timeout
                        )));
                    }
                    let _ = self.device.poll(wgpu::PollType::Poll);
                    self.check()?;
                    std::thread::sleep(Duration::from_micros(200));
                }
            }
        }
    }
}
