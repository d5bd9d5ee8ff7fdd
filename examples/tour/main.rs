//! The tour of mbrl: every worked example in order, each with the numbers it is about and
//! their reference values.
//!
//! ```text
//! cargo run --release --example tour              # readable summary, figures as SVG
//! cargo run --release --example tour -- --json    # one JSON object, for scripts
//! ```

#[path = "../common/mod.rs"]
mod common;
mod parts;

fn main() {
    let args = common::Args::parse();
    let start = std::time::Instant::now();
    let sections = parts::run_all(&args, true);
    common::emit(&args, &sections);
    let done = format!(
        "tour finished in {:.1} s; figures in {}",
        start.elapsed().as_secs_f64(),
        args.out_dir.display()
    );
    if args.json {
        eprintln!("{done}");
    } else {
        println!("{done}");
    }
}
