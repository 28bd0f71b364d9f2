//! The OpenAI-compatible HTTP backend (OpenAI, vLLM, Ollama, llama.cpp's server, …): chat
//! completions with JSON answers, images as base64 PNG data URLs.
//!
//! Every question is asked for a JSON object of a given shape. A request that fails
//! (connection refused, timeout, 429, 5xx) is retried up to `max_retries` times, waiting
//! `backoff_s` doubled each time, or what a 429's `Retry-After` says (capped at
//! `max_retry_after_s`). An answer that is not valid JSON of the right shape, or that names
//! an option outside the list, is asked again once with the error stated; if that fails too,
//! the offline fallback answers, and the event is counted ([`OpenAiBackend::stats`]).
//! Answers are cached on disk by (backend, model, prompt) ([`ResponseCache`]).

use std::io::Read;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use oon_config::LlmConfig;
use oon_core::{Commonsense, CommonsenseError, RgbImage};
use serde_json::{Value, json};

use crate::cache::ResponseCache;

/// Why a request got no usable answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HttpError {
    /// No connection, or it broke.
    #[error("{url}: cannot connect: {reason}")]
    Connect {
        /// The endpoint.
        url: String,
        /// What the transport said.
        reason: String,
    },
    /// No answer in time.
    #[error("{url}: no answer within {seconds} s")]
    Timeout {
        /// The endpoint.
        url: String,
        /// The timeout.
        seconds: f32,
    },
    /// A status other than 200.
    #[error("{url}: HTTP {status}: {body}")]
    Status {
        /// The endpoint.
        url: String,
        /// The status code.
        status: u16,
        /// The start of the body.
        body: String,
    },
    /// A 200 whose content is not what was asked for.
    #[error("{url}: bad answer: {reason}")]
    BadAnswer {
        /// The endpoint.
        url: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// Counts of what happened, for reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct LlmStats {
    /// Questions asked.
    pub questions: u64,
    /// Answered from the cache.
    pub cached: u64,
    /// HTTP requests sent (retries included).
    pub requests: u64,
    /// Requests retried after a failure.
    pub retries: u64,
    /// Answers asked again because they were invalid.
    pub invalid_answers: u64,
    /// Questions the fallback answered.
    pub fallbacks: u64,
}

/// The HTTP backend.
pub struct OpenAiBackend {
    agent: ureq::Agent,
    base_url: String,
    api_key: Option<String>,
    cfg: LlmConfig,
    name: String,
    fallback: Arc<dyn Commonsense>,
    cache: Option<ResponseCache>,
    stats: Mutex<LlmStats>,
}

/// A validated answer, or why it is not one.
type Checked<T> = Result<T, String>;

impl OpenAiBackend {
    /// A client for `base_url` (the config's, unless overridden: `$OPENAI_BASE_URL` is the
    /// caller's to read) with `api_key`; `fallback` answers what the server cannot.
    pub fn new(
        cfg: &LlmConfig,
        base_url: &str,
        api_key: Option<String>,
        fallback: Arc<dyn Commonsense>,
        cache: Option<ResponseCache>,
    ) -> Self {
        let timeout = Duration::from_secs_f32(cfg.timeout_s.max(0.001));
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .timeout_global(Some(timeout))
            .http_status_as_error(false)
            .build()
            .into();
        Self {
            agent,
            base_url: base_url.trim_end_matches('/').to_owned(),
            api_key,
            name: format!("openai:{}", cfg.model),
            cfg: cfg.clone(),
            fallback,
            cache,
            stats: Mutex::new(LlmStats::default()),
        }
    }

    /// What happened so far.
    pub fn stats(&self) -> LlmStats {
        *self.stats.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn count(&self, f: impl FnOnce(&mut LlmStats)) {
        f(&mut self.stats.lock().unwrap_or_else(PoisonError::into_inner));
    }

    fn url(&self) -> String {
        format!("{}/chat/completions", self.base_url)
    }

    /// One POST with retries; the body of the 200.
    fn post(&self, body: &Value) -> Result<String, HttpError> {
        let url = self.url();
        let mut wait = Duration::from_secs_f32(self.cfg.backoff_s.max(0.0));
        let mut attempt = 0;
        loop {
            self.count(|s| s.requests += 1);
            let started = Instant::now();
            let mut req = self
                .agent
                .post(&url)
                .header("Content-Type", "application/json");
            if let Some(key) = &self.api_key {
                req = req.header("Authorization", &format!("Bearer {key}"));
            }
            let result = req.send(body.to_string().as_bytes());
            let (error, retry_after) = match result {
                Ok(mut resp) => {
                    let status = resp.status().as_u16();
                    let retry_after = resp
                        .headers()
                        .get("retry-after")
                        .and_then(|v| v.to_str().ok())
                        .and_then(|v| v.trim().parse::<f32>().ok());
                    let mut text = String::new();
                    let read = resp
                        .body_mut()
                        .as_reader()
                        .read_to_string(&mut text)
                        .map_err(|e| e.to_string());
                    match (status, read) {
                        (200, Ok(_)) => return Ok(text),
                        (200, Err(e)) => (classify(&url, &e, started, self.cfg.timeout_s), None),
                        (s, _) => (
                            HttpError::Status {
                                url: url.clone(),
                                status: s,
                                body: text.chars().take(200).collect(),
                            },
                            retry_after,
                        ),
                    }
                }
                Err(e) => (
                    classify(&url, &e.to_string(), started, self.cfg.timeout_s),
                    None,
                ),
            };
            let retryable = match &error {
                HttpError::Status { status, .. } => *status == 429 || *status >= 500,
                HttpError::Connect { .. } | HttpError::Timeout { .. } => true,
                HttpError::BadAnswer { .. } => false,
            };
            if !retryable || attempt >= self.cfg.max_retries {
                return Err(error);
            }
            attempt += 1;
            self.count(|s| s.retries += 1);
            let pause = match retry_after {
                Some(s) if s >= 0.0 => Duration::from_secs_f32(s.min(self.cfg.max_retry_after_s)),
                _ => wait,
            };
            tracing::warn!(%error, retry = attempt, wait_s = pause.as_secs_f32(), "LLM request failed");
            std::thread::sleep(pause);
            wait *= 2;
        }
    }

    /// The JSON object the model answered to `messages`.
    fn chat(&self, messages: &[Value]) -> Result<Value, HttpError> {
        let body = json!({
            "model": self.cfg.model,
            "messages": messages,
            "temperature": 0,
            "response_format": {"type": "json_object"},
        });
        let key = body.to_string();
        if let Some(c) = &self.cache
            && let Some(hit) = c.get(&self.name, &self.cfg.model, &key)
        {
            self.count(|s| s.cached += 1);
            return parse_content(&self.url(), &hit);
        }
        let text = self.post(&body)?;
        let answer = parse_content(&self.url(), &text)?;
        if let Some(c) = &self.cache {
            c.put(&self.name, &self.cfg.model, &key, &text);
        }
        Ok(answer)
    }

    /// Asks `question`, validates the answer with `check`, asks once more with the error
    /// stated, then gives up (the caller falls back).
    fn ask<T>(
        &self,
        question: &str,
        images: &[String],
        check: impl Fn(&Value) -> Checked<T>,
    ) -> Option<T> {
        self.count(|s| s.questions += 1);
        let mut content = vec![json!({"type": "text", "text": question})];
        for url in images {
            content.push(json!({"type": "image_url", "image_url": {"url": url}}));
        }
        let mut messages = vec![
            json!({"role": "system", "content": SYSTEM}),
            json!({"role": "user", "content": content}),
        ];
        for round in 0..2 {
            match self.chat(&messages) {
                Ok(answer) => match check(&answer) {
                    Ok(v) => return Some(v),
                    Err(reason) => {
                        tracing::warn!(backend = %self.name, %reason, "invalid LLM answer");
                        self.count(|s| s.invalid_answers += 1);
                        if round == 0 {
                            messages
                                .push(json!({"role": "assistant", "content": answer.to_string()}));
                            messages.push(json!({"role": "user", "content": format!(
                                "That answer is invalid: {reason}. Answer again with the JSON object asked for."
                            )}));
                        }
                    }
                },
                Err(e) => {
                    tracing::warn!(backend = %self.name, %e, "LLM request failed");
                    if matches!(e, HttpError::BadAnswer { .. }) && round == 0 {
                        self.count(|s| s.invalid_answers += 1);
                        messages.push(json!({"role": "user", "content": format!(
                            "Your answer could not be read: {e}. Answer with a JSON object only."
                        )}));
                        continue;
                    }
                    break;
                }
            }
        }
        self.count(|s| s.fallbacks += 1);
        None
    }

    /// How well `candidate` (the crop of an object the robot sees) matches the goal
    /// (`description`, and its picture when there is one): a score in [0, 1], or `None` when
    /// the server gave no usable answer (there is no offline fallback for images). Images go
    /// as base64 PNG data URLs.
    pub fn compare_images(
        &self,
        description: &str,
        goal_picture: Option<&RgbImage>,
        candidate: &RgbImage,
    ) -> Option<f32> {
        let mut images = vec![data_url(candidate)?];
        let question = match goal_picture {
            Some(goal) => {
                images.push(data_url(goal)?);
                format!(
                    "The first image shows an object the robot sees; the second shows the goal: {description:?}. \
                     Is it the same object instance (same kind, colour and look)? \
                     Answer {{\"match\": <probability from 0 to 1>}}."
                )
            }
            None => format!(
                "The image shows an object the robot sees. Is it {description:?} (same kind and colour)? \
                 Answer {{\"match\": <probability from 0 to 1>}}."
            ),
        };
        self.ask(&question, &images, |v| {
            let p = v
                .get("match")
                .and_then(Value::as_f64)
                .ok_or_else(|| "no number \"match\"".to_owned())?;
            if (0.0..=1.0).contains(&p) {
                Ok(p as f32)
            } else {
                Err(format!("\"match\" is {p}, not in [0, 1]"))
            }
        })
    }
}

/// An image as a `data:image/png;base64,…` URL.
pub fn data_url(img: &RgbImage) -> Option<String> {
    use base64::Engine;
    let raw: Vec<u8> = img.pixels.iter().flatten().copied().collect();
    let buffer = image::RgbImage::from_raw(img.width, img.height, raw)?;
    let mut png = Vec::new();
    buffer
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .ok()?;
    Some(format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png)
    ))
}

const SYSTEM: &str = "You help a household robot. Answer every question with one JSON object of exactly the shape asked for, and nothing else.";

/// Transport errors: timeouts apart from the rest.
fn classify(url: &str, reason: &str, started: Instant, timeout_s: f32) -> HttpError {
    let lower = reason.to_lowercase();
    if lower.contains("timeout")
        || lower.contains("timed out")
        || started.elapsed().as_secs_f32() >= timeout_s
    {
        HttpError::Timeout {
            url: url.to_owned(),
            seconds: timeout_s,
        }
    } else {
        HttpError::Connect {
            url: url.to_owned(),
            reason: reason.to_owned(),
        }
    }
}

/// `choices[0].message.content` of a chat completion, parsed as a JSON object (a
/// ```json fence around it is tolerated).
fn parse_content(url: &str, body: &str) -> Result<Value, HttpError> {
    let bad = |reason: String| HttpError::BadAnswer {
        url: url.to_owned(),
        reason,
    };
    let v: Value = serde_json::from_str(body).map_err(|e| bad(format!("not JSON: {e}")))?;
    let content = v
        .pointer("/choices/0/message/content")
        .and_then(Value::as_str)
        .ok_or_else(|| bad("no choices[0].message.content".to_owned()))?;
    let trimmed = content
        .trim()
        .trim_start_matches("```json")
        .trim_start_matches("```")
        .trim_end_matches("```")
        .trim();
    let answer: Value = serde_json::from_str(trimmed)
        .map_err(|e| bad(format!("content is not JSON ({e}): {:.80}", content)))?;
    if answer.is_object() {
        Ok(answer)
    } else {
        Err(bad(format!("content is not a JSON object: {answer}")))
    }
}

/// The options as a numbered list, one per line, for prompts.
fn numbered(options: &[Vec<String>]) -> String {
    options
        .iter()
        .enumerate()
        .map(|(i, captions)| format!("{i}: {}", captions.join(" / ")))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The option index under `key`, checked against `n` options.
fn index(v: &Value, key: &str, n: usize) -> Checked<usize> {
    let i = v
        .get(key)
        .and_then(Value::as_u64)
        .ok_or_else(|| format!("no whole number {key:?}"))?;
    usize::try_from(i).ok().filter(|i| *i < n).ok_or_else(|| {
        format!(
            "{key:?} is {i}, but the options are numbered 0 to {}",
            n.saturating_sub(1)
        )
    })
}

impl Commonsense for OpenAiBackend {
    fn name(&self) -> &str {
        &self.name
    }

    fn is_carrier(&self, captions: &[&str]) -> Result<bool, CommonsenseError> {
        let q = format!(
            "An object was seen, described as: {}. Is it furniture or a container that other \
             objects are put on or in (a carrier)? Answer {{\"carrier\": true}} or {{\"carrier\": false}}.",
            captions.join(" / ")
        );
        match self.ask(&q, &[], |v| {
            v.get("carrier")
                .and_then(Value::as_bool)
                .ok_or_else(|| "no true/false \"carrier\"".to_owned())
        }) {
            Some(b) => Ok(b),
            None => self.fallback.is_carrier(captions),
        }
    }

    fn rank_carriers_in_room(
        &self,
        target: &str,
        carriers: &[Vec<String>],
        room: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError> {
        if carriers.is_empty() {
            return Ok(Vec::new());
        }
        let n = carriers.len();
        let place = room.map_or_else(
            || "a home".to_owned(),
            |r| format!("a {}", oon_core::names::type_phrase(r)),
        );
        let q = format!(
            "A robot looks for {target:?} in {place}. These are the places it could be on or in:\n{}\n\
             Rank all of them from most to least likely. Answer {{\"ranking\": [indices, most likely first]}}.",
            numbered(carriers)
        );
        let ranking = self.ask(&q, &[], |v| {
            let list = v
                .get("ranking")
                .and_then(Value::as_array)
                .ok_or_else(|| "no list \"ranking\"".to_owned())?;
            let mut seen = vec![false; n];
            let mut order = Vec::with_capacity(n);
            for x in list {
                let i = x
                    .as_u64()
                    .and_then(|i| usize::try_from(i).ok())
                    .filter(|i| *i < n)
                    .ok_or_else(|| format!("{x} is not one of the options 0 to {}", n - 1))?;
                if !std::mem::replace(&mut seen[i], true) {
                    order.push(i);
                }
            }
            if order.is_empty() {
                return Err("the ranking is empty".to_owned());
            }
            Ok(order)
        });
        match ranking {
            // Listed options score by rank; unlisted ones below all of them.
            Some(order) => {
                let mut scores = vec![0.0; n];
                for (r, i) in order.iter().enumerate() {
                    scores[*i] = (n - r) as f32 / n as f32;
                }
                Ok(scores)
            }
            None => self.fallback.rank_carriers_in_room(target, carriers, room),
        }
    }

    fn choose_carrier(
        &self,
        target: &str,
        carriers: &[Vec<String>],
    ) -> Result<usize, CommonsenseError> {
        if carriers.is_empty() {
            return Err(CommonsenseError::no_carriers());
        }
        let q = format!(
            "A robot looks for {target:?} in a home. Which of these places most likely holds it?\n{}\n\
             Answer {{\"carrier\": <index>}}.",
            numbered(carriers)
        );
        match self.ask(&q, &[], |v| index(v, "carrier", carriers.len())) {
            Some(i) => Ok(i),
            None => self.fallback.choose_carrier(target, carriers),
        }
    }

    fn room_type(
        &self,
        object_captions: &[&str],
        room_types: &[String],
    ) -> Result<usize, CommonsenseError> {
        let options: Vec<Vec<String>> = room_types.iter().map(|r| vec![r.clone()]).collect();
        let q = format!(
            "A room holds: {}. Which type of room is it?\n{}\nAnswer {{\"room\": <index>}}.",
            object_captions.join(", "),
            numbered(&options)
        );
        match self.ask(&q, &[], |v| index(v, "room", room_types.len())) {
            Some(i) => Ok(i),
            None => self.fallback.room_type(object_captions, room_types),
        }
    }
}
