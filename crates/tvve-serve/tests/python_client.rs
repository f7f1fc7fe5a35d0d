//! `examples/python_client.py` against a live server: the documented client builds its
//! synthetic observation, sends it in both encodings and gets the same action. Needs `python3`
//! with NumPy; skipped with a note where they are missing.

mod common;

use std::path::Path;
use std::process::Command;

use tvve_serve::ServeOptions;

#[test]
fn the_python_client_gets_the_same_action_in_both_encodings() {
    let numpy = Command::new("python3")
        .args(["-c", "import numpy"])
        .output();
    if !numpy.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: python3 with numpy is not available");
        return;
    }
    let run = common::run_dir("python");
    let server = common::start(&run, ServeOptions::default());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/python_client.py");
    let out = Command::new("python3")
        .arg(&script)
        .args(["--url", &format!("http://{}", server.addr())])
        .output()
        .expect("python3 runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}{stderr}");
    assert!(out.status.success(), "the client failed: {stdout}{stderr}");
    assert!(
        stdout.contains("same action from both encodings: True"),
        "{stdout}"
    );
    assert!(stdout.contains("task pick_and_lift (inferred)"), "{stdout}");
    server.stop().unwrap();
}
