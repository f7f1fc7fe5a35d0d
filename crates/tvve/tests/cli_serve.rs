//! `tvve serve` from the command line: it prints its address, answers `/healthz` and the
//! README's curl example on `/act`, and refuses a folder that is not a run, naming it.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};

use burn::tensor::Device;
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_model::text::Vocabulary;
use tvve_run::checkpoint::{TrainState, save};
use tvve_run::folder::write_run_files;

/// The README's example request body (section "Serving a real robot").
const README_REQUEST: &str = r#"{
  "cameras": [{"name": "overhead", "width": 2, "height": 2,
    "rgb": [200,30,30, 200,30,30, 150,120,90, 150,120,90],
    "depth": [0.5, 0.5, 0.5, null],
    "intrinsics": {"fx": 2.0, "fy": 2.0, "cx": 0.5, "cy": 0.5},
    "extrinsics": [[1,0,0,0.2], [0,-1,0,0], [0,0,-1,1.3], [0,0,0,1]]}],
  "gripper": {"open": true},
  "instruction": "open the drawer"}"#;

/// A scratch run folder, removed when dropped.
struct RunDir(std::path::PathBuf);

impl std::ops::Deref for RunDir {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn tiny_run() -> RunDir {
    let dir = std::env::temp_dir().join(format!("tvve-cli-serve-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let config = ModelConfig::tiny();
    let vocabulary = Vocabulary::from_instructions(["open the drawer", "lift the block"]);
    let tasks = vec!["open_drawer".to_string(), "pick_and_lift".to_string()];
    write_run_files(&dir, &config, &vocabulary, &tasks).unwrap();
    let model = Tvve::new(&config, vocabulary.len(), &Device::flex());
    let state = TrainState {
        stage: 1,
        step: 0,
        seed: 0,
        total_steps: 0,
    };
    save(&dir, &model, b"unused", &state).unwrap();
    RunDir(dir)
}

fn post(addr: &str, path: &str, body: &str) -> (u16, serde_json::Value) {
    let mut s = TcpStream::connect(addr).unwrap();
    let method = if body.is_empty() { "GET" } else { "POST" };
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut raw = String::new();
    s.read_to_string(&mut raw).unwrap();
    let (head, body) = raw.split_once("\r\n\r\n").unwrap();
    let status = head.split(' ').nth(1).unwrap().parse().unwrap();
    (status, serde_json::from_str(body).unwrap())
}

#[test]
fn serves_the_readme_example_and_names_a_bad_run() {
    let run = tiny_run();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args([
            "serve",
            "--run",
            run.to_str().unwrap(),
            "--addr",
            "127.0.0.1:0",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let addr = loop {
        let line = lines
            .next()
            .expect("tvve serve exited before listening")
            .unwrap();
        if let Some(rest) = line.strip_prefix("listening on http://") {
            break rest.split(' ').next().unwrap().to_string();
        }
    };
    let (status, body) = post(&addr, "/healthz", "");
    assert_eq!((status, body), (200, serde_json::json!({"status": "ok"})));
    let (status, reply) = post(&addr, "/act", README_REQUEST);
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!(status, 200, "{reply}");
    assert_eq!(reply["action"].as_array().unwrap().len(), 9);
    assert_eq!(reply["task"], "open_drawer");
    assert_eq!(reply["points"], 3);
    eprintln!("README example reply: {reply}");

    let out = Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args(["serve", "--run", "/no/such/run", "--addr", "127.0.0.1:0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("/no/such/run"), "{err}");
}
