//! `cargo bench`: the same measurements as `promptnav bench`, written to
//! `target/bench-results.json`.

fn main() {
    let opts = promptnav::bench::BenchOptions::default();
    let results = promptnav::bench::run(&opts, &|line| eprintln!("bench: {line}"))
        .expect("an EGL device (see `promptnav bench`'s error)");
    let text = serde_json::to_string_pretty(&results).expect("json") + "\n";
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-results.json");
    promptnav::io::write_atomic(&path, text.as_bytes()).expect("write results");
    print!("{text}");
}
