//! Dyna-Q+ against Dyna-Q on Sutton & Barto's changing mazes: cumulative reward on the
//! blocking maze (Figure 8.4) and on the shortcut maze (Figure 8.5), as SVG figures.
//!
//! ```text
//! cargo run --release --example dyna_plus [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/dyna_plus.rs"]
mod dyna_plus;

fn main() {
    let args = common::Args::parse();
    let section = dyna_plus::run(&args);
    common::emit(&args, &[section]);
}
