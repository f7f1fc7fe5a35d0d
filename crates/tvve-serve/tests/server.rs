//! The server end to end over loopback with a real (untrained, tiny) run folder: routes, the two
//! encodings agreeing, a load test with malformed requests interleaved, the full queue and the
//! timeout. Run with `cargo test -p tvve-serve --test server -- --nocapture` to see the latency
//! percentiles.

mod common;

use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use common::*;
use serde_json::json;
use tvve_serve::ServeOptions;

#[test]
fn health_info_and_unknown_routes() {
    let run = run_dir("routes");
    let server = start(&run, ServeOptions::default());
    let addr = server.addr();
    let r = http(addr, "GET", "/healthz", "application/json", b"");
    assert_eq!((r.status, &r.body), (200, &json!({"status": "ok"})));
    let r = http(addr, "GET", "/info", "application/json", b"");
    assert_eq!(r.status, 200);
    assert_eq!(r.body["tasks"], json!(TASKS));
    assert_eq!(r.body["model"]["name"], "tiny");
    assert_eq!(r.body["model"]["image_size"], 32);
    assert_eq!(r.body["queue"], 8);
    assert_eq!(r.body["max_body_bytes"], 64 << 20);
    assert_eq!(
        r.body["scene_bounds"],
        json!([-0.3, -0.5, 0.6, 0.7, 0.5, 1.6])
    );
    let r = http(addr, "GET", "/nope", "application/json", b"");
    assert_eq!(r.status, 404);
    assert!(r.body["error"].as_str().unwrap().contains("POST /act"));
    server.stop().unwrap();
}

#[test]
fn json_and_binary_encodings_give_the_same_action() {
    let run = run_dir("encodings");
    let server = start(&run, ServeOptions::default());
    let addr = server.addr();
    let cams = scene();
    let j = act_json(addr, &json_request(&cams, json!({})));
    let b = act_binary(addr, &binary_request(&cams, json!({})));
    assert_eq!(action(&j), action(&b));
    assert_eq!(j.body["virtual_cameras"], b.body["virtual_cameras"]);
    assert_eq!(j.body["points"], b.body["points"]);
    assert_eq!(j.body["task"], "pick_and_lift");
    assert_eq!(j.body["task_inferred"], true);
    assert_eq!(j.body["cameras_used"], json!(["front", "overhead"]));
    let k = tiny().mvep.views;
    assert_eq!(j.body["virtual_cameras"].as_array().unwrap().len(), k);
    assert_eq!(j.body["view_params"].as_array().unwrap().len(), k);
    for key in [
        "stage1_render",
        "mvt1",
        "mvep",
        "stage2_render",
        "mvt2_head",
        "point_cloud",
        "queue_wait",
        "total",
    ] {
        assert!(j.body["timings_ms"][key].as_f64().unwrap() >= 0.0, "{key}");
    }
    // Fixed views have no view parameters; random views are a function of the seed.
    let fixed = act_json(
        addr,
        &json_request(&cams, json!({"views": "fixed", "task": "open_drawer"})),
    );
    action(&fixed);
    assert_eq!(fixed.body["task_inferred"], false);
    assert!(
        fixed.body["view_params"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v.is_null())
    );
    let random = |seed: u64| {
        let r = act_binary(
            addr,
            &binary_request(&cams, json!({"views": "random", "seed": seed})),
        );
        action(&r);
        r.body["virtual_cameras"].clone()
    };
    assert_eq!(random(5), random(5));
    assert_ne!(random(5), random(6));
    server.stop().unwrap();
}

/// The malformed requests of the load test, and the status each must get.
fn malformed(
    kind: usize,
    addr: std::net::SocketAddr,
    cams: &[SynthCamera],
) -> (u16, Option<String>, Reply) {
    let good = || json_request(cams, json!({}));
    match kind % 7 {
        0 => {
            let mut r = good();
            r["cameras"][1]["depth"].as_array_mut().unwrap().pop();
            (422, Some("cameras[1].depth".into()), act_json(addr, &r))
        }
        1 => {
            // What Python's json.dumps writes for a NaN.
            let mut r = good();
            r["cameras"][0]["extrinsics"][0][3] = json!("NAN_HERE");
            let text = serde_json::to_string(&r)
                .unwrap()
                .replace("\"NAN_HERE\"", "NaN");
            let reply = http(addr, "POST", "/act", "application/json", text.as_bytes());
            (400, Some("cameras[0].extrinsics".into()), reply)
        }
        2 => {
            let mut r = good();
            r.as_object_mut().unwrap().remove("instruction");
            (422, Some("instruction".into()), act_json(addr, &r))
        }
        3 => {
            let r = json_request(cams, json!({"task": "fly_to_the_moon"}));
            (422, Some("task".into()), act_json(addr, &r))
        }
        4 => {
            // Declared over the limit: refused before the body is read.
            let head = format!(
                "POST /act HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
                 Content-Length: {}\r\nConnection: close\r\n\r\n",
                2 << 20
            );
            (
                413,
                Some("body".into()),
                exchange(addr, head.as_bytes(), b""),
            )
        }
        5 => {
            let mut cams = scene();
            cams[0].depth[100] = f32::INFINITY;
            (
                422,
                Some("cameras[0].depth".into()),
                act_binary(addr, &binary_request(&cams, json!({}))),
            )
        }
        _ => {
            let body = serde_json::to_vec(&good()).unwrap();
            (
                415,
                Some("Content-Type".into()),
                http(addr, "POST", "/act", "text/plain", &body),
            )
        }
    }
}

#[test]
fn load_test_8_clients_200_requests_with_malformed_ones_interleaved() {
    const CLIENTS: usize = 8;
    const PER_CLIENT: usize = 25;
    let run = run_dir("load");
    let options = ServeOptions {
        max_body_bytes: 1 << 20,
        ..ServeOptions::default()
    };
    let server = start(&run, options);
    let addr = server.addr();
    let cams = Arc::new(scene());
    let body = Arc::new(serde_json::to_vec(&json_request(&cams, json!({}))).unwrap());
    let binary = Arc::new(binary_request(&cams, json!({})));
    let started = Instant::now();
    let handles: Vec<_> = (0..CLIENTS)
        .map(|client| {
            let (cams, body, binary) = (cams.clone(), body.clone(), binary.clone());
            std::thread::spawn(move || {
                let mut latencies = Vec::new();
                let mut actions = Vec::new();
                let mut bad = 0;
                for i in 0..PER_CLIENT {
                    let t = Instant::now();
                    let reply = if (client + i) % 2 == 0 {
                        http(addr, "POST", "/act", "application/json", &body)
                    } else {
                        act_binary(addr, &binary)
                    };
                    latencies.push(t.elapsed());
                    actions.push(action(&reply));
                    if i % 4 == 1 {
                        let (status, field, reply) = malformed(client * 7 + bad, addr, &cams);
                        assert_eq!(
                            reply.status,
                            status,
                            "malformed kind {}: {}",
                            (client * 7 + bad) % 7,
                            reply.body
                        );
                        let got = reply.body["field"].as_str().unwrap_or_default();
                        assert!(
                            got.starts_with(field.as_deref().unwrap_or("")),
                            "{}",
                            reply.body
                        );
                        assert!(reply.body["error"].is_string(), "{}", reply.body);
                        bad += 1;
                    }
                }
                (latencies, actions, bad)
            })
        })
        .collect();
    let mut latencies = Vec::new();
    let mut actions = Vec::new();
    let mut bad = 0;
    for h in handles {
        let (l, a, b) = h.join().expect("a client failed");
        latencies.extend(l);
        actions.extend(a);
        bad += b;
    }
    let wall = started.elapsed();
    assert_eq!(actions.len(), CLIENTS * PER_CLIENT, "a request was lost");
    // The same observation gives the same action, whichever client, encoding or load.
    assert!(
        actions.iter().all(|a| a == &actions[0]),
        "actions differ under load"
    );
    latencies.sort();
    let pct = |p: f64| latencies[((latencies.len() - 1) as f64 * p).round() as usize];
    eprintln!(
        "load test: {} good /act requests ({} malformed interleaved) from {CLIENTS} clients in {:.1} s: \
         p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        actions.len(),
        bad,
        wall.as_secs_f64(),
        pct(0.5).as_secs_f64() * 1e3,
        pct(0.99).as_secs_f64() * 1e3,
        latencies.last().unwrap().as_secs_f64() * 1e3,
    );
    // Still serving.
    action(&act_json(addr, &json_request(&cams, json!({}))));
    server.stop().unwrap();
}

#[test]
fn a_full_queue_answers_503_at_once_and_nothing_hangs() {
    const CLIENTS: usize = 12;
    let run = run_dir("queue");
    let options = ServeOptions {
        queue: 1,
        ..ServeOptions::default()
    };
    let server = start(&run, options);
    let addr = server.addr();
    let body = Arc::new(binary_request(&scene(), json!({})));
    let barrier = Arc::new(Barrier::new(CLIENTS));
    let started = Instant::now();
    let handles: Vec<_> = (0..CLIENTS)
        .map(|_| {
            let (body, barrier) = (body.clone(), barrier.clone());
            std::thread::spawn(move || {
                barrier.wait();
                (0..3)
                    .map(|_| {
                        let t = Instant::now();
                        let r = act_binary(addr, &body);
                        (r, t.elapsed())
                    })
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let replies: Vec<_> = handles
        .into_iter()
        .flat_map(|h| h.join().unwrap())
        .collect();
    let ok = replies.iter().filter(|(r, _)| r.status == 200).count();
    let full: Vec<_> = replies.iter().filter(|(r, _)| r.status == 503).collect();
    assert_eq!(ok + full.len(), replies.len(), "only 200 or 503 expected");
    assert!(ok >= 1 && !full.is_empty(), "{ok} ok, {} full", full.len());
    for (r, _) in &full {
        assert!(
            r.body["error"].as_str().unwrap().contains("queue is full"),
            "{}",
            r.body
        );
    }
    assert!(started.elapsed() < Duration::from_secs(60));
    eprintln!(
        "queue 1, {CLIENTS} clients x 3: {ok} answered, {} refused with 503",
        full.len()
    );
    action(&act_binary(addr, &body));
    server.stop().unwrap();
}

#[test]
fn a_request_past_the_timeout_is_504_and_the_server_goes_on() {
    let run = run_dir("timeout");
    let options = ServeOptions {
        timeout: Duration::from_nanos(1),
        ..ServeOptions::default()
    };
    let server = start(&run, options);
    let addr = server.addr();
    let body = binary_request(&scene(), json!({}));
    for _ in 0..3 {
        let r = act_binary(addr, &body);
        assert_eq!(r.status, 504, "{}", r.body);
        assert!(
            r.body["error"].as_str().unwrap().contains("timeout"),
            "{}",
            r.body
        );
    }
    let r = http(addr, "GET", "/healthz", "application/json", b"");
    assert_eq!(r.status, 200);
    server.stop().unwrap();
}
