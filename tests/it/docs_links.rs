//! The repository stands alone: comments cite `docs/<page>.md#<anchor>` sections that exist,
//! never requirement ids, `design.md` or `reference/` briefs kept outside the repository, and
//! the links between the docs pages resolve.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` (recursively) whose name ends in one of `exts`, sorted.
fn files(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, exts, out);
        } else if exts.iter().any(|e| p.to_string_lossy().ends_with(e)) {
            out.push(p);
        }
    }
}

/// The source files whose comments are checked: Rust, shell and Python under `src`, `tests`,
/// `benches`, `examples` and `scripts`, plus `build.rs`.
fn sources() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["src", "tests", "benches", "examples", "scripts"] {
        files(&root().join(dir), &[".rs", ".sh", ".py"], &mut out);
    }
    let build = root().join("build.rs");
    if build.exists() {
        out.push(build);
    }
    out
}

/// The comment text of each line of a source file, with its 1-based line number: a whole-line
/// comment (`//`, `///`, `//!` in Rust; `#` in shell and Python), or in Rust the part after a
/// ` // ` that follows code.
fn comments(path: &Path, text: &str) -> Vec<(usize, String)> {
    let rust = path.extension().is_some_and(|e| e == "rs");
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        let c = if rust {
            if t.starts_with("//") {
                Some(t)
            } else {
                line.find(" // ").map(|k| &line[k + 1..])
            }
        } else if t.starts_with('#') {
            Some(t)
        } else {
            None
        };
        if let Some(c) = c {
            out.push((i + 1, c.to_string()));
        }
    }
    out
}

/// Requirement ids of the form `R<digits>` standing alone (not part of a longer word).
fn requirement_ids(s: &str) -> Vec<String> {
    let b = s.as_bytes();
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = Vec::new();
    for i in 0..b.len() {
        if b[i] != b'R' || (i > 0 && word(b[i - 1])) {
            continue;
        }
        let mut j = i + 1;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > i + 1 && (j == b.len() || !word(b[j])) {
            out.push(s[i..j].to_string());
        }
    }
    out
}

/// GitHub's anchor for a Markdown heading: lower case, punctuation other than `-` and `_`
/// dropped, spaces turned into `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a Markdown page (headings outside code fences, GitHub's `-1`, `-2` suffixes
/// for repeats) and the headings that repeat an anchor.
fn anchors(text: &str) -> (BTreeSet<String>, Vec<String>) {
    let mut set = BTreeSet::new();
    let mut repeats = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if (1..=6).contains(&hashes) && line[hashes..].starts_with(' ') {
            let base = slug(&line[hashes..]);
            let mut a = base.clone();
            let mut n = 0;
            while set.contains(&a) {
                n += 1;
                a = format!("{base}-{n}");
            }
            if n > 0 {
                repeats.push(line.to_string());
            }
            set.insert(a);
        }
    }
    (set, repeats)
}

/// Every `docs/<page>.md` or `docs/<page>.md#<anchor>` cited in `s`.
fn doc_citations(s: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(k) = rest.find("docs/") {
        let tail = &rest[k + 5..];
        let end = tail
            .find(|c: char| !(c.is_ascii_alphanumeric() || "-_.#/".contains(c)))
            .unwrap_or(tail.len());
        let cite = tail[..end].trim_end_matches('.');
        if let Some((page, anchor)) = cite.split_once('#') {
            out.push((page.to_string(), Some(anchor.to_string())));
        } else if cite.ends_with(".md") {
            out.push((cite.to_string(), None));
        }
        rest = &tail[end..];
    }
    out
}

/// Markdown links `](target)` of a docs page that point into `docs/` (relative page links and
/// same-page anchors), as (page, anchor).
fn page_links(page: &str, text: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("](") {
        let tail = &rest[k + 2..];
        let end = tail.find(')').unwrap_or(tail.len());
        let target = &tail[..end];
        rest = &tail[end..];
        if target.contains("://") || target.contains('/') {
            continue;
        }
        let (file, anchor) = match target.split_once('#') {
            Some((f, a)) => (f, Some(a.to_string())),
            None => (target, None),
        };
        let file = if file.is_empty() { page } else { file };
        if file.ends_with(".md") {
            out.push((file.to_string(), anchor));
        }
    }
    out
}

/// Checks one citation against the docs folder; returns a problem, if any.
fn check(page: &str, anchor: Option<&str>) -> Option<String> {
    let path = root().join("docs").join(page);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Some(format!("docs/{page} does not exist"));
    };
    let anchor = anchor?;
    let (set, _) = anchors(&text);
    (!set.contains(anchor)).then(|| format!("docs/{page} has no section #{anchor}"))
}

#[test]
fn comments_cite_no_requirement_ids_or_outside_briefs() {
    let me = root().join(file!());
    let mut bad = Vec::new();
    for path in sources() {
        if path == me {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let rel = path.strip_prefix(root()).unwrap().display().to_string();
        for (line, c) in comments(&path, &text) {
            let mut why: Vec<String> = requirement_ids(&c)
                .into_iter()
                .map(|r| format!("requirement id {r}"))
                .collect();
            for outside in ["design.md", "reference/", "promptable-behaviors.md"] {
                if c.contains(outside) {
                    why.push(format!("`{outside}`"));
                }
            }
            if !why.is_empty() {
                bad.push(format!("{rel}:{line}: {}: {}", why.join(", "), c.trim()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "comments must cite docs/ sections (docs/decisions.md#...), not requirement ids or \
         files outside the repository:\n{}",
        bad.join("\n")
    );
}

#[test]
fn every_cited_docs_section_exists() {
    let mut cited = 0;
    let mut bad = Vec::new();
    let mut texts: Vec<(String, String)> = sources()
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(root()).unwrap().display().to_string();
            (rel, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    for top in ["README.md", "ARCHITECTURE.md"] {
        texts.push((
            top.into(),
            std::fs::read_to_string(root().join(top)).unwrap(),
        ));
    }
    let me = root().join(file!());
    let me = me.strip_prefix(root()).unwrap().display().to_string();
    for (rel, text) in &texts {
        if *rel == me {
            continue;
        }
        for (n, line) in text.lines().enumerate() {
            for (page, anchor) in doc_citations(line) {
                cited += 1;
                if let Some(why) = check(&page, anchor.as_deref()) {
                    bad.push(format!("{rel}:{}: {why}", n + 1));
                }
            }
        }
    }
    assert!(
        cited > 50,
        "only {cited} docs citations found: is the scan broken?"
    );
    assert!(
        bad.is_empty(),
        "dangling docs citations:\n{}",
        bad.join("\n")
    );
}

#[test]
fn docs_pages_link_to_sections_that_exist_and_anchors_are_unique() {
    let mut pages = Vec::new();
    files(&root().join("docs"), &[".md"], &mut pages);
    assert!(pages.len() >= 6, "docs/ has {} pages", pages.len());
    let mut bad = Vec::new();
    for path in &pages {
        let page = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(path).unwrap();
        let (_, repeats) = anchors(&text);
        for h in repeats {
            bad.push(format!("docs/{page}: heading repeats an anchor: {h}"));
        }
        for (target, anchor) in page_links(&page, &text) {
            if let Some(why) = check(&target, anchor.as_deref()) {
                bad.push(format!("docs/{page}: link to {target}: {why}"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn the_scanners_see_what_they_must() {
    assert_eq!(
        requirement_ids("see R12, (R6) and R1–R5"),
        ["R12", "R6", "R1", "R5"]
    );
    assert!(requirement_ids("RN50, R2D2, BR7, 3R4, R").is_empty());
    assert_eq!(slug("Table 3 metrics"), "table-3-metrics");
    assert_eq!(
        slug("Deviations from `ProcTHOR`"),
        "deviations-from-procthor"
    );
    assert_eq!(
        doc_citations("(`docs/rewards.md#house-exploration`), docs/metrics.md."),
        [
            (
                "rewards.md".to_string(),
                Some("house-exploration".to_string())
            ),
            ("metrics.md".to_string(), None)
        ]
    );
    let (set, repeats) = anchors("# A\n```\n# not a heading\n```\n## B c\n## A\n");
    assert_eq!(
        set.into_iter().collect::<Vec<_>>(),
        ["a", "a-1", "b-c"].map(String::from)
    );
    assert_eq!(repeats, ["## A"]);
    let rust = Path::new("x.rs");
    assert_eq!(
        comments(rust, "let u = \"http://x\";\nf(); // R9\n    /// doc"),
        [(2, "// R9".to_string()), (3, "/// doc".to_string())]
    );
}
