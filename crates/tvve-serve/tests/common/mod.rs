//! Shared fixtures of the server tests: a run folder for an untrained tiny model written the
//! way `tvve train` writes one (so the real load path runs), a server on a free loopback port,
//! a synthetic RGB-D observation (a table and a box seen by two cameras), and a minimal
//! HTTP/1.1 client over `TcpStream`.

#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::time::Duration;

use burn::tensor::Device;
use serde_json::{Value, json};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_model::text::Vocabulary;
use tvve_run::checkpoint::{TrainState, save};
use tvve_run::folder::write_run_files;
use tvve_serve::protocol::encode_frame;
use tvve_serve::{ServeOptions, Server};

/// The run's tasks.
pub const TASKS: [&str; 2] = ["open_drawer", "pick_and_lift"];

/// Image side of the synthetic cameras.
pub const SIDE: usize = 64;

/// The tiny model of the tests (32^2 views, width 32).
pub fn tiny() -> ModelConfig {
    ModelConfig::tiny()
}

/// A scratch run folder, removed when dropped (after the server that reads it, declared later).
pub struct RunDir(PathBuf);

impl std::ops::Deref for RunDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes a run folder (per test process and name) with an untrained tiny model.
pub fn run_dir(name: &str) -> RunDir {
    let dir = std::env::temp_dir().join(format!("tvve-serve-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let config = tiny();
    let vocabulary =
        Vocabulary::from_instructions(["open the drawer", "pick up the red block and lift it"]);
    let tasks: Vec<String> = TASKS.iter().map(|t| t.to_string()).collect();
    write_run_files(&dir, &config, &vocabulary, &tasks).unwrap();
    let device = Device::flex();
    device.seed(7);
    let model = Tvve::new(&config, vocabulary.len(), &device);
    let state = TrainState {
        stage: 1,
        step: 0,
        seed: 7,
        total_steps: 0,
    };
    // Serving reads only the weights; the optimizer file just has to exist.
    save(&dir, &model, b"not used by serve", &state).unwrap();
    RunDir(dir)
}

/// A server for `run` on a free loopback port.
pub fn start(run: &Path, options: ServeOptions) -> Server {
    let addr: SocketAddr = "127.0.0.1:0".parse().unwrap();
    Server::start(run, Device::flex(), addr, options).unwrap()
}

/// One synthetic camera: pixels, calibration.
pub struct SynthCamera {
    pub name: &'static str,
    pub rgb: Vec<u8>,
    pub depth: Vec<f32>,
    pub k: [f64; 4],
    pub extrinsics: [[f64; 4]; 4],
}

/// A table (z = 0.752) with a red box on it, ray-cast from a camera at `eye` looking at the
/// box (OpenCV intrinsics for a 60 degree field of view). Misses are NaN.
pub fn synth_camera(name: &'static str, eye: [f64; 3]) -> SynthCamera {
    use nalgebra::Vector3;
    let e = Vector3::from(eye);
    let target = Vector3::new(0.25, 0.0, 0.752);
    let f = (target - e).normalize();
    let r = f.cross(&Vector3::z()).normalize();
    let d = f.cross(&r); // down = forward x right
    let fx = SIDE as f64 / 2.0 / (30f64.to_radians()).tan();
    let c = (SIDE as f64 - 1.0) / 2.0;
    let (bmin, bmax) = ([0.2, -0.05, 0.752], [0.3, 0.05, 0.852]);
    let mut rgb = vec![0u8; SIDE * SIDE * 3];
    let mut depth = vec![f32::NAN; SIDE * SIDE];
    for v in 0..SIDE {
        for u in 0..SIDE {
            let ray = r * ((u as f64 - c) / fx) + d * ((v as f64 - c) / fx) + f; // camera z = 1
            let mut best: Option<(f64, [u8; 3])> = None;
            if ray.z < 0.0 {
                let t = (0.752 - e.z) / ray.z;
                let p = e + ray * t;
                if p.x.abs() < 1.0 && p.y.abs() < 1.0 {
                    best = Some((t, [150, 120, 90]));
                }
            }
            // Slab test for the box.
            let (mut t0, mut t1) = (0f64, f64::INFINITY);
            for a in 0..3 {
                let (o, dir) = (e[a], ray[a]);
                let (lo, hi) = ((bmin[a] - o) / dir, (bmax[a] - o) / dir);
                t0 = t0.max(lo.min(hi));
                t1 = t1.min(lo.max(hi));
            }
            if t0 <= t1 && best.is_none_or(|(t, _)| t0 < t) {
                best = Some((t0, [200, 30, 30]));
            }
            if let Some((t, colour)) = best {
                let i = v * SIDE + u;
                depth[i] = t as f32; // ray scaled to camera z = 1, so t is the depth
                rgb[3 * i..3 * i + 3].copy_from_slice(&colour);
            }
        }
    }
    let extrinsics = [
        [r.x, d.x, f.x, e.x],
        [r.y, d.y, f.y, e.y],
        [r.z, d.z, f.z, e.z],
        [0.0, 0.0, 0.0, 1.0],
    ];
    SynthCamera {
        name,
        rgb,
        depth,
        k: [fx, fx, c, c],
        extrinsics,
    }
}

/// Two cameras on the synthetic scene.
pub fn scene() -> Vec<SynthCamera> {
    vec![
        synth_camera("front", [1.1, 0.0, 1.4]),
        synth_camera("overhead", [0.0, 0.3, 1.8]),
    ]
}

fn camera_fields(c: &SynthCamera) -> Value {
    json!({"name": c.name, "width": SIDE, "height": SIDE,
        "intrinsics": {"fx": c.k[0], "fy": c.k[1], "cx": c.k[2], "cy": c.k[3]},
        "extrinsics": c.extrinsics})
}

/// The JSON request for `cameras` (NaN depth as null).
pub fn json_request(cameras: &[SynthCamera], extra: Value) -> Value {
    let cams: Vec<Value> = cameras
        .iter()
        .map(|c| {
            let mut v = camera_fields(c);
            v["rgb"] = json!(c.rgb);
            let depth: Vec<Option<f32>> = c
                .depth
                .iter()
                .map(|d| (!d.is_nan()).then_some(*d))
                .collect();
            v["depth"] = json!(depth);
            v
        })
        .collect();
    let mut r = json!({"cameras": cams, "gripper": {"open": true},
        "instruction": "pick up the red block and lift it"});
    if let (Some(r), Some(extra)) = (r.as_object_mut(), extra.as_object()) {
        for (k, v) in extra {
            r.insert(k.clone(), v.clone());
        }
    }
    r
}

/// The same request in the binary encoding.
pub fn binary_request(cameras: &[SynthCamera], extra: Value) -> Vec<u8> {
    let mut payload = Vec::new();
    let mut header = json_request(&[], extra);
    let cams: Vec<Value> = cameras
        .iter()
        .map(|c| {
            let mut v = camera_fields(c);
            v["rgb"] = json!({"offset": payload.len(), "len": c.rgb.len(), "dtype": "u8"});
            payload.extend_from_slice(&c.rgb);
            v["depth"] = json!({"offset": payload.len(), "len": c.depth.len(), "dtype": "f32"});
            payload.extend(c.depth.iter().flat_map(|d| d.to_le_bytes()));
            v
        })
        .collect();
    header["cameras"] = json!(cams);
    encode_frame(&serde_json::to_vec(&header).unwrap(), &payload)
}

/// A reply: status and JSON body.
#[derive(Debug)]
pub struct Reply {
    pub status: u16,
    pub body: Value,
}

/// One HTTP/1.1 request (`Connection: close`), the whole body sent, the whole reply read.
pub fn http(addr: SocketAddr, method: &str, path: &str, content_type: &str, body: &[u8]) -> Reply {
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: {content_type}\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    exchange(addr, head.as_bytes(), body)
}

/// Sends `head` and then `body` (ignoring a server that stops reading), reads the reply.
pub fn exchange(addr: SocketAddr, head: &[u8], body: &[u8]) -> Reply {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    s.write_all(head).unwrap();
    let _ = s.write_all(body);
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    parse_reply(&raw)
}

fn parse_reply(raw: &[u8]) -> Reply {
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .unwrap_or_else(|| panic!("no header end in {:?}", String::from_utf8_lossy(raw)));
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    let status: u16 = head.split(' ').nth(1).unwrap().parse().unwrap();
    let mut body = raw[split + 4..].to_vec();
    if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        body = dechunk(&body);
    }
    let body = serde_json::from_slice(&body)
        .unwrap_or_else(|_| Value::String(String::from_utf8_lossy(&body).to_string()));
    Reply { status, body }
}

fn dechunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let Some(end) = b.windows(2).position(|w| w == b"\r\n") else {
            return out;
        };
        let n = usize::from_str_radix(String::from_utf8_lossy(&b[..end]).trim(), 16).unwrap_or(0);
        if n == 0 {
            return out;
        }
        out.extend_from_slice(&b[end + 2..end + 2 + n]);
        b = &b[end + 4 + n..];
    }
}

/// POST /act with a JSON body.
pub fn act_json(addr: SocketAddr, request: &Value) -> Reply {
    http(
        addr,
        "POST",
        "/act",
        "application/json",
        &serde_json::to_vec(request).unwrap(),
    )
}

/// POST /act with a binary body.
pub fn act_binary(addr: SocketAddr, body: &[u8]) -> Reply {
    http(addr, "POST", "/act", "application/x-tvve", body)
}

/// The reply's action, checked to be 9 finite numbers.
pub fn action(reply: &Reply) -> Vec<f64> {
    assert_eq!(reply.status, 200, "{}", reply.body);
    let a: Vec<f64> = reply.body["action"]
        .as_array()
        .unwrap_or_else(|| panic!("no action in {}", reply.body))
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(a.len(), 9, "{a:?}");
    assert!(a.iter().all(|v| v.is_finite()), "{a:?}");
    a
}
