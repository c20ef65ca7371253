//! Asking a person through a local web page: a minimal HTTP/1.1 server on 127.0.0.1 (std
//! `TcpListener`, one connection at a time, `Connection: close`: [`Server`]) that serves the
//! current question or the current step of a demonstration.
//!
//! * A question ([`Web`]): the two clips side by side and three buttons; the answer is a form
//!   POST to `/answer`.
//! * A demonstration ([`DemoPage`]): the robot's current egocentric frame, the target, the step,
//!   one button per action and a Stop button, with the terminal's keys (`w` MoveAhead, `a`
//!   RotateLeft, `d` RotateRight, `u` LookUp, `j` LookDown, `e` End, `q` stop); each press is a
//!   form POST to `/act`, the env steps with the action, and the page shows the new frame.
//!
//! A POST that is taken redirects to `/`, which shows the next question or step once it is
//! ready. A POST for another question or step than the current one (a stale tab) is refused
//! with 409 and changes nothing.
//!
//! Routes: `GET /` the page; questions: `GET /clips/<name>.gif` a clip, `POST /answer` with
//! `question=<query>-<pair>&choice=a|b|equal`; demonstrations: `GET /frame.png` the current
//! frame, `POST /act` with `step=<demonstration>-<step>&key=w|a|d|u|j|e|q`.

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::time::Duration;

use super::ask::{parse_action, Clips, ACTION_KEYS, STOP_KEY};
use crate::agents::Agent;
use crate::env::nav::NavEnv;
use crate::env::{EnvError, Obs};
use crate::mjcf::xml::escape;
use crate::prefs::session::{Answer, Judge, Question};
use crate::prefs::PrefsError;
use crate::task::Action;

/// How long one connection may take to send its request.
const READ_TIMEOUT: Duration = Duration::from_secs(2);
/// Largest request body accepted, bytes.
const MAX_BODY: usize = 4096;

/// The local HTTP server: a listener on 127.0.0.1, one request per connection.
struct Server {
    listener: TcpListener,
}

/// A parsed request: method, path (query string removed) and body.
#[derive(Debug, PartialEq)]
struct Request {
    method: String,
    path: String,
    body: String,
}

/// A response: status line, content type, a `Location` for redirects, body.
#[derive(Debug, PartialEq)]
struct Reply {
    status: &'static str,
    kind: &'static str,
    location: Option<&'static str>,
    body: Vec<u8>,
}

/// What a route makes of a request.
#[derive(Debug, PartialEq)]
enum Routed<T> {
    /// Send the reply and keep waiting.
    Reply(Reply),
    /// The awaited input: send the reply and hand the input over.
    Input(T, Reply),
}

impl Reply {
    fn new(status: &'static str, kind: &'static str, body: Vec<u8>) -> Self {
        Reply {
            status,
            kind,
            location: None,
            body,
        }
    }

    fn html(status: &'static str, body: &str) -> Self {
        Reply::new(status, "text/html; charset=utf-8", body.as_bytes().to_vec())
    }

    fn text(status: &'static str, body: &str) -> Self {
        Reply::new(status, "text/plain", body.as_bytes().to_vec())
    }

    fn not_found() -> Self {
        Reply::text("404 Not Found", "not found")
    }

    /// `409 Conflict` for a POST about another question or step than the current one.
    fn stale(what: &str) -> Self {
        Reply::html(
            "409 Conflict",
            &format!("<p>{what} <a href=\"/\">Current page</a></p>"),
        )
    }

    /// `303 See Other` to `/`, where the next question or step appears.
    fn next() -> Self {
        Reply {
            location: Some("/"),
            ..Reply::new("303 See Other", "text/plain", Vec::new())
        }
    }
}

impl Server {
    /// Binds 127.0.0.1:`port` (0 = any free port).
    fn bind(port: u16) -> std::io::Result<Self> {
        Ok(Server {
            listener: TcpListener::bind(("127.0.0.1", port))?,
        })
    }

    /// The page's URL.
    fn url(&self) -> String {
        match self.listener.local_addr() {
            Ok(a) => format!("http://{a}/"),
            Err(_) => "http://127.0.0.1/".into(),
        }
    }

    /// Serves connections with `route` until a request carries the awaited input.
    ///
    /// # Errors
    /// The listener fails.
    fn wait<T>(&self, mut route: impl FnMut(&Request) -> Routed<T>) -> std::io::Result<T> {
        loop {
            let (stream, _) = self.listener.accept()?;
            let _ = stream.set_read_timeout(Some(READ_TIMEOUT));
            let mut reader = BufReader::new(stream);
            let Some(req) = read_request(&mut reader) else {
                continue;
            };
            let mut stream = reader.into_inner();
            match route(&req) {
                Routed::Reply(r) => send(&mut stream, &r),
                Routed::Input(input, r) => {
                    send(&mut stream, &r);
                    return Ok(input);
                }
            }
        }
    }
}

/// Writes `r` to the connection (a browser that went away is ignored).
fn send(stream: &mut TcpStream, r: &Reply) {
    let location = r
        .location
        .map_or_else(String::new, |l| format!("Location: {l}\r\n"));
    let head = format!(
        "HTTP/1.1 {}\r\n{location}Content-Type: {}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        r.status,
        r.kind,
        r.body.len()
    );
    let _ = stream
        .write_all(head.as_bytes())
        .and_then(|()| stream.write_all(&r.body));
}

/// A person answering questions on a local web page.
pub(super) struct Web<'a> {
    server: Server,
    clips: Clips<'a>,
}

impl<'a> Web<'a> {
    /// Binds 127.0.0.1:`port` (0 = any free port).
    pub(super) fn bind(port: u16, clips: Clips<'a>) -> std::io::Result<Self> {
        Ok(Web {
            server: Server::bind(port)?,
            clips,
        })
    }

    /// The page's URL.
    pub(super) fn url(&self) -> String {
        self.server.url()
    }
}

impl Judge for Web<'_> {
    fn judge(&mut self, q: &Question<'_>) -> Result<Answer, PrefsError> {
        let clips = self.clips.render(q)?;
        let id = format!("{}-{}", q.query, q.pair);
        let page = question_page(q, &id, &clips);
        let dir = self.clips.dir();
        self.server
            .wait(|req| question_route(req, &id, &page, dir))
            .map_err(|e| PrefsError::Labeler(format!("web page: {e}")))
    }
}

/// The question routes (module docs): `page` at `/`, the clips read from `dir`, and the answer
/// to question `id`.
fn question_route(req: &Request, id: &str, page: &str, dir: &Path) -> Routed<Answer> {
    match (req.method.as_str(), req.path.as_str()) {
        ("GET", "/") => Routed::Reply(Reply::html("200 OK", page)),
        ("GET", p) if p.starts_with("/clips/") => {
            let name = &p["/clips/".len()..];
            Routed::Reply(
                match clip_name_ok(name)
                    .then(|| std::fs::read(dir.join(name)).ok())
                    .flatten()
                {
                    Some(bytes) => Reply::new("200 OK", "image/gif", bytes),
                    None => Reply::not_found(),
                },
            )
        }
        ("POST", "/answer") => {
            let form = parse_form(&req.body);
            let choice = field(&form, "choice").and_then(|v| match v {
                "a" => Some(Answer::A),
                "b" => Some(Answer::B),
                "equal" => Some(Answer::Equal),
                _ => None,
            });
            match (choice, field(&form, "question") == Some(id)) {
                (Some(c), true) => Routed::Input(c, Reply::next()),
                (None, _) => Routed::Reply(Reply::text(
                    "400 Bad Request",
                    "choice must be a, b or equal",
                )),
                (_, false) => Routed::Reply(Reply::stale("That question was already answered.")),
            }
        }
        _ => Routed::Reply(Reply::not_found()),
    }
}

/// A person demonstrating on a local web page: one per session, so that every demonstration is
/// on the same URL.
pub(super) struct DemoPage {
    server: Server,
}

impl DemoPage {
    /// Binds 127.0.0.1:`port` (0 = any free port).
    pub(super) fn bind(port: u16) -> std::io::Result<Self> {
        Ok(DemoPage {
            server: Server::bind(port)?,
        })
    }

    /// The page's URL.
    pub(super) fn url(&self) -> String {
        self.server.url()
    }

    /// The demonstrator of demonstration `demo` (0-based) of `demos`, told the episode's
    /// target.
    pub(super) fn person(
        &mut self,
        demo: usize,
        demos: usize,
        target: Option<String>,
    ) -> WebPerson<'_> {
        WebPerson {
            page: self,
            demo,
            demos,
            target,
            step: 0,
        }
    }
}

/// One demonstration on a [`DemoPage`]: each `act` serves the step's page until an action (or
/// Stop) is pressed.
pub(super) struct WebPerson<'p> {
    page: &'p mut DemoPage,
    demo: usize,
    demos: usize,
    target: Option<String>,
    step: usize,
}

impl Agent for WebPerson<'_> {
    fn name(&self) -> String {
        "person".into()
    }

    fn reset(&mut self, _seed: u64) {
        self.step = 0;
    }

    fn act(&mut self, env: &mut NavEnv, obs: &Obs) -> Result<Action, EnvError> {
        let fail = |e: std::io::Error| EnvError::Agent(format!("web page: {e}"));
        let frame =
            crate::io::encode_png(&obs.rgb, obs.width as u32, obs.height as u32).map_err(fail)?;
        let view = StepView {
            id: format!("{}-{}", self.demo, self.step),
            demo: self.demo,
            demos: self.demos,
            step: self.step,
            max_steps: env.config().task.max_steps,
            target: self.target.as_deref(),
        };
        let page = step_page(&view);
        let pressed = self
            .page
            .server
            .wait(|req| step_route(req, &view.id, &page, &frame))
            .map_err(fail)?;
        self.step += 1;
        pressed.ok_or_else(|| EnvError::Agent("the demonstration was stopped".into()))
    }
}

/// The page shown after Stop.
const STOPPED_PAGE: &str = "<!doctype html>\n<html><head><meta charset=\"utf-8\">\
    <title>promptnav: stopped</title></head>\n<body><h1>Stopped</h1>\n<p>The finished \
    demonstrations are saved; rerun the same command to resume.</p></body></html>\n";

/// The demonstration routes (module docs): `page` at `/`, `frame` (PNG) at `/frame.png`, and
/// a press for step `id`: an action (`Some`) or Stop (`None`).
fn step_route(req: &Request, id: &str, page: &str, frame: &[u8]) -> Routed<Option<Action>> {
    match (req.method.as_str(), req.path.as_str()) {
        ("GET", "/") => Routed::Reply(Reply::html("200 OK", page)),
        ("GET", "/frame.png") => Routed::Reply(Reply::new("200 OK", "image/png", frame.to_vec())),
        ("POST", "/act") => {
            let form = parse_form(&req.body);
            let key = field(&form, "key").and_then(|k| {
                if k == STOP_KEY {
                    Some(None)
                } else {
                    parse_action(k).map(Some)
                }
            });
            match (key, field(&form, "step") == Some(id)) {
                (Some(Some(a)), true) => Routed::Input(Some(a), Reply::next()),
                (Some(None), true) => Routed::Input(None, Reply::html("200 OK", STOPPED_PAGE)),
                (None, _) => Routed::Reply(Reply::text(
                    "400 Bad Request",
                    "key must be w, a, d, u, j, e or q",
                )),
                (_, false) => Routed::Reply(Reply::stale(
                    "That is not the current step (already taken, or another tab's).",
                )),
            }
        }
        _ => Routed::Reply(Reply::not_found()),
    }
}

/// Reads the request line, headers and a `Content-Length` body; `None` if malformed or slow.
fn read_request(r: &mut impl BufRead) -> Option<Request> {
    let mut line = String::new();
    r.read_line(&mut line).ok()?;
    let mut parts = line.split_whitespace();
    let method = parts.next()?.to_string();
    let target = parts.next()?;
    let path = target.split('?').next().unwrap_or("/").to_string();
    let mut length = 0usize;
    loop {
        let mut h = String::new();
        if r.read_line(&mut h).ok()? == 0 {
            return None;
        }
        let h = h.trim_end();
        if h.is_empty() {
            break;
        }
        if let Some((k, v)) = h.split_once(':') {
            if k.trim().eq_ignore_ascii_case("content-length") {
                length = v.trim().parse().ok()?;
            }
        }
    }
    if length > MAX_BODY {
        return None;
    }
    let mut body = vec![0u8; length];
    r.read_exact(&mut body).ok()?;
    Some(Request {
        method,
        path,
        body: String::from_utf8_lossy(&body).into_owned(),
    })
}

/// `application/x-www-form-urlencoded` pairs (`+` and `%XX` decoded).
fn parse_form(body: &str) -> Vec<(String, String)> {
    let decode = |s: &str| {
        let bytes = s.as_bytes();
        let mut out = Vec::with_capacity(bytes.len());
        let mut i = 0;
        while i < bytes.len() {
            match bytes[i] {
                b'+' => out.push(b' '),
                b'%' if i + 2 < bytes.len() => {
                    let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
                    match hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                        Some(b) => {
                            out.push(b);
                            i += 2;
                        }
                        None => out.push(b'%'),
                    }
                }
                b => out.push(b),
            }
            i += 1;
        }
        String::from_utf8_lossy(&out).into_owned()
    };
    body.split('&')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (k, v) = p.split_once('=').unwrap_or((p, ""));
            (decode(k), decode(v))
        })
        .collect()
}

/// Clip names the server hands out: `q<digits>-p<digits>-<a|b>.gif`, nothing else.
fn clip_name_ok(name: &str) -> bool {
    name.ends_with(".gif")
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'.')
        && !name.contains("..")
}

/// The value of the first `key` field of a form.
fn field<'f>(form: &'f [(String, String)], key: &str) -> Option<&'f str> {
    form.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

/// The question's page.
fn question_page(q: &Question<'_>, id: &str, clips: &[String; 2]) -> String {
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>promptnav: query {query}/{queries}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em}} .clips{{display:flex;gap:2em}} \
         figure{{margin:0;text-align:center}} img{{width:320px;image-rendering:pixelated}} \
         button{{font-size:1.2em;margin:0.5em}}</style></head>\n<body>\n\
         <h1>Which trajectory do you prefer?</h1>\n\
         <p>Query {query} of {queries}, pair {pair} of {pairs} (episode {episode}).</p>\n\
         <div class=\"clips\">\
         <figure><img id=\"clip-a\" src=\"/clips/{a}\" alt=\"first trajectory\"><figcaption>first</figcaption></figure>\
         <figure><img id=\"clip-b\" src=\"/clips/{b}\" alt=\"second trajectory\"><figcaption>second</figcaption></figure>\
         </div>\n<form method=\"post\" action=\"/answer\">\
         <input type=\"hidden\" name=\"question\" value=\"{id}\">\
         <button id=\"choice-a\" name=\"choice\" value=\"a\">First</button>\
         <button id=\"choice-equal\" name=\"choice\" value=\"equal\">No preference</button>\
         <button id=\"choice-b\" name=\"choice\" value=\"b\">Second</button>\
         </form>\n</body></html>\n",
        query = q.query + 1,
        queries = q.queries,
        pair = q.pair + 1,
        pairs = q.pairs,
        episode = q.a.episode,
        a = clips[0],
        b = clips[1],
    )
}

/// What the demonstration page shows at one step.
struct StepView<'a> {
    /// `<demonstration>-<step>`: the form's `step` field.
    id: String,
    /// Demonstration (0-based) and how many there are.
    demo: usize,
    demos: usize,
    /// Actions taken so far in this demonstration, and the episode's limit.
    step: usize,
    max_steps: u32,
    /// The episode's target category (ObjectNav).
    target: Option<&'a str>,
}

/// The demonstration step's page: the frame, one button per key, and a script that turns a
/// key press into its button's click (and sends at most one press per page).
fn step_page(v: &StepView<'_>) -> String {
    let goal = v.target.map_or_else(
        || "Demonstrate the task".to_string(),
        |t| format!("Find the {}", escape(t)),
    );
    let buttons: String = ACTION_KEYS
        .iter()
        .map(|(k, a)| (*k, format!("{a:?}")))
        .chain([(STOP_KEY, "Stop".to_string())])
        .map(|(k, label)| {
            format!(
                "<button id=\"key-{k}\" name=\"key\" value=\"{k}\" data-key=\"{k}\">{label} \
                 ({k})</button>"
            )
        })
        .collect();
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\">\
         <title>promptnav: demonstration {demo}/{demos}, step {step}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em}} \
         img{{width:448px;image-rendering:pixelated}} \
         button{{font-size:1.2em;margin:0.3em}}</style></head>\n<body>\n\
         <h1>{goal}</h1>\n\
         <p>Demonstration {demo} of {demos}, step {step} (at most {max}).</p>\n\
         <img id=\"frame\" src=\"/frame.png?step={id}\" alt=\"what the robot sees\">\n\
         <form id=\"act\" method=\"post\" action=\"/act\">\
         <input type=\"hidden\" name=\"step\" value=\"{id}\">{buttons}</form>\n\
         <p>Keys: w ahead, a left, d right, u up, j down, e end, q stop.</p>\n\
         <script>\nvar sent = false;\n\
         document.getElementById('act').addEventListener('submit', function (e) {{ \
         if (sent) {{ e.preventDefault(); }} sent = true; }});\n\
         document.addEventListener('keydown', function (e) {{ \
         if (e.ctrlKey || e.metaKey || e.altKey) {{ return; }} \
         var bs = document.querySelectorAll('button[data-key]'); \
         for (var i = 0; i < bs.length; i++) {{ if (bs[i].dataset.key === e.key) {{ \
         e.preventDefault(); bs[i].click(); return; }} }} }});\n\
         </script>\n</body></html>\n",
        demo = v.demo + 1,
        demos = v.demos,
        step = v.step,
        max = v.max_steps,
        id = v.id,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::session::Shown;

    fn post(path: &str, body: &str) -> Request {
        Request {
            method: "POST".into(),
            path: path.into(),
            body: body.into(),
        }
    }

    fn get(path: &str) -> Request {
        Request {
            method: "GET".into(),
            path: path.into(),
            body: String::new(),
        }
    }

    #[test]
    fn requests_and_forms_parse() {
        let raw = "POST /answer?x=1 HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 25\r\n\r\n\
                   question=3-1&choice=a+%3D";
        let req = read_request(&mut raw.as_bytes()).unwrap();
        assert_eq!(req.method, "POST");
        assert_eq!(req.path, "/answer");
        assert_eq!(
            parse_form(&req.body),
            vec![
                ("question".to_string(), "3-1".to_string()),
                ("choice".to_string(), "a =".to_string())
            ]
        );
        // a body larger than the limit, or a truncated one, is no request
        let big = format!(
            "POST / HTTP/1.1\r\nContent-Length: {}\r\n\r\n",
            MAX_BODY + 1
        );
        assert!(read_request(&mut big.as_bytes()).is_none());
        let short = "POST / HTTP/1.1\r\nContent-Length: 10\r\n\r\nabc";
        assert!(read_request(&mut short.as_bytes()).is_none());
        assert_eq!(
            parse_form("a=%zz&b"),
            vec![("a".into(), "%zz".into()), ("b".into(), "".into())]
        );
    }

    #[test]
    fn only_clip_names_are_served() {
        assert!(clip_name_ok("q3-p0-a.gif"));
        assert!(!clip_name_ok("../labels.jsonl"));
        assert!(!clip_name_ok("..gif"));
        assert!(!clip_name_ok("q3/../../x.gif"));
        assert!(!clip_name_ok("q3-p0-a.png"));
    }

    #[test]
    fn the_page_shows_both_clips_and_the_answer_buttons() {
        let s = Shown {
            weights: vec![0.2; 5],
            episode: 4,
            r: vec![0.0; 5],
        };
        let q = Question {
            query: 2,
            pair: 0,
            pairs: 1,
            queries: 10,
            a: &s,
            b: &s,
        };
        let clips = ["q2-p0-a.gif".to_string(), "q2-p0-b.gif".to_string()];
        let html = question_page(&q, "2-0", &clips);
        assert!(html.contains("src=\"/clips/q2-p0-a.gif\"") && html.contains("/clips/q2-p0-b.gif"));
        assert!(html.contains("value=\"2-0\"") && html.contains("Query 3 of 10"));
        for (id, value) in [
            ("choice-a", "a"),
            ("choice-equal", "equal"),
            ("choice-b", "b"),
        ] {
            assert!(
                html.contains(&format!("id=\"{id}\" name=\"choice\" value=\"{value}\"")),
                "{html}"
            );
        }
        assert!(!html.contains("<script>"), "{html}");
    }

    #[test]
    fn an_answer_is_taken_only_for_the_current_question() {
        let dir = Path::new("/nonexistent");
        let take = |body: &str| question_route(&post("/answer", body), "2-0", "page", dir);
        assert_eq!(
            take("question=2-0&choice=equal"),
            Routed::Input(Answer::Equal, Reply::next())
        );
        match take("question=1-0&choice=a") {
            Routed::Reply(r) => assert_eq!(r.status, "409 Conflict"),
            o => panic!("{o:?}"),
        }
        match take("question=2-0&choice=c") {
            Routed::Reply(r) => assert_eq!(r.status, "400 Bad Request"),
            o => panic!("{o:?}"),
        }
        assert_eq!(
            question_route(&get("/clips/q2-p0-a.gif"), "2-0", "page", dir),
            Routed::Reply(Reply::not_found())
        );
    }

    #[test]
    fn a_press_is_taken_as_its_action_or_stop() {
        let take = |body: &str| step_route(&post("/act", body), "1-4", "page", b"png");
        for (k, a) in ACTION_KEYS {
            assert_eq!(
                take(&format!("step=1-4&key={k}")),
                Routed::Input(Some(a), Reply::next()),
                "{k}"
            );
        }
        match take("key=q&step=1-4") {
            Routed::Input(None, r) => {
                assert_eq!(r.status, "200 OK");
                assert!(String::from_utf8_lossy(&r.body).contains("rerun the same command"));
            }
            o => panic!("{o:?}"),
        }
        for bad in ["step=1-4&key=x", "step=1-4", "step=1-4&key=W"] {
            match take(bad) {
                Routed::Reply(r) => assert_eq!(r.status, "400 Bad Request", "{bad}"),
                o => panic!("{bad}: {o:?}"),
            }
        }
        assert_eq!(
            step_route(&get("/frame.png"), "1-4", "page", b"png"),
            Routed::Reply(Reply::new("200 OK", "image/png", b"png".to_vec()))
        );
        assert_eq!(
            step_route(&get("/"), "1-4", "page", b"png"),
            Routed::Reply(Reply::html("200 OK", "page"))
        );
        assert_eq!(
            step_route(&get("/clips/q0-p0-a.gif"), "1-4", "page", b"png"),
            Routed::Reply(Reply::not_found())
        );
    }

    #[test]
    fn a_press_for_another_step_is_refused_and_changes_nothing() {
        // an earlier step of this demonstration, the same step of another one (a second tab),
        // Stop from a stale tab, no step at all
        for body in [
            "step=1-3&key=w",
            "step=0-4&key=w",
            "step=1-3&key=q",
            "key=e",
        ] {
            match step_route(&post("/act", body), "1-4", "page", b"png") {
                Routed::Reply(r) => assert_eq!(r.status, "409 Conflict", "{body}"),
                o => panic!("{body}: {o:?}"),
            }
        }
    }

    #[test]
    fn the_step_page_shows_frame_goal_step_and_every_key() {
        let mut v = StepView {
            id: "1-4".into(),
            demo: 1,
            demos: 3,
            step: 4,
            max_steps: 500,
            target: Some("Vase<"),
        };
        let html = step_page(&v);
        assert!(html.contains("Find the Vase&lt;"), "{html}");
        assert!(
            html.contains("Demonstration 2 of 3, step 4 (at most 500)"),
            "{html}"
        );
        assert!(html.contains("src=\"/frame.png?step=1-4\""), "{html}");
        assert!(html.contains("name=\"step\" value=\"1-4\""), "{html}");
        for k in ["w", "a", "d", "e", "u", "j", "q"] {
            assert!(html.contains(&format!("data-key=\"{k}\"")), "{k}: {html}");
        }
        assert!(
            html.contains(">MoveAhead (w)<") && html.contains(">Stop (q)<"),
            "{html}"
        );
        v.target = None;
        let html = step_page(&v);
        assert!(html.contains("Demonstrate the task"), "{html}");
    }
}
