//! Dependencies run one way: every `crate::…` and `super::…` path in `src/**/*.rs` (in code,
//! not comments or strings; unit tests included) goes from a top-level module to one on a
//! lower line of the layer list in ARCHITECTURE.md's "Layers" block, and inside each top-level
//! module the files (tests left out) form no cycle. Failures name the file, the line and the
//! offending edge.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Upward paths another change of the same issue removes, as `(module, path)`: allowed
/// until then, and an error once no file uses them (so the list only shrinks).
/// `fnv1a` moves out of `render::topdown` to where every module can reach it.
const PENDING: &[(&str, &str)] = &[];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The layers of ARCHITECTURE.md's fenced `layers` block, lowest first: one line per layer,
/// modules separated by spaces.
fn layers() -> BTreeMap<String, usize> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let block = text
        .split("```layers\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("ARCHITECTURE.md has a ```layers block");
    let mut out = BTreeMap::new();
    for (i, line) in block.lines().enumerate() {
        for m in line.split_whitespace() {
            assert!(
                out.insert(m.to_string(), i).is_none(),
                "ARCHITECTURE.md lists {m} in two layers"
            );
        }
    }
    out
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file under `src` (`src/a/mod.rs` and `src/a.rs` are `a`).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") {
        parts.push(stem.to_string());
    }
    parts
}

/// `src` with comments, string and character literals blanked (newlines kept, so byte
/// offsets keep their line numbers).
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = b.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    let mut i = 0;
    while i < b.len() {
        let start = i;
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            blank(&mut out, start, i);
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            blank(&mut out, start, i);
        } else if b[i] == b'r'
            && (i == 0 || !is_ident(b[i - 1]))
            && matches!(b.get(i + 1), Some(b'"' | b'#'))
        {
            // a raw string r"…" or r#"…"#
            let mut j = i + 1;
            while b.get(j) == Some(&b'#') {
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                i += 1;
                continue;
            }
            let hashes = j - i - 1;
            let mut close = vec![b'"'];
            close.extend(std::iter::repeat_n(b'#', hashes));
            i = j + 1;
            while i < b.len() && !b[i..].starts_with(&close) {
                i += 1;
            }
            i = (i + close.len()).min(b.len());
            blank(&mut out, start, i);
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i = (i + 1).min(b.len());
            blank(&mut out, start, i);
        } else if b[i] == b'\'' {
            // a character literal ('x', '\n', '\u{…}'), not a lifetime
            let end = if b.get(i + 1) == Some(&b'\\') {
                b[i + 2..]
                    .iter()
                    .position(|&c| c == b'\'')
                    .map(|p| i + 3 + p)
            } else {
                let ch = src[i + 1..].chars().next().map_or(1, char::len_utf8);
                (b.get(i + 1 + ch) == Some(&b'\'')).then_some(i + 2 + ch)
            };
            match end {
                Some(e) => {
                    blank(&mut out, start, e);
                    i = e;
                }
                None => i += 1,
            }
        } else {
            i += 1;
        }
    }
    String::from_utf8(out).unwrap()
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// One path found in a file: the module it appears in, the absolute path it names (module
/// segments and item, at most the first few), its line, and whether it is in test code.
#[derive(Debug, Clone)]
struct Use {
    from: Vec<String>,
    to: Vec<String>,
    line: usize,
    test: bool,
    text: String,
}

/// The identifier at `i`, if any, and where it ends.
fn ident_at(b: &[u8], i: usize) -> Option<(String, usize)> {
    let mut j = i;
    while j < b.len() && is_ident(b[j]) {
        j += 1;
    }
    (j > i && !b[i].is_ascii_digit()).then(|| (String::from_utf8_lossy(&b[i..j]).into_owned(), j))
}

fn skip_ws(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && b[i].is_ascii_whitespace() {
        i += 1;
    }
    i
}

/// The paths a path expression starting at `i` (after its first segment) names: `a::b::c`,
/// or a use tree `a::{b, c::{d}}` expanded into each leaf. Each path is `prefix` plus the
/// segments read. Returns them and where the expression ends.
fn read_tree(b: &[u8], mut i: usize, prefix: Vec<String>) -> (Vec<Vec<String>>, usize) {
    let mut path = prefix;
    loop {
        let j = skip_ws(b, i);
        if !b[j..].starts_with(b"::") {
            return (vec![path], i);
        }
        let k = skip_ws(b, j + 2);
        if b.get(k) == Some(&b'{') {
            let mut out = Vec::new();
            let mut m = k + 1;
            loop {
                m = skip_ws(b, m);
                match b.get(m) {
                    Some(b'}') => return (out, m + 1),
                    Some(b',') => m += 1,
                    Some(_) => match ident_at(b, m) {
                        Some((seg, e)) => {
                            let mut p = path.clone();
                            p.push(seg);
                            let (more, e) = read_tree(b, e, p);
                            out.extend(more);
                            m = e;
                            // skip an `as alias`
                            let n = skip_ws(b, m);
                            if b[n..].starts_with(b"as ") {
                                m = ident_at(b, skip_ws(b, n + 3)).map_or(n + 3, |(_, e)| e);
                            }
                        }
                        None => m += 1, // `*` or `self`-less punctuation
                    },
                    None => return (out, m),
                }
            }
        }
        match ident_at(b, k) {
            Some((seg, e)) => {
                path.push(seg);
                i = e;
            }
            None => return (vec![path], k),
        }
    }
}

/// The paths of one file (module path `module`) that start with `crate`, `super` or `self`,
/// resolved to absolute module paths, with inline `mod x { … }` blocks and `#[cfg(test)]`
/// marks followed.
fn uses_of(module: &[String], test_file: bool, src: &str) -> (Vec<Use>, Vec<String>) {
    let code = code_only(src);
    let b = code.as_bytes();
    let line_of = |at: usize| code[..at].matches('\n').count() + 1;
    let mut out = Vec::new();
    let mut test_children = Vec::new();
    // (module path, test, brace depth at which it closes)
    let mut stack: Vec<(Vec<String>, bool, usize)> = vec![(module.to_vec(), test_file, 0)];
    let mut depth = 0usize;
    let mut cfg_test = false;
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'{' => {
                depth += 1;
                i += 1;
                continue;
            }
            b'}' => {
                if stack.len() > 1 && stack.last().unwrap().2 == depth {
                    stack.pop();
                }
                depth -= 1;
                i += 1;
                continue;
            }
            b'#' if b[i..].starts_with(b"#[cfg(test)]") => {
                cfg_test = true;
                i += "#[cfg(test)]".len();
                continue;
            }
            b';' => {
                cfg_test = false;
                i += 1;
                continue;
            }
            _ => {}
        }
        if i > 0 && is_ident(b[i - 1]) {
            i += 1;
            continue;
        }
        let Some((word, end)) = ident_at(b, i) else {
            i += 1;
            continue;
        };
        let (here, test, _) = stack.last().unwrap().clone();
        match word.as_str() {
            "mod" => {
                if let Some((name, e)) = ident_at(b, skip_ws(b, end)) {
                    let after = skip_ws(b, e);
                    let mut inner = here.clone();
                    inner.push(name.clone());
                    if b.get(after) == Some(&b'{') {
                        stack.push((inner, test || cfg_test, depth + 1));
                    } else if cfg_test {
                        test_children.push(name);
                    }
                    cfg_test = false;
                    i = after;
                    continue;
                }
            }
            "fn" | "struct" | "enum" | "impl" | "trait" | "const" | "static" | "type" => {
                cfg_test = false;
            }
            "crate" | "super" | "self" if b[skip_ws(b, end)..].starts_with(b"::") => {
                // resolve the prefix: crate::, super::super::, self::
                let mut base: Vec<String> = match word.as_str() {
                    "crate" => Vec::new(),
                    "super" => here[..here.len().saturating_sub(1)].to_vec(),
                    _ => here.clone(),
                };
                let mut e = end;
                while word == "super" && b[skip_ws(b, e)..].starts_with(b"::") {
                    let j = skip_ws(b, skip_ws(b, e) + 2);
                    match ident_at(b, j) {
                        Some((s, f)) if s == "super" => {
                            base.pop();
                            e = f;
                        }
                        _ => break,
                    }
                }
                let (paths, stop) = read_tree(b, e, base);
                let text = code[i..stop].split_whitespace().collect::<String>();
                for to in paths {
                    out.push(Use {
                        from: here.clone(),
                        to,
                        line: line_of(i),
                        test: test || cfg_test,
                        text: text.clone(),
                    });
                }
                i = stop.max(i + 1);
                continue;
            }
            _ => {}
        }
        i = end;
    }
    (out, test_children)
}

/// Every path of every file under `src` (`main.rs` is the binary, a crate of its own), with
/// the file's path relative to the repository.
fn all_uses() -> Vec<(String, Use)> {
    let src = root().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut test_modules: BTreeSet<Vec<String>> = BTreeSet::new();
    // parents (`mod.rs` first in its folder) before children, so that a `#[cfg(test)] mod x;`
    // marks the file `x` as test code
    files.sort_by_key(|f| (f.components().count(), !f.ends_with("mod.rs")));
    let mut out = Vec::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        if rel == Path::new("main.rs") {
            continue;
        }
        let module = module_of(rel);
        let test = (1..=module.len()).any(|n| test_modules.contains(&module[..n]));
        let text = std::fs::read_to_string(&f).unwrap();
        let (uses, test_children) = uses_of(&module, test, &text);
        for c in test_children {
            let mut m = module.clone();
            m.push(c);
            test_modules.insert(m);
        }
        let name = format!("src/{}", rel.display());
        out.extend(uses.into_iter().map(|u| (name.clone(), u)));
    }
    out
}

#[test]
fn modules_only_use_lower_layers() {
    let layers = layers();
    let uses = all_uses();
    let mut modules: BTreeSet<String> = BTreeSet::new();
    for entry in std::fs::read_dir(root().join("src")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        let m = name.trim_end_matches(".rs");
        if !matches!(m, "lib" | "main") {
            modules.insert(m.to_string());
        }
    }
    let listed: BTreeSet<String> = layers.keys().cloned().collect();
    assert_eq!(
        modules, listed,
        "ARCHITECTURE.md's layers must list exactly the top-level modules of src/"
    );
    let mut bad = BTreeSet::new();
    let mut pending_used = BTreeSet::new();
    for (file, u) in &uses {
        let (Some(from), Some(to)) = (u.from.first(), u.to.first()) else {
            continue;
        };
        if from == to || !layers.contains_key(to) {
            continue;
        }
        let path = u.to.join("::");
        if let Some(p) = PENDING.iter().find(|(m, p)| m == from && path == *p) {
            pending_used.insert(*p);
            continue;
        }
        if layers[from] <= layers[to] {
            bad.insert(format!(
                "{file}:{}: `{from}` uses `{to}` ({}), which is not on a lower layer",
                u.line, u.text
            ));
        }
    }
    for p in PENDING {
        if !pending_used.contains(p) {
            bad.insert(format!(
                "`{}` no longer uses `{}`: remove it from PENDING",
                p.0, p.1
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "imports against ARCHITECTURE.md's layers:\n{}",
        bad.into_iter().collect::<Vec<_>>().join("\n")
    );
}

/// The file-level child of `module` that item `name` of `module`'s own file comes from: a
/// child of that name, or a name the module imports from a child (`use child::{Name}`,
/// `pub use child::*` with the child's public items).
fn child_of(
    module: &str,
    name: &str,
    children: &BTreeSet<String>,
    imports: &BTreeMap<(String, String), String>,
) -> Option<String> {
    if children.contains(name) {
        return Some(name.to_string());
    }
    imports
        .get(&(module.to_string(), name.to_string()))
        .cloned()
}

/// The edges between the files of one module, `(from, to)`, each with where it was first seen:
/// file, line and path.
type Edges = BTreeMap<(String, String), (String, usize, String)>;

#[test]
fn the_files_of_a_module_form_no_cycle() {
    let uses = all_uses();
    let src = root().join("src");
    // children of each top-level module, and the names its own file imports from them
    let mut children: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    for f in &files {
        let m = module_of(f.strip_prefix(&src).unwrap());
        if m.len() >= 2 {
            children
                .entry(m[0].clone())
                .or_default()
                .insert(m[1].clone());
        }
    }
    let mut imports: BTreeMap<(String, String), String> = BTreeMap::new();
    for (_, u) in &uses {
        // `use self::child::Name` inside a module's own file
        if u.from.len() == 1 && u.to.len() >= 3 && u.to[0] == u.from[0] {
            imports.insert((u.to[0].clone(), u.to[2].clone()), u.to[1].clone());
        }
    }
    for (m, kids) in &children {
        let own = if src.join(m).join("mod.rs").exists() {
            src.join(m).join("mod.rs")
        } else {
            continue;
        };
        let text = code_only(&std::fs::read_to_string(own).unwrap());
        let b = text.as_bytes();
        let mut i = 0;
        while let Some(p) = text[i..].find("use ") {
            let at = i + p;
            i = at + 4;
            if at > 0 && is_ident(b[at - 1]) {
                continue;
            }
            let Some((first, e)) = ident_at(b, skip_ws(b, at + 4)) else {
                continue;
            };
            let (first, e) = if first == "self" {
                match ident_at(b, skip_ws(b, skip_ws(b, e) + 2)) {
                    Some(x) => x,
                    None => continue,
                }
            } else {
                (first, e)
            };
            if !kids.contains(&first) {
                continue;
            }
            if text[e..].trim_start().starts_with("::*") {
                // a glob: the child's public items
                let child = ["", "/mod"]
                    .iter()
                    .map(|s| src.join(m).join(format!("{first}{s}.rs")))
                    .find(|p| p.exists())
                    .unwrap();
                let ctext = code_only(&std::fs::read_to_string(child).unwrap());
                for kw in ["struct", "enum", "fn", "const", "type", "trait", "static"] {
                    for (k, _) in ctext.match_indices(&format!("pub {kw} ")) {
                        let s = k + 5 + kw.len();
                        if let Some((n, _)) = ident_at(ctext.as_bytes(), s) {
                            imports.insert((m.clone(), n), first.clone());
                        }
                    }
                }
                continue;
            }
            let (paths, _) = read_tree(b, e, vec![first.clone()]);
            for p in paths {
                if let Some(n) = p.last() {
                    imports.insert((m.clone(), n.clone()), first.clone());
                }
            }
        }
    }
    // edges between the children of each module (code outside tests)
    let mut edges: BTreeMap<String, Edges> = BTreeMap::new();
    for (file, u) in &uses {
        if u.test || u.from.len() < 2 || u.to.len() < 2 || u.from[0] != u.to[0] {
            continue;
        }
        let m = &u.from[0];
        // a module of one file has no files to order (its inline modules do not count)
        let Some(kids) = children.get(m) else {
            continue;
        };
        let Some(to) = child_of(m, &u.to[1], kids, &imports) else {
            continue;
        };
        if to != u.from[1] {
            edges
                .entry(m.clone())
                .or_default()
                .entry((u.from[1].clone(), to))
                .or_insert((file.clone(), u.line, u.text.clone()));
        }
    }
    let mut bad = Vec::new();
    for (m, e) in &edges {
        for scc in cycles(e) {
            let mut lines = vec![format!("`{m}`: {} form a cycle:", scc.join(", "))];
            for ((a, b), (file, line, text)) in e {
                if scc.contains(a) && scc.contains(b) {
                    lines.push(format!(
                        "  {file}:{line}: `{m}::{a}` uses `{m}::{b}` ({text})"
                    ));
                }
            }
            bad.push(lines.join("\n"));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The strongly connected components of more than one node (Tarjan), each sorted.
fn cycles<V>(edges: &BTreeMap<(String, String), V>) -> Vec<Vec<String>> {
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges.keys() {
        next.entry(a).or_default().push(b);
        next.entry(b).or_default();
    }
    struct T<'a> {
        next: &'a BTreeMap<&'a str, Vec<&'a str>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        for &w in &t.next[v] {
            if !t.index.contains_key(w) {
                visit(t, w);
                let l = t.low[w].min(t.low[v]);
                t.low.insert(v, l);
            } else if t.stack.contains(&w) {
                let l = t.index[w].min(t.low[v]);
                t.low.insert(v, l);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        next: &next,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for &v in next.keys() {
        if !t.index.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

#[test]
fn the_scanner_resolves_paths_and_skips_comments_and_strings() {
    let src = "use super::{a::B, c};\n\
               // crate::house::X\n\
               let s = \"crate::env::Y\";\n\
               let c = '{';\n\
               #[cfg(test)]\n\
               mod tests {\n    use crate::eval::{run::{self as r}, Z};\n    use super::super::q;\n}\n";
    let module = vec!["prefs".to_string(), "group".to_string()];
    let (uses, _) = uses_of(&module, false, src);
    let got: Vec<(String, usize, bool)> = uses
        .iter()
        .map(|u| (u.to.join("::"), u.line, u.test))
        .collect();
    assert_eq!(
        got,
        vec![
            ("prefs::a::B".to_string(), 1, false),
            ("prefs::c".to_string(), 1, false),
            ("eval::run::self".to_string(), 7, true),
            ("eval::Z".to_string(), 7, true),
            ("prefs::q".to_string(), 8, true),
        ]
    );
    // the edge out of a cycle is found, and one into it is not part of it
    let e: BTreeMap<(String, String), ()> = [("a", "b"), ("b", "a"), ("c", "a")]
        .iter()
        .map(|(x, y)| ((x.to_string(), y.to_string()), ()))
        .collect();
    assert_eq!(cycles(&e), vec![vec!["a".to_string(), "b".to_string()]]);
}
