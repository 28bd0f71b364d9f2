//! The OpenAI-compatible HTTP backend against a real HTTP server this test starts on
//! 127.0.0.1, playing an OpenAI-compatible endpoint with scripted answers: the requests
//! (headers, JSON body, images), good and malformed answers, 429 with Retry-After, 500s,
//! timeouts, a refused connection, and the response cache.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use oon_config::LlmConfig;
use oon_core::{Commonsense, CommonsenseError, RgbImage};
use oon_llm::{CacheMode, OpenAiBackend, ResponseCache};
use serde_json::{Value, json};

/// What the test server answers to one request.
#[derive(Clone)]
enum Reply {
    /// A chat completion whose message content is this text.
    Content(String),
    /// Any status, extra headers and body.
    Raw(u16, Vec<(String, String)>, String),
    /// Waits, then answers.
    Late(Duration, Box<Reply>),
}

fn content(v: Value) -> Reply {
    Reply::Content(v.to_string())
}

/// A request as the server saw it.
#[derive(Debug, Clone)]
struct Seen {
    path: String,
    headers: Vec<(String, String)>,
    body: Value,
}

impl Seen {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

/// The test server: answers requests in order from its script (the last reply repeats).
struct Server {
    url: String,
    seen: Arc<Mutex<Vec<Seen>>>,
}

fn handle(stream: TcpStream, script: &Mutex<Vec<Reply>>, seen: &Mutex<Vec<Seen>>) {
    let mut reader = BufReader::new(stream.try_clone().expect("clone"));
    let mut line = String::new();
    if reader.read_line(&mut line).is_err() || line.is_empty() {
        return;
    }
    let path = line.split_whitespace().nth(1).unwrap_or("").to_owned();
    let mut headers = Vec::new();
    loop {
        let mut h = String::new();
        if reader.read_line(&mut h).is_err() || h.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = h.split_once(':') {
            headers.push((k.trim().to_owned(), v.trim().to_owned()));
        }
    }
    let len: usize = headers
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case("content-length"))
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(0);
    let mut body = vec![0; len];
    if reader.read_exact(&mut body).is_err() {
        return;
    }
    seen.lock().expect("lock").push(Seen {
        path,
        headers,
        body: serde_json::from_slice(&body).unwrap_or(Value::Null),
    });
    let reply = {
        let mut s = script.lock().expect("lock");
        if s.len() > 1 {
            s.remove(0)
        } else {
            s[0].clone()
        }
    };
    let mut reply = reply;
    while let Reply::Late(d, r) = reply {
        std::thread::sleep(d);
        reply = *r;
    }
    let (status, extra, body) = match reply {
        Reply::Content(c) => (
            200,
            Vec::new(),
            json!({"choices": [{"index": 0, "message": {"role": "assistant", "content": c}}]})
                .to_string(),
        ),
        Reply::Raw(s, h, b) => (s, h, b),
        Reply::Late(..) => unreachable!("unwrapped above"),
    };
    let mut out = stream;
    let mut head = format!(
        "HTTP/1.1 {status} X\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n",
        body.len()
    );
    for (k, v) in extra {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    let _ = out.write_all(head.as_bytes());
    let _ = out.write_all(body.as_bytes());
}

fn serve(script: Vec<Reply>) -> Server {
    let listener = TcpListener::bind("127.0.0.1:0").expect("binds");
    let url = format!("http://{}/v1", listener.local_addr().expect("addr"));
    let seen = Arc::new(Mutex::new(Vec::new()));
    let script = Arc::new(Mutex::new(script));
    let log = seen.clone();
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let (script, log) = (script.clone(), log.clone());
            std::thread::spawn(move || handle(stream, &script, &log));
        }
    });
    Server { url, seen }
}

/// A fake fallback for this test: always the last option, never a carrier.
struct FakeFallback;
impl Commonsense for FakeFallback {
    fn name(&self) -> &str {
        "fake-fallback"
    }
    fn is_carrier(&self, _: &[&str]) -> Result<bool, CommonsenseError> {
        Ok(false)
    }
    fn rank_carriers_in_room(
        &self,
        _: &str,
        c: &[Vec<String>],
        _: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError> {
        Ok((0..c.len()).map(|i| i as f32).collect())
    }
    fn room_type(&self, _: &[&str], r: &[String]) -> Result<usize, CommonsenseError> {
        Ok(r.len().saturating_sub(1))
    }
}

fn cfg() -> LlmConfig {
    LlmConfig {
        model: "test-model".to_owned(),
        timeout_s: 2.0,
        max_retries: 2,
        backoff_s: 0.05,
        ..LlmConfig::default()
    }
}

fn backend(url: &str, cfg: &LlmConfig, cache: Option<ResponseCache>) -> OpenAiBackend {
    OpenAiBackend::new(
        cfg,
        url,
        Some("test-key".to_owned()),
        Arc::new(FakeFallback),
        cache,
    )
}

fn carriers() -> Vec<Vec<String>> {
    ["dining table", "sink", "bed"]
        .iter()
        .map(|c| vec![(*c).to_owned()])
        .collect()
}

#[test]
fn a_good_answer_and_the_request_it_came_from() {
    let server = serve(vec![content(json!({"carrier": 1}))]);
    let b = backend(&server.url, &cfg(), None);
    assert_eq!(
        b.choose_carrier("a dirty plate", &carriers())
            .expect("answers"),
        1
    );
    let seen = server.seen.lock().expect("lock").clone();
    assert_eq!(seen.len(), 1);
    let r = &seen[0];
    assert_eq!(r.path, "/v1/chat/completions");
    assert_eq!(r.header("authorization"), Some("Bearer test-key"));
    assert!(
        r.header("content-type")
            .is_some_and(|c| c.contains("application/json"))
    );
    assert_eq!(r.body["model"], "test-model");
    assert_eq!(r.body["temperature"], 0);
    assert_eq!(r.body["response_format"]["type"], "json_object");
    assert_eq!(r.body["messages"][0]["role"], "system");
    let question = r.body["messages"][1]["content"][0]["text"]
        .as_str()
        .expect("text");
    assert!(
        question.contains("a dirty plate") && question.contains("1: sink"),
        "{question}"
    );
    assert_eq!(b.stats().fallbacks, 0);
    assert_eq!(b.name(), "openai:test-model");
}

#[test]
fn nonsense_is_asked_again_once_with_the_error_then_falls_back() {
    // Not JSON, then a good answer: one retry with the error stated.
    let server = serve(vec![
        Reply::Content("the sink, probably".to_owned()),
        content(json!({"carrier": 2})),
    ]);
    let b = backend(&server.url, &cfg(), None);
    assert_eq!(
        b.choose_carrier("a pillow", &carriers()).expect("answers"),
        2
    );
    let seen = server.seen.lock().expect("lock").clone();
    assert_eq!(seen.len(), 2);
    let last = seen[1].body["messages"].as_array().expect("messages");
    assert!(
        last.last()
            .expect("a message")
            .to_string()
            .contains("could not be read")
    );
    assert_eq!((b.stats().invalid_answers, b.stats().fallbacks), (1, 0));

    // A carrier that is not in the list, twice: the fallback answers, counted.
    let server = serve(vec![content(json!({"carrier": 7}))]);
    let b = backend(&server.url, &cfg(), None);
    assert_eq!(
        b.choose_carrier("a pillow", &carriers()).expect("answers"),
        2,
        "the fallback's"
    );
    let seen = server.seen.lock().expect("lock").clone();
    assert_eq!(seen.len(), 2);
    assert!(
        seen[1].body.to_string().contains("numbered 0 to 2"),
        "the error is stated"
    );
    assert_eq!((b.stats().invalid_answers, b.stats().fallbacks), (2, 1));

    // Every question validates its own shape.
    let server = serve(vec![content(json!({"ranking": [2, 0, 9]}))]);
    let b = backend(&server.url, &cfg(), None);
    let fallback_ranks = FakeFallback.rank_carriers("x", &carriers()).expect("ranks");
    assert_eq!(
        b.rank_carriers("x", &carriers()).expect("ranks"),
        fallback_ranks
    );
    let server = serve(vec![content(json!({"ranking": [2, 0]}))]);
    let b = backend(&server.url, &cfg(), None);
    let r = b.rank_carriers("x", &carriers()).expect("ranks");
    assert!(r[2] > r[0] && r[0] > r[1], "{r:?}");
    let server = serve(vec![
        content(json!({"carrier": "yes"})),
        content(json!({"carrier": true})),
    ]);
    let b = backend(&server.url, &cfg(), None);
    assert!(b.is_carrier(&["wooden table"]).expect("answers"));
    let server = serve(vec![content(json!({"room": 0}))]);
    let b = backend(&server.url, &cfg(), None);
    let rooms = ["Kitchen".to_owned(), "Bedroom".to_owned()];
    assert_eq!(b.room_type(&["fridge"], &rooms).expect("answers"), 0);
}

#[test]
fn rate_limits_and_server_errors_are_retried_with_backoff() {
    let server = serve(vec![
        Reply::Raw(
            429,
            vec![("Retry-After".to_owned(), "1".to_owned())],
            "{}".to_owned(),
        ),
        content(json!({"carrier": 0})),
    ]);
    let b = backend(&server.url, &cfg(), None);
    let t0 = Instant::now();
    assert_eq!(b.choose_carrier("a mug", &carriers()).expect("answers"), 0);
    assert!(
        t0.elapsed() >= Duration::from_millis(950),
        "Retry-After honoured"
    );
    assert_eq!((b.stats().requests, b.stats().retries), (2, 1));

    let server = serve(vec![
        Reply::Raw(500, Vec::new(), "oops".to_owned()),
        Reply::Raw(503, Vec::new(), "busy".to_owned()),
        content(json!({"carrier": 2})),
    ]);
    let b = backend(&server.url, &cfg(), None);
    assert_eq!(b.choose_carrier("a mug", &carriers()).expect("answers"), 2);
    assert_eq!(
        (b.stats().requests, b.stats().retries, b.stats().fallbacks),
        (3, 2, 0)
    );

    // More 500s than retries: the fallback answers.
    let server = serve(vec![Reply::Raw(500, Vec::new(), "oops".to_owned())]);
    let b = backend(&server.url, &cfg(), None);
    assert_eq!(b.choose_carrier("a mug", &carriers()).expect("answers"), 2);
    assert_eq!((b.stats().requests, b.stats().fallbacks), (3, 1));

    // A 400 is not retried.
    let server = serve(vec![Reply::Raw(400, Vec::new(), "bad model".to_owned())]);
    let b = backend(&server.url, &cfg(), None);
    b.choose_carrier("a mug", &carriers()).expect("answers");
    assert_eq!(b.stats().requests, 1);
}

#[test]
fn timeouts_and_refused_connections_fall_back() {
    let server = serve(vec![Reply::Late(
        Duration::from_secs(3),
        Box::new(content(json!({"carrier": 0}))),
    )]);
    let quick = LlmConfig {
        timeout_s: 0.3,
        max_retries: 1,
        ..cfg()
    };
    let b = backend(&server.url, &quick, None);
    let t0 = Instant::now();
    assert_eq!(
        b.choose_carrier("a mug", &carriers()).expect("answers"),
        2,
        "the fallback's"
    );
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    assert_eq!((b.stats().requests, b.stats().fallbacks), (2, 1));

    let port = {
        let l = TcpListener::bind("127.0.0.1:0").expect("binds");
        l.local_addr().expect("addr").port()
    };
    let b = backend(&format!("http://127.0.0.1:{port}/v1"), &cfg(), None);
    assert_eq!(b.choose_carrier("a mug", &carriers()).expect("answers"), 2);
    assert_eq!((b.stats().requests, b.stats().fallbacks), (3, 1));
}

#[test]
fn images_go_as_png_data_urls() {
    use base64::Engine;
    let server = serve(vec![content(json!({"match": 0.9}))]);
    let b = backend(&server.url, &cfg(), None);
    let crop = RgbImage::filled(8, 6, [200, 10, 10]);
    let goal = RgbImage::filled(4, 4, [10, 10, 200]);
    assert_eq!(
        b.compare_images("the red mug", Some(&goal), &crop),
        Some(0.9)
    );
    let seen = server.seen.lock().expect("lock").clone();
    let parts = seen[0].body["messages"][1]["content"]
        .as_array()
        .expect("parts")
        .clone();
    let urls: Vec<&str> = parts
        .iter()
        .filter(|p| p["type"] == "image_url")
        .filter_map(|p| p["image_url"]["url"].as_str())
        .collect();
    assert_eq!(urls.len(), 2);
    for u in urls {
        let b64 = u
            .strip_prefix("data:image/png;base64,")
            .expect("a PNG data URL");
        let png = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .expect("base64");
        assert_eq!(&png[..4], b"\x89PNG");
    }
    // Out of range: asked again, then no answer (no offline image fallback).
    let server = serve(vec![content(json!({"match": 3}))]);
    let b = backend(&server.url, &cfg(), None);
    assert_eq!(b.compare_images("the red mug", None, &crop), None);
    assert_eq!(b.stats().fallbacks, 1);
}

#[test]
fn cached_answers_are_not_asked_again() {
    let dir = tempfile::tempdir().expect("tempdir");
    let server = serve(vec![content(json!({"carrier": 1}))]);
    let cache = ResponseCache::new(dir.path(), CacheMode::Write);
    let b = backend(&server.url, &cfg(), Some(cache.clone()));
    assert_eq!(b.choose_carrier("a mug", &carriers()).expect("answers"), 1);
    assert_eq!(b.choose_carrier("a mug", &carriers()).expect("answers"), 1);
    assert_eq!(server.seen.lock().expect("lock").len(), 1);
    assert_eq!(b.stats().cached, 1);
    // A new client reads the same cache: no request at all, even with no server.
    let b = backend(
        "http://127.0.0.1:9/v1",
        &cfg(),
        Some(ResponseCache::new(dir.path(), CacheMode::Read)),
    );
    assert_eq!(b.choose_carrier("a mug", &carriers()).expect("answers"), 1);
    assert_eq!(b.stats().requests, 0);
}
