//! Asking a person through a local web page: a minimal HTTP/1.1 server on 127.0.0.1 (std
//! `TcpListener`, one connection at a time, `Connection: close`) that serves the current
//! question's page (the two clips side by side, three buttons), the clips themselves, and
//! takes the answer as a form POST to `/answer`; it then redirects to `/`, which shows the next
//! question once it is ready. A POST for another question than the current one (a stale tab)
//! is refused with 409 and changes nothing.
//!
//! Routes: `GET /` the page, `GET /clips/<name>.gif` a clip, `POST /answer` with
//! `question=<query>-<pair>&choice=a|b|equal`.

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::time::Duration;

use super::ask::Clips;
use crate::prefs::session::{Answer, Judge, Question};
use crate::prefs::PrefsError;

/// How long one connection may take to send its request.
const READ_TIMEOUT: Duration = Duration::from_secs(2);
/// Largest request body accepted, bytes.
const MAX_BODY: usize = 4096;

/// A person answering on a local web page.
pub(super) struct Web<'a> {
    listener: TcpListener,
    clips: Clips<'a>,
    autoclick: Option<Answer>,
}

/// A parsed request: method, path (query string removed) and body.
#[derive(Debug, PartialEq)]
struct Request {
    method: String,
    path: String,
    body: String,
}

impl<'a> Web<'a> {
    /// Binds 127.0.0.1:`port` (0 = any free port). `autoclick` (a test hook) makes the page
    /// click that answer's button once loaded.
    pub(super) fn bind(
        port: u16,
        clips: Clips<'a>,
        autoclick: Option<Answer>,
    ) -> std::io::Result<Self> {
        let listener = TcpListener::bind(("127.0.0.1", port))?;
        Ok(Web {
            listener,
            clips,
            autoclick,
        })
    }

    /// The page's URL.
    pub(super) fn url(&self) -> String {
        match self.listener.local_addr() {
            Ok(a) => format!("http://{a}/"),
            Err(_) => "http://127.0.0.1/".into(),
        }
    }

    /// Serves one connection; returns the answer if it carried one for `id`.
    fn serve(
        &self,
        stream: TcpStream,
        q: &Question<'_>,
        id: &str,
        clips: &[String; 2],
    ) -> Option<Answer> {
        let _ = stream.set_read_timeout(Some(READ_TIMEOUT));
        let mut reader = BufReader::new(stream);
        let req = read_request(&mut reader)?;
        let mut stream = reader.into_inner();
        let (status, kind, body, answer): (&str, &str, Vec<u8>, Option<Answer>) = match (
            req.method.as_str(),
            req.path.as_str(),
        ) {
            ("GET", "/") => (
                "200 OK",
                "text/html; charset=utf-8",
                page(q, id, clips, self.autoclick).into_bytes(),
                None,
            ),
            ("GET", p) if p.starts_with("/clips/") => {
                let name = &p["/clips/".len()..];
                match clip_name_ok(name)
                    .then(|| std::fs::read(self.clips.dir().join(name)).ok())
                    .flatten()
                {
                    Some(bytes) => ("200 OK", "image/gif", bytes, None),
                    None => not_found(),
                }
            }
            ("POST", "/answer") => {
                let form = parse_form(&req.body);
                let choice =
                    form.iter()
                        .find(|(k, _)| k == "choice")
                        .and_then(|(_, v)| match v.as_str() {
                            "a" => Some(Answer::A),
                            "b" => Some(Answer::B),
                            "equal" => Some(Answer::Equal),
                            _ => None,
                        });
                let same = form.iter().any(|(k, v)| k == "question" && v == id);
                match (choice, same) {
                        (Some(c), true) => {
                            let _ = stream.write_all(
                                b"HTTP/1.1 303 See Other\r\nLocation: /\r\nContent-Length: 0\r\n\
                                  Connection: close\r\n\r\n",
                            );
                            return Some(c);
                        }
                        (None, _) => (
                            "400 Bad Request",
                            "text/plain",
                            b"choice must be a, b or equal".to_vec(),
                            None,
                        ),
                        (_, false) => (
                            "409 Conflict",
                            "text/html; charset=utf-8",
                            b"<p>That question was already answered. <a href=\"/\">Current question</a></p>"
                                .to_vec(),
                            None,
                        ),
                    }
            }
            _ => not_found(),
        };
        let head = format!(
            "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
             Cache-Control: no-store\r\nConnection: close\r\n\r\n",
            body.len()
        );
        let _ = stream
            .write_all(head.as_bytes())
            .and_then(|()| stream.write_all(&body));
        answer
    }
}

fn not_found() -> (&'static str, &'static str, Vec<u8>, Option<Answer>) {
    ("404 Not Found", "text/plain", b"not found".to_vec(), None)
}

impl Judge for Web<'_> {
    fn judge(&mut self, q: &Question<'_>) -> Result<Answer, PrefsError> {
        let clips = self.clips.render(q)?;
        let id = format!("{}-{}", q.query, q.pair);
        loop {
            let (stream, _) = self
                .listener
                .accept()
                .map_err(|e| PrefsError::Labeler(format!("web page: {e}")))?;
            if let Some(answer) = self.serve(stream, q, &id, &clips) {
                return Ok(answer);
            }
        }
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

/// The question's page.
fn page(q: &Question<'_>, id: &str, clips: &[String; 2], autoclick: Option<Answer>) -> String {
    let script = autoclick.map_or_else(String::new, |a| {
        let button = match a {
            Answer::A => "choice-a",
            Answer::B => "choice-b",
            Answer::Equal => "choice-equal",
        };
        format!(
            "<script>window.addEventListener('load', function () {{ \
             document.getElementById('{button}').click(); }});</script>"
        )
    });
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
         </form>\n{script}\n</body></html>\n",
        query = q.query + 1,
        queries = q.queries,
        pair = q.pair + 1,
        pairs = q.pairs,
        episode = q.a.episode,
        a = clips[0],
        b = clips[1],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prefs::session::Shown;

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
    fn the_page_shows_both_clips_and_the_hook_clicks_its_button() {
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
        let html = page(&q, "2-0", &clips, None);
        assert!(html.contains("src=\"/clips/q2-p0-a.gif\"") && html.contains("/clips/q2-p0-b.gif"));
        assert!(html.contains("value=\"2-0\"") && html.contains("Query 3 of 10"));
        assert!(!html.contains("<script>"));
        let html = page(&q, "2-0", &clips, Some(Answer::B));
        assert!(
            html.contains("getElementById('choice-b').click()"),
            "{html}"
        );
    }
}
