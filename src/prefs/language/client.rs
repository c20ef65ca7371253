//! A blocking client for any OpenAI-compatible chat endpoint
//! (`POST {base_url}/chat/completions`: OpenAI, vLLM, llama.cpp's server, Ollama, …).
//!
//! The HTTP is done by `ureq` 2 (blocking, small, rustls with ring: no OpenSSL or cmake needed),
//! which serves `http://` and `https://` through one code path. The API key is read from an
//! environment variable whose *name* is configured; it is sent only in the `Authorization`
//! header, never logged, and redacted from error messages (ureq also masks the header in its
//! own debug logging). Whether the key must be set depends on the endpoint
//! ([`key_required`]): an `https://` endpoint on another machine (api.openai.com and other
//! hosted APIs) needs one; a local server (llama.cpp, vLLM, Ollama: any `http://` endpoint, or a
//! loopback host `localhost`, `127.0.0.0/8`, `::1`) gets the key when the variable is set and
//! none when it is not. Requests time out after `timeout`. 429, 5xx and transport failures
//! (timeouts, refused or reset connections; not a malformed URL) are retried up to
//! `max_retries` times with exponential backoff (`backoff`, doubled per retry, capped at 30 s,
//! or the server's `Retry-After` seconds when given); other 4xx statuses fail at once.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::answer::{parse_answer, AnswerError};
use super::language_space;
use super::prompt::{answer_len, build_prompt, PromptVariant};
use crate::task::{TaskKind, Weights, WeightsError};

/// Connection settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LlmConfig {
    /// Base URL, e.g. `https://api.openai.com/v1` (`/chat/completions` is appended).
    pub base_url: String,
    /// Model name sent in the request.
    pub model: String,
    /// Name of the environment variable holding the API key (default `OPENAI_API_KEY`);
    /// `None` sends no `Authorization` header. When the variable is unset, only an endpoint
    /// that [`key_required`] is an error; any other is sent no key.
    pub api_key_env: Option<String>,
    /// Whole-request timeout (default 60 s).
    pub timeout: Duration,
    /// Retries after the first attempt on 429, 5xx and transport failures (default 3).
    pub max_retries: u32,
    /// First backoff delay, doubled per retry (default 1 s).
    pub backoff: Duration,
    /// Sampling temperature sent with the request (default 0).
    pub temperature: f64,
    /// Optional `max_tokens`.
    pub max_tokens: Option<u32>,
}

impl LlmConfig {
    /// Defaults for a base URL and model.
    pub fn new(base_url: impl Into<String>, model: impl Into<String>) -> Self {
        LlmConfig {
            base_url: base_url.into(),
            model: model.into(),
            api_key_env: Some("OPENAI_API_KEY".to_string()),
            timeout: Duration::from_secs(60),
            max_retries: 3,
            backoff: Duration::from_secs(1),
            temperature: 0.0,
            max_tokens: None,
        }
    }
}

/// One chat message.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChatMessage {
    /// `system`, `user` or `assistant`.
    pub role: String,
    /// The text.
    pub content: String,
}

impl ChatMessage {
    /// A user message.
    pub fn user(content: impl Into<String>) -> Self {
        ChatMessage {
            role: "user".to_string(),
            content: content.into(),
        }
    }
}

/// Why a request or its answer failed. Messages never contain the API key.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LlmError {
    /// The configured key variable is not set (or not UTF-8) and the endpoint needs a key
    /// ([`key_required`]).
    #[error(
        "environment variable {var} with the API key is not set; {url} is an https endpoint on \
         another machine, which needs a key (local and http:// servers do not)"
    )]
    MissingKey {
        /// The variable's name.
        var: String,
        /// The endpoint's base URL.
        url: String,
    },
    /// The server answered with an error status.
    #[error("server returned HTTP {status} after {attempts} attempt(s): {body}")]
    Status {
        /// The status code.
        status: u16,
        /// Start of the response body (key redacted).
        body: String,
        /// Attempts made.
        attempts: u32,
    },
    /// Every attempt timed out.
    #[error("request timed out after {attempts} attempt(s)")]
    Timeout {
        /// Attempts made.
        attempts: u32,
    },
    /// Connection-level failure.
    #[error("request failed after {attempts} attempt(s): {message}")]
    Transport {
        /// The error (key redacted).
        message: String,
        /// Attempts made.
        attempts: u32,
    },
    /// A 2xx response without `choices[0].message.content`.
    #[error("unexpected response: {reason}")]
    BadResponse {
        /// What was wrong.
        reason: String,
    },
    /// The model's text could not be parsed into weights.
    #[error("could not parse the model's answer: {0}")]
    Answer(#[from] AnswerError),
    /// The parsed weights were rejected.
    #[error(transparent)]
    Weights(#[from] WeightsError),
}

/// A key that does not show itself in `Debug` output.
struct Secret(String);

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("<redacted>")
    }
}

/// An LLM-based weight estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LanguageEstimate {
    /// The policy's weights, in the task's official order.
    pub weights: Weights,
    /// The parsed answer in the prompt's space (`[TE, HE, S]` for FleeNav).
    pub preference: Vec<f64>,
    /// The model's full reply.
    pub reply: String,
}

/// The chat client.
#[derive(Debug)]
pub struct LlmClient {
    cfg: LlmConfig,
    key: Option<Secret>,
    agent: ureq::Agent,
}

/// Outcome of one attempt, before deciding on a retry.
enum Attempt {
    Done(String),
    Retry(LlmError, Option<Duration>),
    Fail(LlmError),
}

const MAX_BACKOFF: Duration = Duration::from_secs(30);
const BODY_SNIPPET: usize = 300;

impl LlmClient {
    /// Builds a client, reading the key variable now.
    ///
    /// # Errors
    /// [`LlmError::MissingKey`] if `api_key_env` names a variable that is not set and the
    /// endpoint [`key_required`].
    pub fn new(cfg: LlmConfig) -> Result<Self, LlmError> {
        let key = match &cfg.api_key_env {
            None => None,
            Some(var) => match std::env::var(var) {
                Ok(k) => Some(Secret(k)),
                Err(_) if key_required(&cfg.base_url) => {
                    return Err(LlmError::MissingKey {
                        var: var.clone(),
                        url: cfg.base_url.clone(),
                    })
                }
                Err(_) => None,
            },
        };
        let agent = ureq::AgentBuilder::new().timeout(cfg.timeout).build();
        Ok(LlmClient { cfg, key, agent })
    }

    fn url(&self) -> String {
        format!(
            "{}/chat/completions",
            self.cfg.base_url.trim_end_matches('/')
        )
    }

    fn redact(&self, s: &str) -> String {
        match &self.key {
            Some(Secret(k)) if !k.is_empty() => s.replace(k.as_str(), "<redacted>"),
            _ => s.to_string(),
        }
    }

    fn attempt(&self, body: &str, attempts: u32) -> Attempt {
        let mut req = self
            .agent
            .post(&self.url())
            .set("Content-Type", "application/json");
        if let Some(Secret(k)) = &self.key {
            req = req.set("Authorization", &format!("Bearer {k}"));
        }
        match req.send_string(body) {
            Ok(resp) => match resp.into_string() {
                Ok(text) => Attempt::Done(text),
                Err(e) => Attempt::Retry(self.io_error(&e, attempts), None),
            },
            Err(ureq::Error::Status(status, resp)) => {
                let retry_after = resp
                    .header("Retry-After")
                    .and_then(|v| v.trim().parse::<u64>().ok())
                    .map(Duration::from_secs);
                let text = resp.into_string().unwrap_or_default();
                let snippet: String = self.redact(&text).chars().take(BODY_SNIPPET).collect();
                let err = LlmError::Status {
                    status,
                    body: snippet,
                    attempts,
                };
                if status == 429 || status >= 500 {
                    Attempt::Retry(err, retry_after)
                } else {
                    Attempt::Fail(err)
                }
            }
            Err(ureq::Error::Transport(t)) => {
                if matches!(
                    t.kind(),
                    ureq::ErrorKind::InvalidUrl | ureq::ErrorKind::UnknownScheme
                ) {
                    // a malformed base URL will not get better
                    return Attempt::Fail(LlmError::Transport {
                        message: self.redact(&t.to_string()),
                        attempts,
                    });
                }
                let timed_out = std::error::Error::source(&t)
                    .and_then(|s| s.downcast_ref::<std::io::Error>())
                    .is_some_and(is_timeout);
                let err = if timed_out {
                    LlmError::Timeout { attempts }
                } else {
                    LlmError::Transport {
                        message: self.redact(&t.to_string()),
                        attempts,
                    }
                };
                Attempt::Retry(err, None)
            }
        }
    }

    fn io_error(&self, e: &std::io::Error, attempts: u32) -> LlmError {
        if is_timeout(e) {
            LlmError::Timeout { attempts }
        } else {
            LlmError::Transport {
                message: self.redact(&e.to_string()),
                attempts,
            }
        }
    }

    /// Sends the messages and returns the first choice's text.
    ///
    /// # Errors
    /// [`LlmError::Status`], [`LlmError::Timeout`] or [`LlmError::Transport`] once retries are
    /// spent (or at once for non-retryable statuses), [`LlmError::BadResponse`] for a 2xx reply
    /// of the wrong shape.
    pub fn chat(&self, messages: &[ChatMessage]) -> Result<String, LlmError> {
        let mut body = serde_json::json!({
            "model": self.cfg.model,
            "messages": messages,
            "temperature": self.cfg.temperature,
        });
        if let Some(n) = self.cfg.max_tokens {
            body["max_tokens"] = n.into();
        }
        let body = body.to_string();
        let mut delay = self.cfg.backoff;
        let mut attempts = 0;
        loop {
            attempts += 1;
            match self.attempt(&body, attempts) {
                Attempt::Done(text) => return parse_reply(&text),
                Attempt::Fail(e) => return Err(e),
                Attempt::Retry(e, retry_after) => {
                    if attempts > self.cfg.max_retries {
                        return Err(e);
                    }
                    std::thread::sleep(retry_after.unwrap_or(delay).min(MAX_BACKOFF));
                    delay = (delay * 2).min(MAX_BACKOFF);
                }
            }
        }
    }

    /// Prompts the model with one instruction and parses its answer into the task's weights.
    ///
    /// # Errors
    /// As [`LlmClient::chat`], plus [`LlmError::Answer`] when the reply has no usable list.
    /// Falling back to uniform weights on such an error is the caller's choice.
    pub fn estimate(
        &self,
        task: TaskKind,
        variant: PromptVariant,
        instruction: &str,
    ) -> Result<LanguageEstimate, LlmError> {
        let prompt = build_prompt(task, variant, instruction);
        let reply = self.chat(&[ChatMessage::user(prompt)])?;
        let preference = parse_answer(&reply, answer_len(task))?;
        let weights = language_space(task).to_weights(&preference)?;
        Ok(LanguageEstimate {
            weights,
            preference,
            reply,
        })
    }
}

/// Whether an endpoint needs an API key: an `https://` URL whose host is not loopback
/// (api.openai.com and other hosted APIs). A plain `http://` endpoint (a server on this machine
/// or the local network: llama.cpp, vLLM, Ollama) and any loopback host (`localhost`,
/// `127.0.0.0/8`, `::1`) do not. A URL that does not parse needs none here; the request then
/// fails with [`LlmError::Transport`].
pub fn key_required(base_url: &str) -> bool {
    let Ok(url) = url::Url::parse(base_url) else {
        return false;
    };
    let loopback = match url.host() {
        Some(url::Host::Domain(d)) => d.eq_ignore_ascii_case("localhost"),
        Some(url::Host::Ipv4(ip)) => ip.is_loopback(),
        Some(url::Host::Ipv6(ip)) => ip.is_loopback(),
        None => false,
    };
    url.scheme() == "https" && !loopback
}

fn is_timeout(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock
    )
}

/// `choices[0].message.content` of a chat-completions reply.
fn parse_reply(text: &str) -> Result<String, LlmError> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| LlmError::BadResponse {
        reason: format!("not JSON ({e})"),
    })?;
    v.pointer("/choices/0/message/content")
        .and_then(|c| c.as_str())
        .map(str::to_string)
        .ok_or_else(|| LlmError::BadResponse {
            reason: "no choices[0].message.content string".to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{BufRead, BufReader, Read, Write};
    use std::net::TcpListener;
    use std::sync::mpsc;
    use std::thread;

    /// A request as the test server saw it.
    struct Seen {
        request_line: String,
        headers: Vec<(String, String)>,
        body: String,
    }

    impl Seen {
        fn header(&self, name: &str) -> Option<&str> {
            self.headers
                .iter()
                .find(|(n, _)| n.eq_ignore_ascii_case(name))
                .map(|(_, v)| v.as_str())
        }
    }

    /// Serves one scripted reply per connection on 127.0.0.1 (port 0) in a thread: status,
    /// body and a delay before answering. Returns the base URL and the requests seen.
    fn serve(script: Vec<(u16, String, Duration)>) -> (String, mpsc::Receiver<Seen>) {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let (tx, rx) = mpsc::channel();
        thread::spawn(move || {
            for (status, body, delay) in script {
                let Ok((stream, _)) = listener.accept() else {
                    return;
                };
                let mut reader = BufReader::new(stream.try_clone().unwrap());
                let mut request_line = String::new();
                reader.read_line(&mut request_line).unwrap();
                let mut headers = Vec::new();
                loop {
                    let mut line = String::new();
                    reader.read_line(&mut line).unwrap();
                    let line = line.trim_end().to_string();
                    if line.is_empty() {
                        break;
                    }
                    if let Some((n, v)) = line.split_once(':') {
                        headers.push((n.trim().to_string(), v.trim().to_string()));
                    }
                }
                let len = headers
                    .iter()
                    .find(|(n, _)| n.eq_ignore_ascii_case("content-length"))
                    .and_then(|(_, v)| v.parse::<usize>().ok())
                    .unwrap_or(0);
                let mut buf = vec![0; len];
                reader.read_exact(&mut buf).unwrap();
                let _ = tx.send(Seen {
                    request_line: request_line.trim_end().to_string(),
                    headers,
                    body: String::from_utf8(buf).unwrap(),
                });
                thread::sleep(delay);
                let reason = if status == 200 { "OK" } else { "Error" };
                let reply = format!(
                    "HTTP/1.1 {status} {reason}\r\nContent-Type: application/json\r\n\
                     Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
                    body.len()
                );
                let mut stream = stream;
                let _ = stream.write_all(reply.as_bytes());
            }
        });
        (format!("http://{addr}/v1"), rx)
    }

    fn ok_body(content: &str) -> String {
        serde_json::json!({"choices": [{"index": 0, "message": {"role": "assistant", "content": content}}]})
            .to_string()
    }

    fn config(base: &str, var: &str) -> LlmConfig {
        LlmConfig {
            api_key_env: Some(var.to_string()),
            timeout: Duration::from_secs(5),
            max_retries: 2,
            backoff: Duration::from_millis(10),
            ..LlmConfig::new(base, "test-model")
        }
    }

    const KEY: &str = "sk-test-7f3a9";

    #[test]
    fn request_shape_and_successful_parse() {
        // a variable name no other test uses; set before the client reads it
        std::env::set_var("PROMPTNAV_TEST_KEY_SHAPE", KEY);
        let (base, seen) = serve(vec![(
            200,
            ok_body("Rationale: hurry.\nAnswer: [0.6, 0.1, 0.1, 0.1, 0.1]"),
            Duration::ZERO,
        )]);
        let client =
            LlmClient::new(config(&format!("{base}/"), "PROMPTNAV_TEST_KEY_SHAPE")).unwrap();
        assert!(!format!("{client:?}").contains(KEY));
        let est = client
            .estimate(TaskKind::ObjectNav, PromptVariant::Cot, "I'm late!")
            .unwrap();
        assert_eq!(est.weights.argmax(), 0);
        assert!((est.weights.as_slice()[0] - 0.6).abs() < 1e-12);
        let req = seen.recv().unwrap();
        assert_eq!(req.request_line, "POST /v1/chat/completions HTTP/1.1");
        assert_eq!(
            req.header("authorization"),
            Some(format!("Bearer {KEY}").as_str())
        );
        assert!(req
            .header("content-type")
            .unwrap()
            .starts_with("application/json"));
        let body: serde_json::Value = serde_json::from_str(&req.body).unwrap();
        assert_eq!(body["model"], "test-model");
        assert_eq!(body["messages"][0]["role"], "user");
        let content = body["messages"][0]["content"].as_str().unwrap();
        assert!(content.contains("Scenario: I'm late!") && content.ends_with("Answer:"));
    }

    #[test]
    fn fleenav_answers_are_mapped_by_r6() {
        let (base, _seen) = serve(vec![(
            200,
            ok_body("Answer: [0.2, 0.2, 0.6]"),
            Duration::ZERO,
        )]);
        let cfg = LlmConfig {
            api_key_env: None,
            ..config(&base, "unused")
        };
        let est = LlmClient::new(cfg)
            .unwrap()
            .estimate(TaskKind::FleeNav, PromptVariant::Plain, "Careful!")
            .unwrap();
        let expect = [0.25, 0.15, 0.15, 0.45];
        for (a, b) in est.weights.as_slice().iter().zip(expect) {
            assert!((a - b).abs() < 1e-12);
        }
        assert_eq!(est.preference.len(), 3);
    }

    #[test]
    fn unauthorized_is_not_retried_and_key_is_redacted() {
        std::env::set_var("PROMPTNAV_TEST_KEY_401", KEY);
        let echo = format!("{{\"error\": \"bad key {KEY}\"}}");
        let (base, seen) = serve(vec![
            (401, echo, Duration::ZERO),
            (200, ok_body("Answer: [1,0,0,0,0]"), Duration::ZERO),
        ]);
        let client = LlmClient::new(config(&base, "PROMPTNAV_TEST_KEY_401")).unwrap();
        let err = client.chat(&[ChatMessage::user("hi")]).unwrap_err();
        assert!(
            matches!(
                err,
                LlmError::Status {
                    status: 401,
                    attempts: 1,
                    ..
                }
            ),
            "{err}"
        );
        let msg = format!("{err} {err:?}");
        assert!(!msg.contains(KEY), "{msg}");
        assert!(msg.contains("<redacted>"));
        assert!(seen.recv().is_ok());
        assert!(
            seen.recv_timeout(Duration::from_millis(200)).is_err(),
            "no second request"
        );
    }

    #[test]
    fn server_errors_are_retried_then_succeed_or_give_up() {
        let (base, _seen) = serve(vec![
            (500, "{}".to_string(), Duration::ZERO),
            (429, "{}".to_string(), Duration::ZERO),
            (200, ok_body("Answer: [0, 1, 0, 0, 0]"), Duration::ZERO),
        ]);
        let cfg = LlmConfig {
            api_key_env: None,
            ..config(&base, "unused")
        };
        let reply = LlmClient::new(cfg)
            .unwrap()
            .chat(&[ChatMessage::user("hi")])
            .unwrap();
        assert_eq!(reply, "Answer: [0, 1, 0, 0, 0]");

        let (base, seen) = serve(vec![
            (503, "{}".to_string(), Duration::ZERO),
            (500, "{}".to_string(), Duration::ZERO),
            (
                429,
                "{\"error\": \"slow down\"}".to_string(),
                Duration::ZERO,
            ),
        ]);
        let cfg = LlmConfig {
            api_key_env: None,
            ..config(&base, "unused")
        };
        let err = LlmClient::new(cfg)
            .unwrap()
            .chat(&[ChatMessage::user("hi")])
            .unwrap_err();
        assert!(
            matches!(
                err,
                LlmError::Status {
                    status: 429,
                    attempts: 3,
                    ..
                }
            ),
            "{err}"
        );
        assert_eq!(seen.try_iter().count(), 3);
    }

    #[test]
    fn slow_servers_time_out() {
        let slow = Duration::from_millis(1500);
        let (base, _seen) = serve(vec![
            (200, ok_body("late"), slow),
            (200, ok_body("late"), slow),
        ]);
        let cfg = LlmConfig {
            api_key_env: None,
            timeout: Duration::from_millis(200),
            max_retries: 1,
            ..config(&base, "unused")
        };
        let err = LlmClient::new(cfg)
            .unwrap()
            .chat(&[ChatMessage::user("hi")])
            .unwrap_err();
        assert!(matches!(err, LlmError::Timeout { attempts: 2 }), "{err:?}");
    }

    #[test]
    fn bad_replies_and_missing_keys() {
        let (base, _seen) = serve(vec![
            (200, "not json".to_string(), Duration::ZERO),
            (200, "{\"choices\": []}".to_string(), Duration::ZERO),
            (200, ok_body("I refuse to answer."), Duration::ZERO),
        ]);
        let cfg = LlmConfig {
            api_key_env: None,
            ..config(&base, "unused")
        };
        let client = LlmClient::new(cfg).unwrap();
        let m = [ChatMessage::user("hi")];
        assert!(matches!(client.chat(&m), Err(LlmError::BadResponse { .. })));
        assert!(matches!(client.chat(&m), Err(LlmError::BadResponse { .. })));
        assert!(matches!(
            client.estimate(TaskKind::ObjectNav, PromptVariant::Plain, "x"),
            Err(LlmError::Answer(AnswerError::NoList))
        ));
        let bad_url = LlmConfig {
            api_key_env: None,
            ..config("not a url", "unused")
        };
        let err = LlmClient::new(bad_url).unwrap().chat(&m).unwrap_err();
        assert!(
            matches!(err, LlmError::Transport { attempts: 1, .. }),
            "{err:?}"
        );
        let missing = LlmClient::new(config(
            "https://api.openai.com/v1",
            "PROMPTNAV_TEST_KEY_DEFINITELY_UNSET",
        ));
        assert!(
            matches!(missing, Err(LlmError::MissingKey { ref var, .. }) if var == "PROMPTNAV_TEST_KEY_DEFINITELY_UNSET"),
            "{missing:?}"
        );
    }

    #[test]
    fn only_remote_https_endpoints_need_a_key() {
        for url in [
            "https://api.openai.com/v1",
            "https://llm.example.org:8443/v1",
            "https://192.168.1.20/v1",
        ] {
            assert!(key_required(url), "{url}");
        }
        for url in [
            "http://127.0.0.1:8080/v1",
            "http://localhost:11434/v1",
            "https://localhost/v1",
            "https://127.0.0.2:8000/v1",
            "http://[::1]:8000/v1",
            "https://[::1]/v1",
            "http://gpu-box.lan:8000/v1",
            "not a url",
        ] {
            assert!(!key_required(url), "{url}");
        }
    }

    #[test]
    fn a_local_server_is_asked_without_a_key_when_none_is_set() {
        // the default key variable's name, but one no test sets
        let var = "PROMPTNAV_TEST_KEY_LOCAL_UNSET";
        let (base, seen) = serve(vec![(
            200,
            ok_body("Answer: [0.1, 0.1, 0.1, 0.6, 0.1]"),
            Duration::ZERO,
        )]);
        let client = LlmClient::new(config(&base, var)).unwrap();
        let est = client
            .estimate(TaskKind::ObjectNav, PromptVariant::Plain, "Quiet, please.")
            .unwrap();
        assert_eq!(est.weights.argmax(), 3);
        let req = seen.recv().unwrap();
        assert_eq!(req.request_line, "POST /v1/chat/completions HTTP/1.1");
        assert_eq!(req.header("authorization"), None);
        // a local server with the variable set is sent the key
        std::env::set_var("PROMPTNAV_TEST_KEY_LOCAL_SET", KEY);
        let (base, seen) = serve(vec![(200, ok_body("Answer: [1,0,0,0,0]"), Duration::ZERO)]);
        let client = LlmClient::new(config(&base, "PROMPTNAV_TEST_KEY_LOCAL_SET")).unwrap();
        client.chat(&[ChatMessage::user("hi")]).unwrap();
        let req = seen.recv().unwrap();
        assert_eq!(
            req.header("authorization"),
            Some(format!("Bearer {KEY}").as_str())
        );
    }
}
