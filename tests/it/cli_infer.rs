//! `promptnav infer pairwise | group | demo | eval` end to end on the hand-made house of
//! `cli_eval`: simulated sessions give simplex vectors, the same for the same seed; an
//! interrupted terminal session resumes to the uninterrupted result; another run's labels are
//! refused; a person's demonstration is typed in; the question page is answered and
//! demonstrations are pressed on the demonstration page in headless Chromium, whose screenshot
//! of the question page shows both maps; `infer eval` writes the Table-3 rows; a hosted LLM
//! endpoint without its key is bad input.

use super::cli_eval::setup;
use super::{bin, run};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The common arguments of a small session on the fixture's three episodes.
fn session<'a>(method: &'a str, policy: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "infer",
        method,
        "--policy",
        policy,
        "--episodes",
        "episodes.jsonl",
        "--size",
        "64x64",
        "--clip-size",
        "48",
        "--seed",
        "5",
        "--out",
        out,
    ]
}

/// Runs the binary with `stdin` fed to it; returns (exit code, stdout, stderr).
fn run_with_input(args: &[&str], cwd: &Path, stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run promptnav");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The printed weight vector, checked to lie on the simplex with `k` entries.
fn weights(stdout: &str, k: usize) -> Vec<f64> {
    let w: Vec<f64> =
        serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    assert_eq!(w.len(), k, "{stdout}");
    assert!(w.iter().all(|&v| v >= 0.0), "{stdout}");
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-3, "{stdout}");
    w
}

/// The answer lines of a labels file (the header excluded).
fn labels(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().map(|l| serde_json::from_str(l).unwrap());
    let header: serde_json::Value = lines.next().unwrap();
    assert_eq!(header["kind"], "header");
    lines.collect()
}

#[test]
fn simulated_sessions_give_simplex_weights_and_repeat_for_a_seed() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let w_star = [
        "--simulate",
        "0.05,0.05,0.05,0.8,0.05",
        "--calibration",
        "4",
    ];
    let cases: [(&str, &[&str]); 3] = [
        ("pairwise", &["--n", "6"]),
        ("group", &["--n", "3", "--m", "2", "--selection", "active"]),
        ("demo", &["--n", "2", "--m", "4"]),
    ];
    let mut pairwise_stdout = String::new();
    for (method, extra) in cases {
        let mut results = Vec::new();
        for out in ["a", "b"] {
            let out = format!("{method}-{out}");
            let mut args = session(method, "random", &out);
            args.extend(w_star);
            args.extend(extra);
            let (code, stdout, err) = run(&args, dir.path());
            assert_eq!(code, 0, "{method}: {err}");
            weights(&stdout, 5);
            let result: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(dir.path().join(&out).join("result.json")).unwrap(),
            )
            .unwrap();
            assert_eq!(
                result["method"],
                if method == "group" {
                    "group_active"
                } else {
                    method
                }
            );
            assert!(result["simulated"].is_array(), "{result}");
            results.push((stdout, result));
        }
        assert_eq!(results[0], results[1], "{method}: same seed, other result");
        if method == "pairwise" {
            pairwise_stdout = results[0].0.clone();
        }
    }
    // every answer of the group session is in its labels file: N·M pairs
    assert_eq!(labels(&dir.path().join("group-a/labels.jsonl")).len(), 6);
    // a rerun of a finished session replays everything and prints the same weights
    let mut args = session("pairwise", "random", "pairwise-a");
    args.extend(w_star);
    args.extend(["--n", "6"]);
    let (code, stdout, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("resuming: 6 answers"), "{err}");
    assert!(err.contains("0 rollouts simulated"), "{err}");
    assert_eq!(stdout, pairwise_stdout);
}

#[test]
fn an_interrupted_terminal_session_resumes_to_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let args = |out| {
        let mut a = session("pairwise", "random", out);
        a.extend(["--n", "4"]);
        a
    };
    let (code, full, err) = run_with_input(&args("full"), dir.path(), "1\n2\n=\n1\n");
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.matches("which trajectory").count(), 4, "{err}");
    weights(&full, 5);
    // the clips a person sees
    let gif = std::fs::read(dir.path().join("full/clips/q0-p0-a.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    // two answers, then the input ends: both are saved, the run stops with exit 1
    let (code, _, err) = run_with_input(&args("part"), dir.path(), "1\n2\n");
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("2 answers are saved"), "{err}");
    assert_eq!(labels(&dir.path().join("part/labels.jsonl")).len(), 2);
    // the rerun asks only the two others and ends where the uninterrupted run did
    let (code, resumed, err) = run_with_input(&args("part"), dir.path(), "=\n1\n");
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.matches("which trajectory").count(), 2, "{err}");
    assert!(err.contains("query 3/4"), "{err}");
    assert_eq!(resumed, full);
    let answers: Vec<String> = labels(&dir.path().join("part/labels.jsonl"))
        .iter()
        .map(|l| l["answer"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(answers, ["a", "b", "equal", "a"]);
    // the same folder under another seed or method is another run: refused, naming the field
    let mut other = args("part");
    let seed = other.iter().position(|a| *a == "5").unwrap();
    other[seed] = "6";
    let (code, _, err) = run_with_input(&other, dir.path(), "");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("its seed is '5', this run's is '6'"), "{err}");
    let mut other = session("group", "random", "part");
    other.extend(["--n", "4"]);
    let (code, _, err) = run_with_input(&other, dir.path(), "");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("method"), "{err}");
    // bad arguments
    for (extra, what) in [
        (["--m", "3"], "--m 3"),
        (["--ui", "phone"], "--ui"),
        (["--simulate", "1,2"], "--simulate"),
    ] {
        let mut a = args("bad");
        a.extend(extra);
        let (code, _, err) = run_with_input(&a, dir.path(), "");
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(what), "{err}");
    }
}

#[test]
fn a_person_types_a_demonstration() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = session("demo", "random", "demo");
    args.extend(["--n", "1", "--m", "3"]);
    // an unknown key is asked again; End finishes the episode
    let (code, stdout, err) = run_with_input(&args, dir.path(), "w\nx\na\nj\ne\n");
    assert_eq!(code, 0, "{err}");
    weights(&stdout, 5);
    assert!(err.contains("find the Vase"), "{err}");
    assert!(err.contains("'x' is not one of the choices"), "{err}");
    let demos = promptnav::eval::record::read_records(&dir.path().join("demo/demos.jsonl"))
        .unwrap()
        .records;
    assert_eq!(demos.len(), 1);
    assert_eq!(demos[0].policy, "person");
    // MoveAhead, RotateLeft, LookDown, End in the official action order
    assert_eq!(demos[0].actions, vec![0, 1, 5, 3]);
    assert!(image::open(dir.path().join("demo/demo-frame.png")).is_ok());
    // the rerun reuses the recorded demonstration without asking
    let (code, again, err) = run_with_input(&args, dir.path(), "");
    assert_eq!(code, 0, "{err}");
    assert_eq!(again, stdout);
}

/// Chromium from Debian's package; scripts/setup.sh installs it, so its absence fails the test.
fn chromium() -> &'static str {
    ["chromium", "chromium-browser"]
        .into_iter()
        .find(|c| {
            Command::new(c)
                .arg("--version")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        })
        .expect("no chromium on PATH (scripts/setup.sh installs Debian's chromium)")
}

/// What the stand-in person does on each page the browser loads: the test's proxy adds a
/// script that clicks a question page's button, or presses a demonstration step page's key.
#[derive(Clone, Copy)]
enum Person {
    /// Clicks the button with this id on every question page.
    Click(&'static str),
    /// Presses these keys, one per demonstration step (a reloaded step presses its key again).
    Press(&'static str),
}

/// Which key the next step page presses: the step ids seen so far, in order.
#[derive(Default)]
struct Presses {
    steps: Vec<String>,
}

impl Person {
    /// The script added to the HTML `page`, if any.
    fn script(self, page: &str, presses: &mut Presses) -> Option<String> {
        match self {
            Person::Click(button) => page.contains(&format!("id=\"{button}\"")).then(|| {
                format!(
                    "window.addEventListener('load', function () {{ \
                     document.getElementById('{button}').click(); }});"
                )
            }),
            Person::Press(keys) => {
                let at = page.find("name=\"step\" value=\"")? + "name=\"step\" value=\"".len();
                let step = page[at..].split('"').next()?.to_string();
                let n = match presses.steps.iter().position(|s| *s == step) {
                    Some(n) => n,
                    None => {
                        presses.steps.push(step);
                        presses.steps.len() - 1
                    }
                };
                let key = keys.chars().nth(n)?;
                Some(format!(
                    "window.addEventListener('load', function () {{ \
                     document.dispatchEvent(new KeyboardEvent('keydown', {{key: '{key}'}})); }});"
                ))
            }
        }
    }
}

/// Reads one HTTP message (head and a `Content-Length` body, or everything until the peer
/// closes when `to_eof`) from `r`; `None` if the connection ends first.
fn read_message(r: &mut impl BufRead, to_eof: bool) -> Option<(String, Vec<u8>)> {
    let mut head = String::new();
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).ok()? == 0 {
            return None;
        }
        head.push_str(&line);
        if line == "\r\n" || line == "\n" {
            break;
        }
    }
    let mut body = Vec::new();
    if to_eof {
        r.read_to_end(&mut body).ok()?;
    } else {
        let length = head
            .lines()
            .filter_map(|l| l.split_once(':'))
            .find(|(k, _)| k.trim().eq_ignore_ascii_case("content-length"))
            .map_or(0, |(_, v)| v.trim().parse().unwrap_or(0));
        body.resize(length, 0);
        r.read_exact(&mut body).ok()?;
    }
    Some((head, body))
}

/// `head` with its `Connection` header replaced by `Connection: close`.
fn closing(head: &str) -> String {
    let mut lines: Vec<&str> = head
        .lines()
        .filter(|l| !l.is_empty() && !l.to_ascii_lowercase().starts_with("connection:"))
        .collect();
    lines.push("Connection: close");
    lines.iter().map(|l| format!("{l}\r\n")).collect::<String>() + "\r\n"
}

/// Passes one request of a browser connection on to the app at `app` (on a connection of its
/// own, closed after the reply) and the reply back, adding the person's script to HTML pages
/// (and fixing their `Content-Length`); the browser's connection is closed after it.
fn relay(browser: TcpStream, app: &str, person: Person, presses: &Mutex<Presses>) -> Option<()> {
    browser
        .set_read_timeout(Some(Duration::from_secs(30)))
        .ok()?;
    let mut from_browser = BufReader::new(browser.try_clone().ok()?);
    let (head, body) = read_message(&mut from_browser, false)?;
    let head = closing(&head);
    let mut upstream = TcpStream::connect(app).ok()?;
    upstream.write_all(head.as_bytes()).ok()?;
    upstream.write_all(&body).ok()?;
    let (head, mut body) = read_message(&mut BufReader::new(upstream), true)?;
    let mut head = closing(&head);
    if head
        .to_ascii_lowercase()
        .contains("content-type: text/html")
    {
        let page = String::from_utf8_lossy(&body).into_owned();
        if let Some(script) = person.script(&page, &mut presses.lock().unwrap()) {
            body = page
                .replace("</body>", &format!("<script>{script}</script></body>"))
                .into_bytes();
            head = head
                .lines()
                .map(|l| {
                    if l.to_ascii_lowercase().starts_with("content-length:") {
                        format!("Content-Length: {}\r\n", body.len())
                    } else {
                        format!("{l}\r\n")
                    }
                })
                .collect();
        }
    }
    let mut browser = from_browser.into_inner();
    browser.write_all(head.as_bytes()).ok()?;
    browser.write_all(&body).ok()
}

/// Runs the binary with `args` in `cwd` while headless `browser` visits the page it prints,
/// through a proxy that plays `person`, until it exits (at most ten visits); returns (exit
/// code, stdout, stderr).
fn browse(browser: &str, args: &[&str], cwd: &Path, person: Person) -> (i32, String, String) {
    let mut child = Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the URL is printed on stderr; keep draining it afterwards
    let (tx, rx) = std::sync::mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    let drain = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(i) = line.find("http://127.0.0.1:") {
                let url = line[i..].split_whitespace().next().unwrap().to_string();
                let _ = tx.send(url);
            }
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    let url = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the server printed its URL");
    let app = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();
    // the proxy: one thread per browser connection, until the app has exited
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    listener.set_nonblocking(true).unwrap();
    let proxy_url = format!("http://{}/", listener.local_addr().unwrap());
    let stop = Arc::new(AtomicBool::new(false));
    let proxy = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            let presses = Arc::new(Mutex::new(Presses::default()));
            while !stop.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((conn, _)) => {
                        conn.set_nonblocking(false).unwrap();
                        let (app, presses) = (app.clone(), Arc::clone(&presses));
                        std::thread::spawn(move || relay(conn, &app, person, &presses));
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(10)),
                }
            }
        })
    };
    let profile = tempfile::tempdir().unwrap();
    let mut visits = 0;
    while child.try_wait().unwrap().is_none() && visits < 10 {
        visits += 1;
        let page = Command::new("timeout")
            .args(["60", browser, "--headless", "--no-sandbox", "--disable-gpu"])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .args(["--virtual-time-budget=3000", "--dump-dom", &proxy_url])
            .stderr(Stdio::null())
            .output()
            .unwrap();
        assert!(page.status.success() || page.status.code() == Some(124));
    }
    let out = child.wait_with_output().unwrap();
    stop.store(true, Ordering::Relaxed);
    proxy.join().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        drain.join().unwrap(),
    )
}

#[test]
fn the_web_page_is_answered_in_headless_chromium() {
    let browser = chromium();
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = session("pairwise", "random", "web");
    args.extend(["--n", "3", "--ui", "web"]);
    let (code, stdout, err) = browse(browser, &args, dir.path(), Person::Click("choice-b"));
    assert_eq!(code, 0, "{err}");
    weights(&stdout, 5);
    let answers: Vec<String> = labels(&dir.path().join("web/labels.jsonl"))
        .iter()
        .map(|l| l["answer"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(answers, ["b", "b", "b"], "{err}");
    // the page showed each query's two clips and maps
    for q in 0..3 {
        for side in ["a", "b"] {
            for file in [
                format!("q{q}-p0-{side}.gif"),
                format!("q{q}-p0-{side}-map.png"),
            ] {
                let clip = dir.path().join("web/clips").join(file);
                assert!(clip.exists(), "{}", clip.display());
            }
        }
    }
}

/// Floor tints of the top-down maps (`TopDownColours::default().rooms`).
fn floor_tints() -> [[u8; 3]; 4] {
    promptnav::render::TopDownColours::default().rooms
}

#[test]
fn the_question_page_shows_maps_and_figures_in_a_headless_chromium_screenshot() {
    let browser = chromium();
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = session("pairwise", "random", "shot");
    // clips large enough to look at
    let size = args.iter().position(|a| *a == "48").unwrap();
    args[size] = "128";
    args.extend(["--n", "1", "--ui", "web"]);
    let mut child = Command::new(bin())
        .args(&args)
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let url = loop {
        let mut line = String::new();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no URL printed");
        if let Some(i) = line.find("http://127.0.0.1:") {
            break line[i..].split_whitespace().next().unwrap().to_string();
        }
    };
    // the page as the browser builds it, and as it looks (kept under the target folder, for a
    // person to look at: CARGO_TARGET_TMPDIR/question-page.png)
    let chrome = |extra: &[String]| {
        let out = Command::new("timeout")
            .args(["60", browser, "--headless", "--no-sandbox", "--disable-gpu"])
            .arg(format!(
                "--user-data-dir={}",
                dir.path().join("profile").display()
            ))
            .args(["--hide-scrollbars", "--window-size=1100,1250"])
            .args(["--virtual-time-budget=3000"])
            .args(extra)
            .arg(&url)
            .stderr(Stdio::null())
            .output()
            .unwrap();
        assert!(out.status.success(), "chromium failed: {:?}", out.status);
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let dom = chrome(&["--dump-dom".into()]);
    assert!(dom.contains("find: Vase"), "{dom}");
    for id in ["map-a", "map-b", "stats-a", "stats-b", "objectives"] {
        assert!(dom.contains(&format!("id=\"{id}\"")), "{id}: {dom}");
    }
    let shot = Path::new(env!("CARGO_TARGET_TMPDIR")).join("question-page.png");
    let _ = std::fs::remove_file(&shot);
    chrome(&[format!("--screenshot={}", shot.display())]);
    let img = image::open(&shot).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1100, 1250));
    // both maps were loaded and drawn: their room floors fill many pixels
    let floors = img
        .pixels()
        .filter(|p| floor_tints().contains(&p.0))
        .count();
    assert!(
        floors > 2 * 2000,
        "{floors} floor pixels in {}",
        shot.display()
    );
    // answer the question so the session ends
    let app = url.trim_start_matches("http://").trim_end_matches('/');
    let mut conn = TcpStream::connect(app).unwrap();
    let body = "question=0-0&choice=a";
    write!(
        conn,
        "POST /answer HTTP/1.1\r\nHost: {app}\r\nConnection: close\r\n\
         Content-Type: application/x-www-form-urlencoded\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut reply = String::new();
    BufReader::new(conn).read_line(&mut reply).unwrap();
    assert!(reply.starts_with("HTTP/1.1 303"), "{reply}");
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    weights(&String::from_utf8_lossy(&out.stdout), 5);
    for side in ["a", "b"] {
        let map = dir.path().join(format!("shot/clips/q0-p0-{side}-map.png"));
        assert!(image::open(&map).is_ok(), "{}", map.display());
    }
}

#[test]
fn demonstrations_are_pressed_on_the_web_page_in_headless_chromium() {
    let browser = chromium();
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let mut args = session("demo", "random", "web-demo");
    args.extend(["--n", "2", "--m", "2", "--ui", "web"]);
    // one step, then Stop: like the terminal's q, nothing is saved and the run exits 1
    let (code, _, err) = browse(browser, &args, dir.path(), Person::Press("wq"));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("the demonstration was stopped"), "{err}");
    assert!(err.contains("0 demonstrations are saved"), "{err}");
    // the rerun asks both: MoveAhead, RotateLeft, LookDown, End, then the next episode's
    // RotateRight, LookUp, End
    let (code, stdout, err) = browse(browser, &args, dir.path(), Person::Press("wajedue"));
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        err.matches("demonstration 1/2: episode ep-0").count(),
        1,
        "{err}"
    );
    assert_eq!(
        err.matches("demonstration 2/2: episode ep-1").count(),
        1,
        "{err}"
    );
    weights(&stdout, 5);
    let demos = promptnav::eval::record::read_records(&dir.path().join("web-demo/demos.jsonl"))
        .unwrap()
        .records;
    let got: Vec<(&str, &str, &[u8])> = demos
        .iter()
        .map(|d| {
            (
                d.episode_id.as_str(),
                d.policy.as_str(),
                d.actions.as_slice(),
            )
        })
        .collect();
    assert_eq!(
        got,
        [
            ("ep-0", "person", &[0u8, 1, 5, 3][..]),
            ("ep-1", "person", &[2u8, 4, 3][..])
        ],
        "{err}"
    );
    let result: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("web-demo/result.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(result["method"], "demo");
    assert_eq!(result["answers"], 2);
    weights(&result["weights"].to_string(), 5);
    // the rerun reuses both demonstrations: no page is opened, the same weights are printed
    let (code, again, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("http://"), "{err}");
    assert_eq!(again, stdout);
}

#[test]
fn infer_eval_writes_the_table_3_rows() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let args = [
        "infer",
        "eval",
        "--policy",
        "random",
        "--episodes",
        "episodes.jsonl",
        "--size",
        "64x64",
        "--users",
        "2",
        "--calibration",
        "4",
        "--pairwise",
        "3",
        "--group",
        "2:2",
        "--demo-rollouts",
        "2",
        "--candidates",
        "500",
        "--pool-size",
        "200",
        "--bootstrap",
        "20",
        "--out",
        "t3",
        "--json",
        "rows.json",
        "--quiet",
    ];
    let (code, stdout, err) = run(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("| method | N | M | Acc | peak | cosine | L1 |"),
        "{stdout}"
    );
    assert!(stdout.starts_with("Episodes: `custom:"), "{stdout}");
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("rows.json")).unwrap())
            .unwrap();
    let methods: Vec<(&str, u64, u64)> = rows
        .iter()
        .map(|r| {
            for key in ["method", "n", "m", "acc", "peak", "cosine", "l1"] {
                assert!(r.get(key).is_some(), "{key} missing in {r}");
            }
            let acc = r["acc"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&acc), "{r}");
            // the table names the episode list: here a file, so `custom:` and its hash
            assert!(r["split"].as_str().unwrap().starts_with("custom:"), "{r}");
            (
                r["method"].as_str().unwrap(),
                r["n"].as_u64().unwrap(),
                r["m"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        methods,
        [
            ("pairwise", 3, 1),
            ("group_random", 2, 2),
            ("group_active", 2, 2),
            ("demo", 1, 2),
            ("language_offline", 1, 1)
        ]
    );
    for f in ["table3.md", "table3.csv", "table3.json", "rollouts.jsonl"] {
        assert!(dir.path().join("t3").join(f).exists(), "{f}");
    }
    // the rerun replays every rollout and writes the same table
    let before = std::fs::read_to_string(dir.path().join("t3/table3.json")).unwrap();
    let mut again = args.to_vec();
    again.retain(|a| *a != "--quiet");
    let (code, _, err) = run(&again, dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("0 rollouts played"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("t3/table3.json")).unwrap(),
        before
    );
    // no policy and nothing shipped for it: bad input
    let (code, _, err) = run(
        &["infer", "eval", "--out", "x", "--task", "fleenav"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--policy"), "{err}");
}

#[test]
fn a_hosted_endpoint_without_its_key_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(bin())
        .args([
            "infer",
            "language",
            "--endpoint",
            "https://api.openai.com/v1",
        ])
        .args(["--api-key-env", "PROMPTNAV_TEST_CLI_KEY_UNSET", "I'm late!"])
        .env_remove("PROMPTNAV_TEST_CLI_KEY_UNSET")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("PROMPTNAV_TEST_CLI_KEY_UNSET"), "{err}");
    assert!(err.contains("local and http:// servers do not"), "{err}");
    // a closed set of choices is refused by clap, listing them
    let (code, _, err) = run(
        &["infer", "language", "--variant", "fancy", "--offline", "hi"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("plain, icl, cot, icl-cot"), "{err}");
}
