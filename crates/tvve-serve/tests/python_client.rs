//! `examples/python_client.py` against a live server: the documented client builds its
//! synthetic observation, sends it in both encodings and gets the same action. Needs `python3`
//! with NumPy (`.ci/run` installs NumPy). In CI (`CI` set, as `.ci/run` runs) their absence is
//! a failure, so that a green CI means the client ran; elsewhere the test says it was skipped.

mod common;

use std::path::Path;
use std::process::Command;

use tvve_serve::ServeOptions;

/// Whether this run is CI's: `CI` set to anything but empty, `0` or `false`.
fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !matches!(v.as_str(), "" | "0" | "false"))
}

/// Why the client cannot run here (no `python3`, or no NumPy for it), if it cannot.
fn missing_python() -> Option<String> {
    match Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
    {
        Err(e) => Some(format!("python3 does not start: {e}")),
        Ok(o) if !o.status.success() => Some(format!(
            "python3 cannot import numpy: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Ok(_) => None,
    }
}

#[test]
fn the_python_client_gets_the_same_action_in_both_encodings() {
    if let Some(why) = missing_python() {
        assert!(
            !in_ci(),
            "CI must run the Python client ({why}); .ci/run installs NumPy"
        );
        eprintln!("skipped: {why}");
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
