//! Which processor runs the model (`--device`): `cpu`, burn's pure-Rust `flex` backend with
//! this project's fused kernels (the default, and the only one a default build has), or
//! `vulkan`, burn's wgpu backend pinned to Vulkan (a build with `--features vulkan`). The
//! model, its checkpoints and every command are the same on both; only the tensors' device
//! differs. The fused ops fall back to standard ops on Vulkan (`tvve_model::fused`).

use anyhow::Result;
use burn::tensor::Device;
use clap::{Args, ValueEnum};

/// `--device` of the commands that run the model.
#[derive(Debug, Clone, Copy, Args)]
pub struct DeviceArg {
    /// Where the model runs: `cpu` (default) or `vulkan` (the first Vulkan adapter wgpu
    /// prefers, a GPU before a software device such as Mesa's lavapipe; needs a build with
    /// `--features vulkan`; `CUBECL_WGPU_DEFAULT_DEVICE` picks another adapter).
    #[arg(long, value_enum, default_value_t = ComputeDevice::Cpu)]
    pub device: ComputeDevice,
}

impl DeviceArg {
    /// The burn device (see [`ComputeDevice::device`]).
    pub fn burn_device(&self) -> Result<Device> {
        self.device.device()
    }

    /// The name `--device` took.
    pub fn name(&self) -> &'static str {
        self.device.name()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ComputeDevice {
    /// burn's `flex` CPU backend with the fused kernels.
    Cpu,
    /// burn's wgpu backend on Vulkan (a build with `--features vulkan`).
    Vulkan,
}

impl ComputeDevice {
    /// The name `--device` takes, as reports print it.
    pub fn name(self) -> &'static str {
        match self {
            ComputeDevice::Cpu => "cpu",
            ComputeDevice::Vulkan => "vulkan",
        }
    }

    /// The burn device for inference (wrap with `.autodiff()` to train). The first Vulkan call
    /// acquires the adapter; a machine without one is an error that says what to install.
    pub fn device(self) -> Result<Device> {
        match self {
            ComputeDevice::Cpu => Ok(Device::flex()),
            ComputeDevice::Vulkan => vulkan(),
        }
    }
}

#[cfg(feature = "vulkan")]
fn vulkan() -> Result<Device> {
    use std::sync::OnceLock;

    use burn::tensor::wgpu::WgpuBackend;

    // wgpu's runtime is initialised once per process and refuses a second `init`; a server or
    // a quickstart asks for the device more than once.
    static DEVICE: OnceLock<Result<Device, String>> = OnceLock::new();
    DEVICE
        .get_or_init(|| {
            Device::wgpu_options()
                .graphics_api(WgpuBackend::Vulkan)
                .init()
                .map_err(|e| e.to_string())
        })
        .clone()
        .map_err(|e| {
            anyhow::anyhow!(
                "--device vulkan: no usable Vulkan adapter ({e}); install a GPU's Vulkan \
                 driver, or Mesa's software device (Debian: mesa-vulkan-drivers libvulkan1)"
            )
        })
}

#[cfg(not(feature = "vulkan"))]
fn vulkan() -> Result<Device> {
    anyhow::bail!(
        "--device vulkan: this tvve was built without the Vulkan backend; rebuild with \
         `cargo build --release --features vulkan`"
    )
}
