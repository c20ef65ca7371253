//! Asking a person through a local web page: an HTTP server on 127.0.0.1 ([`Server`], on
//! `tiny_http`: a worker thread per connection, so a browser's idle pre-connection holds up
//! nothing) that serves the current question or the current step of a demonstration; form
//! bodies are decoded by `form_urlencoded`.
//!
//! * A question ([`WebFrontend::judge`]): what the person is asked to judge, the target
//!   ("find: Television"), a one-line reminder of the objectives, and per trajectory its
//!   egocentric clip, its top-down map with the path (eval's picture drawing), its length and
//!   collisions; three buttons; the answer is a form POST to `/answer`.
//! * A demonstration ([`WebPerson`]): the robot's current egocentric frame, the target, the
//!   step, one button per action and a Stop button, with the terminal's keys (`w` MoveAhead,
//!   `a` RotateLeft, `d` RotateRight, `u` LookUp, `j` LookDown, `e` End, `q` stop); each press
//!   is a form POST to `/act`, the env steps with the action, and the page shows the new frame.
//!
//! A POST that is taken redirects to `/`, which shows the next question or step once it is
//! ready. A POST for another question or step than the current one (a stale tab) is refused
//! with 409 and changes nothing.
//!
//! Routes: `GET /` the page; questions: `GET /clips/<name>` a clip (`.gif`) or map
//! (`-map.png`), `POST /answer` with `question=<query>-<pair>&choice=a|b|equal`;
//! demonstrations: `GET /frame.png` the current frame, `POST /act` with
//! `step=<demonstration>-<step>&key=w|a|d|u|j|e|q`.

use std::io::Read;
use std::net::SocketAddr;
use std::path::Path;

use super::ask::{announce_demo, parse_action, show_note, ACTION_KEYS, STOP_KEY};
use crate::agents::Agent;
use crate::env::nav::NavEnv;
use crate::env::{EnvError, Obs};
use crate::eval::infer::{Clip, Clips, Frontend, Note, QuestionClips};
use crate::mjcf::xml::escape;
use crate::prefs::language::prompt::objective_definitions;
use crate::prefs::session::{Answer, Question};
use crate::prefs::PrefsError;
use crate::task::episode::Episode;
use crate::task::{Action, TaskKind};

/// Largest request body accepted, bytes.
const MAX_BODY: usize = 4096;

/// The local HTTP server on 127.0.0.1.
struct Server {
    http: tiny_http::Server,
}

/// A request as the routes see it: method, path (query string removed) and body.
#[derive(Debug, PartialEq)]
struct Request {
    method: String,
    path: String,
    body: String,
}

/// A response: status code, content type, a `Location` for redirects, body.
#[derive(Debug, PartialEq)]
struct Reply {
    status: u16,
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
    fn new(status: u16, kind: &'static str, body: Vec<u8>) -> Self {
        Reply {
            status,
            kind,
            location: None,
            body,
        }
    }

    fn html(status: u16, body: &str) -> Self {
        Reply::new(status, "text/html; charset=utf-8", body.as_bytes().to_vec())
    }

    fn text(status: u16, body: &str) -> Self {
        Reply::new(status, "text/plain", body.as_bytes().to_vec())
    }

    fn not_found() -> Self {
        Reply::text(404, "not found")
    }

    /// `409 Conflict` for a POST about another question or step than the current one.
    fn stale(what: &str) -> Self {
        Reply::html(
            409,
            &format!("<p>{what} <a href=\"/\">Current page</a></p>"),
        )
    }

    /// `303 See Other` to `/`, where the next question or step appears.
    fn next() -> Self {
        Reply {
            location: Some("/"),
            ..Reply::new(303, "text/plain", Vec::new())
        }
    }

    /// As a `tiny_http` response, with a `Content-Length` (never chunked) and `no-store`.
    fn into_response(self) -> tiny_http::Response<std::io::Cursor<Vec<u8>>> {
        let header = |k: &str, v: &str| {
            tiny_http::Header::from_bytes(k.as_bytes(), v.as_bytes()).expect("ASCII header")
        };
        let mut r = tiny_http::Response::from_data(self.body)
            .with_status_code(self.status)
            .with_chunked_threshold(usize::MAX)
            .with_header(header("Content-Type", self.kind))
            .with_header(header("Cache-Control", "no-store"));
        if let Some(l) = self.location {
            r.add_header(header("Location", l));
        }
        r
    }
}

impl Server {
    /// Binds 127.0.0.1:`port` (0 = any free port).
    fn bind(port: u16) -> std::io::Result<Self> {
        let http = tiny_http::Server::http(("127.0.0.1", port)).map_err(std::io::Error::other)?;
        Ok(Server { http })
    }

    /// The bound address.
    fn addr(&self) -> Option<SocketAddr> {
        self.http.server_addr().to_ip()
    }

    /// The page's URL.
    fn url(&self) -> String {
        match self.addr() {
            Some(a) => format!("http://{a}/"),
            None => "http://127.0.0.1/".into(),
        }
    }

    /// Answers requests with `route` until one carries the awaited input. Connections are
    /// read by the server's workers, so a slow or idle one delays only itself.
    ///
    /// # Errors
    /// The server stopped.
    fn wait<T>(&self, mut route: impl FnMut(&Request) -> Routed<T>) -> std::io::Result<T> {
        loop {
            let mut rq = self.http.recv()?;
            let routed = match read_request(&mut rq) {
                Some(req) => route(&req),
                None => Routed::Reply(Reply::text(413, "request body too large")),
            };
            // a browser that went away is ignored
            match routed {
                Routed::Reply(r) => {
                    let _ = rq.respond(r.into_response());
                }
                Routed::Input(input, r) => {
                    let _ = rq.respond(r.into_response());
                    return Ok(input);
                }
            }
        }
    }
}

/// The method, path and body (at most [`MAX_BODY`] bytes; `None` when larger) of a request.
fn read_request(rq: &mut tiny_http::Request) -> Option<Request> {
    if rq.body_length().is_some_and(|n| n > MAX_BODY) {
        return None;
    }
    let mut body = Vec::new();
    rq.as_reader()
        .take(MAX_BODY as u64 + 1)
        .read_to_end(&mut body)
        .ok()?;
    if body.len() > MAX_BODY {
        return None;
    }
    Some(Request {
        method: rq.method().as_str().to_string(),
        path: rq.url().split('?').next().unwrap_or("/").to_string(),
        body: String::from_utf8_lossy(&body).into_owned(),
    })
}

/// A person answering questions, or demonstrating, on one local web page (so that every
/// question and demonstration is on the same URL).
pub(super) struct WebFrontend {
    server: Option<Server>,
    port: u16,
    quiet: bool,
}

impl WebFrontend {
    /// A page on 127.0.0.1:`port` (0 = any free port), bound by [`WebFrontend::open`] or at
    /// the first demonstration.
    pub(super) fn new(port: u16, quiet: bool) -> Self {
        WebFrontend {
            server: None,
            port,
            quiet,
        }
    }

    /// Binds the page (once) and returns its URL.
    ///
    /// # Errors
    /// The port cannot be bound.
    pub(super) fn open(&mut self) -> std::io::Result<String> {
        if self.server.is_none() {
            self.server = Some(Server::bind(self.port)?);
        }
        Ok(self.server.as_ref().map(Server::url).unwrap_or_default())
    }

    /// The bound server.
    fn server(&self) -> std::io::Result<&Server> {
        self.server
            .as_ref()
            .ok_or_else(|| std::io::Error::other("the page is not open"))
    }
}

impl Frontend for WebFrontend {
    fn note(&mut self, note: Note) {
        show_note(note, self.quiet);
    }

    fn judge(&mut self, clips: &Clips<'_>, q: &Question<'_>) -> Result<Answer, PrefsError> {
        let shown = clips.render(q)?;
        let id = format!("{}-{}", q.query, q.pair);
        let page = question_page(q, &id, &shown, clips.space().task());
        let dir = clips.dir();
        self.server()
            .and_then(|s| s.wait(|req| question_route(req, &id, &page, dir)))
            .map_err(|e| PrefsError::Labeler(format!("web page: {e}")))
    }

    fn demonstrator(
        &mut self,
        demo: usize,
        demos: usize,
        episode: &Episode,
    ) -> Result<Box<dyn Agent + '_>, std::io::Error> {
        if self.server.is_none() {
            let url = self.open()?;
            eprintln!("open {url} in a browser to demonstrate");
        }
        announce_demo(demo, demos, episode);
        Ok(Box::new(WebPerson {
            server: self.server()?,
            demo,
            demos,
            target: episode.target.clone(),
            step: 0,
        }))
    }
}

/// The question routes (module docs): `page` at `/`, the clips and maps read from `dir`, and
/// the answer to question `id`.
fn question_route(req: &Request, id: &str, page: &str, dir: &Path) -> Routed<Answer> {
    match (req.method.as_str(), req.path.as_str()) {
        ("GET", "/") => Routed::Reply(Reply::html(200, page)),
        ("GET", p) if p.starts_with("/clips/") => {
            let name = &p["/clips/".len()..];
            Routed::Reply(
                match clip_kind(name).and_then(|kind| {
                    std::fs::read(dir.join(name))
                        .ok()
                        .map(|bytes| Reply::new(200, kind, bytes))
                }) {
                    Some(reply) => reply,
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
                (None, _) => Routed::Reply(Reply::text(400, "choice must be a, b or equal")),
                (_, false) => Routed::Reply(Reply::stale("That question was already answered.")),
            }
        }
        _ => Routed::Reply(Reply::not_found()),
    }
}

/// One demonstration on the page: each `act` serves the step's page until an action (or Stop)
/// is pressed.
pub(super) struct WebPerson<'p> {
    server: &'p Server,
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
        ("GET", "/") => Routed::Reply(Reply::html(200, page)),
        ("GET", "/frame.png") => Routed::Reply(Reply::new(200, "image/png", frame.to_vec())),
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
                (Some(None), true) => Routed::Input(None, Reply::html(200, STOPPED_PAGE)),
                (None, _) => Routed::Reply(Reply::text(400, "key must be w, a, d, u, j, e or q")),
                (_, false) => Routed::Reply(Reply::stale(
                    "That is not the current step (already taken, or another tab's).",
                )),
            }
        }
        _ => Routed::Reply(Reply::not_found()),
    }
}

/// `application/x-www-form-urlencoded` pairs (`+` and `%XX` decoded; a malformed escape is
/// kept as it is).
fn parse_form(body: &str) -> Vec<(String, String)> {
    form_urlencoded::parse(body.as_bytes())
        .into_owned()
        .collect()
}

/// The content type of a file the question page may ask for: `q<digits>-p<digits>-<a|b>.gif`
/// (a clip) or `…-map.png` (its map); `None` for any other name.
fn clip_kind(name: &str) -> Option<&'static str> {
    let plain = name
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'.')
        && !name.contains("..")
        && name.starts_with('q');
    if !plain {
        None
    } else if name.ends_with("-map.png") {
        Some("image/png")
    } else if name.ends_with(".gif") {
        Some("image/gif")
    } else {
        None
    }
}

/// The value of the first `key` field of a form.
fn field<'f>(form: &'f [(String, String)], key: &str) -> Option<&'f str> {
    form.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

/// What the person is asked to judge: ObjectNav's target, or FleeNav's goal.
fn goal_line(task: TaskKind, target: Option<&str>) -> String {
    match (task, target) {
        (TaskKind::ObjectNav, Some(t)) => format!("find: {}", escape(t)),
        (TaskKind::ObjectNav, None) => "find: the target object".into(),
        (TaskKind::FleeNav, _) => "flee: get as far from the start as possible".into(),
    }
}

/// The one-line reminder of what the objectives mean, in the words of the language prompt
/// (FleeNav's flee term is always on; its other three are what the answers weigh).
fn objectives_line(task: TaskKind) -> String {
    let flee = [("Flee", "get far from where the robot starts.")];
    let lead: &[(&str, &str)] = match task {
        TaskKind::FleeNav => &flee,
        TaskKind::ObjectNav => &[],
    };
    lead.iter()
        .chain(objective_definitions(task))
        .map(|(name, what)| format!("<b>{name}</b>: {}", what.trim_end_matches('.')))
        .collect::<Vec<_>>()
        .join(" · ")
}

/// One trajectory's figure: its clip, its map with the path, its length and collisions.
fn trajectory_figure(tag: &str, caption: &str, c: &Clip) -> String {
    let plural = |n: u32, one: &str| {
        if n == 1 {
            format!("{n} {one}")
        } else {
            format!("{n} {one}s")
        }
    };
    format!(
        "<figure id=\"trajectory-{tag}\"><figcaption>{caption}</figcaption>\
         <img class=\"clip\" id=\"clip-{tag}\" src=\"/clips/{gif}\" alt=\"{caption} trajectory, as \
         the robot saw it\">\
         <img class=\"map\" id=\"map-{tag}\" src=\"/clips/{map}\" alt=\"{caption} trajectory, from \
         above\">\
         <p class=\"stats\" id=\"stats-{tag}\">{steps}, {length:.1} m, {collisions}</p></figure>",
        gif = c.gif,
        map = c.map,
        steps = plural(c.steps, "step"),
        length = c.path_length_m,
        collisions = plural(c.collisions, "collision"),
    )
}

/// The question's page.
fn question_page(q: &Question<'_>, id: &str, shown: &QuestionClips, task: TaskKind) -> String {
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>promptnav: query {query}/{queries}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em}} .clips{{display:flex;gap:2em}} \
         figure{{margin:0;text-align:center}} figcaption{{font-weight:bold;font-size:1.2em}} \
         img{{display:block;width:320px;margin:0.4em auto}} img.clip{{image-rendering:pixelated}} \
         #goal{{font-size:1.4em}} .objectives{{font-size:0.9em;color:#444}} \
         button{{font-size:1.2em;margin:0.5em}}</style></head>\n<body>\n\
         <h1>Which trajectory do you prefer?</h1>\n\
         <p id=\"goal\">{goal}</p>\n\
         <p>Query {query} of {queries}, pair {pair} of {pairs} (episode {episode}).</p>\n\
         <p class=\"objectives\" id=\"objectives\">Objectives: {objectives}.</p>\n\
         <div class=\"clips\">{a}{b}</div>\n\
         <form method=\"post\" action=\"/answer\">\
         <input type=\"hidden\" name=\"question\" value=\"{id}\">\
         <button id=\"choice-a\" name=\"choice\" value=\"a\">First</button>\
         <button id=\"choice-equal\" name=\"choice\" value=\"equal\">No preference</button>\
         <button id=\"choice-b\" name=\"choice\" value=\"b\">Second</button>\
         </form>\n</body></html>\n",
        query = q.query + 1,
        queries = q.queries,
        pair = q.pair + 1,
        pairs = q.pairs,
        goal = goal_line(task, shown.target.as_deref()),
        episode = escape(&shown.episode),
        objectives = objectives_line(task),
        a = trajectory_figure("a", "First", &shown.clips[0]),
        b = trajectory_figure("b", "Second", &shown.clips[1]),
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
    use std::io::Write;
    use std::net::TcpStream;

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
    fn forms_decode_plus_and_percent_escapes() {
        assert_eq!(
            parse_form("question=3-1&choice=a+%3D"),
            vec![
                ("question".to_string(), "3-1".to_string()),
                ("choice".to_string(), "a =".to_string())
            ]
        );
        assert_eq!(
            parse_form("a=%zz&b"),
            vec![("a".into(), "%zz".into()), ("b".into(), "".into())]
        );
    }

    #[test]
    fn only_clip_and_map_names_are_served() {
        assert_eq!(clip_kind("q3-p0-a.gif"), Some("image/gif"));
        assert_eq!(clip_kind("q3-p0-b-map.png"), Some("image/png"));
        assert_eq!(clip_kind("../labels.jsonl"), None);
        assert_eq!(clip_kind("..gif"), None);
        assert_eq!(clip_kind("q3/../../x.gif"), None);
        assert_eq!(clip_kind("q3-p0-a.png"), None);
        assert_eq!(clip_kind("result.gif"), None);
    }

    fn clip(tag: &str, steps: u32, collisions: u32) -> Clip {
        Clip {
            gif: format!("q2-p0-{tag}.gif"),
            map: format!("q2-p0-{tag}-map.png"),
            steps,
            path_length_m: 3.25,
            collisions,
        }
    }

    #[test]
    fn the_page_shows_target_objectives_clips_maps_figures_and_buttons() {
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
        let shown = QuestionClips {
            clips: [clip("a", 31, 1), clip("b", 1, 0)],
            episode: "ep-4".into(),
            target: Some("Television<".into()),
        };
        let html = question_page(&q, "2-0", &shown, TaskKind::ObjectNav);
        assert!(
            html.contains("<p id=\"goal\">find: Television&lt;</p>"),
            "{html}"
        );
        for src in [
            "/clips/q2-p0-a.gif",
            "/clips/q2-p0-b.gif",
            "/clips/q2-p0-a-map.png",
            "/clips/q2-p0-b-map.png",
        ] {
            assert!(html.contains(&format!("src=\"{src}\"")), "{src}: {html}");
        }
        assert!(
            html.contains("id=\"stats-a\">31 steps, 3.2 m, 1 collision<"),
            "{html}"
        );
        assert!(
            html.contains("id=\"stats-b\">1 step, 3.2 m, 0 collisions<"),
            "{html}"
        );
        // the five objectives, in weight order, on one line
        let line = html
            .lines()
            .find(|l| l.contains("id=\"objectives\""))
            .unwrap();
        let at: Vec<usize> = [
            "Time efficiency",
            "Path efficiency",
            "House exploration",
            "Safety",
            "Object exploration",
        ]
        .iter()
        .map(|o| line.find(&format!("<b>{o}</b>")).expect(o))
        .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{line}");
        assert!(html.contains("value=\"2-0\"") && html.contains("Query 3 of 10"));
        assert!(html.contains("(episode ep-4)"), "{html}");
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
        // FleeNav: no target; flee and its three preference objectives
        let html = question_page(&q, "2-0", &shown, TaskKind::FleeNav);
        assert!(html.contains("flee: get as far from the start"), "{html}");
        let line = html
            .lines()
            .find(|l| l.contains("id=\"objectives\""))
            .unwrap();
        for o in ["Flee", "Time efficiency", "House exploration", "Safety"] {
            assert!(line.contains(&format!("<b>{o}</b>")), "{o}: {line}");
        }
        assert!(!line.contains("Path efficiency"), "{line}");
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
            Routed::Reply(r) => assert_eq!(r.status, 409),
            o => panic!("{o:?}"),
        }
        match take("question=2-0&choice=c") {
            Routed::Reply(r) => assert_eq!(r.status, 400),
            o => panic!("{o:?}"),
        }
        assert_eq!(
            question_route(&get("/clips/q2-p0-a.gif"), "2-0", "page", dir),
            Routed::Reply(Reply::not_found())
        );
    }

    /// Sends `request` on `conn` and reads the reply until the server closes it.
    fn exchange(conn: &mut TcpStream, request: &str) -> String {
        conn.write_all(request.as_bytes()).unwrap();
        let mut reply = String::new();
        conn.read_to_string(&mut reply).unwrap();
        reply
    }

    #[test]
    fn an_idle_connection_does_not_hold_up_another() {
        let server = Server::bind(0).unwrap();
        let addr = server.addr().unwrap();
        let post = move |choice: &str| {
            let body = format!("question=0-0&choice={choice}");
            format!(
                "POST /answer HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\
                 Content-Length: {}\r\n\r\n{body}",
                body.len()
            )
        };
        let client = std::thread::spawn(move || {
            // a browser's pre-connection, opened first and silent until the other connection
            // has its answer; a guard against a hang, not a timing check
            let guard = Some(std::time::Duration::from_secs(60));
            let mut idle = TcpStream::connect(addr).unwrap();
            idle.set_read_timeout(guard).unwrap();
            let mut other = TcpStream::connect(addr).unwrap();
            other.set_read_timeout(guard).unwrap();
            let first = exchange(&mut other, &post("a"));
            // the pre-connection is still usable afterwards
            let second = exchange(&mut idle, &post("b"));
            (first, second)
        });
        let route = |req: &Request| question_route(req, "0-0", "page", Path::new("/nonexistent"));
        assert_eq!(server.wait(route).unwrap(), Answer::A);
        assert_eq!(server.wait(route).unwrap(), Answer::B);
        let (first, second) = client.join().unwrap();
        for reply in [first, second] {
            assert!(reply.starts_with("HTTP/1.1 303"), "{reply}");
            assert!(reply.contains("Location: /\r\n"), "{reply}");
            assert!(reply.contains("Cache-Control: no-store"), "{reply}");
        }
    }

    #[test]
    fn a_large_body_is_refused_and_the_page_binds_loopback_only() {
        let server = Server::bind(0).unwrap();
        let addr = server.addr().unwrap();
        assert!(addr.ip().is_loopback(), "{addr}");
        let client = std::thread::spawn(move || {
            let big = "x".repeat(MAX_BODY + 1);
            let mut conn = TcpStream::connect(addr).unwrap();
            let too_big = exchange(
                &mut conn,
                &format!(
                    "POST /answer HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\
                     Content-Length: {}\r\n\r\n{big}",
                    big.len()
                ),
            );
            let mut conn = TcpStream::connect(addr).unwrap();
            let page = exchange(
                &mut conn,
                &format!("GET /?x=1 HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"),
            );
            (too_big, page)
        });
        let got = server.wait(|req| {
            if req.path == "/" {
                Routed::Input(req.method.clone(), Reply::html(200, "the page"))
            } else {
                Routed::Reply(Reply::not_found())
            }
        });
        assert_eq!(got.unwrap(), "GET");
        let (too_big, page) = client.join().unwrap();
        assert!(too_big.starts_with("HTTP/1.1 413"), "{too_big}");
        assert!(page.starts_with("HTTP/1.1 200"), "{page}");
        assert!(page.ends_with("the page"), "{page}");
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
                assert_eq!(r.status, 200);
                assert!(String::from_utf8_lossy(&r.body).contains("rerun the same command"));
            }
            o => panic!("{o:?}"),
        }
        for bad in ["step=1-4&key=x", "step=1-4", "step=1-4&key=W"] {
            match take(bad) {
                Routed::Reply(r) => assert_eq!(r.status, 400, "{bad}"),
                o => panic!("{bad}: {o:?}"),
            }
        }
        assert_eq!(
            step_route(&get("/frame.png"), "1-4", "page", b"png"),
            Routed::Reply(Reply::new(200, "image/png", b"png".to_vec()))
        );
        assert_eq!(
            step_route(&get("/"), "1-4", "page", b"png"),
            Routed::Reply(Reply::html(200, "page"))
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
                Routed::Reply(r) => assert_eq!(r.status, 409, "{body}"),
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
