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

/// `--precision` of the commands that only run inference (eval, serve, bench model).
#[derive(Debug, Clone, Args)]
pub struct PrecisionArg {
    /// Precision of the linear layers' products on the CPU: `f32` (default) or `bf16` (bf16
    /// operands with f32 sums, on CPUs with AVX-512 BF16; inference only, measured against
    /// f32 in docs/benchmarks.md). Attention, convolutions and everything else stay f32.
    #[arg(long, default_value = "f32", value_name = "f32|bf16")]
    pub precision: String,
}

impl PrecisionArg {
    /// Applies the precision to this process (an error naming the value where it is unknown
    /// or the CPU lacks it; bf16 with `--device vulkan` is refused, as only the CPU has it).
    pub fn apply(&self, device: &DeviceArg) -> Result<()> {
        use tvve_model::fused::{InferencePrecision, set_inference_precision};
        let precision = InferencePrecision::parse(&self.precision)
            .map_err(|e| anyhow::anyhow!("--precision: {e}"))?;
        if precision != InferencePrecision::F32 && device.device != ComputeDevice::Cpu {
            anyhow::bail!(
                "--precision {precision} runs on the CPU only, not --device {}",
                device.name()
            );
        }
        set_inference_precision(precision).map_err(|e| anyhow::anyhow!("--precision: {e}"))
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
