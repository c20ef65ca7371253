//! A tiny XML writer for MJCF: elements with attributes, indentation, escaping, and a fixed
//! number format so the same inputs give byte-identical documents.

use std::fmt::Write;

/// Formats a number for MJCF: rounded to 1e-6, shortest round-trip text, `-0` printed as `0`.
pub fn num(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// Formats a slice of numbers separated by spaces.
pub fn nums(v: &[f64]) -> String {
    v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(" ")
}

/// Formats RGBA colour components.
pub fn rgba(c: [f32; 4]) -> String {
    nums(&c.map(|x| ((x as f64) * 1e4).round() / 1e4))
}

/// Escapes a string for XML, SVG or HTML text and double- or single-quoted attributes (the
/// project's one escaper: MJCF, the plots' SVG labels, the preference web page).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// An XML document being written, with an indentation level.
#[derive(Debug, Default)]
pub struct Writer {
    out: String,
    depth: usize,
}

impl Writer {
    /// A new, empty document.
    pub fn new() -> Self {
        Writer::default()
    }

    fn indent(&mut self) {
        for _ in 0..self.depth {
            self.out.push_str("  ");
        }
    }

    fn attrs(&mut self, attrs: &[(&str, String)]) {
        for (k, v) in attrs {
            let _ = write!(self.out, " {k}=\"{}\"", escape(v));
        }
    }

    /// Writes `<name attrs...>` and indents what follows.
    pub fn open(&mut self, name: &str, attrs: &[(&str, String)]) {
        self.indent();
        let _ = write!(self.out, "<{name}");
        self.attrs(attrs);
        self.out.push_str(">\n");
        self.depth += 1;
    }

    /// Writes `</name>`.
    pub fn close(&mut self, name: &str) {
        self.depth = self.depth.saturating_sub(1);
        self.indent();
        let _ = writeln!(self.out, "</{name}>");
    }

    /// Writes an empty element `<name attrs.../>`.
    pub fn leaf(&mut self, name: &str, attrs: &[(&str, String)]) {
        self.indent();
        let _ = write!(self.out, "<{name}");
        self.attrs(attrs);
        self.out.push_str("/>\n");
    }

    /// Writes a comment line.
    pub fn comment(&mut self, text: &str) {
        self.indent();
        let _ = writeln!(self.out, "<!-- {} -->", text.replace("--", "- -"));
    }

    /// The finished document.
    pub fn finish(self) -> String {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_rounded_and_stable() {
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(-1e-9), "0");
        assert_eq!(num(2.5), "2.5");
        assert_eq!(nums(&[1.0, -2.0]), "1 -2");
    }

    #[test]
    fn writer_escapes_and_nests() {
        let mut w = Writer::new();
        w.open("a", &[("name", "x\"<y>".into())]);
        w.leaf("b", &[]);
        w.close("a");
        assert_eq!(w.finish(), "<a name=\"x&quot;&lt;y&gt;\">\n  <b/>\n</a>\n");
    }
}
