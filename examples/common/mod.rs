//! What every example shares: command-line arguments (`--json`, `--seed N`, `--out DIR`),
//! the report a worked example prints (a readable summary, or one JSON object), and SVG
//! figures drawn with plotters.
//!
//! Included by each example with `#[path = "common/mod.rs"] mod common;`.

#![allow(dead_code)]

pub mod figure;

use std::path::PathBuf;

use serde_json::{Map, Value, json};

/// Command-line arguments shared by the examples.
#[derive(Debug, Clone)]
pub struct Args {
    /// Print one JSON object instead of the readable summary.
    pub json: bool,
    /// The seed of every random draw.
    pub seed: u64,
    /// Where figures are written.
    pub out_dir: PathBuf,
}

impl Args {
    /// Parses `--json`, `--seed N` and `--out DIR` from the command line; exits with a
    /// message on anything else.
    pub fn parse() -> Args {
        let mut args = Args {
            json: false,
            seed: 0,
            out_dir: PathBuf::from("target/mbrl-figures"),
        };
        let mut it = std::env::args().skip(1);
        while let Some(a) = it.next() {
            match a.as_str() {
                "--json" => args.json = true,
                "--seed" => {
                    args.seed = it.next().and_then(|s| s.parse().ok()).unwrap_or_else(|| {
                        usage("--seed needs a non-negative integer");
                    })
                }
                "--out" => {
                    args.out_dir = it
                        .next()
                        .map(PathBuf::from)
                        .unwrap_or_else(|| usage("--out needs a directory"))
                }
                "-h" | "--help" => usage(""),
                other => usage(&format!("unknown argument `{other}`")),
            }
        }
        args
    }

    /// `out_dir/name`, creating `out_dir` if needed.
    pub fn figure_path(&self, name: &str) -> PathBuf {
        std::fs::create_dir_all(&self.out_dir).expect("cannot create the figure directory");
        self.out_dir.join(name)
    }
}

fn usage(problem: &str) -> ! {
    if !problem.is_empty() {
        eprintln!("error: {problem}");
    }
    eprintln!("usage: [--json] [--seed N] [--out DIR]");
    std::process::exit(2)
}

/// The results of one worked example: readable lines, and named values for JSON.
#[derive(Debug, Clone)]
pub struct Section {
    /// A short key (`sgd`, `cem`, ...), the JSON field of this section.
    pub key: &'static str,
    /// The title printed above the lines.
    pub title: String,
    lines: Vec<String>,
    values: Map<String, Value>,
    figures: Vec<PathBuf>,
}

impl Section {
    /// An empty section.
    pub fn new(key: &'static str, title: impl Into<String>) -> Section {
        Section {
            key,
            title: title.into(),
            lines: Vec::new(),
            values: Map::new(),
            figures: Vec::new(),
        }
    }

    /// A readable line (not in JSON).
    pub fn line(&mut self, text: impl Into<String>) {
        self.lines.push(text.into());
    }

    /// A named result for JSON (not printed; pair it with a `line`).
    pub fn value(&mut self, key: &str, value: impl Into<Value>) {
        self.values.insert(key.to_string(), value.into());
    }

    /// A number printed as `label: value (reference: r)` and stored under `key`.
    pub fn metric(&mut self, key: &str, label: &str, value: f64, reference: Option<&str>) {
        match reference {
            Some(r) => self.line(format!("{label}: {value:.6} (reference: {r})")),
            None => self.line(format!("{label}: {value:.6}")),
        }
        self.value(key, value);
    }

    /// Records a figure written by the example.
    pub fn figure(&mut self, path: PathBuf) {
        self.line(format!("figure: {}", path.display()));
        self.figures.push(path);
    }

    /// The section as a JSON object (its values and figure paths).
    pub fn to_json(&self) -> Value {
        let mut v = self.values.clone();
        v.insert(
            "figures".into(),
            json!(
                self.figures
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
            ),
        );
        Value::Object(v)
    }

    /// Prints the title and the lines.
    pub fn print(&self) {
        println!("== {} ==", self.title);
        for l in &self.lines {
            println!("  {l}");
        }
        println!();
    }
}

/// Prints the sections: readable, or as one JSON object keyed by section.
pub fn emit(args: &Args, sections: &[Section]) {
    if args.json {
        let mut all = Map::new();
        all.insert("seed".into(), json!(args.seed));
        for s in sections {
            all.insert(s.key.to_string(), s.to_json());
        }
        println!("{}", Value::Object(all));
    } else {
        for s in sections {
            s.print();
        }
    }
}
