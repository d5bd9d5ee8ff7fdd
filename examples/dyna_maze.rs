//! Sutton & Barto's Figure 8.2: steps per episode of Dyna-Q on the Dyna maze with n = 0, 5
//! and 50 planning steps (30 runs x 50 episodes), written as an SVG figure, and the
//! greedy policy after 50 episodes drawn on the maze.
//!
//! ```text
//! cargo run --release --example dyna_maze [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/dyna.rs"]
mod dyna;

fn main() {
    let args = common::Args::parse();
    let section = dyna::maze(&args);
    common::emit(&args, &[section]);
}
